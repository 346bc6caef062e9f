//! A lane: what one rollout of a learner needs (the scene checker, the
//! workspace, the trajectories, the noise) and the trials and tests it runs
//! with the learner's current means. A learner has one lane, or several
//! when it runs trials ahead on helper threads (`lanes`).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::ds::{
    euclidean, power_of_log, DynamicalSystem, Mode, Obstruction, ReachLeft, Trajectory, Workspace,
    REST_SPEED,
};
use crate::error::Error;
use crate::nac::config::{LearnMode, NacConfig};
use crate::nac::exploration::ExplorationNoise;
use crate::nac::normals::Normals;
use crate::nac::task::{Task, TaskScene};

/// Which command a rollout executes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Command {
    /// This trial's noisy command `r`.
    Noisy,
    /// The modulation `m` of the current means.
    Means,
}

/// Where a rollout is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Record {
    /// The trial's own rollout, which the reward scores.
    Trial,
    /// The success test's.
    Test,
}

/// What a piece of the learner's loop found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Outcome {
    /// The success test's verdict and, if asked, the evaluation's reward and
    /// DS test distance.
    Tested {
        success: bool,
        evaluation: Option<(f64, f64)>,
    },
    /// The trial's reward.
    Scored(f64),
}

/// One rollout engine of a learner, with all its buffers.
pub(super) struct Lane<'a> {
    task: &'a Task,
    cfg: &'a NacConfig,
    pub(super) scene: TaskScene<'a>,
    ws: Workspace,
    pub(super) traj: Trajectory,
    pub(super) test_traj: Trajectory,
    /// With `settle`: the tested path's tail to rest.
    test_tail: Trajectory,
    /// In `rl` mode: how far the means' modulation can still move each
    /// joint, so that a success test stops once it cannot succeed.
    reach_left: ReachLeft,
    /// The modulation (N x s) of the learner's current means, and trial 1's
    /// (the demonstrated one).
    pub(super) m: Vec<f64>,
    m1: Vec<f64>,
    /// This trial's noisy command (N x s).
    pub(super) r_cmd: Vec<f64>,
    pub(super) noise: ExplorationNoise,
    /// With a learned gamma: this trial's standard normal for `ln p`.
    pub(super) gamma_z: f64,
    /// With a learned gamma: `ln p` of the means and this trial's `ln p'`.
    pub(super) log_gamma: f64,
    trial_log_gamma: f64,
    /// The hand at the goal configuration, for the hand-tolerance test.
    goal_hand: Option<Vector3<f64>>,
    /// The lane's own copy of the task's system, whose gamma exponent it
    /// sets per rollout when the learner learns gamma.
    ds: DynamicalSystem,
}

impl<'a> Lane<'a> {
    /// A lane at the demonstrated means (their modulation `m1`).
    pub(super) fn new(
        task: &'a Task,
        cfg: &'a NacConfig,
        noise: ExplorationNoise,
        m1: &[f64],
    ) -> Result<Self, Error> {
        let (n, s) = (task.basis.n, task.basis.s);
        let mut scene = task.scene_checker();
        // Validated with the task; called on this checker so that what the
        // start sets up (the self pairs touching there) holds for its rollouts.
        scene.check_start(&task.start)?;
        let goal_hand = scene.hand_point(&task.goal);
        let log_gamma = libm::log(task.ds.params.gamma_power);
        Ok(Self {
            task,
            cfg,
            scene,
            ws: Workspace::new(s),
            traj: Trajectory::new(n, s),
            test_traj: Trajectory::new(n, s),
            test_tail: Trajectory::new(0, s),
            reach_left: ReachLeft::new(n, s),
            m: m1.to_vec(),
            m1: m1.to_vec(),
            r_cmd: vec![0.0; n * s],
            noise,
            gamma_z: 0.0,
            log_gamma,
            trial_log_gamma: log_gamma,
            goal_hand,
            ds: task.ds.clone(),
        })
    }

    /// The exponent of gamma of the lane's last rollout.
    pub(super) fn gamma_power(&self) -> f64 {
        self.ds.params.gamma_power
    }

    /// The success test of the means set in this lane, and with
    /// `evaluate` their noise-free evaluation.
    pub(super) fn test(&mut self, evaluate: bool) -> Outcome {
        Outcome::Tested {
            // the evaluation reads the tested path
            success: self.success_test(!evaluate),
            evaluation: evaluate.then(|| self.evaluate()),
        }
    }

    /// A noisy trial around the means set in this lane, its normals drawn
    /// from a generator seeded with `seed`.
    pub(super) fn trial(&mut self, seed: u64) -> Outcome {
        let mut normals = Normals::new(ChaCha8Rng::seed_from_u64(seed));
        Outcome::Scored(self.noisy_trial(|| normals.sample()))
    }

    pub(super) fn rollout(&mut self, mode: Mode, command: Command, record: Record) {
        self.rollout_until(mode, command, record, None);
    }

    /// [`Self::rollout`]; with `out_of_reach = Some(d)` (the modulation
    /// alone) stopped once its end can no longer come within `d` of the goal
    /// ([`ReachLeft`]), the record then cut short. Returns whether it ran to
    /// the end.
    fn rollout_until(
        &mut self,
        mode: Mode,
        command: Command,
        record: Record,
        out_of_reach: Option<f64>,
    ) -> bool {
        if self.cfg.learn_gamma {
            self.ds.params.gamma_power = power_of_log(match command {
                Command::Noisy => self.trial_log_gamma,
                Command::Means => self.log_gamma,
            });
        }
        let u = match command {
            Command::Noisy => &self.r_cmd,
            Command::Means => &self.m,
        };
        let traj = match record {
            Record::Trial => &mut self.traj,
            Record::Test => &mut self.test_traj,
        };
        let reach = self.task.reach(u, mode);
        let Some(d) = out_of_reach else {
            self.ds
                .rollout_into(reach, &mut self.scene, &mut self.ws, traj);
            return true;
        };
        debug_assert_eq!(
            mode,
            Mode::Modulation,
            "the bound holds without the attractor"
        );
        self.reach_left.set(u, self.ds.params.dt);
        let (left, goal) = (&self.reach_left, &self.task.goal);
        self.ds
            .rollout_until(reach, &mut self.scene, &mut self.ws, traj, |n, x| {
                left.out_of_reach(n, x, goal, d)
            })
    }

    /// The task's reward of `command` as recorded in `record`.
    fn reward(&mut self, command: Command, record: Record) -> f64 {
        let u = match command {
            Command::Noisy => &self.r_cmd,
            Command::Means => &self.m,
        };
        let traj = match record {
            Record::Trial => &self.traj,
            Record::Test => &self.test_traj,
        };
        self.task.reward(u, &self.m1, traj, &mut self.scene)
    }

    /// The success test with the current means (recorded as `Test`; with
    /// `settle`, its tail to rest in `test_tail`). With `may_stop`, a test
    /// of the modulation alone stops as soon as its end can no longer come
    /// within the success distance ([`ReachLeft`]), its record then cut short.
    pub(super) fn success_test(&mut self, may_stop: bool) -> bool {
        let mode = match self.cfg.mode {
            LearnMode::DsRl => Mode::Ds,
            LearnMode::Rl => Mode::Modulation,
        };
        // the bound fails for the attractor, a settled tail and motion limits
        let stop =
            may_stop && mode == Mode::Modulation && !self.cfg.settle && self.ds.motion.is_none();
        let distance = stop.then_some(self.cfg.success_distance);
        if !self.rollout_until(mode, Command::Means, Record::Test, distance) {
            return false;
        }
        self.test_tail.clear();
        if self.cfg.settle {
            let (n, s) = (self.test_traj.len(), self.test_traj.dof);
            let v = &self.test_traj.velocities[(n - 1) * s..n * s];
            self.task.ds.settle_into(
                self.test_traj.last(),
                v,
                &self.task.goal,
                REST_SPEED,
                self.task.ds.max_settle_steps(),
                &mut self.scene,
                &mut self.ws,
                &mut self.test_tail,
            );
        }
        let end = last_state(&self.test_traj, &self.test_tail);
        let close = euclidean(end, &self.task.goal) < self.cfg.success_distance;
        close
            && (!self.task.reward.uses_forbidden()
                || self.scene.forbidden_states(&self.test_traj)
                    + self.scene.forbidden_states(&self.test_tail)
                    == 0)
            && self.hand_reached()
            && self.clear()
    }

    /// The optional hand-tolerance test of the tested path's end (settled
    /// with `settle`).
    fn hand_reached(&mut self) -> bool {
        let Some(tol) = self.cfg.hand_tolerance else {
            return true;
        };
        let end = self
            .scene
            .hand_point(last_state(&self.test_traj, &self.test_tail));
        match (end, self.goal_hand) {
            (Some(end), Some(goal)) => (end - goal).norm() <= tol,
            _ => true, // refused in `Learner::new` when there is no robot
        }
    }

    /// The optional clearance test of the tested path and its tail: no
    /// blocked step and at least `clearance` from every obstacle.
    fn clear(&mut self) -> bool {
        let Some(c) = self.cfg.clearance else {
            return true;
        };
        self.test_traj.blocked_steps() + self.test_tail.blocked_steps() == 0
            && self.scene.clearance(&self.test_traj) >= c
            && self.scene.clearance(&self.test_tail) >= c
    }

    /// The noise-free reward of the current means: the modulation-only
    /// rollout of `m` scored by eq 16/33 (the paper's r_q(xi^s) of its
    /// convergence criterion). Call right after [`Self::success_test`]: in
    /// `rl` mode that test already rolled this trajectory out.
    /// Also returns the dynamical system's distance to the goal with the
    /// means (the DS test), recorded at every evaluation.
    pub(super) fn evaluate(&mut self) -> (f64, f64) {
        let goal = &self.task.goal;
        let (r, ds) = match self.cfg.mode {
            LearnMode::Rl => {
                let r = self.reward(Command::Means, Record::Test);
                self.rollout(Mode::Ds, Command::Means, Record::Trial);
                (r, self.traj.final_distance(goal))
            }
            LearnMode::DsRl => {
                let ds = self.test_traj.final_distance(goal);
                self.rollout(Mode::Modulation, Command::Means, Record::Trial);
                (self.reward(Command::Means, Record::Trial), ds)
            }
        };
        (self.with_ds_term(r, ds), ds)
    }

    /// `r` with the dynamical-system term of distance `ds` (when weighted).
    fn with_ds_term(&self, r: f64, ds: f64) -> f64 {
        let w = self.cfg.ds_weight();
        if w > 0.0 {
            r - w * self.task.reward.distance_weight() * ds
        } else {
            r
        }
    }

    /// Draws this trial's noise and noisy command from `normal` (the means'
    /// normals, then with a learned gamma one for `ln p`), rolls it out, and
    /// returns its reward. The critics' basis vectors come from the noise
    /// when the learner takes the trial.
    pub(super) fn noisy_trial(&mut self, mut normal: impl FnMut() -> f64) -> f64 {
        let b = &*self.task.basis;
        self.noise.draw(b, &self.m, &mut self.r_cmd, &mut normal);
        if self.cfg.learn_gamma {
            // drawn after the means' normals: without it the streams are as they were
            self.gamma_z = normal();
            self.trial_log_gamma = self.log_gamma + self.cfg.gamma_sigma * self.gamma_z;
        }
        self.score_command()
    }

    /// A trial's reward of the command in `r_cmd`: its modulation-only
    /// rollout scored by the task, with the dynamical-system term.
    pub(super) fn score_command(&mut self) -> f64 {
        self.rollout(Mode::Modulation, Command::Noisy, Record::Trial);
        let r = self.reward(Command::Noisy, Record::Trial);
        if self.cfg.ds_weight() > 0.0 {
            // the success test rolls its own path into the test record later
            self.rollout(Mode::Ds, Command::Noisy, Record::Test);
            self.with_ds_term(r, self.test_traj.final_distance(&self.task.goal))
        } else {
            r
        }
    }
}

/// A tested path's last state: its settled tail's, when it has one.
fn last_state<'a>(path: &'a Trajectory, tail: &'a Trajectory) -> &'a [f64] {
    if tail.is_empty() {
        path.last()
    } else {
        tail.last()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nac::tests::toy_task;

    /// In `rl` mode a success test that may stop early gives the verdict of
    /// the test run to the end, for means that end on the goal, near it and
    /// far from it; and some of those tests do stop early.
    #[test]
    fn a_test_stopped_early_gives_the_full_tests_verdict() {
        let task = toy_task();
        let b = &*task.basis;
        let mut m1 = vec![0.0; b.n * b.s];
        b.modulation_into(&b.mu, &mut m1);
        let (mut stopped, mut passed, mut tests) = (0, 0, 0);
        for d in [1e-3, 0.05, 0.2] {
            let cfg = NacConfig {
                mode: LearnMode::Rl,
                success_distance: d,
                ..NacConfig::default()
            };
            let noise = ExplorationNoise::new(b, &cfg).unwrap();
            let mut lane = Lane::new(&task, &cfg, noise, &m1).unwrap();
            for j in 0..41 {
                // constant speeds that end at f times the goal (the toy task runs 1 s)
                let f = 0.5 + 0.025 * j as f64;
                let theta: Vec<f64> = [0.3, 0.6, 0.3, 0.6].iter().map(|v| v * f).collect();
                b.modulation_into(&theta, &mut lane.m);
                let quick = lane.success_test(true);
                let quick_path = lane.test_traj.clone();
                let full = lane.success_test(false);
                assert_eq!(quick, full, "f {f}, d {d}");
                tests += 1;
                passed += usize::from(full);
                // a stopped test leaves the last test's states after its stop
                stopped += usize::from(quick_path != lane.test_traj);
            }
        }
        assert!(passed > 0 && passed < tests, "{passed} of {tests} passed");
        assert!(stopped > tests / 3, "{stopped} of {tests} stopped early");
    }
}
