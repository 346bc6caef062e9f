//! The arm in a scene as the rollout's obstruction: forward kinematics into
//! a fixed buffer, the link tests, and what a blocked step's subsets share
//! (the subset memo, the last blocker, the candidate's verdicts and overlap,
//! the hulls' witnesses).

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::bounding_volume::BoundingVolume;

use super::arm::{may_touch, Arm, LinkShape};
use super::linear::LinearContact;
use super::scene::Scene;
use super::shapes::{capsule_box_contact, capsule_core, touching_witnessed, ParryShape, Witness};
use super::subset_memo::{SubsetMemo, Verdict};
use crate::ds::{each_subset, first_moved, moved_joints, set_bits, Obstruction};
use crate::error::{invalid, Error};
use crate::kinematics::JointValue;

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
    /// values (with their half angles' sines and cosines) and each shape's
    /// verdict there (unknown where the test did not get to it).
    full_q: Vec<f64>,
    full_values: Vec<JointValue>,
    full: Vec<Verdict>,
    /// Per link shape and obstacle, what their last GJK queries found.
    witnesses: Vec<Witness>,
    /// In a blocked step: per link shape, how far it overlaps an obstacle
    /// at the candidate (0 where it is free or not measured), and per joint
    /// its step `cand - xs`.
    overlap: Vec<f64>,
    step: Vec<f64>,
    /// Per link shape: its contact at the candidate with the box it
    /// overlaps most, carried to the subsets to first order (where
    /// `carried`).
    contact: Vec<LinearContact>,
    carried: Vec<bool>,
    /// Whether each shape's contact may be carried: its joints all turn.
    carries: Vec<bool>,
    /// How many subset verdicts the overlap, and the carried contact,
    /// decided (for the tests).
    #[cfg(test)]
    pub(crate) by_overlap: usize,
    #[cfg(test)]
    pub(crate) by_contact: usize,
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

    /// The arm's clearance along a trajectory: its smallest distance to an
    /// obstacle over the states (infinity without obstacles).
    pub fn path_clearance(&mut self, traj: &crate::ds::Trajectory) -> f64 {
        self.full_q.clear();
        let states = (0..traj.len()).map(|n| traj.position(n));
        self.arm
            .path_distance(states, &mut self.poses, self.scene, None)
    }

    /// The hand points (N x 3, row-major) of a trajectory and its
    /// clearance, from one forward kinematics a state.
    pub fn hand_path_and_clearance(&mut self, traj: &crate::ds::Trajectory) -> (Vec<f64>, f64) {
        self.full_q.clear();
        let chain = &self.arm.chain;
        let mut hand = Vec::with_capacity(3 * traj.len());
        let mut record = |poses: &[Isometry3<f64>]| {
            hand.extend_from_slice(chain.hand_pose_from(poses).translation.vector.as_slice());
        };
        let states = (0..traj.len()).map(|n| traj.position(n));
        let clearance =
            self.arm
                .path_distance(states, &mut self.poses, self.scene, Some(&mut record));
        (hand, clearance)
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
            .link_poses_and_values_into(q, &mut self.poses, &mut self.full_values);
        // each shape's verdict kept: a slide that follows starts from them
        self.full_q.clear();
        self.full_q.extend_from_slice(q);
        self.full.iter_mut().for_each(|v| *v = Verdict::Unknown);
        let (arm, scene) = (self.arm, self.scene);
        let n = scene.obstacles.len();
        let (witnesses, full, poses) = (&mut self.witnesses, &mut self.full, &self.poses);
        let mut test = |i: usize| {
            let ls = &arm.shapes[i];
            if ls.last_q_index < first_moved {
                return false;
            }
            let pose = ls.placed(&poses[ls.link]);
            let blocked =
                shape_collides_witnessed(arm, ls, &pose, scene, &mut witnesses[i * n..(i + 1) * n]);
            full[i] = if blocked {
                Verdict::Blocked
            } else {
                Verdict::Free
            };
            blocked
        };
        // the shape that blocked the last slide first: pressing on an
        // obstacle, it usually blocks this step too, and the others need no test
        let blocker = self.blocker;
        let blocked_by_obstacle = obstacles
            && ((blocker < arm.shapes.len() && test(blocker))
                || (0..arm.shapes.len()).any(|i| i != blocker && test(i)));
        blocked_by_obstacle
            || self
                .arm
                .self_touches(&self.poses, first_moved, &self.excluded)
    }

    fn begin_rollout(&mut self) {
        self.blocker = usize::MAX;
        self.witnesses
            .iter_mut()
            .for_each(|w| *w = Witness::default());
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
        memo.begin(&arm.chain, xs, cand, known.then_some(&self.full_values[..]));
        if known {
            // the step's candidate is the subset of every joint: its poses and verdicts are known
            let last_q = arm.shapes.iter().map(|s| s.last_q_index);
            memo.seed_full(&arm.chain, &self.poses, &self.full, last_q);
        }
        for (s, (c, x)) in self.step.iter_mut().zip(cand.iter().zip(xs)) {
            *s = c - x;
        }
        // How deep each blocked capsule presses into a box at the candidate,
        // and its contact with the deepest one. Only boxes: their distance is
        // in closed form, exact to rounding, where parry's GJK distance to a
        // sphere or cylinder stops at a relative tolerance that the 1 nm
        // margin would not cover.
        for (i, ls) in arm.shapes.iter().enumerate() {
            self.overlap[i] = 0.0;
            self.carried[i] = false;
            if !known || self.full[i] != Verdict::Blocked || ls.reach.is_empty() {
                continue;
            }
            let pose = ls.placed(&self.poses[ls.link]);
            let aabb = ls.shape.aabb(&pose);
            let mut deepest = None;
            for ob in &self.scene.obstacles {
                if !aabb.intersects(&ob.aabb) {
                    continue;
                }
                if let Some(c) = capsule_box_contact(&pose, &ls.shape, &ob.pose, &ob.shape) {
                    if c.depth > self.overlap[i] {
                        self.overlap[i] = c.depth;
                        deepest = Some((ob, c));
                    }
                }
            }
            if let (true, Some((ob, c)), Some([a, b])) =
                (self.carries[i], deepest, capsule_core(&ls.shape))
            {
                let poses = &self.poses;
                let at = (&pose, a, b);
                self.contact[i].take(&arm.chain, ls.link, |l| poses[l], at, &ob.pose, &c);
                self.carried[i] = true;
            }
        }
    }

    fn blocks_subset(&mut self, trial: &[f64], mask: u32, first_moved: usize) -> bool {
        if self.arm.self_collision() || self.memo.is_none() {
            return self.blocks(trial, first_moved); // the memo shares obstacle verdicts only
        }
        self.first_free_by_memo(&[mask], |_| first_moved).is_none()
    }

    fn first_free(
        &mut self,
        xs: &[f64],
        cand: &[f64],
        masks: &[u32],
        trial: &mut [f64],
    ) -> Option<u32> {
        if self.arm.self_collision() || self.memo.is_none() {
            return each_subset(self, xs, cand, masks, trial);
        }
        let moved = moved_joints(xs, cand);
        self.first_free_by_memo(masks, |mask| first_moved(mask, moved))
    }
}

impl ArmInScene<'_> {
    /// The first of `masks` whose subset is free, by the memo of this
    /// blocked step (`begin_subsets`), with each mask's `first_moved`.
    fn first_free_by_memo(
        &mut self,
        masks: &[u32],
        first_moved_of: impl Fn(u32) -> usize,
    ) -> Option<u32> {
        if self.scene.obstacles.is_empty() {
            return masks.first().copied();
        }
        let (arm, scene) = (self.arm, self.scene);
        let memo = self.memo.as_mut().expect("begin_subsets made the memo");
        let chain = &arm.chain;
        let n = scene.obstacles.len();
        let all_witnesses = &mut self.witnesses;
        let (overlap, step) = (&self.overlap, &self.step);
        let (contact, carried) = (&self.contact, &self.carried);
        #[cfg(test)]
        let by_overlap = &mut self.by_overlap;
        #[cfg(test)]
        let by_contact = &mut self.by_contact;
        let mut verdict = |i: usize, mask: u32, first_moved: usize| {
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
                let moved: f64 = set_bits(behind).map(|d| ls.reach[d] * step[d].abs()).sum();
                if moved + CONTACT_MARGIN < overlap[i] {
                    #[cfg(test)]
                    {
                        *by_overlap += 1;
                    }
                    memo.set_verdict(i, key, Verdict::Blocked);
                    return Verdict::Blocked;
                }
                // Or, to first order, its contact point stays within the radius.
                if carried[i]
                    && contact[i].still_touches(behind, -1.0, step, &ls.reach, CONTACT_MARGIN)
                {
                    #[cfg(test)]
                    {
                        *by_contact += 1;
                    }
                    memo.set_verdict(i, key, Verdict::Blocked);
                    return Verdict::Blocked;
                }
            }
            let pose = ls.placed(&memo.pose(chain, ls.link, mask));
            let witnesses = &mut all_witnesses[i * n..(i + 1) * n];
            let v = if shape_collides_witnessed(arm, ls, &pose, scene, witnesses) {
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
        let blocker = &mut self.blocker;
        masks.iter().copied().find(|&mask| {
            let first_moved = first_moved_of(mask);
            if *blocker < arm.shapes.len()
                && verdict(*blocker, mask, first_moved) == Verdict::Blocked
            {
                return false;
            }
            match (0..arm.shapes.len())
                .find(|&i| i != *blocker && verdict(i, mask, first_moved) == Verdict::Blocked)
            {
                Some(i) => {
                    *blocker = i;
                    false
                }
                None => true,
            }
        })
    }
}

impl Arm {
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
            full_values: vec![JointValue::new(0.0); self.dof()],
            full: vec![Verdict::Unknown; self.shapes.len()],
            witnesses: vec![Witness::default(); self.shapes.len() * scene.obstacles.len()],
            overlap: vec![0.0; self.shapes.len()],
            step: vec![0.0; self.dof()],
            contact: self
                .shapes
                .iter()
                .map(|s| LinearContact::new(s.last_q_index))
                .collect(),
            carried: vec![false; self.shapes.len()],
            carries: self
                .shapes
                .iter()
                .map(|s| !s.reach.is_empty() && LinearContact::carried_on(&self.chain, s.link))
                .collect(),
            #[cfg(test)]
            by_overlap: 0,
            #[cfg(test)]
            by_contact: 0,
        }
    }
}

/// How much deeper than the joints left behind can move it a shape must
/// overlap an obstacle at the candidate for a subset's verdict to be taken
/// as blocked without its test (metres): far above the rounding of either.
const CONTACT_MARGIN: f64 = 1e-9;

/// [`Arm::shape_collides`], where a hull keeps a [`Witness`] of its last
/// contact with each obstacle in `witnesses`.
fn shape_collides_witnessed(
    arm: &Arm,
    ls: &LinkShape,
    pose: &Isometry3<f64>,
    scene: &Scene,
    witnesses: &mut [Witness],
) -> bool {
    if !matches!(ls.shape, ParryShape::Hull(_)) {
        return arm.shape_collides(ls, pose, scene);
    }
    hull_collides(ls, pose, scene, witnesses)
}

/// [`Arm::shape_collides`] for a hull shape with its witnesses (kept out of
/// line: the capsules' loop stays as small as it was).
#[inline(never)]
fn hull_collides(
    ls: &LinkShape,
    pose: &Isometry3<f64>,
    scene: &Scene,
    witnesses: &mut [Witness],
) -> bool {
    let mut aabb = None;
    scene.obstacles.iter().zip(witnesses).any(|(ob, w)| {
        may_touch(ls, pose, ob, &mut aabb)
            && touching_witnessed(pose, &ls.shape, &ob.pose, &ob.shape, w)
    })
}
