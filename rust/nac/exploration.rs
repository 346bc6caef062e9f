//! Exploration around the modulation (eq 15) and its score (eq 23-24).
//!
//! `episode` (the default) draws one `eps_k ~ N(0, S'_k)` per component for
//! the whole trial, `S'_k = sigma_scale^2 S_k + sigma_min^2 I` with `S_k` the
//! component's conditional velocity covariance, so the demonstrated
//! variability shapes the exploration as the paper intends (`sigma_min = 0`)
//! while the perturbation stays coherent over the movement; the floor
//! `sigma_min` keeps demonstrations that barely vary from freezing it:
//!
//! ```text
//! r[n] = sum_k h[n,k] (theta_k + eps_k + c[n,k])
//! ```
//!
//! `step` is eq 15 literally, `r[n] = m[n] + eps[n]`, `eps[n] ~ N(0,
//! sigma_scale^2 Sigma[n] + sigma_min^2 I)`. The score of the Gaussian policy is
//! `S'^-1 eps` (S' the exploration covariance), which the critic's basis
//! (eq 25) is built from.
//!
//! Every trial draws from its own random stream, seeded from `(seed,
//! learner, trial)`, so a result never depends on threads or batching.

use nalgebra::DMatrix;

use super::basis::ModulationBasis;
use super::config::{Exploration, NacConfig};
use crate::error::{invalid, Error};

/// Seed of trial `trial` of learner `learner` under `seed`: a SplitMix64 mix,
/// so each trial has its own stream whatever the thread count or batching.
pub fn trial_seed(seed: u64, learner: u64, trial: u64) -> u64 {
    let mut x = seed;
    for v in [learner, trial] {
        x = splitmix64(x ^ splitmix64(v.wrapping_add(0x9E37_79B9_7F4A_7C15)));
    }
    x
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Lower Cholesky factor of a symmetric positive-definite `p x p` block.
pub(crate) fn cholesky_factor(block: &[f64], p: usize, what: &str) -> Result<DMatrix<f64>, Error> {
    let m = DMatrix::from_row_slice(p, p, block);
    let sym = (&m + m.transpose()) * 0.5;
    sym.cholesky()
        .map(|c| c.l())
        .ok_or_else(|| invalid(format!("{what} is not positive definite")))
}

/// Lower Cholesky factor of `scale^2 S + floor^2 I`: the exploration
/// covariance with a floor in every direction.
fn floored_factor(
    block: &[f64],
    p: usize,
    scale: f64,
    floor: f64,
    what: &str,
) -> Result<DMatrix<f64>, Error> {
    let m = DMatrix::from_row_slice(p, p, block);
    let cov =
        (&m + m.transpose()) * (0.5 * scale * scale) + DMatrix::identity(p, p) * (floor * floor);
    cov.cholesky()
        .map(|c| c.l())
        .ok_or_else(|| invalid(format!("{what} is not positive definite")))
}

/// The exploration of one learner: the covariance factors, this trial's
/// noise and its score.
#[derive(Clone)]
pub(crate) struct ExplorationNoise {
    pub(crate) kind: Exploration,
    /// Lower Cholesky factors (scaled by sigma_scale) of the exploration
    /// covariances and the inverses of those covariances: K blocks of s x s
    /// (episode) or N blocks (step).
    chol: Vec<f64>,
    inv: Vec<f64>,
    /// This trial's noise: episode eps_k (K x s); step eps[n] (N x s).
    eps: Vec<f64>,
    /// Its score pieces: episode S'^-1 eps_k (K x s); step Sigma'^-1 eps[n] (N x s).
    pub(crate) score: Vec<f64>,
    /// Standard normals of one block.
    z: Vec<f64>,
}

impl ExplorationNoise {
    pub(crate) fn new(basis: &ModulationBasis, cfg: &NacConfig) -> Result<Self, Error> {
        let (n, k, s) = (basis.n, basis.k, basis.s);
        let (blocks, src, what) = match cfg.exploration {
            Exploration::Episode => (k, &basis.component_cov, "component covariance S_k"),
            Exploration::Step => (n, &basis.sigma, "regression covariance Sigma[n]"),
        };
        let mut chol = vec![0.0; blocks * s * s];
        let mut inv = vec![0.0; blocks * s * s];
        let floor = cfg.sigma_min();
        for blk in 0..blocks {
            let block = &src[blk * s * s..(blk + 1) * s * s];
            let l = if floor > 0.0 {
                floored_factor(block, s, cfg.sigma_scale, floor, &format!("{what} {blk}"))?
            } else {
                // The paper's exploration, computed as it always was, so its
                // results stay bit for bit.
                cholesky_factor(block, s, &format!("{what} {blk}"))? * cfg.sigma_scale
            };
            let cov = &l * l.transpose();
            let covinv = cov
                .clone()
                .cholesky()
                .map(|c| c.inverse())
                .ok_or_else(|| invalid(format!("{what} {blk} is not invertible")))?;
            for r in 0..s {
                for c in 0..s {
                    chol[blk * s * s + r * s + c] = l[(r, c)];
                    inv[blk * s * s + r * s + c] = covinv[(r, c)];
                }
            }
        }
        Ok(Self {
            kind: cfg.exploration,
            chol,
            inv,
            eps: vec![0.0; blocks * s],
            score: vec![0.0; blocks * s],
            z: vec![0.0; s],
        })
    }

    /// How many standard normals one trial draws.
    pub(crate) fn n_normals(&self) -> usize {
        self.eps.len()
    }

    /// Block `(j, l)` (s x s) of the policy's Fisher information for the
    /// means: `S'_j^-1` on the diagonal for `episode` (0 elsewhere), and
    /// `sum_n gamma^n h[n,j] h[n,l] Sigma'[n]^-1` for `step`.
    pub(crate) fn fisher_block(
        &self,
        basis: &ModulationBasis,
        gamma_d: f64,
        j: usize,
        l: usize,
    ) -> Vec<f64> {
        let (n, k, s) = (basis.n, basis.k, basis.s);
        let mut f = vec![0.0; s * s];
        match self.kind {
            Exploration::Episode => {
                if j == l {
                    f.copy_from_slice(&self.inv[j * s * s..(j + 1) * s * s]);
                }
            }
            Exploration::Step => {
                let mut g = 1.0;
                for t in 0..n - 1 {
                    let w = g * basis.h[t * k + j] * basis.h[t * k + l];
                    let inv = &self.inv[t * s * s..(t + 1) * s * s];
                    for (fe, ie) in f.iter_mut().zip(inv) {
                        *fe += w * ie;
                    }
                    g *= gamma_d;
                }
            }
        }
        f
    }

    /// Draws this trial's noise from the standard normals `normal` gives, its
    /// score, and the noisy command `r_cmd` around the modulation `m`.
    pub(crate) fn draw(
        &mut self,
        basis: &ModulationBasis,
        m: &[f64],
        r_cmd: &mut [f64],
        mut normal: impl FnMut() -> f64,
    ) {
        let (n, k, s) = (basis.n, basis.k, basis.s);
        let blocks = self.eps.len() / s;
        for blk in 0..blocks {
            for zi in self.z.iter_mut() {
                *zi = normal();
            }
            let l = &self.chol[blk * s * s..(blk + 1) * s * s];
            let inv = &self.inv[blk * s * s..(blk + 1) * s * s];
            let e = &mut self.eps[blk * s..(blk + 1) * s];
            for r in 0..s {
                e[r] = (0..=r).map(|c| l[r * s + c] * self.z[c]).sum();
            }
            let sc = &mut self.score[blk * s..(blk + 1) * s];
            for r in 0..s {
                sc[r] = (0..s).map(|c| inv[r * s + c] * e[c]).sum();
            }
        }
        r_cmd.copy_from_slice(m);
        match self.kind {
            Exploration::Episode => episode_noise(r_cmd, &basis.h, &self.eps, n, k, s),
            Exploration::Step => {
                for (r, e) in r_cmd.iter_mut().zip(&self.eps) {
                    *r += e;
                }
            }
        }
    }
}

/// eq 15's noise added to the command: `r[n] += sum_j h_j(n) eps_j`, row by
/// row, each sum over the components in order.
fn episode_noise(r_cmd: &mut [f64], h: &[f64], eps: &[f64], n: usize, k: usize, s: usize) {
    if s == 4 {
        #[cfg(target_arch = "x86_64")]
        if crate::libm4::avx2() {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { rows_of_four_avx2(r_cmd, h, eps, n, k) };
        }
        return rows_of_four(r_cmd, h, eps, n, k);
    }
    rows_one_joint_at_a_time(r_cmd, h, eps, n, k, s);
}

/// [`episode_noise`] for any number of joints `s`, one joint at a time.
fn rows_one_joint_at_a_time(
    r_cmd: &mut [f64],
    h: &[f64],
    eps: &[f64],
    n: usize,
    k: usize,
    s: usize,
) {
    for (row, h) in r_cmd.chunks_exact_mut(s).zip(h.chunks_exact(k)).take(n) {
        for (&hj, e) in h.iter().zip(eps.chunks_exact(s)) {
            for (r, &e) in row.iter_mut().zip(e) {
                *r += hj * e;
            }
        }
    }
}

/// [`episode_noise`] for four joints, a row in one set of lanes: the same
/// operations per joint as one at a time, so the same bits, in four-wide
/// AVX2 registers where the CPU has them.
#[inline(always)]
fn rows_of_four(r_cmd: &mut [f64], h: &[f64], eps: &[f64], n: usize, k: usize) {
    for (row, h) in r_cmd.chunks_exact_mut(4).zip(h.chunks_exact(k)).take(n) {
        let mut acc = [row[0], row[1], row[2], row[3]];
        for (&hj, e) in h.iter().zip(eps.chunks_exact(4)) {
            for i in 0..4 {
                acc[i] += hj * e[i];
            }
        }
        row.copy_from_slice(&acc);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rows_of_four_avx2(r_cmd: &mut [f64], h: &[f64], eps: &[f64], n: usize, k: usize) {
    rows_of_four(r_cmd, h, eps, n, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_joints_in_lanes_give_the_bits_of_one_at_a_time() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (n, k) = (50, 6);
        let mut u =
            |len: usize| -> Vec<f64> { (0..len).map(|_| rng.random_range(-2.0..2.0)).collect() };
        let (h, eps, m) = (u(n * k), u(k * 4), u(n * 4));
        // one joint at a time: the loop any other number of joints takes
        let mut one = m.clone();
        rows_one_joint_at_a_time(&mut one, &h, &eps, n, k, 4);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut dispatched = m.clone();
        episode_noise(&mut dispatched, &h, &eps, n, k, 4);
        let mut baseline = m.clone();
        rows_of_four(&mut baseline, &h, &eps, n, k);
        assert_eq!(bits(&dispatched), bits(&one));
        assert_eq!(bits(&baseline), bits(&one));
        #[cfg(target_arch = "x86_64")]
        if crate::libm4::avx2() {
            let mut wide = m.clone();
            // SAFETY: the CPU has AVX2, checked just above.
            unsafe { rows_of_four_avx2(&mut wide, &h, &eps, n, k) };
            assert_eq!(bits(&wide), bits(&one));
        }
    }

    #[test]
    fn trial_seeds_differ_and_repeat() {
        assert_eq!(trial_seed(1, 2, 3), trial_seed(1, 2, 3));
        assert_ne!(trial_seed(1, 2, 3), trial_seed(1, 3, 2));
        assert_ne!(trial_seed(1, 2, 3), trial_seed(2, 2, 3));
    }
}
