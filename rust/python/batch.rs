//! Bindings of a batch of learners running in parallel on a background
//! rayon pool, with progress, cancellation and results as they finish.

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::nac::{PyLearningResult, PyNacConfig, PyTask};
use super::to_py;
use crate::batch::{Batch, Job};
use crate::Error;

#[pyclass(name = "BatchRun", module = "reachrl._core", frozen)]
pub(crate) struct PyBatchRun {
    batch: Arc<Batch>,
    handle: Mutex<Option<JoinHandle<Result<(), Error>>>>,
    /// Set, and signalled, when the workers are done: `wait` returns at once
    /// rather than at its next poll (a race of milliseconds would wait for it).
    done: Arc<(Mutex<bool>, Condvar)>,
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
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1"));
        }
        let runner = batch.clone();
        let done = Arc::new((Mutex::new(false), Condvar::new()));
        let signal = done.clone();
        let handle = std::thread::spawn(move || {
            let outcome = runner.run(threads);
            let (flag, cv) = &*signal;
            *flag.lock().unwrap_or_else(|p| p.into_inner()) = true;
            cv.notify_all();
            outcome
        });
        Ok(Self {
            batch,
            handle: Mutex::new(Some(handle)),
            done,
        })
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
        self.handle
            .lock()
            .map(|h| h.as_ref().is_none_or(|h| h.is_finished()))
            .unwrap_or(true)
    }

    /// Waits up to `timeout` seconds (GIL released); true when the batch has finished.
    fn wait(&self, py: Python<'_>, timeout: f64) -> bool {
        let deadline = Instant::now() + Duration::from_secs_f64(timeout.max(0.0));
        py.detach(|| {
            let (flag, cv) = &*self.done;
            let mut finished = flag.lock().unwrap_or_else(|p| p.into_inner());
            while !*finished {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return self.is_done();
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
        let handle = self
            .handle
            .lock()
            .map_err(|_| PyValueError::new_err("batch state poisoned"))?
            .take();
        if let Some(h) = handle {
            py.detach(|| h.join())
                .map_err(|_| PyValueError::new_err("a learner thread panicked"))?
                .map_err(to_py)?;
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
