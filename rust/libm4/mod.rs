//! The `libm` crate's functions of four arguments at once, with its bits.
//!
//! The rollout's hot loop calls two rounded functions per joint and step:
//! the sine and cosine of each half joint angle (forward kinematics) and
//! the logarithm of each joint-limit factor (eq 14). One at a time, the
//! `libm` crate's branches choose each argument's path; here each lane
//! computes what every branch of its range would and keeps the one the
//! scalar function takes, so four lanes share one path through vector
//! registers. Every step is an IEEE add, multiply, divide or bit operation
//! in the scalar function's order, with no fused multiply-add, so the bits
//! are the `libm` crate's on every machine; the path is compiled twice,
//! for AVX2's four-wide registers and for the two-wide SSE2 of any x86_64,
//! and chosen at run time, which changes no bit (`tests` compare both with
//! the scalar function). A group holding an argument outside the shared
//! path's range goes to the scalar function lane by lane.

mod log;
mod sincos;

pub use log::log;
pub use sincos::sincos;

/// Whether this CPU has AVX2 (detected once, then a load).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// `lane` of four arguments, the four lanes on one path: `lane` gives a
/// lane's result and whether it is the scalar function's; where one is
/// not, the lanes that are not are taken from `scalar`. Inlined into a
/// function compiled for AVX2 and into one for the baseline.
#[inline(always)]
fn four_lanes<T: Copy + Default>(
    x: [f64; 4],
    lane: fn(f64) -> (T, bool),
    scalar: fn(f64) -> T,
) -> [T; 4] {
    let (mut y, mut exact) = ([T::default(); 4], [true; 4]);
    for i in 0..4 {
        (y[i], exact[i]) = lane(x[i]);
    }
    if exact != [true; 4] {
        for i in (0..4).filter(|&i| !exact[i]) {
            y[i] = scalar(x[i]);
        }
    }
    y
}

/// The least double whose high word (sign apart) is above `word`: fdlibm's
/// `ix <= word` is `|x| < above(word)`, a comparison of doubles, which
/// vector registers have where a comparison of 64-bit integers they lack.
const fn above(word: u32) -> f64 {
    f64::from_bits(((word as u64) + 1) << 32)
}

/// All ones where `c`, else zeros: a select by bit operations.
#[inline(always)]
fn mask(c: bool) -> u64 {
    (c as u64).wrapping_neg()
}

/// `a` where `m` is all ones, `b` where it is zeros.
#[inline(always)]
fn pick(m: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}
