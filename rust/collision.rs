//! Collision tests of the arm's links against a scene (SPEC sections 3 and 5).
//!
//! Obstacles block the arm's links; forbidden volumes (the chess task) are
//! tested on the hand point only and never block. Every query tests bounding
//! boxes first and runs parry's exact test only where they overlap.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::{self, PointQuery};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, Segment, Shape};

use crate::ds::Obstruction;
use crate::error::{invalid, Error};
use crate::kinematics::{Chain, Primitive};

/// A parry shape for a primitive; parry's cylinder runs along y, so a
/// cylinder also gets the rotation that turns its axis onto z.
///
/// A capsule is kept as its core segment and radius: two shapes touch when
/// the distance between their cores is at most the sum of their radii. GJK
/// on the segment (a polytope) converges in a few exact steps, where GJK on
/// the round capsule iterates toward its curved surface: this is most of the
/// cost of a collision query.
enum ParryShape {
    Cuboid(Cuboid),
    Ball(Ball),
    Capsule(Segment, f64),
    Cylinder(Cylinder),
}

impl ParryShape {
    fn new(prim: &Primitive) -> Result<Self, Error> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(invalid(format!(
                    "{name} must be positive and finite, got {v}"
                )))
            }
        };
        Ok(match prim {
            Primitive::Box { half_extents } => {
                for v in half_extents.iter() {
                    positive("box size", *v)?;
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
        })
    }

    /// The rotation from the primitive's frame (axis z) to parry's (axis y).
    fn correction(&self) -> Isometry3<f64> {
        match self {
            ParryShape::Cylinder(_) => {
                Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)
            }
            _ => Isometry3::identity(),
        }
    }

    /// The shape without its rounding margin.
    fn core(&self) -> &dyn Shape {
        match self {
            ParryShape::Cuboid(s) => s,
            ParryShape::Ball(s) => s,
            ParryShape::Capsule(s, _) => s,
            ParryShape::Cylinder(s) => s,
        }
    }

    /// The rounding radius around the core (a capsule's radius, else 0).
    fn margin(&self) -> f64 {
        match self {
            ParryShape::Capsule(_, r) => *r,
            _ => 0.0,
        }
    }

    fn aabb(&self, pose: &Isometry3<f64>) -> Aabb {
        match self {
            // A segment's box is its two end points' (parry's generic path
            // queries six support points).
            ParryShape::Capsule(seg, r) => {
                let (a, b) = (pose * seg.a, pose * seg.b);
                Aabb::new(a.inf(&b), a.sup(&b)).loosened(*r)
            }
            _ => self.core().compute_aabb(pose),
        }
    }

    fn contains_point(&self, pose: &Isometry3<f64>, point: &Point3<f64>) -> bool {
        match self {
            ParryShape::Capsule(seg, r) => seg.distance_to_point(pose, point, true) <= *r,
            _ => self.core().contains_point(pose, point),
        }
    }
}

/// Squared distance between the segment `a`-`b` and the box `[-h, h]`, both
/// in the box's frame, in closed form.
///
/// The squared distance from `a + t (b - a)` to the box is convex and, between
/// the parameters where the point crosses a face plane (at most six), a
/// quadratic in `t`; the minimum is the least of each piece's minimum. This
/// replaces GJK for the pair that dominates the arm's queries: a link capsule
/// against a box.
fn segment_box_sq_distance(a: &Point3<f64>, b: &Point3<f64>, h: &Vector3<f64>) -> f64 {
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
    let mut best = sq_at(0.0).min(sq_at(1.0));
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
            best = best.min(sq_at(t));
        }
    }
    best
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
    let to_box = pc.inv_mul(ps);
    Some(CapsuleInBox {
        a: to_box * seg.a,
        b: to_box * seg.b,
        radius: r,
        half: cuboid.half_extents,
    })
}

/// Distance between the cores of two placed shapes (0 when they overlap).
fn core_distance(pa: &Isometry3<f64>, a: &ParryShape, pb: &Isometry3<f64>, b: &ParryShape) -> f64 {
    match capsule_in_box_frame(pa, a, pb, b) {
        Some(c) => segment_box_sq_distance(&c.a, &c.b, &c.half).sqrt(),
        None => query::distance(pa, a.core(), pb, b.core()).unwrap_or(0.0),
    }
}

/// Whether two placed shapes touch or overlap (exact).
fn touching(pa: &Isometry3<f64>, a: &ParryShape, pb: &Isometry3<f64>, b: &ParryShape) -> bool {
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
    if margin > 0.0 {
        core_distance(pa, a, pb, b) <= margin
    } else {
        query::intersection_test(pa, a.core(), pb, b.core()).unwrap_or(true)
    }
}

/// Distance between two placed shapes, 0 when they touch or overlap.
fn separation(pa: &Isometry3<f64>, a: &ParryShape, pb: &Isometry3<f64>, b: &ParryShape) -> f64 {
    (core_distance(pa, a, pb, b) - a.margin() - b.margin()).max(0.0)
}

/// A primitive placed in the world, with its bounding box.
struct Placed {
    name: String,
    shape: ParryShape,
    pose: Isometry3<f64>,
    aabb: Aabb,
}

impl Placed {
    fn new(name: String, prim: &Primitive, pose: Isometry3<f64>) -> Result<Self, Error> {
        let shape = ParryShape::new(prim)?;
        let pose = pose * shape.correction();
        let aabb = shape.aabb(&pose);
        Ok(Self {
            name,
            shape,
            pose,
            aabb,
        })
    }
}

/// An obstacle or forbidden volume as given by the user.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub name: String,
    pub shape: Primitive,
    pub pose: Isometry3<f64>,
}

impl Body {
    /// A body centred at `center` with roll-pitch-yaw `rpy` (URDF convention).
    pub fn new(
        name: impl Into<String>,
        shape: Primitive,
        center: [f64; 3],
        rpy: [f64; 3],
    ) -> Result<Self, Error> {
        if !center.iter().chain(&rpy).all(|v| v.is_finite()) {
            return Err(invalid("obstacle center and rpy must be finite"));
        }
        Ok(Self {
            name: name.into(),
            shape,
            pose: Isometry3::from_parts(
                Translation3::from(center),
                UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
            ),
        })
    }
}

/// The world around the arm: blocking obstacles and forbidden volumes.
pub struct Scene {
    obstacles: Vec<Placed>,
    forbidden: Vec<Placed>,
}

impl Scene {
    pub fn new(obstacles: &[Body], forbidden: &[Body]) -> Result<Self, Error> {
        let place = |bodies: &[Body]| -> Result<Vec<Placed>, Error> {
            bodies
                .iter()
                .map(|b| Placed::new(b.name.clone(), &b.shape, b.pose))
                .collect()
        };
        Ok(Self {
            obstacles: place(obstacles)?,
            forbidden: place(forbidden)?,
        })
    }

    pub fn empty() -> Self {
        Self {
            obstacles: Vec::new(),
            forbidden: Vec::new(),
        }
    }

    pub fn n_obstacles(&self) -> usize {
        self.obstacles.len()
    }

    pub fn n_forbidden(&self) -> usize {
        self.forbidden.len()
    }

    /// Whether `point` lies inside (or on) a forbidden volume.
    pub fn in_forbidden(&self, point: &Point3<f64>) -> bool {
        self.forbidden
            .iter()
            .any(|f| f.aabb.contains_local_point(point) && f.shape.contains_point(&f.pose, point))
    }
}

/// One collision primitive of a moving link.
struct LinkShape {
    link: usize,
    link_name: String,
    shape: ParryShape,
    /// Placement in the link frame, parry correction included.
    local: Isometry3<f64>,
    last_dof: usize,
}

/// An arm's kinematic chain with its links' collision shapes.
pub struct Arm {
    pub chain: Chain,
    shapes: Vec<LinkShape>,
}

/// A link touching an obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Touch {
    pub link: String,
    pub obstacle: String,
}

impl Arm {
    /// Collision shapes of every link the joints move (links fixed to the base
    /// never move, so they are not tested).
    pub fn new(chain: Chain) -> Result<Self, Error> {
        let mut shapes = Vec::new();
        for (i, link) in chain.links.iter().enumerate() {
            let Some(last_dof) = link.last_dof else {
                continue;
            };
            for (prim, origin) in &link.collisions {
                let shape = ParryShape::new(prim)
                    .map_err(|e| Error::Urdf(format!("link {:?}: {e}", link.name)))?;
                let local = origin * shape.correction();
                shapes.push(LinkShape {
                    link: i,
                    link_name: link.name.clone(),
                    shape,
                    local,
                    last_dof,
                });
            }
        }
        Ok(Self { chain, shapes })
    }

    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Names of the links that carry collision shapes.
    pub fn collision_links(&self) -> Vec<String> {
        let mut names: Vec<String> = self.shapes.iter().map(|s| s.link_name.clone()).collect();
        names.dedup();
        names
    }

    /// Whether any link shape moved by a joint `>= first_moved` touches an
    /// obstacle, given the link poses.
    fn collides(&self, poses: &[Isometry3<f64>], scene: &Scene, first_moved: usize) -> bool {
        self.shapes
            .iter()
            .filter(|s| s.last_dof >= first_moved)
            .any(|ls| self.shape_collides(ls, &(poses[ls.link] * ls.local), scene))
    }

    /// Whether one link shape at world pose `pose` touches an obstacle.
    fn shape_collides(&self, ls: &LinkShape, pose: &Isometry3<f64>, scene: &Scene) -> bool {
        let aabb = ls.shape.aabb(pose);
        scene
            .obstacles
            .iter()
            .any(|ob| aabb.intersects(&ob.aabb) && touching(pose, &ls.shape, &ob.pose, &ob.shape))
    }

    /// A reusable collision checker of this arm in `scene`, with its own pose buffer.
    pub fn checker<'a>(&'a self, scene: &'a Scene) -> ArmInScene<'a> {
        ArmInScene {
            arm: self,
            scene,
            poses: vec![Isometry3::identity(); self.chain.links.len()],
            memo: SubsetMemo::new(self),
        }
    }

    /// Whether the arm at `q` touches an obstacle.
    pub fn in_collision(&self, q: &[f64], scene: &Scene) -> Result<bool, Error> {
        let poses = self.chain.link_poses(q)?;
        Ok(self.collides(&poses, scene, 0))
    }

    /// The smallest distance between a link and an obstacle (0 when touching
    /// or penetrating; infinity without obstacles or link shapes).
    pub fn distance(&self, q: &[f64], scene: &Scene) -> Result<f64, Error> {
        let poses = self.chain.link_poses(q)?;
        let mut best = f64::INFINITY;
        for ls in &self.shapes {
            let pose = poses[ls.link] * ls.local;
            for ob in &scene.obstacles {
                best = best.min(separation(&pose, &ls.shape, &ob.pose, &ob.shape));
            }
        }
        Ok(best)
    }

    /// Every (link, obstacle) pair in contact at `q`.
    pub fn touches(&self, q: &[f64], scene: &Scene) -> Result<Vec<Touch>, Error> {
        let poses = self.chain.link_poses(q)?;
        let mut out = Vec::new();
        for ls in &self.shapes {
            let pose = poses[ls.link] * ls.local;
            let aabb = ls.shape.aabb(&pose);
            for ob in &scene.obstacles {
                if aabb.intersects(&ob.aabb) && touching(&pose, &ls.shape, &ob.pose, &ob.shape) {
                    let t = Touch {
                        link: ls.link_name.clone(),
                        obstacle: ob.name.clone(),
                    };
                    if !out.contains(&t) {
                        out.push(t);
                    }
                }
            }
        }
        Ok(out)
    }

    /// Whether the hand point at `q` is inside a forbidden volume.
    pub fn hand_in_forbidden(&self, q: &[f64], scene: &Scene) -> Result<bool, Error> {
        let hand = self.chain.fk(q)?.translation.vector;
        Ok(scene.in_forbidden(&Point3::from(hand)))
    }
}

/// The arm in a scene as the rollout's [`Obstruction`]: forward kinematics
/// into a fixed buffer, then the link tests.
pub struct ArmInScene<'a> {
    arm: &'a Arm,
    scene: &'a Scene,
    poses: Vec<Isometry3<f64>>,
    memo: SubsetMemo,
}

/// What the subsets of one blocked step share. Each joint takes one of two
/// values (current or candidate), so a link's pose depends only on the
/// choices of the joints up to its own, and so does each of its shapes'
/// verdicts: both are computed once per choice pattern instead of once per
/// subset. The poses are the same products as [`Chain::link_poses_into`]'s,
/// so verdicts are bit-identical to the direct test.
struct SubsetMemo {
    /// Per joint of the configuration: its motion at the current value and at
    /// the candidate's (two sin_cos per joint and blocked step).
    motions: Vec<[Isometry3<f64>; 2]>,
    /// Per link: its pose for each pattern of the joints up to its last one.
    poses: Vec<Vec<Option<Isometry3<f64>>>>,
    /// Per link shape: 0 unknown, 1 free, 2 blocked, for each pattern.
    verdicts: Vec<Vec<u8>>,
}

impl SubsetMemo {
    fn new(arm: &Arm) -> Self {
        let patterns = |last: Option<usize>| last.map_or(1, |d| 1usize << (d + 1));
        Self {
            motions: vec![[Isometry3::identity(); 2]; arm.dof()],
            poses: arm
                .chain
                .links
                .iter()
                .map(|l| vec![None; patterns(l.last_dof)])
                .collect(),
            verdicts: arm
                .shapes
                .iter()
                .map(|s| vec![0; patterns(Some(s.last_dof))])
                .collect(),
        }
    }

    fn pattern(mask: u32, last: Option<usize>) -> usize {
        last.map_or(0, |d| (mask as usize) & ((1usize << (d + 1)) - 1))
    }

    /// The pose of link `k` for the joint choices `mask`.
    fn pose(&mut self, chain: &Chain, k: usize, mask: u32) -> Isometry3<f64> {
        let key = Self::pattern(mask, chain.links[k].last_dof);
        if let Some(p) = self.poses[k][key] {
            return p;
        }
        let p = if k == 0 {
            Isometry3::identity()
        } else {
            let parent = self.pose(chain, k - 1, mask);
            let joint = &chain.joints[k - 1];
            let motion = joint
                .dof
                .map(|d| &self.motions[d][usize::from(mask & (1 << d) != 0)]);
            chain.place(&parent, joint, motion)
        };
        self.poses[k][key] = Some(p);
        p
    }
}

impl ArmInScene<'_> {
    /// The hand point at `q` (the buffer is reused).
    pub fn hand(&mut self, q: &[f64]) -> Vector3<f64> {
        self.arm.chain.link_poses_into(q, &mut self.poses);
        self.arm
            .chain
            .hand_pose_from(&self.poses)
            .translation
            .vector
    }

    pub fn scene(&self) -> &Scene {
        self.scene
    }
}

impl Obstruction for ArmInScene<'_> {
    fn blocks(&mut self, q: &[f64], first_moved: usize) -> bool {
        if self.scene.obstacles.is_empty() {
            return false;
        }
        self.arm.chain.link_poses_into(q, &mut self.poses);
        self.arm.collides(&self.poses, self.scene, first_moved)
    }

    fn begin_subsets(&mut self, xs: &[f64], cand: &[f64]) {
        let m = &mut self.memo;
        for joint in &self.arm.chain.joints {
            if let Some(d) = joint.dof {
                m.motions[d] = [joint.motion(xs[d]), joint.motion(cand[d])];
            }
        }
        m.poses
            .iter_mut()
            .for_each(|v| v.iter_mut().for_each(|p| *p = None));
        m.verdicts
            .iter_mut()
            .for_each(|v| v.iter_mut().for_each(|x| *x = 0));
    }

    fn blocks_subset(&mut self, _trial: &[f64], mask: u32, first_moved: usize) -> bool {
        if self.scene.obstacles.is_empty() {
            return false;
        }
        let chain = &self.arm.chain;
        for (i, ls) in self.arm.shapes.iter().enumerate() {
            if ls.last_dof < first_moved {
                continue;
            }
            let key = SubsetMemo::pattern(mask, Some(ls.last_dof));
            if self.memo.verdicts[i][key] == 0 {
                let pose = self.memo.pose(chain, ls.link, mask) * ls.local;
                let blocked = self.arm.shape_collides(ls, &pose, self.scene);
                self.memo.verdicts[i][key] = if blocked { 2 } else { 1 };
            }
            if self.memo.verdicts[i][key] == 2 {
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ds::{Contact, DsParams, DynamicalSystem, JointLimits, Mode};
    use crate::kinematics::{ChainSpec, HOAP3_URDF};

    fn arm() -> Arm {
        Arm::new(Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap()).unwrap()
    }

    fn cube(center: [f64; 3], half: f64) -> Body {
        Body::new(
            "cube",
            Primitive::Box {
                half_extents: Vector3::repeat(half),
            },
            center,
            [0.0; 3],
        )
        .unwrap()
    }

    #[test]
    fn forearm_capsule_against_boxes_at_known_distances() {
        let arm = arm();
        // At q = 0 the forearm axis runs along x from 0.111 to 0.282 at y = -0.111, z = 0, radius 0.022.
        let q = [0.0; 4];
        let above =
            |gap: f64| Scene::new(&[cube([0.2, -0.111, 0.022 + gap + 0.01], 0.01)], &[]).unwrap();
        assert!((arm.distance(&q, &above(0.03)).unwrap() - 0.03).abs() < 1e-9);
        assert!(!arm.in_collision(&q, &above(0.001)).unwrap());
        assert!(arm.in_collision(&q, &above(-0.001)).unwrap());
        let inside = Scene::new(&[cube([0.2, -0.111, 0.0], 0.005)], &[]).unwrap();
        assert!(arm.in_collision(&q, &inside).unwrap());
        assert_eq!(
            arm.touches(&q, &inside).unwrap(),
            vec![Touch {
                link: "forearm".into(),
                obstacle: "cube".into()
            }]
        );
        // The torso (a base-link shape) is never tested: it does not move.
        assert_eq!(
            arm.collision_links(),
            vec!["upper_arm".to_string(), "forearm".to_string()]
        );
    }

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

    #[test]
    fn forbidden_volumes_test_the_hand_point_only() {
        let arm = arm();
        let vol = cube([0.282, -0.111, 0.0], 0.01);
        let scene = Scene::new(&[], &[vol]).unwrap();
        assert!(arm.hand_in_forbidden(&[0.0; 4], &scene).unwrap());
        assert!(!arm.in_collision(&[0.0; 4], &scene).unwrap());
        assert!(!arm
            .hand_in_forbidden(&[0.3, 0.0, 0.0, 0.0], &scene)
            .unwrap());
    }

    #[test]
    fn rollout_into_a_wall_stops_or_slides_and_never_enters() {
        let arm = arm();
        // Swing the straight arm down (shoulder pitch 0 -> 1.4) and out (roll -> -1.0)
        // through a plate below it; only by rolling out first can it pass the plate.
        let wall = Body::new(
            "wall",
            Primitive::Box {
                half_extents: Vector3::new(0.05, 0.15, 0.005),
            },
            [0.25, -0.111, -0.12],
            [0.0; 3],
        )
        .unwrap();
        let scene = Scene::new(&[wall], &[]).unwrap();
        let limits = JointLimits::new(arm.chain.lower.clone(), arm.chain.upper.clone()).unwrap();
        let start = [0.0, -0.05, 0.0, -0.05];
        let goal = [1.4, -1.0, 0.0, -0.05];
        for contact in [Contact::Freeze, Contact::Slide] {
            let ds = DynamicalSystem::new(DsParams::default(), limits.clone(), contact).unwrap();
            let zero = vec![0.0; ds.n_samples() * 4];
            let mut check = arm.checker(&scene);
            let traj = ds
                .rollout(&start, &goal, &zero, Mode::Ds, &mut check)
                .unwrap();
            assert!(
                traj.blocked.iter().any(|&b| b),
                "{contact:?} should touch the wall"
            );
            for n in 0..traj.len() {
                assert!(
                    !arm.in_collision(traj.position(n), &scene).unwrap(),
                    "{contact:?} inside at {n}"
                );
            }
            let pitch_end = traj.last()[0];
            match contact {
                Contact::Freeze => {
                    assert!(pitch_end < 0.7, "freeze stops at the plate: {pitch_end}")
                }
                Contact::Slide => assert!(
                    (pitch_end - 1.4).abs() < 0.05,
                    "slide gets past the plate: {pitch_end}"
                ),
            }
        }
    }
}
