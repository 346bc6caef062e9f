//! Inverse kinematics of the whole hand frame, position and orientation:
//! weighted damped least squares on the 6 x dof Jacobian within the joint
//! limits, with an optional pull toward a rest posture that settles what
//! redundancy is left.

use nalgebra::{Isometry3, Matrix6, Vector3, Vector6};

use super::chain::{Chain, JointKind};
use super::ik::IkOptions;
use super::rotation::scaled_axis;
use crate::error::{check_vector, invalid, Error};

/// Options of [`Chain::ik_pose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseOptions {
    /// Position tolerance (metres), iterations, damping and restarts.
    pub solver: IkOptions,
    /// Orientation tolerance: the angle of the remaining rotation, radians.
    pub angle_tolerance: f64,
    /// Metres an orientation error of one radian weighs as (the scale that
    /// puts the two halves of the error in one norm).
    pub orientation_weight: f64,
    /// Null-space gain toward the rest posture (used only when one is given).
    pub gain: f64,
}

impl Default for PoseOptions {
    fn default() -> Self {
        Self {
            solver: IkOptions::default(),
            angle_tolerance: 1e-5,
            orientation_weight: 0.1,
            gain: 0.1,
        }
    }
}

/// The outcome of a pose solve.
#[derive(Debug, Clone)]
pub struct PoseIkResult {
    pub q: Vec<f64>,
    /// Whether both the position and the orientation are within tolerance.
    pub reached: bool,
    /// Distance of the hand point from the target position, metres.
    pub residual: f64,
    /// Angle of the rotation from the hand's orientation to the target's, radians.
    pub angle_residual: f64,
    pub iterations: usize,
}

impl PoseOptions {
    pub fn validate(&self) -> Result<(), Error> {
        self.solver.validate()?;
        for (name, v) in [
            ("angle_tolerance", self.angle_tolerance),
            ("orientation_weight", self.orientation_weight),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!(
                    "{name} must be positive and finite, got {v}"
                )));
            }
        }
        if !(self.gain.is_finite() && self.gain >= 0.0) {
            return Err(invalid(format!(
                "posture gain must be non-negative, got {}",
                self.gain
            )));
        }
        Ok(())
    }
}

/// Scratch space of one solve, allocated once.
struct Work {
    poses: Vec<Isometry3<f64>>,
    jac: Vec<Vector6<f64>>,
    trial: Vec<f64>,
}

impl Chain {
    /// IK of the hand frame to `target` (position and orientation) from `q0`.
    ///
    /// The error is `e = [p* - p; w theta u]`, where `theta u` is the
    /// rotation vector of `R* R^T` and `w` the orientation weight; each
    /// iteration takes the Levenberg-Marquardt step
    /// `dq = J^T (J J^T + lambda^2 I)^-1 (e - J z) + z` on the weighted 6 x dof
    /// Jacobian, clamped to the limits, with `z = gain (rest - q)` the pull
    /// toward `rest` (none without one), and keeps it only if `|e|` shrinks.
    /// When the solve from `q0` stalls it restarts from `restarts` seeds
    /// spread over the limits, deterministically, and returns the best.
    pub fn ik_pose(
        &self,
        target: &Isometry3<f64>,
        q0: &[f64],
        rest: Option<&[f64]>,
        opts: &PoseOptions,
    ) -> Result<PoseIkResult, Error> {
        self.check_q(q0)?;
        if let Some(r) = rest {
            check_vector("rest", r, self.dof())?;
        }
        let t = target.translation.vector;
        let r = target.rotation.coords;
        if !(t.iter().chain(r.iter()).all(|v| v.is_finite())) {
            return Err(invalid("the target pose must be finite".to_string()));
        }
        opts.validate()?;
        let mut work = Work {
            poses: vec![Isometry3::identity(); self.links.len()],
            jac: vec![Vector6::zeros(); self.dof()],
            trial: vec![0.0; self.dof()],
        };
        let mut best = self.pose_from(target, q0, rest, opts, &mut work);
        let mut total = best.iterations;
        let cost = |s: &PoseIkResult| s.residual + opts.orientation_weight * s.angle_residual;
        for k in 1..=opts.solver.restarts {
            if best.reached {
                break;
            }
            let sol = self.pose_from(target, &self.restart_seed(k), rest, opts, &mut work);
            total += sol.iterations;
            if cost(&sol) < cost(&best) {
                best = sol;
            }
        }
        best.iterations = total;
        Ok(best)
    }

    /// The weighted pose error at `q` (poses written into `work.poses`).
    fn pose_error(
        &self,
        target: &Isometry3<f64>,
        q: &[f64],
        w: f64,
        poses: &mut [Isometry3<f64>],
    ) -> Vector6<f64> {
        self.link_poses_into(q, poses);
        let hand = self.hand_pose_from(poses);
        let dp = target.translation.vector - hand.translation.vector;
        let dr: Vector3<f64> = scaled_axis(&(target.rotation * hand.rotation.inverse())) * w;
        Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
    }

    /// Columns of the weighted 6 x dof Jacobian of the hand frame: for a
    /// rotation about the world axis `a` through `o`, `[a x (p - o); w a]`;
    /// for a translation along `a`, `[a; 0]`.
    fn pose_jacobian_from(&self, poses: &[Isometry3<f64>], w: f64, jac: &mut [Vector6<f64>]) {
        let hand = self.hand_pose_from(poses).translation.vector;
        for (j, joint) in self.joints.iter().enumerate() {
            let Some(d) = joint.q_index else { continue };
            let frame = poses[j + 1];
            let a = frame.rotation * joint.axis;
            jac[d] = match joint.kind {
                JointKind::Prismatic => Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0),
                _ => {
                    let v = a.cross(&(hand - frame.translation.vector));
                    Vector6::new(v.x, v.y, v.z, w * a.x, w * a.y, w * a.z)
                }
            };
        }
    }

    fn pose_from(
        &self,
        target: &Isometry3<f64>,
        q0: &[f64],
        rest: Option<&[f64]>,
        opts: &PoseOptions,
        work: &mut Work,
    ) -> PoseIkResult {
        let (w, n) = (opts.orientation_weight, self.dof());
        let mut q: Vec<f64> = q0
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(x, (lo, hi))| x.clamp(*lo, *hi))
            .collect();
        let mut err = self.pose_error(target, &q, w, &mut work.poses);
        let mut lambda = opts.solver.damping;
        // The pull toward the rest posture chooses a branch while the solve
        // converges; once it stands in the way of a step, it is dropped.
        let mut gain = if rest.is_some() { opts.gain } else { 0.0 };
        let within = |e: &Vector6<f64>| {
            e.fixed_rows::<3>(0).norm() < opts.solver.tolerance
                && e.fixed_rows::<3>(3).norm() < w * opts.angle_tolerance
        };
        let mut iterations = opts.solver.max_iterations;
        // With a rest posture the solve goes on inside the tolerance while the
        // pull still moves the arm: the answer is where it settles, so that
        // the next sample of a path does not take up the remaining drift.
        let mut moved = f64::INFINITY;
        for it in 0..opts.solver.max_iterations {
            if within(&err) && (gain == 0.0 || moved < opts.solver.tolerance) {
                iterations = it;
                break;
            }
            self.link_poses_into(&q, &mut work.poses);
            self.pose_jacobian_from(&work.poses, w, &mut work.jac);
            let mut jjt = Matrix6::identity() * lambda * lambda;
            for col in &work.jac {
                jjt += col * col.transpose();
            }
            let Some(ch) = jjt.cholesky() else { break };
            let pull = |c: usize| rest.map_or(0.0, |r| gain * (r[c] - q[c]));
            let jz: Vector6<f64> = (0..n).map(|c| work.jac[c] * pull(c)).sum();
            let y = ch.solve(&(err - jz));
            for (c, x) in work.trial.iter_mut().enumerate() {
                *x = (q[c] + work.jac[c].dot(&y) + pull(c)).clamp(self.lower[c], self.upper[c]);
            }
            let trial_err = self.pose_error(target, &work.trial, w, &mut work.poses);
            if trial_err.norm() < err.norm() || (gain > 0.0 && within(&trial_err)) {
                moved = q
                    .iter()
                    .zip(&work.trial)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                q.copy_from_slice(&work.trial);
                err = trial_err;
                lambda = (lambda * 0.5).max(opts.solver.damping);
            } else if gain > 0.0 {
                gain = 0.0;
            } else {
                lambda *= 4.0;
                if lambda > 1e3 {
                    break; // no descent direction within the limits
                }
            }
        }
        PoseIkResult {
            reached: within(&err),
            residual: err.fixed_rows::<3>(0).norm(),
            angle_residual: err.fixed_rows::<3>(3).norm() / w,
            q,
            iterations,
        }
    }
}

#[cfg(test)]
// tests build inputs and references with the platform's functions
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use crate::kinematics::{ChainSpec, HOAP3_URDF};
    use nalgebra::{Translation3, UnitQuaternion};

    /// A 6-joint arm (spherical wrist) on which any nearby pose is reachable.
    const ARM6: &str = r#"<robot name="arm6">
      <link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/>
      <link name="l4"/><link name="l5"/><link name="l6"/>
      <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/>
        <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
        <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
        <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
      <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
        <origin xyz="0 0 0.25"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
        <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/>
        <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    </robot>"#;

    fn arm6() -> Chain {
        Chain::from_urdf_str(ARM6, &ChainSpec::default()).unwrap()
    }

    #[test]
    fn reaches_a_pose_of_the_arm_from_elsewhere() {
        let c = arm6();
        let q_true = [0.4, 0.5, 0.9, -0.7, 0.6, 0.3];
        let target = c.fk(&q_true).unwrap();
        let sol = c
            .ik_pose(
                &target,
                &[0.0, 0.3, 0.5, 0.0, 0.2, 0.0],
                None,
                &PoseOptions::default(),
            )
            .unwrap();
        assert!(sol.reached, "{sol:?}");
        let hand = c.fk(&sol.q).unwrap();
        assert!((hand.translation.vector - target.translation.vector).norm() < 1e-5);
        assert!(hand.rotation.angle_to(&target.rotation) < 1e-5);
    }

    #[test]
    fn an_unreachable_orientation_is_reported_not_reached() {
        // The 4-joint HOAP-3 arm cannot hold every orientation at a point.
        let c = Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap();
        let p = c.fk(&[0.6, -0.5, 0.3, -1.0]).unwrap().translation;
        let target = Isometry3::from_parts(
            Translation3::from(p.vector),
            UnitQuaternion::from_euler_angles(2.5, 0.0, 1.0),
        );
        let opts = PoseOptions {
            solver: IkOptions {
                restarts: 2,
                ..PoseOptions::default().solver
            },
            ..PoseOptions::default()
        };
        let sol = c.ik_pose(&target, &[0.0; 4], None, &opts).unwrap();
        assert!(!sol.reached && sol.angle_residual > 0.1, "{sol:?}");
    }

    #[test]
    fn bad_targets_and_options_are_errors() {
        let c = arm6();
        let mut bad = Isometry3::identity();
        bad.translation.vector.x = f64::NAN;
        assert!(c
            .ik_pose(&bad, &[0.0; 6], None, &PoseOptions::default())
            .is_err());
        let opts = PoseOptions {
            orientation_weight: 0.0,
            ..PoseOptions::default()
        };
        assert!(c
            .ik_pose(&Isometry3::identity(), &[0.0; 6], None, &opts)
            .is_err());
        assert!(c
            .ik_pose(
                &Isometry3::identity(),
                &[0.0; 6],
                Some(&[0.0; 5]),
                &PoseOptions::default()
            )
            .is_err());
    }
}
