//! The modulation's weight over time (paper eq 11).

/// Weight of the modulation at time `t` of a movement of duration `T` (eq 11):
///
/// ```text
/// gamma(t) = ((T - t) / T)^2
/// ```
///
/// 1 at the start and 0 at the end, so the attractor alone decides where the
/// movement ends. Times outside `[0, T]` are clamped to it.
pub fn gamma(t: f64, duration: f64) -> f64 {
    let r = ((duration - t) / duration).clamp(0.0, 1.0);
    r * r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_is_one_at_start_and_zero_at_end() {
        assert_eq!(gamma(0.0, 2.0), 1.0);
        assert_eq!(gamma(2.0, 2.0), 0.0);
        assert!((gamma(1.0, 2.0) - 0.25).abs() < 1e-15);
        assert_eq!(gamma(3.0, 2.0), 0.0);
    }
}
