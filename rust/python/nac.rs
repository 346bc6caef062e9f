//! Bindings of the learner: its configuration, the task, one learner's run
//! and its typed result.

use std::sync::Arc;

use numpy::{
    PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::ds::PyDynamicalSystem;
use super::robot::{PyRobot, PyScene};
use super::{choice, matrix, slice, to_py};
use crate::batch::{self, Job};
use crate::collision::Scene;
use crate::ds::Trajectory;
use crate::nac::{
    self, Learner, LearningResult, ModulationBasis, NacConfig, Reward, RunRecord, Task,
};

/// Every constant of the learner; see reachrl.NACConfig.
#[pyclass(name = "NacConfig", module = "reachrl._core", frozen)]
pub(crate) struct PyNacConfig {
    pub(crate) inner: Arc<NacConfig>,
}

#[pymethods]
impl PyNacConfig {
    #[new]
    #[pyo3(signature = (*, exploration, step, critic, mode, stop, sigma_scale, sigma_min, alpha_learn, step_decay, beta_f, h, epsilon, success_distance, max_trials, gamma_d, h_r, epsilon_r, hand_tolerance, clearance, settle, ds_weight, learn_gamma, gamma_sigma))]
    // The arguments are the Python call's.
    #[allow(clippy::too_many_arguments)]
    fn new(
        exploration: &str,
        step: &str,
        critic: &str,
        mode: &str,
        stop: &str,
        sigma_scale: f64,
        sigma_min: Option<f64>,
        alpha_learn: f64,
        step_decay: f64,
        beta_f: f64,
        h: usize,
        epsilon: f64,
        success_distance: f64,
        max_trials: usize,
        gamma_d: f64,
        h_r: usize,
        epsilon_r: f64,
        hand_tolerance: Option<f64>,
        clearance: Option<f64>,
        settle: bool,
        ds_weight: Option<f64>,
        learn_gamma: bool,
        gamma_sigma: f64,
    ) -> PyResult<Self> {
        let cfg = NacConfig {
            exploration: choice(exploration)?,
            step: choice(step)?,
            critic: choice(critic)?,
            mode: choice(mode)?,
            stop: choice(stop)?,
            sigma_scale,
            sigma_min,
            alpha_learn,
            step_decay,
            beta_f,
            h,
            epsilon,
            success_distance,
            max_trials,
            gamma_d,
            h_r,
            epsilon_r,
            hand_tolerance,
            clearance,
            settle,
            ds_weight,
            learn_gamma,
            gamma_sigma,
        };
        cfg.validate().map_err(to_py)?;
        Ok(Self {
            inner: Arc::new(cfg),
        })
    }
}

/// A copy of a C-contiguous table of the given shape.
fn table(name: &str, a: &PyReadonlyArrayDyn<'_, f64>, shape: &[usize]) -> PyResult<Vec<f64>> {
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {shape:?}, got {:?}",
            a.shape()
        )));
    }
    Ok(a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be C-contiguous float64")))?
        .to_vec())
}

/// A learning problem (see reachrl.Task).
#[pyclass(name = "Task", module = "reachrl._core", frozen)]
pub(crate) struct PyTask {
    pub(crate) inner: Arc<Task>,
}

#[pymethods]
impl PyTask {
    #[new]
    #[pyo3(signature = (ds, robot, scene, h, c, sigma, mu, component_cov, start, goal, reward, weights, contact_weight))]
    // The arguments are the Python call's.
    #[allow(clippy::too_many_arguments)]
    fn new(
        ds: &PyDynamicalSystem,
        robot: Option<&PyRobot>,
        scene: Option<&PyScene>,
        h: PyReadonlyArrayDyn<'_, f64>,
        c: PyReadonlyArrayDyn<'_, f64>,
        sigma: PyReadonlyArrayDyn<'_, f64>,
        mu: PyReadonlyArrayDyn<'_, f64>,
        component_cov: PyReadonlyArrayDyn<'_, f64>,
        start: Vec<f64>,
        goal: Vec<f64>,
        reward: &str,
        weights: [f64; 3],
        contact_weight: f64,
    ) -> PyResult<Self> {
        if h.ndim() != 2 || mu.ndim() != 2 {
            return Err(PyValueError::new_err(
                "h must have shape (N, K) and mu (K, s)",
            ));
        }
        let (n, k) = (h.shape()[0], h.shape()[1]);
        let s = mu.shape()[1];
        let basis = ModulationBasis {
            n,
            k,
            s,
            h: table("h", &h, &[n, k])?,
            c: table("c", &c, &[n, k, s])?,
            sigma: table("sigma", &sigma, &[n, s, s])?,
            mu: table("mu", &mu, &[k, s])?,
            component_cov: table("component_cov", &component_cov, &[k, s, s])?,
        };
        let task = Task {
            ds: ds.inner.clone(),
            arm: robot.map(|r| r.arm.clone()),
            scene: scene
                .map(|s| s.scene.clone())
                .unwrap_or_else(|| Arc::new(Scene::empty())),
            basis: Arc::new(basis),
            start,
            goal,
            reward: Reward::of_kind(choice(reward)?, weights),
            contact_weight,
        };
        task.validate().map_err(to_py)?;
        Ok(Self {
            inner: Arc::new(task),
        })
    }

    /// One noisy trial from given standard normals: (command, reward, basis vectors).
    #[allow(clippy::type_complexity)]
    fn probe_trial<'py>(
        &self,
        py: Python<'py>,
        config: &PyNacConfig,
        normals: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        f64,
        Vec<Bound<'py, PyArray1<f64>>>,
    )> {
        let mut learner = Learner::new(&self.inner, &config.inner).map_err(to_py)?;
        let (cmd, r, phis) = learner
            .probe_trial(slice("normals", &normals)?)
            .map_err(to_py)?;
        let (n, s) = (self.inner.basis.n, self.inner.basis.s);
        Ok((
            matrix(py, cmd, n, s)?,
            r,
            phis.into_iter()
                .map(|p| PyArray1::from_vec(py, p))
                .collect(),
        ))
    }

    /// The rewards of P sets of means (P, K, s), scored in parallel with the GIL released.
    fn score_many<'py>(
        &self,
        py: Python<'py>,
        config: &PyNacConfig,
        means: PyReadonlyArray3<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let b = &self.inner.basis;
        let shape = means.shape();
        if shape[1] != b.k || shape[2] != b.s {
            return Err(PyValueError::new_err(format!(
                "means must have shape (P, {}, {}), got {shape:?}",
                b.k, b.s
            )));
        }
        let data = means
            .as_slice()
            .map_err(|_| PyValueError::new_err("means must be C-contiguous"))?
            .to_vec();
        let (t, c) = (self.inner.clone(), config.inner.clone());
        let scores = py
            .detach(move || nac::score_many(&t, &c, &data))
            .map_err(to_py)?;
        Ok(PyArray1::from_vec(py, scores))
    }

    /// The success test and noise-free evaluation of means (K, s): (success, reward, DS distance).
    fn test(
        &self,
        config: &PyNacConfig,
        means: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<(bool, f64, f64)> {
        let mut learner = Learner::new(&self.inner, &config.inner).map_err(to_py)?;
        let theta = self.means("means", &means)?;
        Ok(learner.test(&theta))
    }

    /// The result of a run another optimiser drove: the final rollouts of `means`.
    #[pyo3(signature = (config, means, success, rewards, evaluation_trials, evaluation_rewards, evaluation_ds_distances, trials, updates, wall_time))]
    #[allow(clippy::too_many_arguments)]
    fn result_of(
        &self,
        config: &PyNacConfig,
        means: PyReadonlyArray2<'_, f64>,
        success: bool,
        rewards: Vec<f64>,
        evaluation_trials: Vec<usize>,
        evaluation_rewards: Vec<f64>,
        evaluation_ds_distances: Vec<f64>,
        trials: usize,
        updates: usize,
        wall_time: f64,
    ) -> PyResult<PyLearningResult> {
        let learner = Learner::new(&self.inner, &config.inner).map_err(to_py)?;
        let theta = self.means("means", &means)?;
        let record = RunRecord {
            rewards,
            evaluations: evaluation_trials
                .into_iter()
                .zip(evaluation_rewards)
                .collect(),
            evaluation_ds_distances,
            trials,
            updates,
            wall_time,
        };
        let result = learner.result_of(&theta, success, record);
        Ok(PyLearningResult::new(result, &self.inner.basis))
    }
}

impl PyTask {
    /// A (K, s) table of finite means as the core's row-major vector.
    fn means(&self, name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<f64>> {
        let b = &self.inner.basis;
        if a.shape() != [b.k, b.s] {
            return Err(PyValueError::new_err(format!(
                "{name} must have shape ({}, {}), got {:?}",
                b.k,
                b.s,
                a.shape()
            )));
        }
        let v: Vec<f64> = a.as_array().iter().copied().collect();
        if v.iter().any(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("{name} must be finite")));
        }
        Ok(v)
    }
}

/// What one learner reports; see reachrl.LearningResult.
#[pyclass(name = "LearningResult", module = "reachrl._core", frozen)]
pub(crate) struct PyLearningResult {
    inner: LearningResult,
    /// Components K and joints s of the means.
    k: usize,
}

impl PyLearningResult {
    pub(crate) fn new(inner: LearningResult, basis: &ModulationBasis) -> Self {
        Self { inner, k: basis.k }
    }
}

fn positions<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix(py, t.positions.clone(), t.len(), t.dof)
}

fn velocities<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix(py, t.velocities.clone(), t.len(), t.dof)
}

fn hand<'py>(py: Python<'py>, h: &[f64]) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
    if h.is_empty() {
        Ok(None)
    } else {
        matrix(py, h.to_vec(), h.len() / 3, 3).map(Some)
    }
}

#[pymethods]
impl PyLearningResult {
    #[getter]
    fn success(&self) -> bool {
        self.inner.success
    }
    #[getter]
    fn trials(&self) -> usize {
        self.inner.trials
    }
    #[getter]
    fn updates(&self) -> usize {
        self.inner.updates
    }
    #[getter]
    fn rewards<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.rewards.clone())
    }
    #[getter]
    fn evaluation_trials<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(
            py,
            self.inner.evaluations.iter().map(|e| e.0 as i64).collect(),
        )
    }
    #[getter]
    fn evaluation_rewards<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.evaluations.iter().map(|e| e.1).collect())
    }
    #[getter]
    fn evaluation_ds_distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.evaluation_ds_distances.clone())
    }
    #[getter]
    fn means<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = self.inner.means.len() / self.k;
        matrix(py, self.inner.means.clone(), self.k, s)
    }
    #[getter]
    fn ds_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        positions(py, &self.inner.ds_trajectory)
    }
    #[getter]
    fn ds_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        velocities(py, &self.inner.ds_trajectory)
    }
    #[getter]
    fn ds_blocked<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.ds_trajectory.blocked.clone())
    }
    #[getter]
    fn modulation_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        positions(py, &self.inner.modulation_trajectory)
    }
    #[getter]
    fn modulation_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        velocities(py, &self.inner.modulation_trajectory)
    }
    #[getter]
    fn modulation_blocked<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.modulation_trajectory.blocked.clone())
    }
    #[getter]
    fn ds_hand<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        hand(py, &self.inner.ds_hand)
    }
    #[getter]
    fn modulation_hand<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        hand(py, &self.inner.modulation_hand)
    }
    #[getter]
    fn ds_clearance(&self) -> f64 {
        self.inner.ds_clearance
    }
    #[getter]
    fn modulation_clearance(&self) -> f64 {
        self.inner.modulation_clearance
    }
    #[getter]
    fn ds_distance(&self) -> f64 {
        self.inner.ds_distance
    }
    #[getter]
    fn modulation_distance(&self) -> f64 {
        self.inner.modulation_distance
    }
    #[getter]
    fn wall_time(&self) -> f64 {
        self.inner.wall_time
    }
    #[getter]
    fn gamma_power(&self) -> f64 {
        self.inner.gamma_power
    }
}

/// Runs one learner with the GIL released, on the calling thread with the
/// other threads of a pool of `threads` (None: one a core) as its lanes.
#[pyfunction]
#[pyo3(signature = (task, config, seed, learner, threads = None))]
pub(crate) fn learn(
    py: Python<'_>,
    task: &PyTask,
    config: &PyNacConfig,
    seed: u64,
    learner: u64,
    threads: Option<usize>,
) -> PyResult<PyLearningResult> {
    let job = Job {
        task: task.inner.clone(),
        config: config.inner.clone(),
        seed,
        learner,
    };
    let result = py
        .detach(move || batch::learn_alone(&job, threads))
        .map_err(to_py)?
        .ok_or_else(|| PyValueError::new_err("the learner stopped before its end"))?;
    Ok(PyLearningResult::new(result, &task.inner.basis))
}
