//! Rotations from angles and back, with the `libm` crate's sine, cosine and
//! arctangent.
//!
//! nalgebra's constructors call the platform's libm, and glibc chooses its
//! `sincos`, `atan2`, `log` and `exp` by CPU features at run time, and
//! without FMA they round some results differently (docs/design.md, "The
//! same bits on any machine", has the counts). The `libm` crate is portable Rust with
//! no such choice, so a pose has the same bits on every machine. These are
//! nalgebra's formulas with its functions.

use nalgebra::{Quaternion, Unit, UnitQuaternion, Vector3};

/// The rotation by `angle` about the unit vector `axis`:
/// `q = (cos(angle/2), sin(angle/2) axis)`.
#[inline]
pub fn about_unit_axis(axis: &Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    let (sin, cos) = libm::sincos(0.5 * angle);
    from_half_angle(axis, sin, cos)
}

/// [`about_unit_axis`] given the half angle's sine and cosine.
#[inline(always)]
pub(crate) fn from_half_angle(axis: &Vector3<f64>, sin: f64, cos: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::from_parts(cos, axis * sin))
}

/// The rotation of URDF's roll-pitch-yaw (about the fixed x, then y, then z
/// axes): `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    let (sr, cr) = libm::sincos(0.5 * roll);
    let (sp, cp) = libm::sincos(0.5 * pitch);
    let (sy, cy) = libm::sincos(0.5 * yaw);
    UnitQuaternion::new_unchecked(Quaternion::new(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ))
}

/// The rotation vector of `r`: its axis times its angle in [0, pi], zero
/// for the identity.
pub fn scaled_axis(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = r.quaternion();
    let v = if q.w >= 0.0 { q.imag() } else { -q.imag() };
    match Unit::try_new(v, 0.0) {
        Some(axis) => axis.into_inner() * (2.0 * libm::atan2(q.imag().norm(), q.w.abs())),
        None => Vector3::zeros(),
    }
}

#[cfg(test)]
// tests build inputs and references with the platform's functions
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// nalgebra's constructors with the platform's libm agree to rounding.
    #[test]
    fn agree_with_nalgebra() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..2000 {
            let mut angle = || rng.random_range(-7.0..7.0);
            let (r, p, y, a) = (angle(), angle(), angle(), angle());
            let rpy = from_rpy(r, p, y);
            assert!(rpy.angle_to(&UnitQuaternion::from_euler_angles(r, p, y)) < 1e-14);
            let axis = Vector3::new(r, p, y).normalize();
            let turn = about_unit_axis(&axis, a);
            let theirs = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), a);
            assert!(turn.angle_to(&theirs) < 1e-14);
            assert!((scaled_axis(&rpy) - rpy.scaled_axis()).norm() < 1e-13);
        }
        assert_eq!(scaled_axis(&UnitQuaternion::identity()), Vector3::zeros());
    }

    /// Known values: a quarter turn about z maps x to y; URDF's rpy order.
    #[test]
    fn known_rotations() {
        let quarter = std::f64::consts::FRAC_PI_2;
        let z = about_unit_axis(&Vector3::z(), quarter);
        assert!((z * Vector3::x() - Vector3::y()).norm() < 1e-15);
        // roll then yaw, about fixed axes: x -> x (roll) -> y (yaw); z -> -y (roll) -> x (yaw)
        let r = from_rpy(quarter, 0.0, quarter);
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-15);
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-15);
        let v = scaled_axis(&about_unit_axis(&Vector3::y(), -2.0));
        assert!((v - Vector3::new(0.0, -2.0, 0.0)).norm() < 1e-15);
    }
}
