//! The modulation's weight over time (paper eq 11), and its family.

/// The exponent of eq 11.
pub const QUADRATIC: f64 = 2.0;
/// The range of exponents a family member may have: beyond it the weight
/// is a step at one end of the movement rather than a hand-over.
pub const POWER_RANGE: (f64, f64) = (0.25, 16.0);

/// [`POWER_RANGE`] in `ln p`, where a learned exponent is explored and stepped.
pub fn log_power_range() -> (f64, f64) {
    let (lo, hi) = POWER_RANGE;
    (libm::log(lo), libm::log(hi))
}

/// The exponent for `ln p`, within [`POWER_RANGE`]; at a bound of `ln p`,
/// the bound itself (`exp(ln 16)` rounds to 15.999999999999998).
pub fn power_of_log(log_p: f64) -> f64 {
    let (lo, hi) = POWER_RANGE;
    let (log_lo, log_hi) = log_power_range();
    if log_p >= log_hi {
        hi
    } else if log_p <= log_lo {
        lo
    } else {
        libm::exp(log_p).clamp(lo, hi)
    }
}

/// Weight of the modulation at time `t` of a movement of duration `T`:
///
/// ```text
/// gamma(t) = ((T - t) / T)^p        (eq 11: p = 2)
/// ```
///
/// 1 at the start and 0 at the end for every `p > 0`, decreasing in
/// between, so the attractor alone decides where the movement ends; a
/// smaller `p` leaves the modulation in control longer (the paper names
/// gamma's fixed shape as what keeps an obstacle near the end of the
/// movement from being avoided). Times outside `[0, T]` are clamped to it.
pub fn gamma(t: f64, duration: f64, power: f64) -> f64 {
    let r = ((duration - t) / duration).clamp(0.0, 1.0);
    if power == QUADRATIC {
        r * r // eq 11 exactly, as it always was computed
    } else {
        libm::pow(r, power)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A learned exponent clamped at a bound is the bound, exactly.
    #[test]
    fn the_exponent_at_a_bound_is_the_bound() {
        let (lo, hi) = POWER_RANGE;
        let (log_lo, log_hi) = log_power_range();
        assert_eq!(power_of_log(log_hi), hi);
        assert_eq!(power_of_log(log_lo), lo);
        assert_eq!(power_of_log(40.0), hi);
        assert_eq!(power_of_log(-40.0), lo);
        assert!((power_of_log(libm::log(2.0)) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn gamma_is_one_at_start_and_zero_at_end() {
        assert_eq!(gamma(0.0, 2.0, QUADRATIC), 1.0);
        assert_eq!(gamma(2.0, 2.0, QUADRATIC), 0.0);
        assert!((gamma(1.0, 2.0, QUADRATIC) - 0.25).abs() < 1e-15);
        assert_eq!(gamma(3.0, 2.0, QUADRATIC), 0.0);
    }

    #[test]
    fn every_member_hands_over_monotonically() {
        for p in [0.25, 0.5, 1.0, 3.0, 16.0] {
            assert_eq!(gamma(0.0, 2.0, p), 1.0);
            assert_eq!(gamma(2.0, 2.0, p), 0.0);
            let mut last = 1.0;
            for i in 1..=200 {
                let g = gamma(i as f64 * 0.01, 2.0, p);
                assert!(g <= last && (0.0..=1.0).contains(&g), "p = {p}");
                last = g;
            }
        }
        // eq 11 is the member p = 2, bit for bit
        for i in 0..=200 {
            let t = i as f64 * 0.01;
            let r = (2.0 - t) / 2.0;
            assert_eq!(gamma(t, 2.0, 2.0), r * r);
        }
    }
}
