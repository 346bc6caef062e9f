//! The critic: LSTD-Q estimates of the natural gradient (eq 25-29), the
//! window test that decides when it has settled, and forgetting (eq 31-32).
//!
//! Per critic (one per GMM component, as the paper applies the algorithm to
//! each mean separately, or one over all means), each trial adds its basis
//! vector `phi` and reward `R` to the sufficient statistics
//!
//! ```text
//! A = A + phi phi^T,   b = b + phi R          (eq 27-28; A_1 = I, b_1 = 0)
//! [v, w] = A^-1 b                             (eq 29)
//! ```
//!
//! with `phi = [1, S'^-1 eps_k]` for episode exploration and
//! `phi = sum_n gamma^n [1, h[n,k] Sigma'[n]^-1 eps[n]]` for step
//! exploration (eq 25). `w` estimates the natural gradient; once its angle
//! to each of its last `h` values is below `epsilon`, the actor may step
//! (eq 30) and the statistics are forgotten, `A = beta A`, `b = beta b`
//! (eq 31-32).

use super::basis::ModulationBasis;
use super::config::Exploration;

/// In-place Cholesky solve of the small SPD system `a x = b` (p x p,
/// row-major); `l` is scratch of p*p. Returns false if `a` is not positive
/// definite. Hand-written because the per-trial critic solve must not allocate.
pub(crate) fn cholesky_solve(a: &[f64], b: &[f64], p: usize, l: &mut [f64], x: &mut [f64]) -> bool {
    for i in 0..p {
        for j in 0..=i {
            let mut sum = a[i * p + j];
            for k in 0..j {
                sum -= l[i * p + k] * l[j * p + k];
            }
            if i == j {
                if sum <= 0.0 || !sum.is_finite() {
                    return false;
                }
                l[i * p + i] = sum.sqrt();
            } else {
                l[i * p + j] = sum / l[j * p + j];
            }
        }
    }
    for i in 0..p {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i * p + k] * x[k];
        }
        x[i] = sum / l[i * p + i];
    }
    for i in (0..p).rev() {
        let mut sum = x[i];
        for k in i + 1..p {
            sum -= l[k * p + i] * x[k];
        }
        x[i] = sum / l[i * p + i];
    }
    true
}

/// The angle between two vectors; infinite when one is zero.
fn angle(a: &[f64], b: &[f64]) -> f64 {
    let (mut dot, mut na, mut nb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        dot += x * y;
        na += x * x;
        nb += y * y;
    }
    if na == 0.0 || nb == 0.0 {
        return f64::INFINITY;
    }
    libm::acos((dot / (na.sqrt() * nb.sqrt())).clamp(-1.0, 1.0))
}

/// One critic: LSTD-Q statistics and the window of recent gradients.
pub(crate) struct Critic {
    /// The components it covers: `first_component .. first_component + n_components`.
    pub(crate) first_component: usize,
    n_components: usize,
    /// Length of `phi`: 1 + n_components * s.
    n_params: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    phi: Vec<f64>,
    /// The solution `[v, w]` of eq 29.
    solution: Vec<f64>,
    /// Ring of the last `h` gradients w (each `n_params - 1` long).
    history: Vec<f64>,
    history_len: usize,
    history_next: usize,
    /// Updates made so far, `j` of the fisher step's decay.
    pub(crate) updates: usize,
    /// Fisher information of the covered means ((p-1) x (p-1), row-major).
    fisher: Vec<f64>,
}

impl Critic {
    /// A critic of `n_components` components from `first_component`, `s`
    /// joints each, window `h`, Fisher information `fisher`.
    pub(crate) fn new(
        first_component: usize,
        n_components: usize,
        s: usize,
        h: usize,
        fisher: Vec<f64>,
    ) -> Self {
        let p = 1 + n_components * s;
        let mut a = vec![0.0; p * p];
        for i in 0..p {
            a[i * p + i] = 1.0; // A_1 = I (eq 27)
        }
        Self {
            first_component,
            n_components,
            n_params: p,
            a,
            b: vec![0.0; p],
            phi: vec![0.0; p],
            solution: vec![0.0; p],
            history: vec![0.0; h * (p - 1)],
            history_len: 0,
            history_next: 0,
            updates: 0,
            fisher,
        }
    }

    pub(crate) fn n_params(&self) -> usize {
        self.n_params
    }

    /// The basis vector `phi` of this trial (eq 25) from the score of its
    /// noise of kind `kind` (`ExplorationNoise::score`).
    pub(crate) fn fill_basis(
        &mut self,
        kind: Exploration,
        score: &[f64],
        basis: &ModulationBasis,
        gamma_d: f64,
    ) {
        let (n, k, s) = (basis.n, basis.k, basis.s);
        self.phi.iter_mut().for_each(|x| *x = 0.0);
        match kind {
            Exploration::Episode => {
                self.phi[0] = 1.0;
                for a in 0..self.n_components {
                    let j = self.first_component + a;
                    self.phi[1 + a * s..1 + (a + 1) * s]
                        .copy_from_slice(&score[j * s..(j + 1) * s]);
                }
            }
            Exploration::Step => {
                let mut g = 1.0;
                for t in 0..n - 1 {
                    self.phi[0] += g;
                    for a in 0..self.n_components {
                        let w = g * basis.h[t * k + self.first_component + a];
                        for i in 0..s {
                            self.phi[1 + a * s + i] += w * score[t * s + i];
                        }
                    }
                    g *= gamma_d;
                }
            }
        }
    }

    /// Sets the basis to `[1, score]`: for a critic of parameters other than
    /// the means (the learned gamma's exponent), whose score the learner
    /// computes itself.
    pub(crate) fn set_basis(&mut self, score: &[f64]) {
        self.phi[0] = 1.0;
        self.phi[1..].copy_from_slice(score);
    }

    pub(crate) fn basis_vector(&self) -> &[f64] {
        &self.phi
    }

    /// Adds the trial with basis `phi` and reward `r` to the sufficient
    /// statistics (eq 27-28) and solves for `[v, w]` (eq 29) by Cholesky.
    /// False when the system has no solution this trial.
    pub(crate) fn observe(&mut self, r: f64, scratch: &mut [f64]) -> bool {
        let p = self.n_params;
        for i in 0..p {
            for j in 0..p {
                self.a[i * p + j] += self.phi[i] * self.phi[j];
            }
            self.b[i] += self.phi[i] * r;
        }
        cholesky_solve(
            &self.a,
            &self.b,
            p,
            &mut scratch[..p * p],
            &mut self.solution,
        )
    }

    /// The current natural-gradient estimate `w`.
    pub(crate) fn gradient(&self) -> &[f64] {
        &self.solution[1..]
    }

    /// Whether `w` has settled: its window of `h` past values is full and
    /// each lies within `epsilon` radians of it.
    pub(crate) fn settled(&self, h: usize, epsilon: f64) -> bool {
        let q = self.n_params - 1;
        let w = self.gradient();
        self.history_len == h
            && (0..h).all(|i| angle(w, &self.history[i * q..(i + 1) * q]) < epsilon)
    }

    /// `w^T F w`: the squared length of `w` in the Fisher metric.
    pub(crate) fn fisher_norm_sq(&self) -> f64 {
        let q = self.n_params - 1;
        let w = self.gradient();
        let mut wfw = 0.0;
        for i in 0..q {
            for j in 0..q {
                wfw += w[i] * self.fisher[i * q + j] * w[j];
            }
        }
        wfw
    }

    /// After an update: forget (eq 31-32) and restart the window empty (the
    /// current w is not kept), so a critic updates at most every h + 1 trials.
    pub(crate) fn forget(&mut self, beta_f: f64) {
        for x in self.a.iter_mut().chain(self.b.iter_mut()) {
            *x *= beta_f; // eq 31-32
        }
        self.history_len = 0;
        self.history_next = 0;
    }

    /// Without an update: keep the current w in the window of `h`.
    pub(crate) fn remember(&mut self, h: usize) {
        let q = self.n_params - 1;
        let slot = self.history_next;
        self.history[slot * q..(slot + 1) * q].copy_from_slice(&self.solution[1..]);
        self.history_next = (self.history_next + 1) % h;
        self.history_len = (self.history_len + 1).min(h);
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    use super::*;
    use crate::nac::exploration::cholesky_factor;

    #[test]
    fn cholesky_solve_matches_known_solution() {
        let a = [4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let x_true = [1.0, -2.0, 0.5];
        let b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[i * 3 + j] * x_true[j]).sum())
            .collect();
        let (mut l, mut x) = ([0.0; 9], [0.0; 3]);
        assert!(cholesky_solve(&a, &b, 3, &mut l, &mut x));
        for i in 0..3 {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
        assert!(!cholesky_solve(
            &[1.0, 2.0, 2.0, 1.0],
            &[1.0, 1.0],
            2,
            &mut l[..4],
            &mut x[..2]
        ));
    }

    /// Linear-Gaussian episodic toy: action a = theta + eps, eps ~ N(0, S),
    /// reward R = -(a - a*)^T Q (a - a*). Its natural gradient is known:
    /// F^-1 grad J = S * (-2 Q (theta - a*)), and the critic's w must converge to it.
    #[test]
    fn critic_converges_to_the_closed_form_natural_gradient() {
        let s = 2;
        let sc = [[0.09, 0.02], [0.02, 0.04]];
        let l = cholesky_factor(&[sc[0][0], sc[0][1], sc[1][0], sc[1][1]], 2, "S").unwrap();
        let sinv = DMatrix::from_row_slice(2, 2, &[sc[0][0], sc[0][1], sc[1][0], sc[1][1]])
            .try_inverse()
            .unwrap();
        let q = [[2.0, 0.5], [0.5, 1.0]];
        let (theta, target) = ([0.4, -0.3], [0.0, 0.2]);
        let mut cr = Critic::new(0, 1, s, 5, vec![0.0; 4]);
        let mut scratch = vec![0.0; 9];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200_000 {
            let z = [
                rng.sample::<f64, _>(StandardNormal),
                rng.sample::<f64, _>(StandardNormal),
            ];
            let eps = [l[(0, 0)] * z[0], l[(1, 0)] * z[0] + l[(1, 1)] * z[1]];
            let d = [theta[0] + eps[0] - target[0], theta[1] + eps[1] - target[1]];
            let r = -(d[0] * (q[0][0] * d[0] + q[0][1] * d[1])
                + d[1] * (q[1][0] * d[0] + q[1][1] * d[1]));
            let score = &sinv * nalgebra::Vector2::new(eps[0], eps[1]);
            cr.phi.copy_from_slice(&[1.0, score[0], score[1]]);
            assert!(cr.observe(r, &mut scratch));
        }
        let dtheta = [theta[0] - target[0], theta[1] - target[1]];
        let grad = [
            -2.0 * (q[0][0] * dtheta[0] + q[0][1] * dtheta[1]),
            -2.0 * (q[1][0] * dtheta[0] + q[1][1] * dtheta[1]),
        ];
        let natural = [
            sc[0][0] * grad[0] + sc[0][1] * grad[1],
            sc[1][0] * grad[0] + sc[1][1] * grad[1],
        ];
        for i in 0..2 {
            assert!(
                (cr.gradient()[i] - natural[i]).abs() < 0.01,
                "w {:?} vs natural gradient {natural:?}",
                cr.gradient()
            );
        }
    }

    #[test]
    fn the_window_settles_only_when_full_and_aligned() {
        let mut cr = Critic::new(0, 1, 2, 3, vec![1.0, 0.0, 0.0, 1.0]);
        cr.solution.copy_from_slice(&[0.0, 1.0, 0.0]);
        assert!(!cr.settled(3, 0.1), "empty window");
        for _ in 0..3 {
            cr.remember(3);
        }
        assert!(cr.settled(3, 0.1));
        cr.solution.copy_from_slice(&[0.0, 0.0, 1.0]);
        assert!(!cr.settled(3, 0.1), "turned by 90 degrees");
        assert_eq!(cr.fisher_norm_sq(), 1.0);
        cr.forget(0.5);
        assert!(!cr.settled(3, 10.0), "the window restarts empty");
    }
}
