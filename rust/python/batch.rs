//! Bindings of a batch of learners running in parallel on a kept rayon
//! pool, with progress, cancellation and results as they finish.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::nac::{PyLearningResult, PyNacConfig, PyTask};
use super::to_py;
use crate::batch::{Batch, Job};

/// How the workers ended: None while they run, else Ok or a learner's panic.
type Outcome = Mutex<Option<Result<(), String>>>;

#[pyclass(name = "BatchRun", module = "reachrl._core", frozen)]
pub(crate) struct PyBatchRun {
    batch: Arc<Batch>,
    /// Set, and signalled, when the workers are done, with a learner's
    /// panic if one panicked: `wait` returns at once rather than at its next
    /// poll (a race of milliseconds would wait for it).
    done: Arc<(Outcome, Condvar)>,
}

#[pymethods]
impl PyBatchRun {
    #[new]
    #[pyo3(signature = (tasks, configs, seeds, learners, threads = None, race = false))]
    fn new(
        tasks: Vec<PyRef<'_, PyTask>>,
        configs: Vec<PyRef<'_, PyNacConfig>>,
        seeds: Vec<u64>,
        learners: Vec<u64>,
        threads: Option<usize>,
        race: bool,
    ) -> PyResult<Self> {
        let n = tasks.len();
        if configs.len() != n || seeds.len() != n || learners.len() != n {
            return Err(PyValueError::new_err(format!(
                "tasks, configs, seeds and learners must have one entry per learner ({n}), got {}, {}, {}",
                configs.len(),
                seeds.len(),
                learners.len()
            )));
        }
        let jobs = (0..n)
            .map(|i| Job {
                task: tasks[i].inner.clone(),
                config: configs[i].inner.clone(),
                seed: seeds[i],
                learner: learners[i],
            })
            .collect();
        let mut batch = Batch::new(jobs).map_err(to_py)?;
        if race {
            batch = batch.racing().map_err(to_py)?;
        }
        let batch = Arc::new(batch);
        let done = Arc::new((Mutex::new(None), Condvar::new()));
        let signal = done.clone();
        batch
            .clone()
            .spawn(threads, move |outcome| {
                let (flag, cv) = &*signal;
                *flag.lock().unwrap_or_else(|p| p.into_inner()) = Some(outcome);
                cv.notify_all();
            })
            .map_err(to_py)?;
        Ok(Self { batch, done })
    }

    fn __len__(&self) -> usize {
        self.batch.len()
    }

    #[getter]
    fn trials_done(&self) -> u64 {
        self.batch.trials_done()
    }

    #[getter]
    fn learners_done(&self) -> usize {
        self.batch.learners_done()
    }

    fn is_done(&self) -> bool {
        self.done.0.lock().map(|d| d.is_some()).unwrap_or(true)
    }

    /// Waits up to `timeout` seconds (GIL released); true when the batch has finished.
    fn wait(&self, py: Python<'_>, timeout: f64) -> bool {
        let deadline = Instant::now() + Duration::from_secs_f64(timeout.max(0.0));
        py.detach(|| {
            let (flag, cv) = &*self.done;
            let mut finished = flag.lock().unwrap_or_else(|p| p.into_inner());
            while finished.is_none() {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return false;
                }
                finished = cv
                    .wait_timeout(finished, left)
                    .unwrap_or_else(|p| p.into_inner())
                    .0;
            }
            true
        })
    }

    fn cancel(&self) {
        self.batch.cancel();
    }

    /// A race's winner: the index of the success of fewest trials (ties to
    /// the lowest learner), once the batch is done; None without a success.
    fn winner(&self) -> Option<usize> {
        self.batch.winner()
    }

    /// Results finished since the last call, as (index, result) pairs.
    fn take_finished(&self) -> Vec<(usize, PyLearningResult)> {
        let jobs = self.batch.jobs();
        self.batch
            .take_finished()
            .into_iter()
            .map(|(i, r)| (i, PyLearningResult::new(r, &jobs[i].task.basis)))
            .collect()
    }

    /// Waits for the workers to end and returns the results not taken yet,
    /// as (index, result) pairs.
    fn join(&self, py: Python<'_>) -> PyResult<Vec<(usize, PyLearningResult)>> {
        let outcome = py.detach(|| {
            let (flag, cv) = &*self.done;
            let mut finished = flag.lock().unwrap_or_else(|p| p.into_inner());
            while finished.is_none() {
                finished = cv.wait(finished).unwrap_or_else(|p| p.into_inner());
            }
            finished.clone()
        });
        if let Some(Err(panic)) = outcome {
            return Err(PyValueError::new_err(format!(
                "a learner panicked: {panic}"
            )));
        }
        let jobs = self.batch.jobs();
        Ok(self
            .batch
            .take_results()
            .into_iter()
            .enumerate()
            .filter_map(|(i, r)| r.map(|r| (i, PyLearningResult::new(r, &jobs[i].task.basis))))
            .collect::<Vec<_>>())
    }
}
