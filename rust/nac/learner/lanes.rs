//! A learner's lanes: the next jobs of its loop run ahead, side by side.
//!
//! The loop's work is a sequence: the success test after trial 1, trials
//! 2, 3, ..., and after each trial that moves the means a success test
//! again. Every piece but the next may be wasted (a trial that moves the
//! means, or a test that ends the run, makes the ones after it stale), yet
//! each is a pure function of the means and its trial's seed: a
//! [`Pipeline`] hands out the sequence as if nothing moved (an epoch) to
//! as many lanes as the learner has, each a rollout engine of its own,
//! and the learner takes the finished pieces in order. When a piece moves
//! the means, the learner starts a new epoch from the next piece and the
//! old epoch's stragglers are dropped.
//!
//! A piece lasts one rollout (tens of microseconds to milliseconds), too
//! short to hand to a sleeping thread: a parked rayon worker took from tens
//! of microseconds to 1.9 ms to wake on the project's VM (`cargo bench
//! --bench pool_wake`). So each helper stays on the pipeline for as long as
//! the learner runs, and the learner's own thread takes pieces too: it
//! never waits for a thread to wake, and with one thread, or busy workers,
//! it runs them all itself. Both wait for a piece by yielding their core,
//! not by spinning: a woken helper may land on the learner's own core, and
//! spinning there it took half of it (a box-task learn after 0.2 s idle
//! took 1.5x its time on one thread). Which lane runs a piece changes no result: a
//! rollout's verdicts depend on its own path alone (`Obstruction::begin_rollout`).

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, RwLock};

use rayon::{Scope, ThreadPool};

use super::lane::{Lane, Outcome};
use crate::ds::Trajectory;
use crate::nac::exploration::trial_seed;

/// The most lanes a learner takes, however many threads are free: pieces
/// run ahead past the next update of the means are wasted, and the
/// learners of the paper's tasks update every few to a few dozen trials.
pub const MAX_LANES: usize = 4;

/// How many pieces past the last one the learner took the lanes may run,
/// per lane. With one, a lane stood idle whenever the piece the learner
/// waited for was another's; with two, a box-task learner of 1 000 trials
/// on two lanes ran its rollouts 4-7 % faster (eight seeds, ds+rl and rl,
/// every seed faster), for the pieces more that an update drops. Measured
/// on two cores only: with four lanes an update drops up to seven pieces.
const AHEAD_PER_LANE: usize = 2;

/// A piece of the learner's loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Next {
    /// The success test after trial `trial` (trial 1's, or the one after
    /// the update that trial made), with the evaluation of the means.
    Test { trial: usize, evaluate: bool },
    /// A noisy trial.
    Trial(usize),
}

impl Next {
    /// The trial this piece belongs to.
    pub(super) fn trial(self) -> usize {
        match self {
            Next::Test { trial, .. } | Next::Trial(trial) => trial,
        }
    }
}

/// An epoch's sequence: its first piece, then the trials after it.
struct Plan {
    epoch: u32,
    first: Next,
    /// The means' modulation and `ln p` of this epoch.
    m: Vec<f64>,
    log_gamma: f64,
}

impl Plan {
    fn piece(&self, index: u32) -> Next {
        match index {
            0 => self.first,
            j => Next::Trial(self.first.trial() + j as usize),
        }
    }
}

/// A finished piece, as a lane left it.
pub(super) struct Finished {
    /// `(epoch << 32 | index) + 1` of the piece (0: none yet).
    key: u64,
    pub(super) outcome: Option<Outcome>,
    /// A trial's noise score and gamma normal (for the critics' bases).
    pub(super) score: Vec<f64>,
    pub(super) gamma_z: f64,
    /// A test's rollouts: the success test's, and the evaluation's.
    pub(super) test_traj: Trajectory,
    pub(super) traj: Trajectory,
}

/// A lane and the epoch whose means it holds.
struct Worker<'a> {
    lane: Lane<'a>,
    epoch: Option<u32>,
}

/// The shared state of a learner's lanes during a run.
pub(super) struct Pipeline<'a> {
    /// `epoch << 32 | index` of the next piece to hand out.
    cursor: AtomicU64,
    /// How many pieces of the current epoch the learner has taken: the
    /// lanes run at most [`AHEAD_PER_LANE`] pieces a lane further.
    taken: AtomicU32,
    plan: RwLock<Plan>,
    /// The finished pieces, piece `j` in `finished[j % len]` (a slot for
    /// each piece that may run ahead), and their keys (to wait on without
    /// the lock).
    finished: Vec<Mutex<Finished>>,
    ready: Vec<AtomicU64>,
    workers: Vec<Mutex<Worker<'a>>>,
    /// Set when the run ends (the helpers return) or a helper panicked.
    stop: AtomicBool,
    failed: AtomicBool,
    seed: u64,
    learner: u64,
    max_trials: usize,
}

fn key(epoch: u32, index: u32) -> u64 {
    ((epoch as u64) << 32) | index as u64
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // a piece that panicked leaves its buffers as the panic left it; the
    // panic itself reaches the learner (`failed`)
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl<'a> Pipeline<'a> {
    /// A pipeline over `lanes`, whose first epoch starts with `first` and
    /// the means of lane 0; trial `t` is seeded by `(seed, learner, t)`.
    pub(super) fn new(
        lanes: Vec<Lane<'a>>,
        first: Next,
        seed: u64,
        learner: u64,
        max_trials: usize,
    ) -> Self {
        let n = AHEAD_PER_LANE * lanes.len();
        let finished = (0..n)
            .map(|_| {
                let lane = &lanes[0];
                Mutex::new(Finished {
                    key: 0,
                    outcome: None,
                    score: lane.noise.score.clone(),
                    gamma_z: 0.0,
                    test_traj: lane.test_traj.clone(),
                    traj: lane.traj.clone(),
                })
            })
            .collect();
        let plan = Plan {
            epoch: 0,
            first,
            m: lanes[0].m.clone(),
            log_gamma: lanes[0].log_gamma,
        };
        Self {
            cursor: AtomicU64::new(0),
            taken: AtomicU32::new(0),
            plan: RwLock::new(plan),
            finished,
            ready: (0..n).map(|_| AtomicU64::new(0)).collect(),
            workers: lanes
                .into_iter()
                .map(|lane| {
                    Mutex::new(Worker {
                        lane,
                        epoch: Some(0),
                    })
                })
                .collect(),
            stop: AtomicBool::new(false),
            failed: AtomicBool::new(false),
            seed,
            learner,
            max_trials,
        }
    }

    pub(super) fn into_lanes(self) -> Vec<Lane<'a>> {
        self.workers
            .into_iter()
            .map(|w| w.into_inner().unwrap_or_else(|p| p.into_inner()).lane)
            .collect()
    }

    /// Lane 0, the learner's own (between its pieces).
    pub(super) fn own_lane(&self) -> impl std::ops::DerefMut<Target = Lane<'a>> + '_ {
        OwnLane(lock(&self.workers[0]))
    }

    /// Hands out the next piece to lane `i` and runs it; false if there was
    /// none to take (all handed out, or as far ahead as the lanes may run).
    fn work(&self, i: usize) -> bool {
        let ahead = self.finished.len() as u32;
        let (epoch, index, piece, mut w) = {
            let plan = self.plan.read().unwrap_or_else(|p| p.into_inner());
            let cursor = self.cursor.load(Ordering::Acquire);
            let (e, j) = ((cursor >> 32) as u32, cursor as u32);
            if e != plan.epoch || j >= self.taken.load(Ordering::Acquire) + ahead {
                return false;
            }
            let p = plan.piece(j);
            if p.trial() > self.max_trials
                || self
                    .cursor
                    .compare_exchange(cursor, key(e, j + 1), Ordering::AcqRel, Ordering::Relaxed)
                    .is_err()
            {
                return false;
            }
            let mut w = lock(&self.workers[i]);
            if w.epoch != Some(e) {
                w.lane.m.copy_from_slice(&plan.m);
                w.lane.log_gamma = plan.log_gamma;
                w.epoch = Some(e);
            }
            (e, j, p, w)
        };
        let outcome = match piece {
            Next::Test { evaluate, .. } => w.lane.test(evaluate),
            Next::Trial(t) => w.lane.trial(trial_seed(self.seed, self.learner, t as u64)),
        };
        let slot = index as usize % self.finished.len();
        let done = key(epoch, index) + 1;
        let mut f = lock(&self.finished[slot]);
        if f.key < done {
            // a straggler of an older epoch never hides a newer piece
            f.key = done;
            f.outcome = Some(outcome);
            match piece {
                Next::Trial(_) => {
                    f.score.copy_from_slice(&w.lane.noise.score);
                    f.gamma_z = w.lane.gamma_z;
                }
                Next::Test { evaluate, .. } => {
                    f.test_traj.copy_from(&w.lane.test_traj);
                    if evaluate {
                        f.traj.copy_from(&w.lane.traj);
                    }
                }
            }
            self.ready[slot].store(done, Ordering::Release);
        }
        true
    }

    /// The piece the learner takes next (index `index` of epoch `epoch`),
    /// once a lane has finished it; the learner's own lane works on the
    /// pieces ahead meanwhile. None when the sequence ends there
    /// (`max_trials`).
    pub(super) fn next_finished(
        &self,
        epoch: u32,
        index: u32,
    ) -> Option<(Next, MutexGuard<'_, Finished>)> {
        let piece = self
            .plan
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .piece(index);
        if piece.trial() > self.max_trials {
            return None;
        }
        let slot = index as usize % self.finished.len();
        let done = key(epoch, index) + 1;
        while self.ready[slot].load(Ordering::Acquire) != done {
            if self.failed.load(Ordering::Acquire) {
                panic!("a helper of the learner's lanes panicked");
            }
            if !self.work(0) {
                std::thread::yield_now();
            }
        }
        Some((piece, lock(&self.finished[slot])))
    }

    /// Marks `count` pieces of the current epoch as taken.
    pub(super) fn taken(&self, count: u32) {
        self.taken.store(count, Ordering::Release);
    }

    /// Starts epoch `epoch` with `first` and the means of `m` and `log_gamma`.
    pub(super) fn restart(&self, epoch: u32, first: Next, m: &[f64], log_gamma: f64) {
        let mut plan = self.plan.write().unwrap_or_else(|p| p.into_inner());
        plan.epoch = epoch;
        plan.first = first;
        plan.m.copy_from_slice(m);
        plan.log_gamma = log_gamma;
        self.taken.store(0, Ordering::Release);
        self.cursor.store(key(epoch, 0), Ordering::Release);
    }

    /// A helper's loop: runs pieces on lane `i` until the run ends.
    fn serve(&self, i: usize) {
        let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            while !self.stop.load(Ordering::Acquire) {
                if !self.work(i) {
                    std::thread::yield_now();
                }
            }
        }));
        if let Err(panic) = ran {
            self.failed.store(true, Ordering::Release);
            std::panic::resume_unwind(panic);
        }
    }
}

struct OwnLane<'g, 'a>(MutexGuard<'g, Worker<'a>>);

impl<'a> std::ops::Deref for OwnLane<'_, 'a> {
    type Target = Lane<'a>;
    fn deref(&self) -> &Lane<'a> {
        &self.0.lane
    }
}

impl<'a> std::ops::DerefMut for OwnLane<'_, 'a> {
    fn deref_mut(&mut self) -> &mut Lane<'a> {
        // the learner changes its lane's means itself: the next piece of an
        // epoch sets them again
        self.0.epoch = None;
        &mut self.0.lane
    }
}

/// Runs `body` on this thread with a helper spinning on each lane of
/// `pipeline` but the first, spawned on `pool` (None: the pool this thread
/// works for, or rayon's global one); the helpers stop when `body` returns
/// (or panics).
pub(super) fn with_helpers<R>(
    pool: Option<&ThreadPool>,
    pipeline: &Pipeline,
    body: impl FnOnce() -> R,
) -> R {
    if pipeline.workers.len() < 2 {
        return body();
    }
    /// Stops the helpers however `body` ends, so that the scope can close.
    struct Stop<'s>(&'s AtomicBool);
    impl Drop for Stop<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    // in place: the learner's own lane never waits for a worker to wake
    match pool {
        Some(pool) => pool.in_place_scope(|scope| {
            spawn_helpers(scope, pipeline);
            let _stop = Stop(&pipeline.stop);
            body()
        }),
        None => rayon::in_place_scope(|scope| {
            spawn_helpers(scope, pipeline);
            let _stop = Stop(&pipeline.stop);
            body()
        }),
    }
}

fn spawn_helpers<'s>(scope: &Scope<'s>, pipeline: &'s Pipeline) {
    for i in 1..pipeline.workers.len() {
        scope.spawn(move |_| pipeline.serve(i));
    }
}
