//! The pyo3 bindings: `reachrl._core`. These modules only convert arguments
//! and results and map [`Error`] to Python exceptions; every computation,
//! default and option name comes from the plain-Rust core.

mod batch;
mod ds;
mod nac;
mod robot;

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::ds::{Contact, DsParams, Mode};
use crate::kinematics::{IkOptions, PoseOptions, PostureOptions};
use crate::nac::{CriticKind, Exploration, LearnMode, NacConfig, Reward, StepRule, Stop};
use crate::options::{Choice, RewardKind};
use crate::Error;

pyo3::create_exception!(
    reachrl._core,
    URDFError,
    PyValueError,
    "A robot description that cannot be read or used."
);

pub(crate) fn to_py(err: Error) -> PyErr {
    match err {
        Error::InvalidArgument(m) => PyValueError::new_err(m),
        Error::Urdf(m) => URDFError::new_err(m),
    }
}

/// The option value named `value`, as a `ValueError` naming the field if unknown.
pub(crate) fn choice<T: Choice>(value: &str) -> PyResult<T> {
    T::parse(value).map_err(to_py)
}

pub(crate) fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a contiguous float64 array")))
}

pub(crate) fn slice2<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a C-contiguous float64 array")))
}

pub(crate) fn matrix<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, data).reshape([rows, cols])
}

/// The triangles (rows of three indices into `points`) of the convex hull
/// of `points` (n, 3).
#[pyfunction]
fn convex_hull(points: PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[u32; 3]>> {
    let flat = slice2("points", &points)?;
    if points.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "points must have shape (n, 3), got {:?}",
            points.shape()
        )));
    }
    let pts: Vec<nalgebra::Point3<f64>> = flat
        .chunks_exact(3)
        .map(|c| nalgebra::Point3::new(c[0], c[1], c[2]))
        .collect();
    if pts.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(PyValueError::new_err("points must be finite"));
    }
    crate::collision::hull_triangles(&pts).map_err(to_py)
}

/// Every default of the core, by section and field name, as the Python
/// package and the configuration files name them.
#[pyfunction]
fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    let n = NacConfig::default();
    let nac = PyDict::new(py);
    nac.set_item("exploration", n.exploration.name())?;
    nac.set_item("step", n.step.name())?;
    nac.set_item("critic", n.critic.name())?;
    nac.set_item("mode", n.mode.name())?;
    nac.set_item("stop", n.stop.name())?;
    nac.set_item("sigma_scale", n.sigma_scale)?;
    nac.set_item("sigma_min", n.sigma_min)?;
    nac.set_item("alpha_learn", n.alpha_learn)?;
    nac.set_item("step_decay", n.step_decay)?;
    nac.set_item("beta_f", n.beta_f)?;
    nac.set_item("h", n.h)?;
    nac.set_item("epsilon", n.epsilon)?;
    nac.set_item("success_distance", n.success_distance)?;
    nac.set_item("max_trials", n.max_trials)?;
    nac.set_item("gamma_d", n.gamma_d)?;
    nac.set_item("h_r", n.h_r)?;
    nac.set_item("epsilon_r", n.epsilon_r)?;
    nac.set_item("hand_tolerance", n.hand_tolerance)?;
    nac.set_item("clearance", n.clearance)?;
    nac.set_item("settle", n.settle)?;
    nac.set_item("ds_weight", n.ds_weight)?;
    nac.set_item("learn_gamma", n.learn_gamma)?;
    nac.set_item("gamma_sigma", n.gamma_sigma)?;
    // The contact term's weight belongs to the task's reward in the core;
    // Python sets it on the learner's settings beside c1-c3.
    nac.set_item("c4", crate::nac::DEFAULT_CONTACT_WEIGHT)?;
    out.set_item("nac", nac)?;

    let p = DsParams::default();
    let ds = PyDict::new(py);
    ds.set_item("alpha", p.alpha)?;
    ds.set_item("beta", p.beta)?;
    ds.set_item("dt", p.dt)?;
    ds.set_item("duration", p.duration)?;
    ds.set_item("gamma_power", p.gamma_power)?;
    ds.set_item("contact", Contact::OPTIONS[0].0)?;
    out.set_item("ds", ds)?;
    let settle = PyDict::new(py);
    settle.set_item("rest_speed", crate::ds::REST_SPEED)?;
    settle.set_item("max_time", crate::ds::MAX_SETTLE_TIME)?;
    out.set_item("settle", settle)?;

    let ik_dict = |o: &IkOptions| -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("tolerance", o.tolerance)?;
        d.set_item("max_iterations", o.max_iterations)?;
        d.set_item("damping", o.damping)?;
        d.set_item("restarts", o.restarts)?;
        Ok(d)
    };
    out.set_item("ik", ik_dict(&IkOptions::default())?)?;
    let posture = PostureOptions::default();
    let ikp = ik_dict(&posture.solver)?;
    ikp.del_item("restarts")?;
    ikp.set_item("gain", posture.gain)?;
    out.set_item("ik_posture", ikp)?;
    let pose = PoseOptions::default();
    let ikpose = ik_dict(&pose.solver)?;
    ikpose.set_item("angle_tolerance", pose.angle_tolerance)?;
    ikpose.set_item("orientation_weight", pose.orientation_weight)?;
    ikpose.set_item("gain", pose.gain)?;
    out.set_item("ik_pose", ikpose)?;

    let reward = PyDict::new(py);
    for (name, kind) in RewardKind::OPTIONS {
        reward.set_item(*name, Reward::default_weights(*kind).to_vec())?;
    }
    out.set_item("reward", reward)?;

    let bounds = PyDict::new(py);
    bounds.set_item("reward_weight", crate::nac::MAX_WEIGHT)?;
    bounds.set_item("min_size", crate::kinematics::MIN_SIZE)?;
    bounds.set_item("convergence_ds_weight", crate::nac::CONVERGENCE_DS_WEIGHT)?;
    bounds.set_item("ds_rl_sigma_min", crate::nac::DEFAULT_SIGMA_MIN)?;
    bounds.set_item("max_sigma_min", crate::nac::MAX_SIGMA_MIN)?;
    out.set_item("bounds", bounds)?;
    Ok(out)
}

/// The names every option takes, the default first.
#[pyfunction]
fn options(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    out.set_item(Exploration::FIELD, Exploration::names())?;
    out.set_item(StepRule::FIELD, StepRule::names())?;
    out.set_item(CriticKind::FIELD, CriticKind::names())?;
    out.set_item(LearnMode::FIELD, LearnMode::names())?;
    out.set_item(Stop::FIELD, Stop::names())?;
    out.set_item(Contact::FIELD, Contact::names())?;
    out.set_item("rollout_mode", Mode::names())?;
    out.set_item(RewardKind::FIELD, RewardKind::names())?;
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<ds::PyDynamicalSystem>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::PyScene>()?;
    m.add_class::<nac::PyNacConfig>()?;
    m.add_class::<nac::PyTask>()?;
    m.add_class::<nac::PyLearningResult>()?;
    m.add_class::<batch::PyBatchRun>()?;
    m.add_function(wrap_pyfunction!(nac::learn, m)?)?;
    m.add("URDFError", m.py().get_type::<URDFError>())?;
    m.add_function(wrap_pyfunction!(ds::gamma, m)?)?;
    m.add_function(wrap_pyfunction!(ds::joint_limit_factor, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add_function(wrap_pyfunction!(convex_hull, m)?)?;
    m.add_function(wrap_pyfunction!(options, m)?)?;
    Ok(())
}
