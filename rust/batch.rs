//! Many independent learners in parallel on a rayon pool.
//!
//! Each job carries its own seed and learner index, so its result is the same
//! whatever the thread count or the way jobs are split into batches. A batch
//! exposes its progress (trials done, learners finished) while it runs and
//! can be cancelled; finished learners' results are kept.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};

use crate::error::{invalid, Error};
use crate::nac::{Learner, LearningResult, NacConfig, Task, MAX_LANES};

/// One learner to run.
#[derive(Clone)]
pub struct Job {
    pub task: Arc<Task>,
    pub config: Arc<NacConfig>,
    pub seed: u64,
    pub learner: u64,
}

/// Runs one learner on the calling thread, the other threads of a kept
/// pool of `threads` (None: one a core) as the helpers of its lanes (up to
/// [`MAX_LANES`]); None if it stopped before its end. The result is the
/// same whatever the threads.
pub fn learn_alone(job: &Job, threads: Option<usize>) -> Result<Option<LearningResult>, Error> {
    let pool = pool(threads)?;
    let lanes = pool.current_num_threads().clamp(1, MAX_LANES);
    let learner = Learner::new(&job.task, &job.config)?.with_lanes(lanes, Some(pool))?;
    Ok(learner.run(
        job.seed,
        job.learner,
        &AtomicU64::new(0),
        &AtomicBool::new(false),
        None,
    ))
}

/// A value on a cache line of its own (128 bytes: two lines, for the
/// adjacent-line prefetcher), so that workers writing one counter do not
/// evict another that the others read.
#[repr(align(128))]
struct Padded<T>(T);

impl<T> std::ops::Deref for Padded<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

/// A batch of jobs with its shared progress counters and results.
pub struct Batch {
    jobs: Vec<Job>,
    trials_done: Padded<AtomicU64>,
    learners_done: Padded<AtomicUsize>,
    cancel: Padded<AtomicBool>,
    /// In a race: the smallest key of a success so far (`u64::MAX`: none yet).
    race: Option<Padded<AtomicU64>>,
    results: Mutex<Vec<Option<LearningResult>>>,
    /// Indices of finished learners not yet taken, in finishing order.
    finished: Mutex<Vec<usize>>,
}

impl Batch {
    /// Validates every job up front, so a bad one fails before any runs.
    pub fn new(jobs: Vec<Job>) -> Result<Self, Error> {
        // Each distinct (task, config) is built once: jobs sharing them (a
        // race, a sweep's runs) would only repeat the same checks.
        let mut checked = std::collections::HashSet::new();
        for (i, job) in jobs.iter().enumerate() {
            if !checked.insert((Arc::as_ptr(&job.task), Arc::as_ptr(&job.config))) {
                continue;
            }
            Learner::new(&job.task, &job.config)
                .map_err(|e| invalid(format!("learner {i}: {e}")))?;
        }
        let n = jobs.len();
        Ok(Self {
            jobs,
            trials_done: Padded(AtomicU64::new(0)),
            learners_done: Padded(AtomicUsize::new(0)),
            cancel: Padded(AtomicBool::new(false)),
            race: None,
            results: Mutex::new(vec![None; n]),
            finished: Mutex::new(Vec::new()),
        })
    }

    /// The jobs as a race: every learner stops once it can no longer be the
    /// success of fewest trials (ties to the lowest learner index); the
    /// winner's result is the same whatever the threads or the timing.
    pub fn racing(mut self) -> Result<Self, Error> {
        if let Some(j) = self.jobs.iter().find(|j| j.learner >= 1 << 32) {
            return Err(invalid(format!(
                "a race numbers its learners below 2^32, got learner {}",
                j.learner
            )));
        }
        self.race = Some(Padded(AtomicU64::new(u64::MAX)));
        Ok(self)
    }

    /// The winner of a race: the index of the finished success of fewest
    /// trials, ties to the lowest learner index (None: no success, or not a race).
    pub fn winner(&self) -> Option<usize> {
        let best = self.race.as_ref()?.load(Ordering::Relaxed);
        (best != u64::MAX).then(|| {
            self.jobs
                .iter()
                .position(|j| j.learner == (best & 0xffff_ffff))
                .unwrap_or(0)
        })
    }

    pub fn jobs(&self) -> &[Job] {
        &self.jobs
    }

    pub fn len(&self) -> usize {
        self.jobs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.jobs.is_empty()
    }

    /// Runs all jobs on `threads` worker threads (None: rayon's default
    /// count) and returns when they are done.
    pub fn run(&self, threads: Option<usize>) -> Result<(), Error> {
        pool(threads)?.install(|| self.run_here());
        Ok(())
    }

    /// Starts the jobs on `threads` worker threads and returns at once;
    /// `done` is called on a worker when they are done, with the message of
    /// a learner's panic if one panicked.
    pub fn spawn(
        self: Arc<Self>,
        threads: Option<usize>,
        done: impl FnOnce(Result<(), String>) + Send + 'static,
    ) -> Result<(), Error> {
        pool(threads)?.spawn(move || {
            // rayon aborts the process on a panic in a spawned job: catch it
            let outcome =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.run_here()));
            done(outcome.map_err(|p| {
                p.downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "a learner panicked".into())
            }));
        });
        Ok(())
    }

    /// The jobs on the current rayon pool.
    fn run_here(&self) {
        // Threads beyond one a learner become lanes that run its next trials
        // ahead (a lone `learn` on two threads); the result is the same.
        let lanes = (rayon::current_num_threads() / self.jobs.len().max(1)).clamp(1, MAX_LANES);
        // One stealable task per learner: learners take from milliseconds to
        // seconds, and rayon's default chunks would leave a thread idle behind
        // a chunk of slow ones.
        self.jobs
            .par_iter()
            .enumerate()
            .with_max_len(1)
            .for_each(|(i, job)| {
                if self.cancel.load(Ordering::Relaxed) {
                    return;
                }
                // Validated in `new`, so building the learner cannot fail here.
                let learner =
                    Learner::new(&job.task, &job.config).and_then(|l| l.with_lanes(lanes, None));
                if let Ok(learner) = learner {
                    let race = self.race.as_ref().map(|r| &r.0);
                    let result =
                        learner.run(job.seed, job.learner, &self.trials_done, &self.cancel, race);
                    if let Some(result) = result {
                        self.results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(result);
                        self.finished
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .push(i);
                        self.learners_done.fetch_add(1, Ordering::Relaxed);
                    }
                }
            })
    }

    pub fn trials_done(&self) -> u64 {
        self.trials_done.load(Ordering::Relaxed)
    }

    pub fn learners_done(&self) -> usize {
        self.learners_done.load(Ordering::Relaxed)
    }

    /// Asks running learners to stop after their current trial; learners not
    /// yet started are skipped. Finished results stay.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Takes the results in input order (None for learners that did not
    /// finish or were already taken).
    pub fn take_results(&self) -> Vec<Option<LearningResult>> {
        self.finished
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clear();
        let mut results = self.results.lock().unwrap_or_else(|p| p.into_inner());
        results.iter_mut().map(Option::take).collect()
    }

    /// Takes the results finished since the last call, with their indices.
    pub fn take_finished(&self) -> Vec<(usize, LearningResult)> {
        let indices = std::mem::take(&mut *self.finished.lock().unwrap_or_else(|p| p.into_inner()));
        let mut results = self.results.lock().unwrap_or_else(|p| p.into_inner());
        indices
            .into_iter()
            .filter_map(|i| results[i].take().map(|r| (i, r)))
            .collect()
    }
}

/// The worker pool of `threads` threads (None: rayon's default count),
/// started on first use and kept for the next batch: a race of a few
/// milliseconds would otherwise spend a good part of them starting threads.
/// Pools are kept per process: a child forked from this one (a process
/// pool's worker) inherits them without their threads, and starts its own.
pub fn pool(threads: Option<usize>) -> Result<Arc<ThreadPool>, Error> {
    if threads == Some(0) {
        // rayon would read 0 as its default count
        return Err(invalid("threads must be at least 1 (None: one a core)"));
    }
    /// The process the pools were started in, and the pools by thread count.
    struct Pools(u32, Vec<(Option<usize>, Arc<ThreadPool>)>);
    static POOLS: Mutex<Pools> = Mutex::new(Pools(0, Vec::new()));
    let mut guard = POOLS.lock().unwrap_or_else(|p| p.into_inner());
    let Pools(owner, pools) = &mut *guard;
    if *owner != std::process::id() {
        // the parent's pools have no threads here; dropping one would
        // signal workers that do not exist, so they are forgotten
        std::mem::take(pools).into_iter().for_each(std::mem::forget);
        *owner = std::process::id();
    }
    if let Some((_, pool)) = pools.iter().find(|(t, _)| *t == threads) {
        return Ok(pool.clone());
    }
    let mut builder = ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t);
    }
    let pool = Arc::new(
        builder
            .build()
            .map_err(|e| invalid(format!("cannot start worker threads: {e}")))?,
    );
    pools.push((threads, pool.clone()));
    Ok(pool)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nac::{LearnMode, Stop};

    fn task(goal: [f64; 2]) -> Arc<Task> {
        let mut task = crate::nac::tests::toy_task();
        task.goal = goal.to_vec();
        Arc::new(task)
    }

    fn jobs() -> Vec<Job> {
        let cfg = Arc::new(NacConfig {
            mode: LearnMode::Rl,
            ..NacConfig::default()
        });
        (0..6)
            .map(|i| Job {
                task: task([0.2 + 0.1 * i as f64, 0.6]),
                config: cfg.clone(),
                seed: 11,
                learner: i,
            })
            .collect()
    }

    fn run(jobs: Vec<Job>, threads: usize) -> Vec<LearningResult> {
        let batch = Batch::new(jobs).unwrap();
        batch.run(Some(threads)).unwrap();
        batch
            .take_results()
            .into_iter()
            .map(|r| r.unwrap())
            .collect()
    }

    #[test]
    fn results_do_not_depend_on_threads_or_splits() {
        let one = run(jobs(), 1);
        let two = run(jobs(), 2);
        let mut split = run(jobs()[..2].to_vec(), 2);
        split.extend(run(jobs()[2..].to_vec(), 1));
        for ((a, b), c) in one.iter().zip(&two).zip(&split) {
            assert_eq!(a.rewards, b.rewards);
            assert_eq!(a.means, b.means);
            assert_eq!(a.rewards, c.rewards);
            assert!(a.success);
        }
    }

    #[test]
    fn finished_results_can_be_taken_as_they_come() {
        let batch = Batch::new(jobs()).unwrap();
        batch.run(Some(2)).unwrap();
        let mut got: Vec<usize> = batch.take_finished().into_iter().map(|(i, _)| i).collect();
        got.sort();
        assert_eq!(got, (0..6).collect::<Vec<_>>());
        assert!(batch.take_finished().is_empty());
        assert!(batch.take_results().iter().all(|r| r.is_none()));
    }

    #[test]
    fn a_race_is_won_by_the_fewest_trials_whatever_the_threads() {
        let all = run(jobs(), 1);
        let key = |r: &LearningResult, i: usize| crate::nac::race_key(r.trials, i as u64);
        let expected = (0..all.len()).min_by_key(|&i| key(&all[i], i)).unwrap();
        for threads in [1, 2, 3] {
            let batch = Batch::new(jobs()).unwrap().racing().unwrap();
            batch.run(Some(threads)).unwrap();
            let winner = batch.winner().unwrap();
            assert_eq!(winner, expected);
            let results = batch.take_results();
            let won = results[winner].as_ref().unwrap();
            assert_eq!(won.rewards, all[winner].rewards);
            assert_eq!(won.means, all[winner].means);
        }
    }

    #[test]
    fn a_race_winner_under_the_convergence_stop_learns_on_to_its_stop() {
        let with_stop = |stop| {
            let mut jobs = jobs();
            // the reward pinned: each stop has its own default DS weight
            let cfg = Arc::new(NacConfig {
                stop,
                ds_weight: Some(1.0),
                ..(*jobs[0].config).clone()
            });
            jobs.iter_mut().for_each(|j| j.config = cfg.clone());
            jobs
        };
        // Up to its first success a learner runs the same trials under either stop
        // (with the same reward).
        let first = run(with_stop(Stop::Distance), 1);
        let key = |r: &LearningResult, i: usize| crate::nac::race_key(r.trials, i as u64);
        let expected = (0..first.len()).min_by_key(|&i| key(&first[i], i)).unwrap();
        let alone = run(with_stop(Stop::Convergence), 1);
        for threads in [1, 2] {
            let batch = Batch::new(with_stop(Stop::Convergence))
                .unwrap()
                .racing()
                .unwrap();
            batch.run(Some(threads)).unwrap();
            assert_eq!(batch.winner(), Some(expected));
            let results = batch.take_results();
            let won = results[expected]
                .as_ref()
                .expect("the winner's result is kept");
            assert!(
                won.trials > first[expected].trials,
                "it learned past its success"
            );
            assert_eq!(won.rewards, alone[expected].rewards);
            assert_eq!(won.means, alone[expected].means);
        }
    }

    #[test]
    fn zero_threads_is_an_error_not_all_cores() {
        let err = pool(Some(0)).expect_err("refused");
        assert!(
            err.to_string().contains("threads must be at least 1"),
            "{err}"
        );
        let job = jobs().remove(0);
        assert!(learn_alone(&job, Some(0)).is_err());
    }

    #[test]
    fn cancel_skips_the_rest() {
        let batch = Batch::new(jobs()).unwrap();
        batch.cancel();
        batch.run(Some(1)).unwrap();
        assert_eq!(batch.learners_done(), 0);
        assert!(batch.take_results().iter().all(|r| r.is_none()));
    }
}
