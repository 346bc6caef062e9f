//! The closed-form distance between a segment and a box: the pair that
//! dominates the arm's collision queries (a link capsule against a box
//! obstacle). parry answers it by GJK; the closed form is exact and several
//! times cheaper.

use nalgebra::{Point3, Vector3};

/// Squared distance between the segment `a`-`b` and the box `[-h, h]`, both
/// in the box's frame, in closed form.
///
/// The squared distance from `a + t (b - a)` to the box is convex and, between
/// the parameters where the point crosses a face plane (at most six), a
/// quadratic in `t`; the minimum is the least of each piece's minimum. This
/// replaces GJK for the pair that dominates the arm's queries: a link capsule
/// against a box.
pub(crate) fn segment_box_sq_distance(a: &Point3<f64>, b: &Point3<f64>, h: &Vector3<f64>) -> f64 {
    segment_box_closest(a, b, h).0
}

/// [`segment_box_sq_distance`] with the parameter `t` of a nearest point
/// `a + t (b - a)` (where several are nearest, as when the segment runs
/// inside the box, the first found: an end, then the pieces in order).
#[inline(always)]
pub(crate) fn segment_box_closest(
    a: &Point3<f64>,
    b: &Point3<f64>,
    h: &Vector3<f64>,
) -> (f64, f64) {
    let d = b - a;
    let mut cuts = [0.0f64; 8];
    let mut n = 0;
    cuts[n] = 0.0;
    n += 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for bound in [-h[i], h[i]] {
                let t = (bound - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    cuts[n] = t;
                    n += 1;
                }
            }
        }
    }
    cuts[n] = 1.0;
    n += 1;
    cuts[..n].sort_unstable_by(f64::total_cmp);
    let sq_at = |t: f64| -> f64 {
        (0..3)
            .map(|i| {
                let p = a[i] + t * d[i];
                let out = (p.abs() - h[i]).max(0.0);
                out * out
            })
            .sum()
    };
    let (at0, at1) = (sq_at(0.0), sq_at(1.0));
    let mut best = if at1 < at0 { (at1, 1.0) } else { (at0, 0.0) };
    for w in cuts[..n].windows(2) {
        let (t0, t1) = (w[0], w[1]);
        if t1 <= t0 {
            continue;
        }
        // On this piece each axis is below, inside or above the box throughout.
        let mid = 0.5 * (t0 + t1);
        let (mut qa, mut qb) = (0.0, 0.0);
        for i in 0..3 {
            let p = a[i] + mid * d[i];
            let bound = if p > h[i] {
                h[i]
            } else if p < -h[i] {
                -h[i]
            } else {
                continue;
            };
            qa += d[i] * d[i];
            qb += d[i] * (a[i] - bound);
        }
        if qa > 0.0 {
            let t = (-qb / qa).clamp(t0, t1);
            let sq = sq_at(t);
            if sq < best.0 {
                best = (sq, t);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use nalgebra::Isometry3;
    use parry3d_f64::query;
    use parry3d_f64::shape::{Cuboid, Segment};

    use super::*;

    #[test]
    fn closed_form_segment_box_distance_matches_parry() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
        for k in 0..20_000 {
            let h = Vector3::new(u(0.002, 0.1), u(0.002, 0.1), u(0.002, 0.1));
            let scale = if k % 3 == 0 { 0.05 } else { 0.3 };
            let a = Point3::new(u(-scale, scale), u(-scale, scale), u(-scale, scale));
            let b = if k % 7 == 0 {
                a
            } else {
                Point3::new(u(-scale, scale), u(-scale, scale), u(-scale, scale))
            };
            let ours = segment_box_sq_distance(&a, &b, &h).sqrt();
            let parry = query::distance(
                &Isometry3::identity(),
                &Segment::new(a, b),
                &Isometry3::identity(),
                &Cuboid::new(h),
            )
            .unwrap();
            assert!(
                (ours - parry).abs() < 1e-9,
                "a {a:?} b {b:?} h {h:?}: {ours} vs parry {parry}"
            );
        }
        // Axis-parallel segments, exactly on faces and through the box.
        let h = Vector3::new(0.1, 0.2, 0.3);
        let on = |a: [f64; 3], b: [f64; 3]| {
            segment_box_sq_distance(&Point3::from(a), &Point3::from(b), &h).sqrt()
        };
        assert!((on([0.3, -1.0, 0.0], [0.3, 1.0, 0.0]) - 0.2).abs() < 1e-15);
        assert_eq!(on([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 0.0);
        assert_eq!(on([0.1, 0.2, 0.3], [0.1, 0.2, 0.3]), 0.0);
    }
}
