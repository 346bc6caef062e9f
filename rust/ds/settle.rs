//! Bringing a movement to rest after its time `T`.
//!
//! At `T` the modulation's weight is 0 (eq 11) and the attractor alone acts,
//! but the arm may still move: a controller must not be handed a movement
//! that ends in motion.

use super::limits::limit_factor_of;
use super::{DsParams, DynamicalSystem, Obstruction, Trajectory, Workspace, MAX_SAMPLES};
use crate::error::{check_vector, invalid, Error};

/// A joint slower than this counts as at rest, rad/s (m/s): a controller's
/// "stopped" threshold is of this order, far below what the examples'
/// demonstrations move at (0.24-0.66 rad/s).
pub const REST_SPEED: f64 = 0.005;

/// The longest tail [`DynamicalSystem::settle`] adds by default, seconds.
pub const MAX_SETTLE_TIME: f64 = 2.0;

impl DynamicalSystem {
    /// The steps of the longest default tail: [`MAX_SETTLE_TIME`] at this
    /// `dt`, and at most [`MAX_SAMPLES`] (a tiny `dt` would otherwise ask
    /// for billions).
    pub fn max_settle_steps(&self) -> usize {
        ((MAX_SETTLE_TIME / self.params.dt).round() as usize).min(MAX_SAMPLES)
    }

    /// The movement brought to rest: from the last state `x` at velocity
    /// `v` this continues eq 8-9 with `gamma = 0` (the joint-limit factor,
    /// the clamp and the motion limits included) until every joint is
    /// slower than `rest_speed`, for at most `max_steps` steps. A blocked
    /// step stops the arm there (as `freeze` does). Returns the tail's
    /// states, not `x` itself.
    pub fn settle<O: Obstruction>(
        &self,
        x: &[f64],
        v: &[f64],
        goal: &[f64],
        rest_speed: f64,
        max_steps: usize,
        obstruction: &mut O,
    ) -> Result<Trajectory, Error> {
        let s = self.dof();
        check_vector("x", x, s)?;
        check_vector("v", v, s)?;
        check_vector("goal", goal, s)?;
        if !(rest_speed.is_finite() && rest_speed > 0.0) {
            return Err(invalid(format!(
                "rest_speed must be positive, got {rest_speed}"
            )));
        }
        if max_steps > MAX_SAMPLES {
            return Err(invalid(format!(
                "max_steps must be at most {MAX_SAMPLES}, got {max_steps}"
            )));
        }
        let mut tail = Trajectory::new(0, s);
        let mut ws = Workspace::new(s);
        self.settle_into(
            x,
            v,
            goal,
            rest_speed,
            max_steps,
            obstruction,
            &mut ws,
            &mut tail,
        );
        Ok(tail)
    }

    /// [`Self::settle`] into `tail` (replaced; its buffers reused), with
    /// `ws` as scratch, for arguments already checked.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn settle_into<O: Obstruction>(
        &self,
        x: &[f64],
        v: &[f64],
        goal: &[f64],
        rest_speed: f64,
        max_steps: usize,
        obstruction: &mut O,
        ws: &mut Workspace,
        tail: &mut Trajectory,
    ) {
        let s = self.dof();
        let DsParams {
            alpha, beta, dt, ..
        } = self.params;
        let (xs, vs, cand) = (&mut ws.xs, &mut ws.vs, &mut ws.cand);
        xs.copy_from_slice(x);
        vs.copy_from_slice(v);
        tail.clear();
        let (positions, velocities, blocked) =
            (&mut tail.positions, &mut tail.velocities, &mut tail.blocked);
        let at_rest = |vs: &[f64]| vs.iter().all(|w| w.abs() < rest_speed);
        while !at_rest(vs) && blocked.len() < max_steps {
            for i in 0..s {
                let acc = alpha * (-vs[i] + beta * (goal[i] - xs[i])); // eq 8
                let l = limit_factor_of((xs[i] - self.limit_centre[i]) * self.limit_scale[i]);
                let mut w = l * (vs[i] + acc * dt); // eq 9, gamma = 0
                if let Some(m) = &self.motion {
                    w = m.bound(i, w, vs[i], dt);
                }
                cand[i] = (xs[i] + w * dt).clamp(self.limits.lower[i], self.limits.upper[i]);
            }
            let first = cand.iter().zip(xs.iter()).position(|(c, q)| c != q);
            let stop = first.is_some_and(|f| obstruction.blocks(cand, f));
            if stop {
                vs.iter_mut().for_each(|w| *w = 0.0);
            } else {
                for i in 0..s {
                    vs[i] = (cand[i] - xs[i]) / dt;
                }
                xs.copy_from_slice(cand);
            }
            blocked.push(stop);
            positions.extend_from_slice(xs);
            velocities.extend_from_slice(vs);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Contact, JointLimits, MotionLimits, Unobstructed};
    use super::*;

    #[test]
    fn the_longest_default_tail_is_bounded_for_a_tiny_dt() {
        let limits = JointLimits::new(vec![-3.0; 2], vec![3.0; 2]).unwrap();
        let params = DsParams {
            dt: 1e-12,
            duration: 1e-7,
            ..DsParams::default()
        };
        let ds = DynamicalSystem::new(params, limits.clone(), Contact::Freeze).unwrap();
        assert_eq!(ds.max_settle_steps(), MAX_SAMPLES);
        let ds = DynamicalSystem::new(DsParams::default(), limits, Contact::Freeze).unwrap();
        assert_eq!(ds.max_settle_steps(), 100); // 2 s at 20 ms
    }

    #[test]
    fn a_movement_is_brought_to_rest_within_its_limits() {
        let limits = JointLimits::new(vec![-3.0; 2], vec![3.0; 2]).unwrap();
        let motion = MotionLimits::new(vec![0.5; 2], vec![2.0; 2]).unwrap();
        let ds = DynamicalSystem::new(DsParams::default(), limits, Contact::Freeze)
            .unwrap()
            .with_motion_limits(motion)
            .unwrap();
        let tail = ds
            .settle(
                &[0.1, -0.2],
                &[0.4, -0.3],
                &[0.0, 0.0],
                1e-3,
                1000,
                &mut Unobstructed,
            )
            .unwrap();
        let n = tail.len();
        assert!(n > 10 && n < 1000, "{n}");
        let last_v = &tail.velocities[(n - 1) * 2..];
        assert!(last_v.iter().all(|v| v.abs() < 1e-3));
        // every step within the bounds, from the given velocity on
        let mut prev = [0.4, -0.3];
        for k in 0..n {
            for (i, p) in prev.iter_mut().enumerate() {
                let v = tail.velocities[2 * k + i];
                assert!(v.abs() <= 0.5 + 1e-12 && (v - *p).abs() <= 2.0 * 0.02 + 1e-12);
                *p = v;
            }
        }
        assert!(tail.final_distance(&[0.0, 0.0]) < 0.01);
        assert!(ds
            .settle(&[0.0; 2], &[0.0; 2], &[0.0; 2], 0.0, 10, &mut Unobstructed)
            .is_err());
    }
}
