//! A mesh link's convex hull as the collision tests use it.
//!
//! A robot's collision meshes have hundreds of hull vertices, and GJK asks
//! the hull for a support point (the vertex farthest along a direction) at
//! every iteration. parry's convex polyhedron finds it by a pass over every
//! vertex. Here it is found by **hill climbing**: the support point of a
//! convex polytope along `d` is reached from any vertex by moving to a
//! neighbour (along the hull's triangulated edges) while `d · v` grows, since
//! a linear function has no local maximum on a convex polytope's edge graph
//! but the global one. Each climb starts at the vertex extreme along the
//! centre of the direction's cell in a cube map of directions, so it takes a
//! step or two. The answer is the scan's support point (up to ties between
//! vertices equally far along `d`), so GJK decides as it did.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingSphere};
use parry3d_f64::shape::{ConvexPolyhedron, Shape, SupportMap};

/// The hull's vertices with their neighbours along the hull's edges, whose
/// support points are found by hill climbing.
pub(crate) struct Climb {
    points: Vec<Point3<f64>>,
    /// Vertex `i`'s neighbours are `neighbours[first[i]..first[i + 1]]`.
    first: Vec<u32>,
    neighbours: Vec<u32>,
    /// Where a climb starts: for each cell of a cube map of directions
    /// ([`CELLS`] x [`CELLS`] on each face), the vertex extreme along the
    /// cell's centre, so that a climb is a step or two.
    starts: Vec<u32>,
}

/// Cells along each edge of a face of the climb's cube map.
const CELLS: usize = 16;

/// The cube map cell of a direction: the face of its largest coordinate
/// (axis and sign), and where the other two fall on that face.
fn cell(dir: &Vector3<f64>) -> usize {
    let axis = dir.iamax();
    let top = dir[axis].abs();
    if top == 0.0 || !top.is_finite() {
        return 0;
    }
    let at = |c: f64| (((c / top + 1.0) * 0.5 * CELLS as f64) as usize).min(CELLS - 1);
    let (u, v) = (at(dir[(axis + 1) % 3]), at(dir[(axis + 2) % 3]));
    ((2 * axis + usize::from(dir[axis] < 0.0)) * CELLS + u) * CELLS + v
}

/// The direction through the centre of cube map cell `k`.
fn cell_centre(k: usize) -> Vector3<f64> {
    let (face, u, v) = (k / (CELLS * CELLS), k / CELLS % CELLS, k % CELLS);
    let (axis, sign) = (face / 2, if face % 2 == 0 { 1.0 } else { -1.0 });
    let at = |i: usize| (i as f64 + 0.5) / CELLS as f64 * 2.0 - 1.0;
    let mut d = Vector3::zeros();
    d[axis] = sign;
    d[(axis + 1) % 3] = at(u);
    d[(axis + 2) % 3] = at(v);
    d
}

impl Climb {
    /// The climb over the hull `points` whose faces are `triangles`.
    fn new(points: Vec<Point3<f64>>, triangles: &[[u32; 3]]) -> Self {
        let n = points.len();
        let mut pairs: Vec<(u32, u32)> = triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .flat_map(|(a, b)| [(a, b), (b, a)])
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        let mut first = vec![0u32; n + 1];
        for &(a, _) in &pairs {
            first[a as usize + 1] += 1;
        }
        for i in 0..n {
            first[i + 1] += first[i];
        }
        let mut climb = Climb {
            points,
            first,
            neighbours: pairs.iter().map(|&(_, b)| b).collect(),
            starts: Vec::with_capacity(6 * CELLS * CELLS),
        };
        // each cell's start climbed to from the last cell's (a neighbouring
        // direction): a few steps each, where scans would cost cells x vertices
        let mut from = 0;
        for k in 0..6 * CELLS * CELLS {
            from = climb.climb_from(from, &cell_centre(k));
            climb.starts.push(from as u32);
        }
        climb
    }

    /// The vertex farthest along `dir`, climbing from vertex `from`.
    fn climb_from(&self, from: usize, dir: &Vector3<f64>) -> usize {
        let (mut best, mut best_dot) = (from, self.points[from].coords.dot(dir));
        loop {
            let here = best;
            for &j in &self.neighbours[self.first[here] as usize..self.first[here + 1] as usize] {
                let d = self.points[j as usize].coords.dot(dir);
                if d > best_dot {
                    (best, best_dot) = (j as usize, d);
                }
            }
            if best == here {
                return best;
            }
        }
    }

    /// Where the climb toward `dir` starts.
    fn start(&self, dir: &Vector3<f64>) -> usize {
        self.starts[cell(dir)] as usize
    }
}

impl SupportMap for Climb {
    fn local_support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        self.points[self.climb_from(self.start(dir), dir)]
    }
}

/// A mesh's convex hull, its climb and its bounding volumes.
pub(crate) struct MeshHull {
    /// parry's polyhedron of the hull: its vertices and point queries.
    pub(crate) exact: ConvexPolyhedron,
    climb: Climb,
    /// Around the hull: spares far obstacles the rest.
    pub(crate) sphere: BoundingSphere,
    /// The hull's box in its own frame.
    local_box: Aabb,
}

impl MeshHull {
    /// The hull of `points`, or None when it is flat or a line.
    pub(crate) fn new(points: &[Point3<f64>]) -> Option<Self> {
        let (vertices, triangles) = parry3d_f64::transformation::try_convex_hull(points).ok()?;
        let exact = ConvexPolyhedron::from_convex_mesh(vertices.clone(), &triangles)?;
        let sphere = exact.compute_local_bounding_sphere();
        let local_box = exact.compute_local_aabb();
        Some(MeshHull {
            exact,
            climb: Climb::new(vertices, &triangles),
            sphere,
            local_box,
        })
    }

    /// The hull's climb.
    pub(crate) fn climb(&self) -> &Climb {
        &self.climb
    }

    /// A box around the placed hull: around its own box placed. Looser
    /// than the hull's tight box, which costs a pass over every vertex (or
    /// six climbs: measured, 31 % more instructions on the iiwa bench).
    pub(crate) fn aabb(&self, pose: &Isometry3<f64>) -> Aabb {
        self.local_box.transform_by(pose)
    }
}

#[cfg(test)]
// tests build inputs and references with the platform's functions
#[allow(clippy::disallowed_methods)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion};
    use parry3d_f64::query;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// Points on a lumpy ellipsoid, 10 x 4 x 3 cm: a link-like hull of
    /// hundreds of vertices.
    fn lumpy(n: usize, seed: u64) -> Vec<Point3<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0f64)).normalize();
                let r = 1.0 + 0.1 * rng.random::<f64>();
                Point3::new(0.05 * r * v.x, 0.02 * r * v.y, 0.015 * r * v.z)
            })
            .collect()
    }

    fn random_pose(rng: &mut ChaCha8Rng, spread: f64) -> Isometry3<f64> {
        let t = Vector3::from_fn(|_, _| rng.random_range(-spread..spread));
        let r = UnitQuaternion::from_euler_angles(
            rng.random::<f64>() * 6.3,
            rng.random::<f64>() * 6.3,
            rng.random::<f64>() * 6.3,
        );
        Isometry3::from_parts(Translation3::from(t), r)
    }

    #[test]
    fn the_climb_finds_the_scans_support_point() {
        let hull = MeshHull::new(&lumpy(2000, 1)).unwrap();
        assert!(
            hull.exact.points().len() > 200,
            "{}",
            hull.exact.points().len()
        );
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..20_000 {
            let d = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0f64));
            let climbed = hull.climb.local_support_point(&d).coords.dot(&d);
            let scanned = hull.exact.local_support_point(&d).coords.dot(&d);
            assert!((climbed - scanned).abs() <= 1e-15, "{climbed} {scanned}");
        }
    }

    /// The verdicts and distances through the climb are parry's on its own
    /// polyhedron, for every pose not within a micrometre of contact.
    #[test]
    fn pair_verdicts_are_parrys_on_the_whole_hull() {
        use crate::collision::shapes::{separation, touching, ParryShape};
        use crate::kinematics::Primitive;
        let points = lumpy(1200, 7);
        let hull = ParryShape::new(&Primitive::ConvexHull {
            points: points.clone(),
        })
        .unwrap();
        let ParryShape::Hull(mesh) = &hull else {
            unreachable!()
        };
        let others = [
            ParryShape::new(&Primitive::Box {
                half_extents: Vector3::new(0.03, 0.02, 0.04),
            })
            .unwrap(),
            ParryShape::new(&Primitive::Capsule {
                radius: 0.02,
                length: 0.1,
            })
            .unwrap(),
            ParryShape::new(&Primitive::ConvexHull {
                points: lumpy(800, 8),
            })
            .unwrap(),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut agree, mut near, mut touches) = (0, 0, 0);
        for other in &others {
            let (other_core, margin): (&dyn Shape, f64) = match other {
                ParryShape::Cuboid(c) => (c, 0.0),
                ParryShape::Capsule(s, r) => (s, *r),
                ParryShape::Hull(h) => (&h.exact, 0.0),
                _ => unreachable!(),
            };
            for _ in 0..4000 {
                let (pa, pb) = (random_pose(&mut rng, 0.08), random_pose(&mut rng, 0.08));
                let dist = query::distance(&pa, &mesh.exact, &pb, other_core).unwrap();
                let d = dist - margin;
                let ours = touching(&pa, &hull, &pb, other);
                if dist > 0.0 && d.abs() < 1e-6 {
                    near += 1;
                    continue;
                }
                assert_eq!(ours, d <= 0.0, "distance {d}");
                let sep = separation(&pa, &hull, &pb, other);
                assert!((sep - d.max(0.0)).abs() < 1e-9, "{sep} {d}");
                agree += 1;
                touches += usize::from(ours);
            }
        }
        assert!(
            agree > 11_000 && touches > 1000 && near < 100,
            "{agree} {touches} {near}"
        );
    }

    #[test]
    fn a_contact_witness_answers_as_gjk_does_along_a_path() {
        use crate::collision::shapes::{touching, touching_witnessed, ParryShape, Witness};
        use crate::kinematics::Primitive;
        // A link-like hull pressed into a box and slid along it in small
        // steps, as a slide's subsets and steps move it: the witnesses kept
        // from the last contact and the last miss must give GJK's verdict
        // every time, and spare GJK for most of the contacts and misses.
        let hull = ParryShape::new(&Primitive::ConvexHull {
            points: lumpy(2000, 5),
        })
        .unwrap();
        let cube = ParryShape::new(&Primitive::Box {
            half_extents: Vector3::new(0.03, 0.02, 0.04),
        })
        .unwrap();
        let at = Isometry3::identity();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut contacts, mut certified, mut apart, mut certified_apart) = (0, 0, 0, 0);
        for _ in 0..40 {
            let mut pose = random_pose(&mut rng, 0.07);
            let mut witness = Witness::default();
            for _ in 0..200 {
                let step = Vector3::from_fn(|_, _| rng.random_range(-0.002..0.002));
                let turn = UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| {
                    rng.random_range(-0.02..0.02)
                }));
                pose = Isometry3::from_parts(
                    Translation3::from(pose.translation.vector + step),
                    turn * pose.rotation,
                );
                let pos12 = pose.inv_mul(&at);
                let before = witness.shows(&pos12, &hull, &cube);
                let exact = touching(&pose, &hull, &at, &cube);
                assert_eq!(
                    touching_witnessed(&pose, &hull, &at, &cube, &mut witness),
                    exact
                );
                assert!(
                    before.is_none_or(|v| v == exact),
                    "a witness showed {before:?} where GJK finds {exact}"
                );
                contacts += usize::from(exact);
                certified += usize::from(before == Some(true));
                apart += usize::from(!exact);
                certified_apart += usize::from(before == Some(false));
            }
        }
        assert!(
            contacts > 1000 && certified * 2 > contacts,
            "{contacts} contacts, {certified} certified"
        );
        assert!(
            apart > 1000 && certified_apart * 2 > apart,
            "{apart} apart, {certified_apart} certified"
        );
    }
}
