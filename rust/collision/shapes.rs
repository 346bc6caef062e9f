//! Collision shapes as parry sees them, and the exact pair tests.

use nalgebra::{Isometry3, Point2, Point3, Unit, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::details::{
    distance_support_map_support_map, intersection_test_support_map_support_map_with_params,
};
use parry3d_f64::query::gjk::{self, CSOPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::query::{self, PointQuery};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, Segment, Shape, SupportMap};

use super::hull::MeshHull;
use super::segment_box::{segment_box_closest, segment_box_sq_distance};
use crate::error::{invalid, Error};
use crate::kinematics::{Primitive, MIN_SIZE};

/// A parry shape for a primitive; parry's cylinder runs along y, so a
/// cylinder also gets the rotation that turns its axis onto z.
///
/// A capsule is kept as its core segment and radius: two shapes touch when
/// the distance between their cores is at most the sum of their radii. GJK
/// on the segment (a polytope) converges in a few exact steps, where GJK on
/// the round capsule iterates toward its curved surface: this is most of the
/// cost of a collision query.
pub(crate) enum ParryShape {
    Cuboid(Cuboid),
    Ball(Ball),
    Capsule(Segment, f64),
    Cylinder(Cylinder),
    /// A mesh's convex hull, with what spares most of its exact tests
    /// (see [`MeshHull`]).
    Hull(Box<MeshHull>),
}

impl ParryShape {
    pub(crate) fn new(prim: &Primitive) -> Result<Self, Error> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v >= MIN_SIZE {
                Ok(v)
            } else {
                Err(invalid(format!(
                    "{name} must be at least {MIN_SIZE:e} m and finite, got {v}"
                )))
            }
        };
        Ok(match prim {
            Primitive::Box { half_extents } => {
                for v in half_extents.iter() {
                    positive("box size", 2.0 * v)?;
                }
                ParryShape::Cuboid(Cuboid::new(*half_extents))
            }
            Primitive::Sphere { radius } => {
                ParryShape::Ball(Ball::new(positive("sphere radius", *radius)?))
            }
            Primitive::Capsule { radius, length } => {
                let r = positive("capsule radius", *radius)?;
                let h = 0.5 * length.max(0.0);
                ParryShape::Capsule(
                    Segment::new(Point3::new(0.0, 0.0, -h), Point3::new(0.0, 0.0, h)),
                    r,
                )
            }
            Primitive::Cylinder { radius, length } => ParryShape::Cylinder(Cylinder::new(
                0.5 * positive("cylinder length", *length)?,
                positive("cylinder radius", *radius)?,
            )),
            Primitive::ConvexHull { points } => {
                let hull = MeshHull::new(points).ok_or_else(|| {
                    invalid(format!(
                        "the convex hull of {} mesh vertices is degenerate (flat or a line)",
                        points.len()
                    ))
                })?;
                ParryShape::Hull(Box::new(hull))
            }
        })
    }

    /// The rotation from the primitive's frame (axis z) to parry's (axis y).
    pub(crate) fn correction(&self) -> Isometry3<f64> {
        match self {
            ParryShape::Cylinder(_) => {
                Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)
            }
            _ => Isometry3::identity(),
        }
    }

    /// The shape's kind, its sizes (box: edge lengths; sphere: radius;
    /// capsule, cylinder: radius and length along z) and a hull's vertices:
    /// what a drawing of it needs.
    pub(crate) fn outline(&self) -> (&'static str, Vec<f64>, Vec<Point3<f64>>) {
        match self {
            ParryShape::Cuboid(c) => ("box", (c.half_extents * 2.0).as_slice().to_vec(), vec![]),
            ParryShape::Ball(b) => ("sphere", vec![b.radius], vec![]),
            ParryShape::Capsule(seg, r) => ("capsule", vec![*r, seg.length()], vec![]),
            ParryShape::Cylinder(c) => ("cylinder", vec![c.radius, 2.0 * c.half_height], vec![]),
            ParryShape::Hull(h) => ("hull", vec![], h.exact.points().to_vec()),
        }
    }

    /// The shape without its rounding margin.
    fn core(&self) -> &dyn Shape {
        match self {
            ParryShape::Cuboid(s) => s,
            ParryShape::Ball(s) => s,
            ParryShape::Capsule(s, _) => s,
            ParryShape::Cylinder(s) => s,
            ParryShape::Hull(s) => &s.exact,
        }
    }

    /// The core's support map (a hull's by hill climbing).
    fn support(&self) -> &dyn SupportMap {
        match self {
            ParryShape::Cuboid(s) => s,
            ParryShape::Ball(s) => s,
            ParryShape::Capsule(s, _) => s,
            ParryShape::Cylinder(s) => s,
            ParryShape::Hull(s) => s.climb(),
        }
    }

    /// Whether a pair with this shape goes to GJK on the climb: a hull's
    /// pairs, but not with a ball, which parry measures exactly as a point
    /// (GJK on a sphere stops at a relative tolerance of about 1e-8).
    fn pair_climbs(a: &ParryShape, b: &ParryShape) -> bool {
        let hull = |s: &ParryShape| matches!(s, ParryShape::Hull(_));
        let ball = |s: &ParryShape| matches!(s, ParryShape::Ball(_));
        (hull(a) || hull(b)) && !ball(a) && !ball(b)
    }

    /// The rounding radius around the core (a capsule's radius, else 0).
    fn margin(&self) -> f64 {
        match self {
            ParryShape::Capsule(_, r) => *r,
            _ => 0.0,
        }
    }

    pub(crate) fn aabb(&self, pose: &Isometry3<f64>) -> Aabb {
        match self {
            // A segment's box is its two end points' (parry's generic path
            // queries six support points).
            ParryShape::Capsule(seg, r) => {
                let (a, b) = ends(pose, seg);
                Aabb::new(a.inf(&b), a.sup(&b)).loosened(*r)
            }
            ParryShape::Hull(h) => h.aabb(pose),
            _ => self.core().compute_aabb(pose),
        }
    }

    /// True when a cheap bound proves the shape at `pose` cannot reach the
    /// box `aabb`: a hull's bounding sphere lies wholly outside it. False
    /// says nothing (the exact tests decide), so verdicts never change.
    #[inline(always)] // called per pair: out of line it cost 3 % of the trials bench
    pub(crate) fn surely_apart(&self, pose: &Isometry3<f64>, aabb: &Aabb) -> bool {
        match self {
            ParryShape::Hull(h) => {
                let centre = pose * h.sphere.center();
                aabb.distance_to_local_point(&centre, true) > h.sphere.radius()
            }
            _ => false,
        }
    }

    /// Distance from `point` to the placed shape, 0 inside.
    pub(crate) fn point_distance(&self, pose: &Isometry3<f64>, point: &Point3<f64>) -> f64 {
        let core = match self {
            ParryShape::Capsule(seg, _) => seg.distance_to_point(pose, point, true),
            _ => self.core().distance_to_point(pose, point, true),
        };
        (core - self.margin()).max(0.0)
    }

    pub(crate) fn contains_point(&self, pose: &Isometry3<f64>, point: &Point3<f64>) -> bool {
        match self {
            ParryShape::Capsule(seg, r) => seg.distance_to_point(pose, point, true) <= *r,
            _ => self.core().contains_point(pose, point),
        }
    }
}

/// `pose * seg.a` and `pose * seg.b` for a capsule's core segment, which
/// runs along z from `-h` to `h` ([`ParryShape::new`]): the end points are
/// `t -+ R (0, 0, h)`, the rotated half-axis computed once, with the terms
/// of the rotation that multiply the axis's zeros left out. The numbers are
/// the full products' (each term left out is an exact 0; negating an input
/// negates every product exactly), up to the sign of an exact zero.
#[inline(always)]
fn ends(pose: &Isometry3<f64>, seg: &Segment) -> (Point3<f64>, Point3<f64>) {
    debug_assert!(seg.a == Point3::new(0.0, 0.0, -seg.b.z) && seg.b.xy() == Point2::origin());
    let h = seg.b.z;
    let (q, w) = (
        pose.rotation.as_ref().vector(),
        pose.rotation.as_ref().scalar(),
    );
    // nalgebra's `q * v`: t = 2 (q x v), then t w + q x t + v
    let t = Vector3::new(q[1] * h * 2.0, -(q[0] * h) * 2.0, 0.0);
    let half_axis = Vector3::new(
        t[0] * w - q[2] * t[1],
        t[1] * w + q[2] * t[0],
        (q[0] * t[1] - q[1] * t[0]) + h,
    );
    let centre = pose.translation.vector;
    (
        Point3::from(centre - half_axis),
        Point3::from(centre + half_axis),
    )
}

/// `pc.inv_mul(ps)`, shorter when `pc`'s rotation is the identity or about
/// one coordinate axis (a table, a shelf, a box turned about the vertical):
/// then its inverse has two or three zero components, and the products by
/// them are left out. The numbers are nalgebra's, up to the sign of an
/// exact zero.
#[inline(always)]
fn inv_mul(pc: &Isometry3<f64>, ps: &Isometry3<f64>) -> Isometry3<f64> {
    let (c, w) = (pc.rotation.as_ref().vector(), pc.rotation.as_ref().scalar());
    let tr = ps.translation.vector - pc.translation.vector;
    let k = match (c[0] != 0.0, c[1] != 0.0, c[2] != 0.0) {
        (false, false, false) if w == 1.0 => {
            return Isometry3::from_parts(tr.into(), ps.rotation);
        }
        (true, false, false) => 0,
        (false, true, false) => 1,
        (false, false, true) => 2,
        _ => return pc.inv_mul(ps),
    };
    // the inverse (a conjugate): w and -c[k] on axis k, i and j the axes after it
    let (ak, i, j) = (-c[k], (k + 1) % 3, (k + 2) % 3);
    // nalgebra's `q * v`: t = 2 (a x v), then t w + a x t + v
    let mut t = Vector3::zeros();
    t[i] = -(ak * tr[j]) * 2.0;
    t[j] = (ak * tr[i]) * 2.0;
    let mut shift = tr;
    shift[i] = (t[i] * w - ak * t[j]) + tr[i];
    shift[j] = (t[j] * w + ak * t[i]) + tr[j];
    // the Hamilton product (a, w) (r, r3), each coordinate's two terms left
    let (r, r3) = (ps.rotation.as_ref().vector(), ps.rotation.as_ref().scalar());
    let mut v = Vector3::zeros();
    v[i] = w * r[i] - ak * r[j];
    v[j] = w * r[j] + ak * r[i];
    v[k] = w * r[k] + ak * r3;
    let q = nalgebra::Quaternion::from_parts(w * r3 - ak * r[k], v);
    Isometry3::from_parts(shift.into(), nalgebra::UnitQuaternion::new_unchecked(q))
}

/// A capsule against a box, seen from the box's frame.
struct CapsuleInBox {
    a: Point3<f64>,
    b: Point3<f64>,
    radius: f64,
    half: Vector3<f64>,
}

/// The pair in the box's frame, if it is a capsule and a box.
fn capsule_in_box_frame(
    pa: &Isometry3<f64>,
    a: &ParryShape,
    pb: &Isometry3<f64>,
    b: &ParryShape,
) -> Option<CapsuleInBox> {
    let (seg, r, ps, cuboid, pc) = match (a, b) {
        (ParryShape::Capsule(seg, r), ParryShape::Cuboid(c)) => (seg, *r, pa, c, pb),
        (ParryShape::Cuboid(c), ParryShape::Capsule(seg, r)) => (seg, *r, pb, c, pa),
        _ => return None,
    };
    let (a, b) = ends(&inv_mul(pc, ps), seg);
    Some(CapsuleInBox {
        a,
        b,
        radius: r,
        half: cuboid.half_extents,
    })
}

/// A capsule's core point nearest a box ([`capsule_box_contact`]).
pub(crate) struct BoxContact {
    /// The point, in the box's frame, and its parameter `t` on the core
    /// (`a + t (b - a)`, from [`ParryShape::Capsule`]'s `a` to `b`).
    pub(crate) point: Point3<f64>,
    pub(crate) t: f64,
    /// How far the capsule overlaps the box: its radius less the point's
    /// distance to the box (positive when they touch). Moving the core by
    /// less than that keeps them touching.
    pub(crate) depth: f64,
    /// The capsule's radius and the box's half extents.
    pub(crate) radius: f64,
    pub(crate) half: Vector3<f64>,
}

/// The core point of capsule `a` nearest box `b`, with their overlap
/// (None unless the pair is a capsule and a box, in this order).
pub(crate) fn capsule_box_contact(
    pa: &Isometry3<f64>,
    a: &ParryShape,
    pb: &Isometry3<f64>,
    b: &ParryShape,
) -> Option<BoxContact> {
    if !matches!(a, ParryShape::Capsule(..)) {
        return None;
    }
    let c = capsule_in_box_frame(pa, a, pb, b)?;
    let (sq, t) = segment_box_closest(&c.a, &c.b, &c.half);
    Some(BoxContact {
        point: c.a + (c.b - c.a) * t,
        t,
        depth: a.margin() + b.margin() - sq.sqrt(),
        radius: c.radius,
        half: c.half,
    })
}

/// The end points of a capsule's core segment, in the capsule's frame (None
/// for other shapes): the core's points farthest from any point are among
/// them.
pub(crate) fn capsule_core(shape: &ParryShape) -> Option<[Point3<f64>; 2]> {
    match shape {
        ParryShape::Capsule(seg, _) => Some([seg.a, seg.b]),
        _ => None,
    }
}

/// Distance between the cores of two placed shapes (0 when they overlap).
fn core_distance(pa: &Isometry3<f64>, a: &ParryShape, pb: &Isometry3<f64>, b: &ParryShape) -> f64 {
    match capsule_in_box_frame(pa, a, pb, b) {
        Some(c) => segment_box_sq_distance(&c.a, &c.b, &c.half).sqrt(),
        None if ParryShape::pair_climbs(a, b) => {
            distance_support_map_support_map(&pa.inv_mul(pb), a.support(), b.support())
        }
        None => query::distance(pa, a.core(), pb, b.core()).unwrap_or(0.0),
    }
}

/// The triangles of the convex hull of `points`, as indices into `points`
/// (parry's hull, for drawing a shape: the view draws each mesh link and
/// round body as the hull of points on its surface).
pub fn hull_triangles(points: &[Point3<f64>]) -> Result<Vec<[u32; 3]>, Error> {
    let key = |p: &Point3<f64>| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let (kept, triangles) = parry3d_f64::transformation::try_convex_hull(points).map_err(|e| {
        invalid(format!(
            "no convex hull of these {} points ({e:?})",
            points.len()
        ))
    })?;
    // parry returns the used points themselves: find each among the inputs
    let mut index = std::collections::HashMap::with_capacity(points.len());
    for (i, p) in points.iter().enumerate().rev() {
        index.insert(key(p), i as u32);
    }
    triangles
        .iter()
        .map(|t| {
            let mut out = [0u32; 3];
            for (o, &k) in out.iter_mut().zip(t) {
                *o = *kept
                    .get(k as usize)
                    .and_then(|p| index.get(&key(p)))
                    .ok_or_else(|| invalid("a hull vertex that is not an input point"))?;
            }
            Ok(out)
        })
        .collect()
}

/// How far inside the witness's tetrahedron the origin must lie, m: deeper
/// than GJK's own tolerances, so that a certified contact is one GJK finds.
const WITNESS_MARGIN: f64 = 1e-9;

/// How far apart along a kept separating axis a hull pair must be for the
/// axis to answer without GJK, m: far above GJK's tolerances, so that a
/// certified miss is one GJK finds.
const APART_MARGIN: f64 = 1e-6;

/// What a hull pair's last GJK queries found, kept as certificates of
/// both verdicts (a slide asks one pair at subsets on both sides of
/// contact, so each kind stays for the next query of its side).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Witness {
    /// Four pairs of points, one on each shape in its own frame, whose
    /// differences (points of the Minkowski difference) enclosed the origin
    /// at the last contact: while they still do, the shapes still overlap
    /// (a convex combination of the differences is a common point).
    contact: Option<[(Point3<f64>, Point3<f64>); 4]>,
    /// The last miss's axis `u` in shape a's frame, along which b lay
    /// beyond a: while b's lowest point along it is above a's highest, a
    /// plane between them separates them.
    apart: Option<Unit<Vector3<f64>>>,
    /// Whether the last GJK query was a contact (it starts the next from
    /// its tetrahedron, a miss from its axis).
    last_hit: bool,
}

impl Witness {
    /// Whether this still shows the pair's verdict at `pos12` (shape b's
    /// frame in a's): the contact's tetrahedron of differences encloses the
    /// origin by [`WITNESS_MARGIN`] from every face (then they touch), or
    /// the pair is [`APART_MARGIN`] apart along the axis (then they do not).
    pub(crate) fn shows(
        &self,
        pos12: &Isometry3<f64>,
        a: &ParryShape,
        b: &ParryShape,
    ) -> Option<bool> {
        if let Some(pairs) = &self.contact {
            let p = pairs.map(|(a, b)| a.coords - (pos12 * b).coords);
            const FACES: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 2, 3], [2, 0, 1, 3], [3, 0, 1, 2]];
            let encloses = FACES.iter().all(|&[i, j, k, l]| {
                let n = (p[k] - p[j]).cross(&(p[l] - p[j]));
                let side = n.dot(&(p[i] - p[j])); // the face's normal toward the opposite vertex
                side != 0.0 && -n.dot(&p[j]) * side.signum() > WITNESS_MARGIN * n.norm()
            });
            if encloses {
                return Some(true);
            }
        }
        match &self.apart {
            Some(u) if gap(pos12, a, b, u) > APART_MARGIN => Some(false),
            _ => None,
        }
    }
}

/// How far b (at `pos12` in a's frame) lies beyond a along the unit axis
/// `u`: b's lowest point along it less a's highest (negative when their
/// projections overlap). Projection shortens distances, so a positive gap
/// is a lower bound of their distance.
fn gap(pos12: &Isometry3<f64>, a: &ParryShape, b: &ParryShape, u: &Unit<Vector3<f64>>) -> f64 {
    let top_a = a.support().local_support_point_toward(u).coords.dot(u);
    let bottom_b = b.support().support_point_toward(pos12, &-*u).coords.dot(u);
    bottom_b - top_a
}

/// Whether two placed shapes touch or overlap (exact).
pub(crate) fn touching(
    pa: &Isometry3<f64>,
    a: &ParryShape,
    pb: &Isometry3<f64>,
    b: &ParryShape,
) -> bool {
    if let Some(CapsuleInBox {
        a: p,
        b: q,
        radius: r,
        half: h,
    }) = capsule_in_box_frame(pa, a, pb, b)
    {
        // A separating face plane or an end point near the box settles most
        // pairs before the closed-form distance.
        for i in 0..3 {
            if (p[i] > h[i] + r && q[i] > h[i] + r) || (p[i] < -h[i] - r && q[i] < -h[i] - r) {
                return false;
            }
        }
        let near = |x: &Point3<f64>| {
            (0..3)
                .map(|i| (x[i].abs() - h[i]).max(0.0).powi(2))
                .sum::<f64>()
                <= r * r
        };
        return near(&p) || near(&q) || segment_box_sq_distance(&p, &q, &h) <= r * r;
    }
    let margin = a.margin() + b.margin();
    if ParryShape::pair_climbs(a, b) {
        // GJK on the support maps, a hull's by its climb
        let pos12 = pa.inv_mul(pb);
        return if margin > 0.0 {
            distance_support_map_support_map(&pos12, a.support(), b.support()) <= margin
        } else {
            gjk_overlap(&pos12, a, b, &mut Witness::default())
        };
    }
    if margin > 0.0 {
        core_distance(pa, a, pb, b) <= margin
    } else {
        query::intersection_test(pa, a.core(), pb, b.core()).unwrap_or(true)
    }
}

/// [`touching`], for a pair that keeps a [`Witness`] of its last GJK query.
pub(crate) fn touching_witnessed(
    pa: &Isometry3<f64>,
    a: &ParryShape,
    pb: &Isometry3<f64>,
    b: &ParryShape,
    witness: &mut Witness,
) -> bool {
    if ParryShape::pair_climbs(a, b) && a.margin() + b.margin() == 0.0 {
        gjk_overlap(&pa.inv_mul(pb), a, b, witness)
    } else {
        touching(pa, a, pb, b)
    }
}

/// GJK's overlap test of a hull's pair (b's frame in a's: `pos12`). A
/// witness that still shows the verdict answers without GJK; a contact GJK
/// finds leaves its final tetrahedron as the next witness, a miss its
/// separating axis.
fn gjk_overlap(
    pos12: &Isometry3<f64>,
    a: &ParryShape,
    b: &ParryShape,
    witness: &mut Witness,
) -> bool {
    if let Some(verdict) = witness.shows(pos12, a, b) {
        return verdict;
    }
    let mut simplex = VoronoiSimplex::new();
    // after a contact, GJK starts from its tetrahedron; after a miss, along its axis
    let warm = match (witness.last_hit, &witness.contact) {
        (true, Some(pairs)) => {
            let at = |(a, b): &(Point3<f64>, Point3<f64>)| CSOPoint::new(*a, pos12 * b);
            simplex.reset(at(&pairs[0]));
            pairs[1..].iter().all(|p| simplex.add_point(at(p)))
        }
        _ => false,
    };
    let (hit, axis) = if warm {
        match gjk::closest_points(pos12, a.support(), b.support(), 0.0, false, &mut simplex) {
            GJKResult::Intersection => (true, Vector3::x_axis()),
            GJKResult::Proximity(axis) | GJKResult::NoIntersection(axis) => (false, axis),
            GJKResult::ClosestPoints(_, _, axis) => (false, axis),
        }
    } else {
        intersection_test_support_map_support_map_with_params(
            pos12,
            a.support(),
            b.support(),
            &mut simplex,
            witness.apart.filter(|_| !witness.last_hit),
        )
    };
    witness.last_hit = hit;
    match (hit, simplex.dimension()) {
        (true, 3) => {
            let inv = pos12.inverse();
            witness.contact = Some([0, 1, 2, 3].map(|i| {
                let c = simplex.point(i);
                (c.orig1, inv * c.orig2)
            }));
        }
        (true, _) => witness.contact = None,
        // GJK's separating axis, turned so that b lies beyond a along it
        (false, _) if gap(pos12, a, b, &axis) > 0.0 => witness.apart = Some(axis),
        (false, _) => witness.apart = Some(-axis),
    }
    hit
}

/// Distance between two placed shapes, 0 when they touch or overlap.
pub(crate) fn separation(
    pa: &Isometry3<f64>,
    a: &ParryShape,
    pb: &Isometry3<f64>,
    b: &ParryShape,
) -> f64 {
    (core_distance(pa, a, pb, b) - a.margin() - b.margin()).max(0.0)
}

#[cfg(test)]
// tests build inputs and references with the platform's functions
#[allow(clippy::disallowed_methods)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn a_box_frame_turned_about_an_axis_is_nalgebras_product() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut x = || rng.random_range(-3.0f64..3.0);
        for n in 0..3000 {
            let ps = Isometry3::from_parts(
                Translation3::new(x(), x(), x()),
                UnitQuaternion::from_euler_angles(x(), x(), x()),
            );
            let (angle, t) = (x(), Translation3::new(x(), x(), x()));
            let rotation = match n % 5 {
                0 => UnitQuaternion::identity(),
                1 => UnitQuaternion::from_euler_angles(angle, 0.0, 0.0),
                2 => UnitQuaternion::from_euler_angles(0.0, angle, 0.0),
                3 => UnitQuaternion::from_euler_angles(0.0, 0.0, angle),
                _ => UnitQuaternion::from_euler_angles(angle, x(), x()),
            };
            let pc = Isometry3::from_parts(t, rotation);
            assert_eq!(inv_mul(&pc, &ps), pc.inv_mul(&ps), "case {n}");
        }
    }

    #[test]
    fn a_capsules_ends_are_nalgebras_products() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut x = || rng.random_range(-3.0f64..3.0);
        for _ in 0..2000 {
            let h = x().abs();
            let seg = Segment::new(Point3::new(0.0, 0.0, -h), Point3::new(0.0, 0.0, h));
            let pose = Isometry3::from_parts(
                Translation3::new(x(), x(), x()),
                UnitQuaternion::from_euler_angles(x(), x(), x()),
            );
            assert_eq!(ends(&pose, &seg), (pose * seg.a, pose * seg.b));
        }
    }

    #[test]
    fn a_cubes_hull_is_twelve_triangles_of_its_corners() {
        let mut corners: Vec<Point3<f64>> = (0..8)
            .map(|i| Point3::new(f64::from(i & 1), f64::from((i >> 1) & 1), f64::from(i >> 2)))
            .collect();
        corners.push(Point3::new(0.5, 0.5, 0.5)); // inside: in no triangle
        let triangles = hull_triangles(&corners).unwrap();
        assert_eq!(triangles.len(), 12);
        for t in &triangles {
            assert!(t.iter().all(|&i| i < 8) && t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
        }
        assert!(hull_triangles(&corners[..2]).is_err());
    }

    #[test]
    fn a_hulls_sphere_rules_out_only_what_cannot_touch() {
        // a 10 x 4 x 2 cm brick as a mesh hull, against a 6 cm cube
        let points: Vec<Point3<f64>> = [-1.0, 1.0]
            .iter()
            .flat_map(|&x| [-1.0, 1.0].map(move |y| (x, y)))
            .flat_map(|(x, y)| [-1.0, 1.0].map(move |z| Point3::new(0.05 * x, 0.02 * y, 0.01 * z)))
            .collect();
        let hull = ParryShape::new(&Primitive::ConvexHull { points }).unwrap();
        let cube = ParryShape::new(&Primitive::Box {
            half_extents: Vector3::repeat(0.03),
        })
        .unwrap();
        let at = Isometry3::identity();
        let cube_box = cube.aabb(&at);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (mut ruled_out, mut touching_seen) = (0, 0);
        for _ in 0..5000 {
            let t = Vector3::from_fn(|_, _| rng.random_range(-0.15..0.15));
            let r = UnitQuaternion::from_euler_angles(
                rng.random::<f64>() * 6.3,
                rng.random::<f64>() * 6.3,
                rng.random::<f64>() * 6.3,
            );
            let pose = Isometry3::from_parts(Translation3::from(t), r);
            let touches = touching(&pose, &hull, &at, &cube);
            touching_seen += usize::from(touches);
            if hull.surely_apart(&pose, &cube_box) {
                ruled_out += 1;
                assert!(!touches, "ruled out a touching pose {pose:?}");
            }
        }
        // the bound decides most far poses and the exact test the rest
        assert!(
            ruled_out > 2000 && touching_seen > 100,
            "{ruled_out} {touching_seen}"
        );
        // shapes without a cheap bound never rule anything out
        assert!(!cube.surely_apart(&Isometry3::translation(10.0, 0.0, 0.0), &cube_box));
    }
}
