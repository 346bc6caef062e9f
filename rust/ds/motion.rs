//! Velocity and acceleration limits of the executed movement.
//!
//! The paper's system (eq 8-14) bounds positions only; a real arm's
//! controller also bounds each joint's speed (the URDF's `<limit
//! velocity>`) and acceleration. Applied inside the rollout, they make the
//! collision tests, the reward and the exported trajectory all see the
//! movement that is executed: with `v_{n}` the executed velocity,
//!
//! ```text
//! v = clamp(L vd, v_{n-1} - a dt, v_{n-1} + a dt)     (acceleration)
//! v = clamp(v, -v_max, v_max)                         (velocity)
//! ```
//!
//! so a movement from rest starts with at most `a dt`.

use crate::error::{invalid, Error};

/// Per-joint bounds on the executed velocity and acceleration (infinite: none).
#[derive(Debug, Clone, PartialEq)]
pub struct MotionLimits {
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl MotionLimits {
    pub fn new(velocity: Vec<f64>, acceleration: Vec<f64>) -> Result<Self, Error> {
        if velocity.len() != acceleration.len() {
            return Err(invalid(format!(
                "{} velocity limits but {} acceleration limits",
                velocity.len(),
                acceleration.len()
            )));
        }
        for (name, values) in [("velocity", &velocity), ("acceleration", &acceleration)] {
            if let Some(i) = values.iter().position(|v| v.is_nan() || *v <= 0.0) {
                return Err(invalid(format!(
                    "{name} limit of joint {i} must be positive (or infinite: none), got {}",
                    values[i]
                )));
            }
        }
        Ok(Self {
            velocity,
            acceleration,
        })
    }

    pub fn dof(&self) -> usize {
        self.velocity.len()
    }

    /// Joint `i`'s commanded velocity `v` bounded, given its previous
    /// executed velocity `prev` and the step `dt`.
    #[inline]
    pub fn bound(&self, i: usize, v: f64, prev: f64, dt: f64) -> f64 {
        let da = self.acceleration[i] * dt;
        let vmax = self.velocity[i];
        v.clamp(prev - da, prev + da).clamp(-vmax, vmax)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_applied_and_bad_ones_refused() {
        let m = MotionLimits::new(vec![1.0, f64::INFINITY], vec![2.0, f64::INFINITY]).unwrap();
        assert_eq!(m.bound(0, 5.0, 0.0, 0.02), 0.04); // acceleration first
        assert_eq!(m.bound(0, 5.0, 0.99, 0.02), 1.0); // then velocity
        assert_eq!(m.bound(0, -5.0, -0.5, 0.02), -0.54);
        assert_eq!(m.bound(1, 123.0, 0.0, 0.02), 123.0);
        assert!(MotionLimits::new(vec![1.0], vec![0.0]).is_err());
        assert!(MotionLimits::new(vec![f64::NAN], vec![1.0]).is_err());
        assert!(MotionLimits::new(vec![1.0], vec![1.0, 1.0]).is_err());
    }
}
