//! The learner: trials, the actor's step (eq 30) and the success test (its
//! run to a stop is in `run`).
//!
//! Trial 1 is the success test of the demonstrated means. Every later trial
//! draws exploration noise (eq 15), rolls the noisy command out with the
//! modulation alone, asks the task for its reward (eq 16 or 33), and feeds
//! the critics (eq 25-29). When a critic's gradient has settled, its means
//! take the step
//!
//! ```text
//! theta_k = theta_k + alpha_j w_k / sqrt(w_k^T F_k w_k),  alpha_j = alpha_learn / (1 + j / step_decay)
//! ```
//!
//! (`fisher`, a step of fixed length in the Fisher metric) or eq 30's
//! `theta_k = theta_k + alpha_learn w_k` (`plain`), and the success test
//! runs again: the dynamical system modulated by the new means (`ds+rl`)
//! or the modulation alone (`rl`) must end within `d` of the goal, and, for
//! the forbidden-volume reward, keep the hand out of the volumes.
//!
//! All buffers live in a [`Learner`] sized once; a trial allocates nothing.

mod run;

pub use run::{learn, race_key, RunRecord};

use super::config::{CriticKind, LearnMode, NacConfig, StepRule};
use super::critic::Critic;
use super::exploration::ExplorationNoise;
use super::task::{Task, TaskScene};
use crate::ds::{euclidean, DynamicalSystem, Mode, Obstruction, Trajectory, Workspace, REST_SPEED};
use crate::error::{invalid, Error};

/// Which command a rollout executes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Command {
    /// This trial's noisy command `r`.
    Noisy,
    /// The modulation `m` of the current means.
    Means,
}

/// Where a rollout is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Record {
    /// The trial's own rollout, which the reward scores.
    Trial,
    /// The success test's.
    Test,
}

/// One probed trial: the noisy command (N x s), its reward, each critic's basis vector.
pub type Probe = (Vec<f64>, f64, Vec<Vec<f64>>);

/// A learner with all its buffers: create once per task, run with [`Learner::run`].
pub struct Learner<'a> {
    task: &'a Task,
    cfg: &'a NacConfig,
    scene: TaskScene<'a>,
    ws: Workspace,
    traj: Trajectory,
    test_traj: Trajectory,
    /// With `settle`: the tested path's tail to rest.
    test_tail: Trajectory,
    /// The means being learned (K x s).
    theta: Vec<f64>,
    /// Their modulation (N x s), and trial 1's (the demonstrated one).
    m: Vec<f64>,
    m1: Vec<f64>,
    /// This trial's noisy command (N x s).
    r_cmd: Vec<f64>,
    noise: ExplorationNoise,
    critics: Vec<Critic>,
    /// Scratch of the critics' Cholesky solve.
    scratch_l: Vec<f64>,
    /// The hand at the goal configuration, for the hand-tolerance test.
    goal_hand: Option<nalgebra::Vector3<f64>>,
    /// The learner's own copy of the task's system, whose gamma exponent it
    /// sets per rollout when it learns gamma.
    ds: DynamicalSystem,
    /// With a learned gamma: `ln p` of the means, this trial's `ln p'`, and
    /// the exponent's critic.
    log_gamma: f64,
    trial_log_gamma: f64,
    gamma_critic: Option<Critic>,
}

/// The exponent of gamma for `ln p`, within the family's range.
fn gamma_power_of(log_p: f64) -> f64 {
    let (lo, hi) = crate::ds::POWER_RANGE;
    log_p.exp().clamp(lo, hi)
}

impl<'a> Learner<'a> {
    pub fn new(task: &'a Task, cfg: &'a NacConfig) -> Result<Self, Error> {
        cfg.validate()?;
        task.validate()?;
        // Without a robot nothing blocks: the clearance test passes, but
        // there is no hand to measure.
        if task.arm.is_none() && cfg.hand_tolerance.is_some() {
            return Err(invalid(
                "hand_tolerance measures the hand, so the task needs a robot",
            ));
        }
        let b = &*task.basis;
        let (n, k, s) = (b.n, b.k, b.s);
        let noise = ExplorationNoise::new(b, cfg)?;
        let groups: Vec<(usize, usize)> = match cfg.critic {
            CriticKind::PerComponent => (0..k).map(|j| (j, 1)).collect(),
            CriticKind::Joint => vec![(0, k)],
        };
        check_memory(&groups, s, cfg.h)?;
        let critics = groups
            .into_iter()
            .map(|(first, count)| {
                // The covered means' Fisher information, assembled from blocks.
                let q = count * s;
                let mut fisher = vec![0.0; q * q];
                for a in 0..count {
                    for bb in 0..count {
                        let blk = noise.fisher_block(b, cfg.gamma_d, first + a, first + bb);
                        for r in 0..s {
                            for c in 0..s {
                                fisher[(a * s + r) * q + bb * s + c] = blk[r * s + c];
                            }
                        }
                    }
                }
                Critic::new(first, count, s, cfg.h, fisher)
            })
            .collect::<Vec<_>>();
        let pmax = critics.iter().map(|c| c.n_params()).max().unwrap_or(1);
        let mut scene = task.scene_checker();
        // Validated with the task; called on this checker so that what the
        // start sets up (the self pairs touching there) holds for its rollouts.
        scene.check_start(&task.start)?;
        let goal_hand = scene.hand_point(&task.goal);
        let mut learner = Self {
            task,
            cfg,
            scene,
            ws: Workspace::new(s),
            traj: Trajectory::new(n, s),
            test_traj: Trajectory::new(n, s),
            test_tail: Trajectory::new(0, s),
            theta: b.mu.clone(),
            m: vec![0.0; n * s],
            m1: vec![0.0; n * s],
            r_cmd: vec![0.0; n * s],
            noise,
            critics,
            scratch_l: vec![0.0; pmax * pmax],
            goal_hand,
            ds: task.ds.clone(),
            log_gamma: task.ds.params.gamma_power.ln(),
            trial_log_gamma: task.ds.params.gamma_power.ln(),
            gamma_critic: cfg.learn_gamma.then(|| {
                Critic::new(
                    0,
                    1,
                    1,
                    cfg.h,
                    vec![1.0 / (cfg.gamma_sigma * cfg.gamma_sigma)],
                )
            }),
        };
        b.modulation_into(&learner.theta, &mut learner.m1);
        learner.m.copy_from_slice(&learner.m1);
        Ok(learner)
    }

    fn rollout(&mut self, mode: Mode, command: Command, record: Record) {
        let u = match command {
            Command::Noisy => &self.r_cmd,
            Command::Means => &self.m,
        };
        let traj = match record {
            Record::Trial => &mut self.traj,
            Record::Test => &mut self.test_traj,
        };
        if self.gamma_critic.is_some() {
            self.ds.params.gamma_power = gamma_power_of(match command {
                Command::Noisy => self.trial_log_gamma,
                Command::Means => self.log_gamma,
            });
        }
        self.ds.rollout_into(
            self.task.reach(u, mode),
            &mut self.scene,
            &mut self.ws,
            traj,
        );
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
    /// `settle`, its tail to rest in `test_tail`).
    fn success_test(&mut self) -> bool {
        let mode = match self.cfg.mode {
            LearnMode::DsRl => Mode::Ds,
            LearnMode::Rl => Mode::Modulation,
        };
        self.rollout(mode, Command::Means, Record::Test);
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
            _ => true, // refused in `new` when there is no robot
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
    fn evaluate(&mut self) -> (f64, f64) {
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

    /// Draws this trial's noise and noisy command from `normal`, rolls it
    /// out, and returns its reward, with each critic's basis vector filled.
    fn noisy_trial(&mut self, mut normal: impl FnMut() -> f64) -> f64 {
        let b = &*self.task.basis;
        self.noise.draw(b, &self.m, &mut self.r_cmd, &mut normal);
        if let Some(cr) = &mut self.gamma_critic {
            // drawn after the means' normals: without it the streams are as they were
            let z = normal();
            let sigma = self.cfg.gamma_sigma;
            self.trial_log_gamma = self.log_gamma + sigma * z;
            cr.set_basis(&[z / sigma]); // the score of N(ln p, sigma^2) in ln p
        }
        let r = self.score_command();
        for cr in &mut self.critics {
            cr.fill_basis(&self.noise, b, self.cfg.gamma_d);
        }
        r
    }

    /// A trial's reward of the command in `r_cmd`: its modulation-only
    /// rollout scored by the task, with the dynamical-system term.
    fn score_command(&mut self) -> f64 {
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

    /// The reward of a trial whose command is the modulation of the means
    /// `theta` (K x s, row-major): with episode exploration, the NAC trial
    /// of exploration `theta - means` scores exactly this. What a
    /// black-box optimiser's sample costs.
    pub fn score(&mut self, theta: &[f64]) -> f64 {
        self.task.basis.modulation_into(theta, &mut self.r_cmd);
        self.score_command()
    }

    /// Takes `theta` as the means and runs the success test and the
    /// noise-free evaluation: (success, reward, DS test distance).
    pub fn test(&mut self, theta: &[f64]) -> (bool, f64, f64) {
        self.theta.copy_from_slice(theta);
        self.task.basis.modulation_into(&self.theta, &mut self.m);
        let success = self.success_test();
        let (r, ds) = self.evaluate();
        (success, r, ds)
    }

    /// The actor's step length for a settled critic (eq 30).
    fn step_scale(&self, cr: &Critic) -> f64 {
        let cfg = self.cfg;
        match cfg.step {
            StepRule::Plain => cfg.alpha_learn,
            StepRule::Fisher => {
                let wfw = cr.fisher_norm_sq();
                if wfw > 0.0 && wfw.is_finite() {
                    cfg.alpha_learn / (1.0 + cr.updates as f64 / cfg.step_decay) / wfw.sqrt()
                } else {
                    0.0
                }
            }
        }
    }

    /// Critics and actor for one trial of reward `r`; true if any mean moved.
    fn learn_from(&mut self, r: f64) -> bool {
        let s = self.task.basis.s;
        let (h, epsilon) = (self.cfg.h, self.cfg.epsilon);
        let mut moved = false;
        for i in 0..self.critics.len() {
            if !self.critics[i].observe(r, &mut self.scratch_l) {
                continue; // eq 29 has no solution this trial; keep gathering
            }
            if !self.critics[i].settled(h, epsilon) {
                self.critics[i].remember(h);
                continue;
            }
            let scale = self.step_scale(&self.critics[i]);
            let cr = &mut self.critics[i];
            let first = cr.first_component * s;
            let w = cr.gradient();
            for (t, wi) in self.theta[first..first + w.len()].iter_mut().zip(w) {
                *t += scale * wi; // eq 30
            }
            cr.updates += 1;
            cr.forget(self.cfg.beta_f);
            moved = true;
        }
        if let Some(mut cr) = self.gamma_critic.take() {
            if cr.observe(r, &mut self.scratch_l) {
                if cr.settled(h, epsilon) {
                    let scale = self.step_scale(&cr);
                    let (lo, hi) = crate::ds::POWER_RANGE;
                    self.log_gamma =
                        (self.log_gamma + scale * cr.gradient()[0]).clamp(lo.ln(), hi.ln());
                    cr.updates += 1;
                    cr.forget(self.cfg.beta_f);
                    moved = true;
                } else {
                    cr.remember(h);
                }
            }
            self.gamma_critic = Some(cr);
        }
        moved
    }

    /// One noisy trial from given standard normals (K*s for episode, N*s for
    /// step exploration) with the demonstrated means: the noisy command, its
    /// reward and each critic's basis vector. For checking against a reference.
    pub fn probe_trial(&mut self, normals: &[f64]) -> Result<Probe, Error> {
        if normals.len() != self.noise.n_normals() {
            return Err(invalid(format!(
                "normals must have {} values, got {}",
                self.noise.n_normals(),
                normals.len()
            )));
        }
        let mut it = normals.iter();
        let r = self.noisy_trial(|| *it.next().unwrap_or(&0.0));
        Ok((
            self.r_cmd.clone(),
            r,
            self.critics
                .iter()
                .map(|c| c.basis_vector().to_vec())
                .collect(),
        ))
    }
}

/// The most memory one learner's critics may take, bytes: their statistics
/// (`p^2` for `A`) and their window of `h` gradients (`h (p - 1)`) grow with
/// the settings, so a window or a component count far beyond any run is
/// refused here rather than aborting the process when it is allocated.
pub const MAX_LEARNER_BYTES: u128 = 1 << 30;

fn check_memory(groups: &[(usize, usize)], s: usize, h: usize) -> Result<(), Error> {
    let floats: u128 = groups
        .iter()
        .map(|&(_, count)| {
            let p = 1 + count as u128 * s as u128;
            p * p + h as u128 * (p - 1) + p * 4
        })
        .sum();
    let bytes = floats * 8;
    if bytes > MAX_LEARNER_BYTES {
        return Err(invalid(format!(
            "the critics of h = {h} over {} component group(s) of {s} joints would take {bytes} bytes; \
             at most {MAX_LEARNER_BYTES} (1 GiB) a learner",
            groups.len()
        )));
    }
    Ok(())
}

/// A tested path's last state: its settled tail's, when it has one.
fn last_state<'a>(path: &'a Trajectory, tail: &'a Trajectory) -> &'a [f64] {
    if tail.is_empty() {
        path.last()
    } else {
        tail.last()
    }
}
