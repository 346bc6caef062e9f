//! A learner's run: its trials until a stop (the paper's success within
//! `d` of the goal, the reward-convergence criterion, `max_trials`, a
//! cancel request or a lost race), then the final rollouts of the learned
//! means and the result.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{Command, Learner, Record};
use crate::ds::Mode;
use crate::error::Error;
use crate::nac::config::{LearnMode, NacConfig, Stop};
use crate::nac::exploration::trial_seed;
use crate::nac::result::LearningResult;
use crate::nac::task::Task;

impl Learner<'_> {
    /// Learn until success, `max_trials`, reward convergence (if chosen) or a
    /// cancel request. In a race (`race`: the smallest [`race_key`] of a
    /// success so far, shared by the racing learners) the learner also
    /// stops once it can no longer win: when its next trial's key exceeds
    /// that bound. The winner, the success of fewest trials (ties to the
    /// lowest learner index), is never stopped, so it does not depend on
    /// timing. None when stopped: a result nobody keeps needs no final
    /// rollouts (a race's losers would otherwise hold up its answer).
    pub fn run(
        mut self,
        seed: u64,
        learner: u64,
        progress: &AtomicU64,
        cancel: &AtomicBool,
        race: Option<&AtomicU64>,
    ) -> Option<LearningResult> {
        let clock = Instant::now();
        let cfg = self.cfg;
        let mut log = Log {
            rewards: Vec::with_capacity(cfg.max_trials.min(100_000)),
            evaluations: Vec::new(),
            evaluation_ds_distances: Vec::new(),
            trials: 1,
            updates: 0,
        };
        // Trial 1: the demonstrated means, no noise.
        let mut success = self.success_test();
        let (r1, ds1) = self.evaluate();
        // Whether the buffers hold both rollouts of the current means (a
        // success test and its evaluation since the last noisy trial).
        let mut evaluated = true;
        log.rewards.push(r1);
        log.record(1, r1, ds1);
        // A success's key, published to the race. The key of this learner's
        // first success is kept: once it leads the race, it goes on to its
        // own stop (the convergence stop learns past success).
        let won = |trials: usize| {
            let key = race_key(trials, learner);
            if let Some(best) = race {
                best.fetch_min(key, Ordering::Relaxed);
            }
            key
        };
        let mut first_success = success.then(|| won(1));
        // Progress is shared by every worker: published in batches so the
        // counter's cache line is not passed between cores every trial.
        let mut unpublished = 1u64;
        let stop_on_success = cfg.stop == Stop::Distance;
        if !(success && stop_on_success) {
            for trial in 2..=cfg.max_trials {
                let lost = race.is_some_and(|best| {
                    let best = best.load(Ordering::Relaxed);
                    first_success != Some(best) && race_key(trial, learner) > best
                });
                if lost || cancel.load(Ordering::Relaxed) {
                    progress.fetch_add(unpublished, Ordering::Relaxed);
                    return None;
                }
                log.trials = trial;
                evaluated = false;
                let mut rng = ChaCha8Rng::seed_from_u64(trial_seed(seed, learner, trial as u64));
                let r = self.noisy_trial(|| rng.sample(StandardNormal));
                log.rewards.push(r);
                let moved = self.learn_from(r);
                unpublished += 1;
                if unpublished == PUBLISH_EVERY {
                    progress.fetch_add(unpublished, Ordering::Relaxed);
                    unpublished = 0;
                }
                if !moved {
                    continue;
                }
                log.updates += 1;
                self.task.basis.modulation_into(&self.theta, &mut self.m);
                success = self.success_test();
                if success && first_success.is_none() {
                    first_success = Some(won(trial));
                }
                if success && stop_on_success {
                    let (r, ds) = self.evaluate();
                    log.record(trial, r, ds);
                    evaluated = true;
                    break;
                }
                if cfg.stop == Stop::Convergence {
                    let (r, ds) = self.evaluate();
                    log.record(trial, r, ds);
                    evaluated = true;
                    if converged(&log.evaluations, cfg.h_r, cfg.epsilon_r) {
                        break;
                    }
                }
            }
        }
        progress.fetch_add(unpublished, Ordering::Relaxed);
        Some(self.finish(success, log, clock, evaluated))
    }

    /// The final rollouts of the learned means, and the result. `evaluated`:
    /// the success test and the evaluation of these means left both
    /// rollouts in the buffers (the same commands, the same trajectories).
    fn finish(
        mut self,
        success: bool,
        log: Log,
        clock: Instant,
        evaluated: bool,
    ) -> LearningResult {
        let (ds_trajectory, modulation_trajectory) = if evaluated {
            match self.cfg.mode {
                LearnMode::DsRl => (self.test_traj.clone(), self.traj.clone()),
                LearnMode::Rl => (self.traj.clone(), self.test_traj.clone()),
            }
        } else {
            self.task.basis.modulation_into(&self.theta, &mut self.m);
            self.rollout(Mode::Ds, Command::Means, Record::Test);
            let ds_trajectory = self.test_traj.clone();
            self.rollout(Mode::Modulation, Command::Means, Record::Test);
            (ds_trajectory, self.test_traj.clone())
        };
        let ds_hand = self.scene.hand_path(&ds_trajectory);
        let modulation_hand = self.scene.hand_path(&modulation_trajectory);
        let ds_clearance = self.scene.clearance(&ds_trajectory);
        let modulation_clearance = self.scene.clearance(&modulation_trajectory);
        let goal = &self.task.goal;
        LearningResult {
            success,
            trials: log.trials,
            updates: log.updates,
            rewards: log.rewards,
            evaluations: log.evaluations,
            evaluation_ds_distances: log.evaluation_ds_distances,
            means: self.theta.clone(),
            ds_distance: ds_trajectory.final_distance(goal),
            modulation_distance: modulation_trajectory.final_distance(goal),
            ds_trajectory,
            modulation_trajectory,
            ds_hand,
            modulation_hand,
            ds_clearance,
            modulation_clearance,
            wall_time: clock.elapsed().as_secs_f64(),
            gamma_power: self.ds.params.gamma_power,
        }
    }

    /// The result of a run that another optimiser drove over this task:
    /// the final rollouts of `theta` and the record it kept.
    pub fn result_of(mut self, theta: &[f64], success: bool, record: RunRecord) -> LearningResult {
        self.theta.copy_from_slice(theta);
        let log = Log {
            rewards: record.rewards,
            evaluations: record.evaluations,
            evaluation_ds_distances: record.evaluation_ds_distances,
            trials: record.trials,
            updates: record.updates,
        };
        let mut result = self.finish(success, log, Instant::now(), false);
        result.wall_time = record.wall_time;
        result
    }
}

/// Trials a learner runs between two updates of the shared progress counter.
const PUBLISH_EVERY: u64 = 64;

/// What another optimiser recorded of its run, for [`Learner::result_of`].
pub struct RunRecord {
    pub rewards: Vec<f64>,
    pub evaluations: Vec<(usize, f64)>,
    pub evaluation_ds_distances: Vec<f64>,
    pub trials: usize,
    pub updates: usize,
    pub wall_time: f64,
}

/// What a run records as it goes.
struct Log {
    rewards: Vec<f64>,
    evaluations: Vec<(usize, f64)>,
    evaluation_ds_distances: Vec<f64>,
    trials: usize,
    updates: usize,
}

impl Log {
    /// An evaluation of the means: its trial, reward and DS test distance.
    fn record(&mut self, trial: usize, reward: f64, ds_distance: f64) {
        self.evaluations.push((trial, reward));
        self.evaluation_ds_distances.push(ds_distance);
    }
}

/// The reward-convergence criterion: the mean `|R_u - R_{u-tau}|` over
/// `tau = 1..window` of the latest evaluations is below `epsilon`.
fn converged(evaluations: &[(usize, f64)], window: usize, epsilon: f64) -> bool {
    let n = evaluations.len();
    if n <= window {
        return false;
    }
    let last = evaluations[n - 1].1;
    let mean: f64 = evaluations[n - 1 - window..n - 1]
        .iter()
        .map(|(_, r)| (last - r).abs())
        .sum::<f64>()
        / window as f64;
    mean < epsilon
}

/// Runs one learner (index `learner` of its batch) to the end; None if
/// `cancel` stopped it.
pub fn learn(
    task: &Task,
    cfg: &NacConfig,
    seed: u64,
    learner: u64,
    progress: &AtomicU64,
    cancel: &AtomicBool,
) -> Result<Option<LearningResult>, Error> {
    Ok(Learner::new(task, cfg)?.run(seed, learner, progress, cancel, None))
}

/// The order of a race's successes: fewer trials first, then the lower
/// learner index (learner indices of a race are below 2^32).
pub fn race_key(trials: usize, learner: u64) -> u64 {
    ((trials as u64) << 32) | (learner & 0xffff_ffff)
}
