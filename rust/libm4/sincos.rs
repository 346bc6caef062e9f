//! The sine and cosine of four half joint angles, with the bits of the
//! `libm` crate's `sincos`.
//!
//! Forward kinematics needs `sin(q/2)` and `cos(q/2)` of every joint at
//! every configuration it is asked (a joint's quaternion, see
//! [`crate::kinematics::about_unit_axis`]), and the `libm` crate's scalar `sincos`
//! (fdlibm's `s_sin.c`, `e_rem_pio2.c`, `k_sin.c`, `k_cos.c`) chooses its
//! reduction by branches on the argument's high word. Here the same
//! arithmetic runs for four angles on one path: each lane computes what
//! each branch would (the reduction's multiple `n` of pi/2, from the same
//! thresholds, then the same products in the same order) and keeps the
//! branch's result, so the four lanes share vector registers (see
//! [`super`]). Only the branches of half joint angles are taken this way
//! (`|x| <~ 5pi/4`); any other argument goes to `libm::sincos`.

#[cfg(target_arch = "x86_64")]
use super::avx2;
use super::{above, four_lanes, mask, pick};

// e_rem_pio2.c's and the kernels' constants, by their bits
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);
/// 1.5 * 2^52: added to a small integer `n`, its low bits are `n mod 4`.
const TO_INT: f64 = 6_755_399_441_055_744.0;

/// fdlibm's reduction `x = n pi/2 + y0 + y1` for `|x| <~ 5pi/4` (e_rem_pio2.c's
/// branches that take `n = 1` or `2` from the range, and `n = 0`, no
/// reduction, where `|x| <~ pi/4`), and whether its result is libm's:
/// beyond `5pi/4` (a half angle beyond 2.5 pi: a continuous joint's), and
/// for the two high words near pi/2 and pi where fdlibm reduces more
/// carefully, the lane goes to libm.
#[inline(always)]
fn reduce(x: f64) -> (f64, f64, f64, bool) {
    let a = x.abs();
    let sign = f64::from_bits((x.to_bits() & (1 << 63)) | 1.0f64.to_bits());
    let word = |w: u32| a >= above(w - 1) && a < above(w);
    let exact = a < above(0x400f_6a7a) && !word(0x3ff9_21fb) && !word(0x4009_21fb);
    let n = sign * pick(mask(a < above(0x4002_d97c)), 1.0, 2.0);
    let r = x - n * PIO2_1;
    let w = n * PIO2_1T;
    let y0 = r - w;
    let y1 = (r - y0) - w;
    let direct = mask(a < above(0x3fe9_21fb));
    (
        pick(direct, 0.0, n),
        pick(direct, x, y0),
        pick(direct, 0.0, y1),
        exact,
    )
}

/// `(sin x, cos x)` from the reduction: k_sin.c and k_cos.c, chosen and
/// signed by `n mod 4`.
#[inline(always)]
fn kernels(x: f64, n: f64, y0: f64, y1: f64) -> (f64, f64) {
    let z = y0 * y0;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y0;
    let sin = pick(
        mask(n == 0.0),
        y0 + v * (S1 + z * r),
        y0 - ((z * (0.5 * y1 - v * r) - y1) - v * S1),
    );
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let wc = 1.0 - hz;
    let cos = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1));
    // quadrant n mod 4: (s, c), (c, -s), (-s, -c), (-c, s)
    let quadrant = (n + TO_INT).to_bits();
    let odd = (quadrant & 1).wrapping_neg();
    let s = pick(odd, cos, sin);
    let c = pick(odd, sin, cos);
    let s = f64::from_bits(s.to_bits() ^ ((quadrant & 2) << 62));
    let c = f64::from_bits(c.to_bits() ^ ((quadrant.wrapping_add(1) & 2) << 62));
    // |x| < 2^-27 sqrt(2): s_sin.c returns (x, 1)
    let tiny = mask(x.abs() < above(0x3e46_a09d));
    (pick(tiny, x, s), pick(tiny, 1.0, c))
}

/// One lane: `(sin x, cos x)`, and whether they are `libm::sincos(x)`'s
/// bits (else the lane is to go to it).
#[inline(always)]
fn lane(x: f64) -> ((f64, f64), bool) {
    let (n, y0, y1, exact) = reduce(x);
    (kernels(x, n, y0, y1), exact)
}

/// `libm::sincos` of four angles, on one path for the four lanes (AVX2's
/// or SSE2's registers, chosen at run time: the same bits).
#[inline]
pub fn sincos(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { sincos_avx2(x) };
    }
    unzip(four_lanes(x, lane, libm::sincos))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sincos_avx2(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    unzip(four_lanes(x, lane, libm::sincos))
}

#[inline(always)]
fn unzip(y: [(f64, f64); 4]) -> ([f64; 4], [f64; 4]) {
    (y.map(|p| p.0), y.map(|p| p.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Whether the one path gave `x` its result, which must then be
    /// libm's bits (else `sin_cos4` asks libm itself).
    fn same(x: f64) -> bool {
        let ((s, c), exact) = lane(x);
        let (ls, lc) = libm::sincos(x);
        assert!(
            !exact || (s.to_bits(), c.to_bits()) == (ls.to_bits(), lc.to_bits()),
            "lane({x:e}) = ({s:e}, {c:e}), libm ({ls:e}, {lc:e})"
        );
        exact
    }

    /// The bits of `libm::sincos` over every branch of its reduction: random
    /// angles of every magnitude, both signs, each high word at and beside
    /// the thresholds, near multiples of pi/2 (cancellation), zeros, tiny,
    /// huge and non-finite arguments. Nearly all joint angles take the
    /// one path.
    #[test]
    fn the_bits_of_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut half_angles = 0;
        for _ in 0..400_000 {
            half_angles += same(rng.random_range(-3.9..3.9)) as usize;
            same(rng.random_range(-8.0..8.0));
            same(f64::from_bits(rng.random::<u64>()));
        }
        assert!(
            half_angles > 399_900,
            "{half_angles} of 400 000 on the one path"
        );
        let words: [u32; 12] = [
            0x3e46_a09e,
            0x3fe9_21fb,
            0x3ff9_21fb,
            0x4002_d97c,
            0x4009_21fb,
            0x400f_6a7a,
            0x4012_d97c,
            0x4015_fdbc,
            0x4019_21fb,
            0x401c_463b,
            0x4139_21fb,
            0x7ff0_0000,
        ];
        for hw in words {
            for dw in [-1i64, 0, 1] {
                for _ in 0..2_000 {
                    let high = (hw as i64 + dw) as u64;
                    let x = f64::from_bits((high << 32) | rng.random::<u32>() as u64);
                    same(x);
                    same(-x);
                }
            }
        }
        let mut to_libm = 0;
        for k in 1..2_000 {
            let near = k as f64 * std::f64::consts::FRAC_PI_2;
            for ulps in -40i64..=40 {
                let x = f64::from_bits((near.to_bits() as i64 + ulps) as u64);
                to_libm += !same(x) as usize;
                same(-x);
            }
        }
        assert!(
            to_libm > 0,
            "every argument near a multiple of pi/2 took the one path"
        );
        for x in [
            0.0,
            -0.0,
            1e-300,
            -5e-324,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            let (s, c) = sincos([x, 1.0, x, -2.0]);
            let (ls, lc) = libm::sincos(x);
            for i in [0, 2] {
                assert!(
                    s[i].to_bits() == ls.to_bits() || (s[i].is_nan() && ls.is_nan()),
                    "{x}"
                );
                assert!(
                    c[i].to_bits() == lc.to_bits() || (c[i].is_nan() && lc.is_nan()),
                    "{x}"
                );
            }
            assert_eq!((s[1], c[1]), libm::sincos(1.0));
        }
    }

    /// Four lanes give each lane's bits, whatever the others are (one lane
    /// out of range goes to libm alone), through both compiled paths.
    #[test]
    fn four_lanes_are_four_calls() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..50_000 {
            let mut x: [f64; 4] = std::array::from_fn(|_| rng.random_range(-6.0..6.0));
            if rng.random_range(0..8) == 0 {
                x[rng.random_range(0..4)] = 1e9;
            }
            // the dispatched path (AVX2 on the project's machines) and the baseline one
            let baseline = unzip(four_lanes(x, lane, libm::sincos));
            for (s, c) in [sincos(x), baseline] {
                for i in 0..4 {
                    let (ls, lc) = libm::sincos(x[i]);
                    assert_eq!(
                        (s[i].to_bits(), c[i].to_bits()),
                        (ls.to_bits(), lc.to_bits())
                    );
                }
            }
        }
    }
}
