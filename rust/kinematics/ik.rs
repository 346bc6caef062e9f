//! Inverse kinematics of the hand point: damped least squares
//! (Levenberg-Marquardt) within the joint limits, and a posture-resolved
//! variant that settles the arm's redundancy.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::chain::Chain;
use crate::error::{check_vector, invalid, Error};

/// The outcome of an inverse-kinematics solve.
#[derive(Debug, Clone)]
pub struct IkResult {
    pub q: Vec<f64>,
    /// Whether the hand is within the tolerance of the target.
    pub reached: bool,
    /// Cartesian distance of the hand from the target, metres.
    pub residual: f64,
    pub iterations: usize,
}

/// Options of the damped least-squares solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Cartesian distance that counts as reached, metres.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Smallest damping `lambda` of `(J J^T + lambda^2 I)`.
    pub damping: f64,
    /// Extra starts spread over the limits when the first solve stalls.
    pub restarts: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-5,
            max_iterations: 200,
            damping: 1e-3,
            restarts: 16,
        }
    }
}

/// Options of [`Chain::ik_posture`]: the solver's, with a tighter tolerance
/// and more iterations than [`IkOptions::default`] because demonstrations are
/// built from its answers, and the null-space gain toward the rest posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostureOptions {
    pub solver: IkOptions,
    pub gain: f64,
}

impl Default for PostureOptions {
    fn default() -> Self {
        Self {
            solver: IkOptions {
                tolerance: 1e-6,
                max_iterations: 500,
                damping: 1e-3,
                restarts: 0,
            },
            gain: 0.2,
        }
    }
}

impl IkOptions {
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(invalid(format!(
                "tolerance must be positive and finite, got {}",
                self.tolerance
            )));
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(invalid(format!(
                "damping must be non-negative and finite, got {}",
                self.damping
            )));
        }
        Ok(())
    }
}

impl Chain {
    /// Damped least-squares IK of the hand point to `target` from `q0`, within
    /// the joint limits.
    ///
    /// Each iteration takes `dq = J^T (J J^T + lambda^2 I)^-1 e` clamped to the
    /// limits and keeps it only if the error shrinks, adapting `lambda`
    /// (Levenberg-Marquardt). When the solve from `q0` stalls (a limit or a
    /// singularity), it restarts from `restarts` seeds spread over the limits
    /// and returns the best; the search is deterministic.
    pub fn ik(&self, target: &[f64; 3], q0: &[f64], opts: &IkOptions) -> Result<IkResult, Error> {
        self.check_q(q0)?;
        check_vector("target", target, 3)?;
        opts.validate()?;
        let mut best = self.ik_from(target, q0, opts);
        let mut total = best.iterations;
        for k in 1..=opts.restarts {
            if best.reached {
                break;
            }
            let sol = self.ik_from(target, &self.restart_seed(k), opts);
            total += sol.iterations;
            if sol.residual < best.residual {
                best = sol;
            }
        }
        best.iterations = total;
        Ok(best)
    }

    /// IK that also resolves the arm's redundancy: resolved-rate steps
    /// `dq = J+ e + (I - J+ J) gain (rest - q)` (damped pseudo-inverse `J+`),
    /// so among the configurations reaching `target` it drifts to the one
    /// nearest the posture `rest` along the self-motion manifold. Starting
    /// from the previous sample of a path, it follows the path on one branch.
    pub fn ik_posture(
        &self,
        target: &[f64; 3],
        q0: &[f64],
        rest: &[f64],
        posture: &PostureOptions,
    ) -> Result<IkResult, Error> {
        self.check_q(q0)?;
        check_vector("rest", rest, self.dof())?;
        check_vector("target", target, 3)?;
        let (gain, opts) = (posture.gain, &posture.solver);
        opts.validate()?;
        if !(gain >= 0.0 && gain.is_finite()) {
            return Err(invalid(format!(
                "posture gain must be non-negative, got {gain}"
            )));
        }
        let n = self.dof();
        let mut q: Vec<f64> = q0
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(x, (lo, hi))| x.clamp(*lo, *hi))
            .collect();
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        let mut jac = vec![0.0; 3 * n];
        let mut pull = vec![0.0; n];
        let target = Vector3::from(*target);
        let mut residual = f64::INFINITY;
        for it in 0..opts.max_iterations {
            self.link_poses_into(&q, &mut poses);
            let err = target - self.hand_pose_from(&poses).translation.vector;
            residual = err.norm();
            self.jacobian_from(&poses, &mut jac);
            let mut jjt = Matrix3::identity() * opts.damping * opts.damping;
            for c in 0..n {
                let col = Vector3::new(jac[3 * c], jac[3 * c + 1], jac[3 * c + 2]);
                jjt += col * col.transpose();
            }
            let Some(ch) = jjt.cholesky() else { break };
            let col = |c: usize| Vector3::new(jac[3 * c], jac[3 * c + 1], jac[3 * c + 2]);
            // Null-space part: pull - J+ J pull.
            for c in 0..n {
                pull[c] = gain * (rest[c] - q[c]);
            }
            let jpull: Vector3<f64> = (0..n).map(|c| col(c) * pull[c]).sum();
            let y = ch.solve(&(err - jpull));
            let mut step2 = 0.0;
            for c in 0..n {
                let dq = col(c).dot(&y) + pull[c];
                let new = (q[c] + dq).clamp(self.lower[c], self.upper[c]);
                step2 += (new - q[c]).powi(2);
                q[c] = new;
            }
            if residual < opts.tolerance && step2.sqrt() < opts.tolerance {
                return Ok(IkResult {
                    q,
                    reached: true,
                    residual,
                    iterations: it,
                });
            }
        }
        self.link_poses_into(&q, &mut poses);
        residual = residual.min((target - self.hand_pose_from(&poses).translation.vector).norm());
        Ok(IkResult {
            reached: residual < opts.tolerance,
            q,
            residual,
            iterations: opts.max_iterations,
        })
    }

    /// The `k`-th deterministic restart seed of a stalled solve: a
    /// low-discrepancy point of the limits (clipped to [-pi, pi]).
    pub(super) fn restart_seed(&self, k: usize) -> Vec<f64> {
        (0..self.dof())
            .map(|d| {
                let (lo, hi) = (
                    self.lower[d].max(-std::f64::consts::PI),
                    self.upper[d].min(std::f64::consts::PI),
                );
                lo + (hi - lo) * radical_inverse(k, PRIMES[d % PRIMES.len()])
            })
            .collect()
    }

    fn ik_from(&self, target: &[f64; 3], q0: &[f64], opts: &IkOptions) -> IkResult {
        let n = self.dof();
        let clamp = |q: &mut [f64]| {
            for (x, (lo, hi)) in q.iter_mut().zip(self.lower.iter().zip(&self.upper)) {
                *x = x.clamp(*lo, *hi);
            }
        };
        let mut q = q0.to_vec();
        clamp(&mut q);
        let mut trial = q.clone();
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        let mut jac = vec![0.0; 3 * n];
        let target = Vector3::from(*target);
        let error_at = |q: &[f64], poses: &mut [Isometry3<f64>]| {
            self.link_poses_into(q, poses);
            target - self.hand_pose_from(poses).translation.vector
        };
        let mut err = error_at(&q, &mut poses);
        let mut lambda = opts.damping;
        for it in 0..opts.max_iterations {
            if err.norm() < opts.tolerance {
                return IkResult {
                    q,
                    reached: true,
                    residual: err.norm(),
                    iterations: it,
                };
            }
            self.link_poses_into(&q, &mut poses);
            self.jacobian_from(&poses, &mut jac);
            let mut jjt = Matrix3::identity() * lambda * lambda;
            for c in 0..n {
                let col = Vector3::new(jac[3 * c], jac[3 * c + 1], jac[3 * c + 2]);
                jjt += col * col.transpose();
            }
            let Some(y) = jjt.cholesky().map(|ch| ch.solve(&err)) else {
                break;
            };
            for c in 0..n {
                trial[c] = q[c] + jac[3 * c] * y.x + jac[3 * c + 1] * y.y + jac[3 * c + 2] * y.z;
            }
            clamp(&mut trial);
            let trial_err = error_at(&trial, &mut poses);
            if trial_err.norm() < err.norm() {
                q.copy_from_slice(&trial);
                err = trial_err;
                lambda = (lambda * 0.5).max(opts.damping);
            } else {
                lambda *= 4.0;
                if lambda > 1e3 {
                    break; // no descent direction within the limits
                }
            }
        }
        let residual = err.norm();
        IkResult {
            reached: residual < opts.tolerance,
            q,
            residual,
            iterations: opts.max_iterations,
        }
    }
}

const PRIMES: [usize; 8] = [2, 3, 5, 7, 11, 13, 17, 19];

/// The van der Corput radical inverse of `k` in `base`: a low-discrepancy
/// sequence in [0, 1) for deterministic IK restarts.
fn radical_inverse(mut k: usize, base: usize) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / base as f64);
    while k > 0 {
        inv += (k % base) as f64 * f;
        k /= base;
        f /= base as f64;
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::chain::tests::hoap3;

    #[test]
    fn ik_reaches_a_reachable_target() {
        let c = hoap3();
        let goal_q = [0.6, -0.5, 0.3, -1.0];
        let target = c.fk(&goal_q).unwrap().translation.vector;
        let sol = c
            .ik(
                &[target.x, target.y, target.z],
                &[0.0, -0.2, 0.0, -0.3],
                &IkOptions::default(),
            )
            .unwrap();
        assert!(sol.reached && sol.residual < 1e-4, "{sol:?}");
        let far = c
            .ik(&[1.0, 0.0, 0.0], &[0.0; 4], &IkOptions::default())
            .unwrap();
        assert!(!far.reached && far.residual > 0.5);
    }

    #[test]
    fn posture_ik_reaches_and_prefers_the_rest_posture() {
        let c = hoap3();
        let target = c.fk(&[1.2, -0.5, 0.4, -1.2]).unwrap().translation.vector;
        let t = [target.x, target.y, target.z];
        let opts = PostureOptions {
            solver: IkOptions {
                max_iterations: 2000,
                ..IkOptions::default()
            },
            gain: 0.2,
        };
        let rest_a = [1.4, -0.2, 0.6, -1.0];
        let rest_b = [1.0, -0.9, -0.2, -1.4];
        let a = c
            .ik_posture(&t, &[1.2, -0.5, 0.4, -1.2], &rest_a, &opts)
            .unwrap();
        let b = c
            .ik_posture(&t, &[1.2, -0.5, 0.4, -1.2], &rest_b, &opts)
            .unwrap();
        assert!(a.reached && b.reached, "{a:?} {b:?}");
        let dist =
            |q: &[f64], r: &[f64]| q.iter().zip(r).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
        // each lands nearer its own rest posture than the other's solution does
        assert!(dist(&a.q, &rest_a) < dist(&b.q, &rest_a));
        assert!(dist(&b.q, &rest_b) < dist(&a.q, &rest_b));
    }

    #[test]
    fn bad_options_are_errors() {
        let c = hoap3();
        let bad = IkOptions {
            tolerance: f64::NAN,
            ..IkOptions::default()
        };
        assert!(c.ik(&[0.1, 0.0, 0.0], &[0.0; 4], &bad).is_err());
    }
}
