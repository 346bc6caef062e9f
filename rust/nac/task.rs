//! One learning problem and its reward: the arm and its world, the GMR
//! tables, the start and goal, the dynamical system, and how a rollout is
//! scored (eq 16, eq 33). The learner only asks the task to score what it
//! rolled out, so another optimiser reuses the same task untouched.

use std::sync::Arc;

use nalgebra::{Point3, Vector3};

use super::basis::ModulationBasis;
use crate::collision::{Arm, ArmInScene, Scene};
use crate::ds::{euclidean, DynamicalSystem, Mode, Obstruction, Reach, Trajectory, Unobstructed};
use crate::error::{check_vector, invalid, Error};
use crate::options::RewardKind;

/// The largest reward weight accepted.
pub const MAX_WEIGHT: f64 = 1e9;

/// The episodic reward (eq 16 for the box task, eq 33 for the chess task).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reward {
    /// eq 16: `R = sum_n -c1 ||r[n] - m1[n]|| - c2 ||x_T - xg||`.
    Reach { c1: f64, c2: f64 },
    /// eq 33: `R = sum_n (-c1 ||r[n] - m1[n]|| + c2 P[n]) - c3 ||x_T - xg||`,
    /// `P[n] = -1` when the hand is inside a forbidden volume at state n.
    Forbidden { c1: f64, c2: f64, c3: f64 },
}

impl Reward {
    fn validate(&self) -> Result<(), Error> {
        let cs: &[f64] = match self {
            Reward::Reach { c1, c2 } => &[*c1, *c2],
            Reward::Forbidden { c1, c2, c3 } => &[*c1, *c2, *c3],
        };
        if cs.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(invalid(format!(
                "reward weights must be non-negative and finite, got {cs:?}"
            )));
        }
        // With the fisher step only the weights' ratios matter; weights this
        // large only bring the critic's statistics near overflow.
        if cs.iter().any(|c| *c > MAX_WEIGHT) {
            return Err(invalid(format!(
                "reward weights must be at most {MAX_WEIGHT:e} (only their ratios matter), got {cs:?}"
            )));
        }
        Ok(())
    }

    pub fn uses_forbidden(&self) -> bool {
        matches!(self, Reward::Forbidden { .. })
    }

    /// The weight of the distance-to-goal term: c2 for eq 16, c3 for eq 33.
    pub fn distance_weight(&self) -> f64 {
        match *self {
            Reward::Reach { c2, .. } => c2,
            Reward::Forbidden { c3, .. } => c3,
        }
    }

    /// The reward of `kind` with weights `[c1, c2, c3]` (`reach` ignores c3).
    pub fn of_kind(kind: RewardKind, [c1, c2, c3]: [f64; 3]) -> Self {
        match kind {
            RewardKind::Reach => Reward::Reach { c1, c2 },
            RewardKind::Forbidden => Reward::Forbidden { c1, c2, c3 },
        }
    }

    /// The default weights `[c1, c2, c3]` of `kind` (c3 unused by `reach`):
    /// with the fisher step only their ratios matter.
    pub fn default_weights(kind: RewardKind) -> [f64; 3] {
        match kind {
            RewardKind::Reach => [1.0, 100.0, 0.0],
            RewardKind::Forbidden => [1.0, 1000.0, 1000.0],
        }
    }

    /// The reward of `kind` with its default weights.
    pub fn default_for(kind: RewardKind) -> Self {
        Self::of_kind(kind, Self::default_weights(kind))
    }
}

/// One learning problem: the arm and its world, the GMR tables, the start and
/// goal, the dynamical system and the reward.
#[derive(Clone)]
pub struct Task {
    pub ds: DynamicalSystem,
    pub arm: Option<Arc<Arm>>,
    pub scene: Arc<Scene>,
    pub basis: Arc<ModulationBasis>,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub reward: Reward,
    /// Weight of a reward term `-c4 * (blocked steps of the rollout)`, off
    /// (0) for the paper's experiments; it steers the learner to paths that
    /// do not slide along an obstacle ([`DEFAULT_CONTACT_WEIGHT`] by default).
    pub contact_weight: f64,
}

/// The contact term's default weight: with the default clear-path success
/// (no blocked step) it kept every learned box-task path off the plate
/// with millimetres to spare, where without it a third of the learners
/// failed (`docs/results.md`).
pub const DEFAULT_CONTACT_WEIGHT: f64 = 10.0;

impl Task {
    pub fn validate(&self) -> Result<(), Error> {
        self.basis.validate()?;
        self.reward.validate()?;
        if !(self.contact_weight.is_finite() && (0.0..=MAX_WEIGHT).contains(&self.contact_weight)) {
            return Err(invalid(format!(
                "the contact weight must lie in [0, {MAX_WEIGHT:e}], got {}",
                self.contact_weight
            )));
        }
        let s = self.ds.dof();
        if self.basis.s != s {
            return Err(invalid(format!(
                "basis has {} joints but the dynamical system {s}",
                self.basis.s
            )));
        }
        if self.basis.n != self.ds.n_samples() {
            return Err(invalid(format!(
                "basis has N = {} rows but the dynamical system rolls out N = {} samples (round(duration/dt) + 1)",
                self.basis.n,
                self.ds.n_samples()
            )));
        }
        if let Some(arm) = &self.arm {
            if self.scene.n_obstacles() > 0 && arm.collision_links().is_empty() {
                let ignored = &arm.chain.ignored_mesh_links;
                return Err(invalid(format!(
                    "the scene has obstacles but robot {:?} has no collision geometry{}, so nothing would block it",
                    arm.chain.name,
                    if ignored.is_empty() {
                        String::new()
                    } else {
                        format!(" (mesh links ignored: {})", ignored.join(", "))
                    }
                )));
            }
            if arm.dof() != s {
                return Err(invalid(format!(
                    "robot has {} joints but the dynamical system {s}",
                    arm.dof()
                )));
            }
        } else if self.scene.n_obstacles() + self.scene.n_forbidden() > 0 {
            return Err(invalid(
                "a scene with obstacles or forbidden volumes needs a robot",
            ));
        }
        if self.reward.uses_forbidden() && self.arm.is_none() {
            return Err(invalid("the forbidden-volume reward needs a robot"));
        }
        check_vector("start", &self.start, s)?;
        check_vector("goal", &self.goal, s)?;
        let rest = vec![0.0; self.ds.n_samples() * s];
        self.ds.check_inputs(&self.reach(&rest, Mode::Ds))?;
        self.scene_checker().check_start(&self.start)
    }
}

/// The task's world as the rollout sees it: free space, or the arm in its
/// scene.
pub enum TaskScene<'a> {
    Free(Unobstructed),
    Arm(Box<ArmInScene<'a>>), // boxed: the checker is large, the free variant empty
}

impl Obstruction for TaskScene<'_> {
    fn blocks(&mut self, q: &[f64], first_moved: usize) -> bool {
        match self {
            TaskScene::Free(u) => u.blocks(q, first_moved),
            TaskScene::Arm(a) => a.blocks(q, first_moved),
        }
    }

    fn check_start(&mut self, q: &[f64]) -> Result<(), Error> {
        match self {
            TaskScene::Free(u) => u.check_start(q),
            TaskScene::Arm(a) => a.check_start(q),
        }
    }

    fn begin_rollout(&mut self) {
        match self {
            TaskScene::Free(u) => u.begin_rollout(),
            TaskScene::Arm(a) => a.begin_rollout(),
        }
    }

    // The arm's subset memo shares link poses and verdicts between the
    // subsets `slide` tries; the learner's rollouts get it too.
    fn begin_subsets(&mut self, xs: &[f64], cand: &[f64]) {
        match self {
            TaskScene::Free(u) => u.begin_subsets(xs, cand),
            TaskScene::Arm(a) => a.begin_subsets(xs, cand),
        }
    }

    fn blocks_subset(&mut self, trial: &[f64], mask: u32, first_moved: usize) -> bool {
        match self {
            TaskScene::Free(u) => u.blocks_subset(trial, mask, first_moved),
            TaskScene::Arm(a) => a.blocks_subset(trial, mask, first_moved),
        }
    }

    fn first_free(
        &mut self,
        xs: &[f64],
        cand: &[f64],
        masks: &[u32],
        trial: &mut [f64],
    ) -> Option<u32> {
        match self {
            TaskScene::Free(u) => u.first_free(xs, cand, masks, trial),
            TaskScene::Arm(a) => a.first_free(xs, cand, masks, trial),
        }
    }
}

impl TaskScene<'_> {
    /// Number of states whose hand point lies in a forbidden volume.
    pub fn forbidden_states(&mut self, traj: &Trajectory) -> usize {
        match self {
            TaskScene::Free(_) => 0,
            TaskScene::Arm(a) => (0..traj.len())
                .filter(|&n| {
                    let p = a.hand(traj.position(n));
                    a.scene().in_forbidden(&Point3::from(p))
                })
                .count(),
        }
    }

    /// The smallest clearance along a trajectory (infinity without a robot
    /// or obstacles).
    pub fn clearance(&mut self, traj: &Trajectory) -> f64 {
        match self {
            TaskScene::Free(_) => f64::INFINITY,
            TaskScene::Arm(a) => a.path_clearance(traj),
        }
    }

    /// The hand point at `q`; None without a robot.
    pub fn hand_point(&mut self, q: &[f64]) -> Option<Vector3<f64>> {
        match self {
            TaskScene::Free(_) => None,
            TaskScene::Arm(a) => Some(a.hand(q)),
        }
    }

    /// The hand points (N x 3, row-major) of a trajectory and its
    /// clearance: empty and infinity without a robot.
    pub fn hand_path_and_clearance(&mut self, traj: &Trajectory) -> (Vec<f64>, f64) {
        match self {
            TaskScene::Free(_) => (Vec::new(), f64::INFINITY),
            TaskScene::Arm(a) => a.hand_path_and_clearance(traj),
        }
    }
}

impl Task {
    /// A rollout checker of this task's world, with its own buffers.
    pub fn scene_checker(&self) -> TaskScene<'_> {
        match &self.arm {
            Some(arm) => TaskScene::Arm(Box::new(arm.checker(&self.scene))),
            None => TaskScene::Free(Unobstructed),
        }
    }

    /// The reward of a rollout `traj` of `command` (N x s), against the
    /// demonstrated modulation `demonstrated` (the paper's trial-1 command
    /// `m1`): eq 16 or eq 33. The similarity term sums over the `N - 1`
    /// executed commands, the forbidden-volume term over the `N` states.
    pub fn reward(
        &self,
        command: &[f64],
        demonstrated: &[f64],
        traj: &Trajectory,
        scene: &mut TaskScene,
    ) -> f64 {
        let s = self.basis.s;
        let n = self.basis.n;
        let mut similarity = 0.0;
        for step in 0..n - 1 {
            let row = step * s..(step + 1) * s;
            similarity += euclidean(&command[row.clone()], &demonstrated[row]);
        }
        let dist = traj.final_distance(&self.goal);
        let r = match self.reward {
            Reward::Reach { c1, c2 } => -c1 * similarity - c2 * dist,
            Reward::Forbidden { c1, c2, c3 } => {
                let inside = scene.forbidden_states(traj) as f64;
                -c1 * similarity - c2 * inside - c3 * dist
            }
        };
        if self.contact_weight > 0.0 {
            r - self.contact_weight * traj.blocked_steps() as f64
        } else {
            r
        }
    }

    /// The rollout inputs of `modulation` from this task's start to its goal.
    pub fn reach<'a>(&'a self, modulation: &'a [f64], mode: Mode) -> Reach<'a> {
        Reach {
            start: &self.start,
            goal: &self.goal,
            modulation,
            mode,
        }
    }
}
