//! An arm's links with their collision shapes, and the arm in a scene as the
//! rollout's obstruction.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};

use super::scene::{Placed, Scene};
use super::shapes::{
    capsule_core, overlap, separation, touching, touching_witnessed, ParryShape, Witness,
};
use super::subset_memo::{SubsetMemo, Verdict};
use crate::ds::{set_bits, Obstruction};
use crate::error::{invalid, Error};
use crate::kinematics::{about_axis, axis_of, Chain, JointKind};

/// One collision primitive of a moving link.
pub(crate) struct LinkShape {
    pub(crate) link: usize,
    link_name: String,
    shape: ParryShape,
    /// Placement in the link frame, parry correction included.
    pub(crate) local: Isometry3<f64>,
    /// The highest configuration index that moves the shape.
    pub(crate) last_q_index: usize,
    /// The coordinate axis `local`'s rotation turns about, if one.
    local_axis: Option<usize>,
    /// Per joint index up to `last_q_index`, a bound, whatever the
    /// configuration, on how far a point of the shape's core moves per unit
    /// of that joint's motion (see [`core_reach`]); empty for shapes other
    /// than capsules, whose overlap is not measured.
    reach: Vec<f64>,
}

impl LinkShape {
    /// The shape's world pose, `link * local`, for its link's pose `link`
    /// (nalgebra's numbers, fewer products when `local` turns about an axis:
    /// see [`about_axis`]).
    #[inline(always)]
    pub(crate) fn placed(&self, link: &Isometry3<f64>) -> Isometry3<f64> {
        match self.local_axis {
            Some(k) => Isometry3::from_parts(
                Translation3::from(
                    link.translation.vector + link.rotation * self.local.translation.vector,
                ),
                about_axis(&link.rotation, &self.local.rotation, k),
            ),
            None => link * self.local,
        }
    }

    #[cfg(test)]
    pub(crate) fn placed_about_axis(&self) -> bool {
        self.local_axis.is_some()
    }
}

/// An arm's kinematic chain with its links' collision shapes.
pub struct Arm {
    pub chain: Chain,
    pub(crate) shapes: Vec<LinkShape>,
    /// With self-collision: the pairs of shapes (indices into `shapes`) that
    /// can meet: on links neither adjacent nor moved by the same joints.
    self_pairs: Vec<(usize, usize)>,
    /// Shapes of the links fixed to the base: they never move, so a scene
    /// they do not touch at the start they never touch; only reported.
    base_shapes: Vec<LinkShape>,
}

/// A link's collision shape, for drawing it.
pub struct ShapeOutline {
    pub link: usize,
    pub kind: &'static str,
    pub sizes: Vec<f64>,
    pub local: Isometry3<f64>,
    pub points: Vec<Point3<f64>>,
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
        let (mut shapes, mut base_shapes) = (Vec::new(), Vec::new());
        for (i, link) in chain.links.iter().enumerate() {
            for c in &link.collisions {
                let shape = ParryShape::new(&c.primitive)
                    .map_err(|e| Error::Urdf(format!("link {:?}: {e}", c.link)))?;
                let local = c.placement * shape.correction();
                let reach = match (capsule_core(&shape), link.last_q_index) {
                    (Some(core), Some(_)) => core_reach(&chain, i, &local, &core),
                    _ => Vec::new(),
                };
                let ls = LinkShape {
                    link: i,
                    link_name: c.link.clone(),
                    shape,
                    local,
                    last_q_index: link.last_q_index.unwrap_or(0),
                    local_axis: axis_of(&local.rotation),
                    reach,
                };
                match link.last_q_index {
                    Some(_) => shapes.push(ls),
                    None => base_shapes.push(ls),
                }
            }
        }
        Ok(Self {
            chain,
            shapes,
            self_pairs: Vec::new(),
            base_shapes,
        })
    }

    /// Names of the links fixed to the base that carry collision shapes.
    pub fn base_links(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for s in &self.base_shapes {
            if !names.contains(&s.link_name) {
                names.push(s.link_name.clone());
            }
        }
        names
    }

    /// Every (base link, obstacle) pair in contact: links fixed to the base
    /// stand where they stand whatever the joints do.
    pub fn base_touches(&self, scene: &Scene) -> Vec<Touch> {
        let q: Vec<f64> = (0..self.dof())
            .map(|d| 0.0_f64.clamp(self.chain.lower[d], self.chain.upper[d]))
            .collect();
        let mut poses = vec![Isometry3::identity(); self.chain.links.len()];
        self.chain.link_poses_into(&q, &mut poses);
        let mut out = Vec::new();
        for ls in &self.base_shapes {
            let pose = ls.placed(&poses[ls.link]);
            for ob in &scene.obstacles {
                if touching(&pose, &ls.shape, &ob.pose, &ob.shape) {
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
        out
    }

    /// The arm with its links also tested against each other, except pairs
    /// on adjacent links (they meet at their joint by construction) and on
    /// links that the same joints move (they never move relative to each
    /// other). Links fixed to the base are not part of it: put the base in
    /// the scene as an obstacle.
    pub fn with_self_collision(mut self) -> Self {
        let s = &self.shapes;
        self.self_pairs = (0..s.len())
            .flat_map(|a| (a + 1..s.len()).map(move |b| (a, b)))
            .filter(|&(a, b)| {
                s[a].link.abs_diff(s[b].link) > 1 && s[a].last_q_index != s[b].last_q_index
            })
            .collect();
        self
    }

    /// Whether self-collision is tested.
    pub fn self_collision(&self) -> bool {
        !self.self_pairs.is_empty()
    }

    /// Which self pairs touch, given the link poses; `first_moved` skips the
    /// pairs that no moved joint separates (none of their joints moved).
    fn self_touches(
        &self,
        poses: &[Isometry3<f64>],
        first_moved: usize,
        excluded: &[bool],
    ) -> bool {
        (0..self.self_pairs.len()).any(|k| {
            let (a, b) = self.self_pairs[k];
            let moved = self.shapes[a].last_q_index.max(self.shapes[b].last_q_index) >= first_moved;
            moved && !excluded.get(k).copied().unwrap_or(false) && self.pair_touches(poses, k)
        })
    }

    /// Whether self pair `k` touches, given the link poses.
    fn pair_touches(&self, poses: &[Isometry3<f64>], k: usize) -> bool {
        let (a, b) = self.self_pairs[k];
        let (sa, sb) = (&self.shapes[a], &self.shapes[b]);
        let (pa, pb) = (sa.placed(&poses[sa.link]), sb.placed(&poses[sb.link]));
        sa.shape.aabb(&pa).intersects(&sb.shape.aabb(&pb))
            && touching(&pa, &sa.shape, &pb, &sb.shape)
    }

    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Every collision shape as a drawing needs it: its link's index in the
    /// chain, its kind, sizes and hull vertices (see
    /// [`ParryShape::outline`]), and its placement in the link frame, with
    /// the primitive's axis along z.
    pub fn outlines(&self) -> Vec<ShapeOutline> {
        self.shapes
            .iter()
            .map(|ls| {
                let (kind, sizes, points) = ls.shape.outline();
                ShapeOutline {
                    link: ls.link,
                    kind,
                    sizes,
                    local: ls.local * ls.shape.correction().inverse(),
                    points,
                }
            })
            .collect()
    }

    /// Names of the links that carry collision shapes.
    pub fn collision_links(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for s in &self.shapes {
            if !names.contains(&s.link_name) {
                names.push(s.link_name.clone());
            }
        }
        names
    }

    /// Whether any link shape moved by a joint `>= first_moved` touches an
    /// obstacle, given the link poses.
    fn collides(&self, poses: &[Isometry3<f64>], scene: &Scene, first_moved: usize) -> bool {
        self.shapes
            .iter()
            .filter(|s| s.last_q_index >= first_moved)
            .any(|ls| self.shape_collides(ls, &(ls.placed(&poses[ls.link])), scene))
    }

    /// Whether one link shape at world pose `pose` touches an obstacle.
    pub(crate) fn shape_collides(
        &self,
        ls: &LinkShape,
        pose: &Isometry3<f64>,
        scene: &Scene,
    ) -> bool {
        let mut aabb = None;
        scene.obstacles.iter().any(|ob| {
            may_touch(ls, pose, ob, &mut aabb) && touching(pose, &ls.shape, &ob.pose, &ob.shape)
        })
    }

    /// [`Self::shape_collides`], where a hull keeps a [`Witness`] of its last
    /// contact with each obstacle in `witnesses`.
    fn shape_collides_witnessed(
        &self,
        ls: &LinkShape,
        pose: &Isometry3<f64>,
        scene: &Scene,
        witnesses: &mut [Option<Witness>],
    ) -> bool {
        if !matches!(ls.shape, ParryShape::Hull(_)) {
            return self.shape_collides(ls, pose, scene);
        }
        hull_collides(ls, pose, scene, witnesses)
    }

    /// A reusable collision checker of this arm in `scene`, with its own pose buffer.
    pub fn checker<'a>(&'a self, scene: &'a Scene) -> ArmInScene<'a> {
        ArmInScene {
            arm: self,
            scene,
            poses: vec![Isometry3::identity(); self.chain.links.len()],
            memo: None,
            excluded: vec![false; self.self_pairs.len()],
            blocker: usize::MAX,
            full_q: Vec::with_capacity(self.dof()),
            full_motions: vec![Isometry3::identity(); self.dof()],
            full: vec![Verdict::Unknown; self.shapes.len()],
            witnesses: vec![None; self.shapes.len() * scene.obstacles.len()],
            overlap: vec![0.0; self.shapes.len()],
            step: vec![0.0; self.dof()],
            #[cfg(test)]
            by_overlap: 0,
        }
    }

    /// Whether the arm at `q` touches an obstacle (or, with self-collision,
    /// itself).
    pub fn in_collision(&self, q: &[f64], scene: &Scene) -> Result<bool, Error> {
        let poses = self.chain.link_poses(q)?;
        Ok(self.collides(&poses, scene, 0) || self.self_touches(&poses, 0, &[]))
    }

    /// The smallest distance between a link and an obstacle (0 when touching
    /// or penetrating; infinity without obstacles or link shapes).
    pub fn distance(&self, q: &[f64], scene: &Scene) -> Result<f64, Error> {
        Ok(self.distance_at(&self.chain.link_poses(q)?, scene))
    }

    /// The smallest link-obstacle distance given the link poses.
    fn distance_at(&self, poses: &[Isometry3<f64>], scene: &Scene) -> f64 {
        let mut best = f64::INFINITY;
        for ls in &self.shapes {
            let pose = ls.placed(&poses[ls.link]);
            for ob in &scene.obstacles {
                best = best.min(separation(&pose, &ls.shape, &ob.pose, &ob.shape));
            }
        }
        best
    }

    /// The distance of every tested link (in [`Self::collision_links`]'
    /// order) to every obstacle at `q`, row-major links x obstacles: each
    /// link's nearest shape, 0 in contact.
    pub fn link_distances(&self, q: &[f64], scene: &Scene) -> Result<Vec<f64>, Error> {
        let poses = self.chain.link_poses(q)?;
        let names = self.collision_links();
        let n_ob = scene.obstacles.len();
        let mut out = vec![f64::INFINITY; names.len() * n_ob];
        for ls in &self.shapes {
            let row = names.iter().position(|n| *n == ls.link_name).unwrap_or(0);
            let pose = ls.placed(&poses[ls.link]);
            for (o, ob) in scene.obstacles.iter().enumerate() {
                let d = separation(&pose, &ls.shape, &ob.pose, &ob.shape);
                let cell = &mut out[row * n_ob + o];
                *cell = cell.min(d);
            }
        }
        Ok(out)
    }

    /// Every (link, obstacle) pair in contact at `q`.
    pub fn touches(&self, q: &[f64], scene: &Scene) -> Result<Vec<Touch>, Error> {
        let poses = self.chain.link_poses(q)?;
        let mut out = Vec::new();
        for ls in &self.shapes {
            let pose = ls.placed(&poses[ls.link]);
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
    /// Built on the first blocked `slide` step: `freeze` never needs it, and
    /// its size grows as 2^joints.
    memo: Option<SubsetMemo>,
    /// Self pairs that already touch at the rollout's start, left untested.
    excluded: Vec<bool>,
    /// The link shape that blocked the last subset `slide` tried.
    blocker: usize,
    /// The configuration of the last [`Obstruction::blocks`], its joints'
    /// motions and each shape's verdict there (unknown where the test did
    /// not get to it).
    full_q: Vec<f64>,
    full_motions: Vec<Isometry3<f64>>,
    full: Vec<Verdict>,
    /// Per link shape and obstacle, the witness of their last contact.
    witnesses: Vec<Option<Witness>>,
    /// In a blocked step: per link shape, how far it overlaps an obstacle
    /// at the candidate (0 where it is free or not measured), and per joint
    /// the size of its step.
    overlap: Vec<f64>,
    step: Vec<f64>,
    /// How many subset verdicts the overlap decided (for the tests).
    #[cfg(test)]
    pub(crate) by_overlap: usize,
}

impl ArmInScene<'_> {
    /// The hand point at `q` (the buffer is reused).
    pub fn hand(&mut self, q: &[f64]) -> Vector3<f64> {
        self.full_q.clear(); // the buffer no longer holds the last test's poses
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

    /// The arm's clearance at `q`: its smallest distance to an obstacle
    /// (0 in contact, infinity without obstacles); the buffer is reused.
    pub fn clearance(&mut self, q: &[f64]) -> f64 {
        self.full_q.clear();
        self.arm.chain.link_poses_into(q, &mut self.poses);
        self.arm.distance_at(&self.poses, self.scene)
    }
}

impl Obstruction for ArmInScene<'_> {
    fn blocks(&mut self, q: &[f64], first_moved: usize) -> bool {
        let obstacles = !self.scene.obstacles.is_empty();
        if !obstacles && !self.arm.self_collision() {
            return false;
        }
        self.arm
            .chain
            .link_poses_and_motions_into(q, &mut self.poses, &mut self.full_motions);
        // each shape's verdict kept: a slide that follows starts from them
        self.full_q.clear();
        self.full_q.extend_from_slice(q);
        self.full.iter_mut().for_each(|v| *v = Verdict::Unknown);
        let (arm, scene) = (self.arm, self.scene);
        let n = scene.obstacles.len();
        let blocked_by_obstacle = obstacles
            && arm.shapes.iter().enumerate().any(|(i, ls)| {
                if ls.last_q_index < first_moved {
                    return false;
                }
                let witnesses = &mut self.witnesses[i * n..(i + 1) * n];
                let pose = ls.placed(&self.poses[ls.link]);
                let blocked = arm.shape_collides_witnessed(ls, &pose, scene, witnesses);
                self.full[i] = if blocked {
                    Verdict::Blocked
                } else {
                    Verdict::Free
                };
                blocked
            });
        blocked_by_obstacle
            || self
                .arm
                .self_touches(&self.poses, first_moved, &self.excluded)
    }

    fn check_start(&mut self, q: &[f64]) -> Result<(), Error> {
        if self.arm.self_collision() {
            // Pairs that touch at the start (a gripper's fingers, say) are
            // left untested for this rollout.
            self.arm.chain.link_poses_into(q, &mut self.poses);
            for k in 0..self.excluded.len() {
                self.excluded[k] = self.arm.pair_touches(&self.poses, k);
            }
        }
        if !self.blocks(q, 0) {
            return Ok(());
        }
        let pairs: Vec<String> = self
            .arm
            .touches(q, self.scene)?
            .into_iter()
            .map(|t| format!("{:?} touches {:?}", t.link, t.obstacle))
            .collect();
        Err(invalid(format!(
            "the start configuration is in collision: {}",
            pairs.join(", ")
        )))
    }

    fn begin_subsets(&mut self, xs: &[f64], cand: &[f64]) {
        let arm = self.arm;
        let memo = self.memo.get_or_insert_with(|| {
            SubsetMemo::new(&arm.chain, arm.shapes.iter().map(|s| s.last_q_index))
        });
        let known = self.full_q == cand;
        memo.begin(
            &arm.chain,
            xs,
            cand,
            known.then_some(&self.full_motions[..]),
        );
        if known {
            // the step's candidate is the subset of every joint: its poses and verdicts are known
            let last_q = arm.shapes.iter().map(|s| s.last_q_index);
            memo.seed_full(&arm.chain, &self.poses, &self.full, last_q);
        }
        for (s, (c, x)) in self.step.iter_mut().zip(cand.iter().zip(xs)) {
            *s = (c - x).abs();
        }
        // how deep each blocked capsule presses into an obstacle at the candidate
        for (i, ls) in arm.shapes.iter().enumerate() {
            self.overlap[i] = 0.0;
            if !known || self.full[i] != Verdict::Blocked || ls.reach.is_empty() {
                continue;
            }
            let pose = ls.placed(&self.poses[ls.link]);
            let aabb = ls.shape.aabb(&pose);
            for ob in self
                .scene
                .obstacles
                .iter()
                .filter(|ob| aabb.intersects(&ob.aabb))
            {
                let depth = overlap(&pose, &ls.shape, &ob.pose, &ob.shape);
                self.overlap[i] = self.overlap[i].max(depth);
            }
        }
    }

    fn blocks_subset(&mut self, trial: &[f64], mask: u32, first_moved: usize) -> bool {
        if self.arm.self_collision() {
            return self.blocks(trial, first_moved); // the memo shares obstacle verdicts only
        }
        if self.scene.obstacles.is_empty() {
            return false;
        }
        let (arm, scene) = (self.arm, self.scene);
        let Some(memo) = self.memo.as_mut() else {
            return self.blocks(trial, first_moved);
        };
        let chain = &arm.chain;
        let n = scene.obstacles.len();
        let all_witnesses = &mut self.witnesses;
        let (overlap, step) = (&self.overlap, &self.step);
        #[cfg(test)]
        let by_overlap = &mut self.by_overlap;
        let mut verdict = |i: usize| {
            let ls = &arm.shapes[i];
            if ls.last_q_index < first_moved {
                return Verdict::Free; // unmoved since the last free configuration
            }
            let key = SubsetMemo::pattern(mask, Some(ls.last_q_index));
            let known = memo.verdict(i, key);
            if known != Verdict::Unknown {
                return known;
            }
            if overlap[i] > 0.0 {
                // The joints this subset leaves behind move the shape from
                // the candidate by at most this: less than its overlap
                // there, it still overlaps.
                let behind = !mask & ((2u32 << ls.last_q_index) - 1);
                let moved: f64 = set_bits(behind).map(|d| ls.reach[d] * step[d]).sum();
                if moved + CONTACT_MARGIN < overlap[i] {
                    #[cfg(test)]
                    {
                        *by_overlap += 1;
                    }
                    memo.set_verdict(i, key, Verdict::Blocked);
                    return Verdict::Blocked;
                }
            }
            let pose = ls.placed(&memo.pose(chain, ls.link, mask));
            let witnesses = &mut all_witnesses[i * n..(i + 1) * n];
            let v = if arm.shape_collides_witnessed(ls, &pose, scene, witnesses) {
                Verdict::Blocked
            } else {
                Verdict::Free
            };
            memo.set_verdict(i, key, v);
            v
        };
        // A subset is blocked when any shape is, whichever is asked first:
        // the shape that blocked the last subset usually blocks this one too,
        // and asking it first spares the others' verdicts.
        if self.blocker < arm.shapes.len() && verdict(self.blocker) == Verdict::Blocked {
            return true;
        }
        for i in 0..arm.shapes.len() {
            if i != self.blocker && verdict(i) == Verdict::Blocked {
                self.blocker = i;
                return true;
            }
        }
        false
    }
}

/// How much deeper than the joints left behind can move it a shape must
/// overlap an obstacle at the candidate for a subset's verdict to be taken
/// as blocked without its test (metres): far above the rounding of either.
const CONTACT_MARGIN: f64 = 1e-9;

/// Per joint index, a bound on how far a core point of a shape on link `k`
/// (at `local`, with core points `core`) moves per unit of the joint's
/// motion, whatever the configuration. A rotation by `a` moves a point by at
/// most `a` times its distance from the axis, which is at most the chain's
/// length from the joint to the point: the joint origins' translations
/// between them, the travel of a prismatic joint among them, and the point's
/// distance from its link's origin. A translation by `d` moves every point
/// by `d`. Joints past the shape's link do not move it (0).
fn core_reach(chain: &Chain, k: usize, local: &Isometry3<f64>, core: &[Point3<f64>]) -> Vec<f64> {
    let from_link = core
        .iter()
        .map(|c| (local * c).coords.norm())
        .fold(0.0, f64::max);
    let mut reach = vec![0.0; chain.dof()];
    // the chain's length from link j + 1's origin (joint j's frame) out to the point
    let mut length = from_link;
    for j in (0..k).rev() {
        let joint = &chain.joints[j];
        if let Some(d) = joint.q_index {
            reach[d] = match joint.kind {
                JointKind::Prismatic => 1.0,
                _ => length,
            };
            if joint.kind == JointKind::Prismatic {
                length += chain.lower[d].abs().max(chain.upper[d].abs());
            }
        }
        length += joint.origin.translation.vector.norm();
    }
    reach
}

/// [`Arm::shape_collides`] for a hull shape with its witnesses (kept out of
/// line: the capsules' loop stays as small as it was).
#[inline(never)]
fn hull_collides(
    ls: &LinkShape,
    pose: &Isometry3<f64>,
    scene: &Scene,
    witnesses: &mut [Option<Witness>],
) -> bool {
    let mut aabb = None;
    scene.obstacles.iter().zip(witnesses).any(|(ob, w)| {
        may_touch(ls, pose, ob, &mut aabb)
            && touching_witnessed(pose, &ls.shape, &ob.pose, &ob.shape, w)
    })
}

/// The cheap bounds before a pair's exact test: false when the shape's
/// sphere or box misses the obstacle's box. The shape's own box is computed
/// once (into `aabb`), and only when some obstacle is not already ruled out
/// by the sphere.
#[inline(always)]
fn may_touch(ls: &LinkShape, pose: &Isometry3<f64>, ob: &Placed, aabb: &mut Option<Aabb>) -> bool {
    !ls.shape.surely_apart(pose, &ob.aabb)
        && aabb
            .get_or_insert_with(|| ls.shape.aabb(pose))
            .intersects(&ob.aabb)
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::kinematics::ChainSpec;

    /// Joints about tilted and coordinate axes, a slide, a fixed joint and
    /// capsules placed at angles in their links.
    const MIXED: &str = r#"<robot name="mixed">
      <link name="base"/>
      <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
        <origin xyz="0 0 0.1" rpy="0.3 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="l1"><collision><origin xyz="0.02 0.01 0.05" rpy="0 0.4 0.2"/>
        <geometry><capsule radius="0.02" length="0.1"/></geometry></collision></link>
      <joint name="b" type="prismatic"><parent link="l1"/><child link="l2"/>
        <origin xyz="0.05 0 0.1"/><axis xyz="0.6 0 0.8"/>
        <limit lower="-0.2" upper="0.3" effort="1" velocity="1"/></joint>
      <link name="l2"/>
      <joint name="c" type="revolute"><parent link="l2"/><child link="l3"/>
        <origin xyz="0 0.07 0" rpy="0 1.2 -0.4"/><axis xyz="0.48 0.6 0.64"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="l3"><collision><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/>
        <geometry><capsule radius="0.01" length="0.2"/></geometry></collision></link>
      <joint name="f" type="fixed"><parent link="l3"/><child link="l4"/>
        <origin xyz="0.2 0.03 0" rpy="0.5 0 0"/></joint>
      <link name="l4"/>
      <joint name="d" type="continuous"><parent link="l4"/><child link="l5"/>
        <origin xyz="0 0 0.04"/><axis xyz="1 0 0"/></joint>
      <link name="l5"><collision><origin xyz="0 0.05 0.02" rpy="1 0 0"/>
        <geometry><capsule radius="0.01" length="0.08"/></geometry></collision></link>
    </robot>"#;

    #[test]
    fn a_core_moves_no_farther_than_its_reach_times_the_joints_steps() {
        let arm = Arm::new(Chain::from_urdf_str(MIXED, &ChainSpec::default()).unwrap()).unwrap();
        assert_eq!((arm.dof(), arm.shapes.len()), (4, 3));
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut poses = vec![Isometry3::identity(); arm.chain.links.len()];
        let core_points = |q: &[f64], poses: &mut Vec<Isometry3<f64>>| -> Vec<Point3<f64>> {
            arm.chain.link_poses_into(q, poses);
            arm.shapes
                .iter()
                .flat_map(|ls| {
                    let pose = ls.placed(&poses[ls.link]);
                    capsule_core(&ls.shape).unwrap().map(|c| pose * c)
                })
                .collect()
        };
        let (mut tight, mut pairs) = (0.0f64, 0);
        for n in 0..20_000 {
            let q: Vec<f64> = (0..4)
                .map(|d| {
                    rng.random_range(arm.chain.lower[d].max(-3.0)..arm.chain.upper[d].min(3.0))
                })
                .collect();
            let size = [0.5, 0.01][n % 2];
            let mut moved = q.clone();
            let changed = rng.random_range(1u32..16);
            for d in set_bits(changed) {
                moved[d] = (q[d] + rng.random_range(-size..size))
                    .clamp(arm.chain.lower[d], arm.chain.upper[d]);
            }
            let (before, after) = (core_points(&q, &mut poses), core_points(&moved, &mut poses));
            for (k, ls) in arm.shapes.iter().enumerate() {
                let bound: f64 = set_bits(changed)
                    .map(|d| ls.reach[d] * (moved[d] - q[d]).abs())
                    .sum();
                for e in 0..2 {
                    let shift = (after[2 * k + e] - before[2 * k + e]).norm();
                    assert!(
                        shift <= bound + 1e-12,
                        "shape {k}, {q:?} -> {moved:?}: {shift} > {bound}"
                    );
                    if bound > 0.0 {
                        tight = tight.max(shift / bound);
                        pairs += 1;
                    }
                }
            }
        }
        // the bound is not loose everywhere: some motions come near it
        assert!(
            pairs > 10_000 && tight > 0.8,
            "{pairs} pairs, at most {tight} of the bound"
        );
        // joints past a shape's link do not move it
        assert_eq!(arm.shapes[0].reach[1..], [0.0; 3]);
    }
}
