//! Joint limits and the factor that slows a joint near them (paper eq 13-14).

use crate::error::{invalid, Error};
use crate::libm4;

/// The joint-limit factor of eq 14, with eq 13 outside the limits:
///
/// ```text
/// L = 1 - |artanh(1.52 (q - qmean) / (qmax - qmin))|^10   for q in [qmin, qmax]
/// L = 0                                                    otherwise
/// ```
///
/// It is 1 at the centre and about 0.037 at a limit. A joint without finite
/// limits is never slowed (`L = 1`).
pub fn joint_limit_factor(q: f64, qmin: f64, qmax: f64) -> f64 {
    if !(qmin.is_finite() && qmax.is_finite()) {
        return if q >= qmin && q <= qmax { 1.0 } else { 0.0 };
    }
    if q < qmin || q > qmax {
        return 0.0;
    }
    limit_factor_of(1.52 * (q - 0.5 * (qmin + qmax)) / (qmax - qmin))
}

/// `1 - |artanh(x)|^10` for the scaled offset `x = 1.52 (q - qmean) / (qmax - qmin)`.
#[inline]
pub(crate) fn limit_factor_of(x: f64) -> f64 {
    // artanh(x) = ln((1 + x) / (1 - x)) / 2: one ln, cheaper than libm's atanh;
    // its rounding near x = 0 vanishes in the tenth power.
    tenth_power_from(libm::log((1.0 + x) / (1.0 - x)))
}

/// [`limit_factor_of`] of four scaled offsets, their logarithms taken
/// together ([`libm4::log`]): the same bits.
#[inline]
pub(crate) fn limit_factors_of(x: [f64; 4]) -> [f64; 4] {
    libm4::log(x.map(|x| (1.0 + x) / (1.0 - x))).map(tenth_power_from)
}

/// `1 - |ln(r) / 2|^10`.
#[inline(always)]
fn tenth_power_from(ln: f64) -> f64 {
    let a = 0.5 * ln;
    let a2 = a * a;
    let a4 = a2 * a2;
    1.0 - a4 * a4 * a2
}

/// Joint limits `[lower, upper]` of every joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl JointLimits {
    /// Limits from per-joint bounds; infinite bounds mean "unlimited".
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Self, Error> {
        if lower.len() != upper.len() {
            return Err(invalid(format!(
                "joint_limits: {} lower bounds but {} upper bounds",
                lower.len(),
                upper.len()
            )));
        }
        for (i, (lo, hi)) in lower.iter().zip(&upper).enumerate() {
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(invalid(format!(
                    "joint_limits[{i}] must satisfy lower < upper, got [{lo}, {hi}]"
                )));
            }
        }
        Ok(Self { lower, upper })
    }

    /// No limits on `s` joints.
    pub fn unlimited(s: usize) -> Self {
        Self {
            lower: vec![f64::NEG_INFINITY; s],
            upper: vec![f64::INFINITY; s],
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.lower.len()
    }

    /// Whether `q` lies inside the limits.
    pub fn contains(&self, q: &[f64]) -> bool {
        q.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .all(|(x, (lo, hi))| x >= lo && x <= hi)
    }

    /// Per joint, eq 14's centre `qmean` and scale `1.52 / (qmax - qmin)`;
    /// both 0 for an unlimited joint, so its factor is 1.
    pub(crate) fn factor_terms(&self) -> (Vec<f64>, Vec<f64>) {
        let bounded = |i: usize| self.lower[i].is_finite() && self.upper[i].is_finite();
        (0..self.dof())
            .map(|i| {
                if bounded(i) {
                    (
                        0.5 * (self.lower[i] + self.upper[i]),
                        1.52 / (self.upper[i] - self.lower[i]),
                    )
                } else {
                    (0.0, 0.0)
                }
            })
            .unzip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_limit_factor_shape() {
        assert_eq!(joint_limit_factor(0.5, -1.0, 2.0), 1.0);
        let at_limit = joint_limit_factor(2.0, -1.0, 2.0);
        assert!((at_limit - 0.0372).abs() < 1e-3, "{at_limit}");
        assert_eq!(joint_limit_factor(2.1, -1.0, 2.0), 0.0);
        assert_eq!(
            joint_limit_factor(5.0, f64::NEG_INFINITY, f64::INFINITY),
            1.0
        );
        // Symmetric about the centre and decreasing toward the limits.
        let a = joint_limit_factor(1.9, -1.0, 2.0);
        let b = joint_limit_factor(-0.9, -1.0, 2.0);
        assert!((a - b).abs() < 1e-12 && a < 1.0 && a > at_limit);
    }

    #[test]
    fn crossed_limits_are_errors() {
        assert!(JointLimits::new(vec![1.0], vec![0.0]).is_err());
        assert!(JointLimits::new(vec![f64::NAN], vec![0.0]).is_err());
        assert!(JointLimits::new(vec![0.0, 1.0], vec![1.0]).is_err());
    }
}
