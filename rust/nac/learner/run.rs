//! A learner's run: its trials until a stop (the paper's success within
//! `d` of the goal, the reward-convergence criterion, `max_trials`, a
//! cancel request or a lost race), then the final rollouts of the learned
//! means and the result.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use super::lane::{Command, Outcome, Record};
use super::lanes::{with_helpers, Next, Pipeline};
use super::Learner;
use crate::ds::Mode;
use crate::error::Error;
use crate::nac::config::{LearnMode, NacConfig, Stop};
use crate::nac::result::LearningResult;
use crate::nac::task::Task;

/// How a run's loop ended.
enum End {
    /// At a stop: the last test's verdict, and whether lane 0's buffers
    /// hold the success test and the evaluation of the final means.
    Stopped { success: bool, evaluated: bool },
    /// Cancelled, or out of a race it can no longer win.
    Dropped,
}

impl<'a> Learner<'a> {
    /// Learn until success, `max_trials`, reward convergence (if chosen) or a
    /// cancel request. In a race (`race`: the smallest [`race_key`] of a
    /// success so far, shared by the racing learners) the learner also
    /// stops once it can no longer win: when its next trial's key exceeds
    /// that bound. The winner, the success of fewest trials (ties to the
    /// lowest learner index), is never stopped, so it does not depend on
    /// timing. None when stopped: a result nobody keeps needs no final
    /// rollouts (a race's losers would otherwise hold up its answer).
    ///
    /// With several lanes ([`Self::with_lanes`]) the loop's next pieces
    /// run ahead, side by side, as if no trial moved the means and no test
    /// ended the run (`lanes`); the learner takes their outcomes in order
    /// and drops those after the first that did. Trial `t` draws its noise
    /// from its own seed, so the outcomes it takes are the ones a single
    /// lane finds.
    pub fn run(
        mut self,
        seed: u64,
        learner: u64,
        progress: &AtomicU64,
        cancel: &AtomicBool,
        race: Option<&AtomicU64>,
    ) -> Option<LearningResult> {
        let clock = Instant::now();
        let mut log = Log {
            rewards: Vec::with_capacity(self.cfg.max_trials.min(100_000)),
            evaluations: Vec::new(),
            evaluation_ds_distances: Vec::new(),
            trials: 1,
            updates: 0,
        };
        let first = Next::Test {
            trial: 1,
            evaluate: true,
        };
        let lanes = std::mem::take(&mut self.lanes);
        let pipeline = Pipeline::new(lanes, first, seed, learner, self.cfg.max_trials);
        let helpers = self.helpers.clone();
        let end = with_helpers(helpers.as_deref(), &pipeline, || {
            self.pieces(&pipeline, &mut log, learner, progress, cancel, race)
        });
        self.lanes = pipeline.into_lanes();
        match end {
            End::Stopped { success, evaluated } => {
                Some(self.finish(success, log, clock, evaluated))
            }
            End::Dropped => None,
        }
    }

    /// The loop of trials and tests, taking the pipeline's pieces in order.
    fn pieces(
        &mut self,
        pipeline: &Pipeline,
        log: &mut Log,
        learner: u64,
        progress: &AtomicU64,
        cancel: &AtomicBool,
        race: Option<&AtomicU64>,
    ) -> End {
        let cfg = self.cfg;
        let stop_on_success = cfg.stop == Stop::Distance;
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
        let mut first_success = None;
        let mut success = false;
        // Whether lane 0 holds both rollouts of the current means (a success
        // test and its evaluation since the last noisy trial).
        let mut evaluated = false;
        // Progress is shared by every worker: published in batches so the
        // counter's cache line is not passed between cores every trial.
        let mut unpublished = 1u64;
        let (mut epoch, mut index) = (0u32, 0u32);
        let end = loop {
            let Some((piece, done)) = pipeline.next_finished(epoch, index) else {
                break End::Stopped { success, evaluated };
            };
            index += 1;
            match (piece, done.outcome) {
                (
                    Next::Test { trial, .. },
                    Some(Outcome::Tested {
                        success: s,
                        evaluation,
                    }),
                ) => {
                    success = s;
                    if success && first_success.is_none() {
                        first_success = Some(won(trial));
                    }
                    let ends = success && stop_on_success;
                    if evaluation.is_some() || ends {
                        // the final means' rollouts, for the result
                        let mut own = pipeline.own_lane();
                        self.set_means(&mut own);
                        own.test_traj.copy_from(&done.test_traj);
                        let (r, ds) = match evaluation {
                            Some(e) => {
                                own.traj.copy_from(&done.traj);
                                e
                            }
                            None => own.evaluate(),
                        };
                        if trial == 1 {
                            log.rewards.push(r);
                        }
                        log.record(trial, r, ds);
                        evaluated = true;
                    }
                    if ends
                        || (trial > 1
                            && cfg.stop == Stop::Convergence
                            && converged(&log.evaluations, cfg.h_r, cfg.epsilon_r))
                    {
                        break End::Stopped { success, evaluated };
                    }
                }
                (Next::Trial(trial), Some(Outcome::Scored(r))) => {
                    let lost = race.is_some_and(|best| {
                        let best = best.load(Ordering::Relaxed);
                        first_success != Some(best) && race_key(trial, learner) > best
                    });
                    if lost || cancel.load(Ordering::Relaxed) {
                        break End::Dropped;
                    }
                    log.trials = trial;
                    evaluated = false;
                    log.rewards.push(r);
                    self.fill_bases(&done.score, done.gamma_z);
                    drop(done);
                    let moved = self.learn_from(r);
                    unpublished += 1;
                    if unpublished == PUBLISH_EVERY {
                        progress.fetch_add(unpublished, Ordering::Relaxed);
                        unpublished = 0;
                    }
                    if moved {
                        // the pieces run ahead used the old means
                        log.updates += 1;
                        let mut own = pipeline.own_lane();
                        self.set_means(&mut own);
                        (epoch, index) = (epoch + 1, 0);
                        let first = Next::Test {
                            trial,
                            evaluate: cfg.stop == Stop::Convergence,
                        };
                        pipeline.restart(epoch, first, &own.m, own.log_gamma);
                        continue;
                    }
                }
                _ => unreachable!("a piece's outcome answers its job"),
            }
            pipeline.taken(index);
        };
        progress.fetch_add(unpublished, Ordering::Relaxed);
        end
    }

    /// The final rollouts of the learned means, and the result. `evaluated`:
    /// lane 0's buffers hold the success test and the evaluation of these
    /// means (the same commands, the same trajectories).
    fn finish(
        mut self,
        success: bool,
        log: Log,
        clock: Instant,
        evaluated: bool,
    ) -> LearningResult {
        let mode = self.cfg.mode;
        let mut lanes = std::mem::take(&mut self.lanes);
        let lane = &mut lanes[0];
        let (ds_trajectory, modulation_trajectory) = if evaluated {
            match mode {
                LearnMode::DsRl => (lane.test_traj.clone(), lane.traj.clone()),
                LearnMode::Rl => (lane.traj.clone(), lane.test_traj.clone()),
            }
        } else {
            self.set_means(lane);
            lane.rollout(Mode::Ds, Command::Means, Record::Test);
            let ds_trajectory = lane.test_traj.clone();
            lane.rollout(Mode::Modulation, Command::Means, Record::Test);
            (ds_trajectory, lane.test_traj.clone())
        };
        let (ds_hand, ds_clearance) = lane.scene.hand_path_and_clearance(&ds_trajectory);
        let (modulation_hand, modulation_clearance) =
            lane.scene.hand_path_and_clearance(&modulation_trajectory);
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
            gamma_power: lane.gamma_power(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nac::learner::MAX_LANES;
    use crate::nac::tests::toy_task;

    fn run_on(task: &Task, cfg: &NacConfig, lanes: usize, threads: usize) -> LearningResult {
        let pool = crate::batch::pool(Some(threads)).unwrap();
        let learner = Learner::new(task, cfg)
            .unwrap()
            .with_lanes(lanes, Some(pool))
            .unwrap();
        learner
            .run(5, 2, &AtomicU64::new(0), &AtomicBool::new(false), None)
            .expect("nothing stops it")
    }

    #[test]
    fn a_learner_learns_the_same_on_any_lanes_and_threads() {
        let task = toy_task();
        let configs = [
            NacConfig {
                mode: LearnMode::Rl,
                ..NacConfig::default()
            },
            NacConfig::default(),
            NacConfig {
                mode: LearnMode::Rl,
                stop: Stop::Convergence,
                max_trials: 400,
                ..NacConfig::default()
            },
            NacConfig {
                learn_gamma: true,
                ds_weight: Some(0.5),
                max_trials: 300,
                success_distance: 1e-9,
                ..NacConfig::default()
            },
            NacConfig {
                max_trials: 3,
                ..NacConfig::default()
            },
        ];
        for cfg in &configs {
            let one = run_on(&task, cfg, 1, 1);
            assert!(
                one.updates > 0 || cfg.max_trials == 3,
                "{cfg:?}: nothing learned"
            );
            for (lanes, threads) in [(2, 1), (2, 2), (3, 2), (4, 3)] {
                let other = run_on(&task, cfg, lanes, threads);
                let what = format!("{lanes} lanes on {threads} threads, {cfg:?}");
                assert_eq!(
                    (other.success, other.trials, other.updates),
                    (one.success, one.trials, one.updates),
                    "{what}"
                );
                assert_eq!(other.rewards, one.rewards, "{what}");
                assert_eq!(other.evaluations, one.evaluations, "{what}");
                assert_eq!(other.means, one.means, "{what}");
                assert_eq!(other.ds_trajectory, one.ds_trajectory, "{what}");
                assert_eq!(
                    other.modulation_trajectory, one.modulation_trajectory,
                    "{what}"
                );
                assert_eq!(other.gamma_power, one.gamma_power, "{what}");
            }
        }
    }

    #[test]
    fn lanes_beyond_the_bound_are_an_error() {
        let task = toy_task();
        let cfg = NacConfig::default();
        for lanes in [0, MAX_LANES + 1] {
            let err = Learner::new(&task, &cfg)
                .unwrap()
                .with_lanes(lanes, None)
                .err()
                .expect("refused");
            assert!(err.to_string().contains("lanes"), "{err}");
        }
    }
}
