//! The natural logarithm of four arguments, with the bits of the `libm`
//! crate's `log` (fdlibm's `e_log.c`): `x = 2^k (1 + f)` with `1 + f` in
//! `[sqrt(2)/2, sqrt(2))`, `s = f / (2 + f)`, and
//! `log x = k ln2_hi + (f - (hfsq - (s (hfsq + R(s^2)) + k ln2_lo)))`.
//! The shared path takes positive normal finite arguments (the scalar
//! function's one branch for them); zeros, subnormals, negatives,
//! infinities and NaN go to `libm::log`.

#[cfg(target_arch = "x86_64")]
use super::avx2;
use super::four_lanes;

// e_log.c's constants, by their bits
const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
const LG1: f64 = f64::from_bits(0x3FE5_5555_5555_5593);
const LG2: f64 = f64::from_bits(0x3FD9_9999_9997_FA04);
const LG3: f64 = f64::from_bits(0x3FD2_4924_9422_9359);
const LG4: f64 = f64::from_bits(0x3FCC_71C5_1D8E_78AF);
const LG5: f64 = f64::from_bits(0x3FC7_4664_96CB_03DE);
const LG6: f64 = f64::from_bits(0x3FC3_9A09_D078_C69F);
const LG7: f64 = f64::from_bits(0x3FC2_F112_DF3E_5244);
/// The high-word offset that moves `[sqrt(2)/2, sqrt(2))` onto an exponent boundary.
const SHIFT: u64 = (0x3ff0_0000 - 0x3fe6_a09e) << 32;
/// 2^52 with an integer `e < 2^52` in its low bits is `2^52 + e`; less
/// `2^52 + 1023` it is `k = e - 1023` as a double, exactly (vector
/// registers of AVX2 have no conversion of 64-bit integers).
const TWO_52: u64 = 0x4330_0000_0000_0000;
const TWO_52_BIAS: f64 = 4_503_599_627_371_519.0;

/// One lane: `log x` for a positive normal finite `x`, and whether `x` is one.
#[inline(always)]
fn lane(x: f64) -> (f64, bool) {
    let exact = (f64::MIN_POSITIVE..f64::INFINITY).contains(&x);
    let ui = x.to_bits().wrapping_add(SHIFT);
    let e = (ui >> 52) & 0x7ff;
    let dk = f64::from_bits(TWO_52 | e) - TWO_52_BIAS;
    let m = f64::from_bits((ui & 0x000f_ffff_ffff_ffff) + (0x3fe6_a09e << 32));
    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;
    (s * (hfsq + r) + dk * LN2_LO - hfsq + f + dk * LN2_HI, exact)
}

/// `libm::log` of four arguments, on one path for the four lanes (AVX2's
/// or SSE2's registers, chosen at run time: the same bits).
#[inline]
pub fn log(x: [f64; 4]) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { log_avx2(x) };
    }
    four_lanes(x, lane, libm::log)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn log_avx2(x: [f64; 4]) -> [f64; 4] {
    four_lanes(x, lane, libm::log)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn same_bits(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// The bits of `libm::log`: the joint-limit factors' ratios, arguments
    /// of every exponent and mantissa, the neighbours of 1, sqrt(2)/2 and
    /// the smallest normal, and what goes to libm (zeros, subnormals,
    /// negatives, infinities, NaN); through both compiled paths.
    #[test]
    fn the_bits_of_libm() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let mut shared = 0;
        let check = |x: [f64; 4]| {
            for y in [log(x), four_lanes(x, lane, libm::log)] {
                for i in 0..4 {
                    assert!(same_bits(y[i], libm::log(x[i])), "log({:e})", x[i]);
                }
            }
        };
        for _ in 0..200_000 {
            let ratio = |r: &mut ChaCha8Rng| {
                let x: f64 = r.random_range(-0.76..0.76);
                (1.0 + x) / (1.0 - x)
            };
            let x = [
                ratio(&mut rng),
                ratio(&mut rng),
                ratio(&mut rng),
                ratio(&mut rng),
            ];
            shared += x.iter().filter(|v| lane(**v).1).count();
            check(x);
            check(std::array::from_fn(|_| {
                f64::from_bits(rng.random::<u64>() >> 1)
            }));
            check(std::array::from_fn(|_| f64::from_bits(rng.random::<u64>())));
        }
        assert_eq!(
            shared, 800_000,
            "every ratio of eq 14 takes the shared path"
        );
        for near in [
            1.0,
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::SQRT_2,
            f64::MIN_POSITIVE,
        ] {
            for ulps in -200i64..=200 {
                check([
                    f64::from_bits((near.to_bits() as i64 + ulps) as u64),
                    2.0,
                    0.5,
                    3.0,
                ]);
            }
        }
        let odd = [
            0.0,
            -0.0,
            5e-324,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
        ];
        for x in odd {
            check([x, 1.5, x, 0.25]);
        }
    }
}
