//! The pyo3 bindings: `reachrl._core`. This module only converts arguments
//! and results and maps [`Error`] to Python exceptions; every computation is
//! delegated to the plain-Rust core.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::ds::{self, Contact, DsParams, DynamicalSystem, JointLimits, Mode, Unobstructed};
use crate::Error;

fn to_py(err: Error) -> PyErr {
    match err {
        Error::InvalidArgument(m) | Error::Urdf(m) => PyValueError::new_err(m),
    }
}

fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a contiguous float64 array")))
}

fn slice2<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a C-contiguous float64 array")))
}

fn parse_mode(mode: &str) -> PyResult<Mode> {
    match mode {
        "ds" => Ok(Mode::Ds),
        "modulation" => Ok(Mode::Modulation),
        _ => Err(PyValueError::new_err(format!(
            "mode must be 'ds' or 'modulation', got {mode:?}"
        ))),
    }
}

fn parse_contact(contact: &str) -> PyResult<Contact> {
    match contact {
        "slide" => Ok(Contact::Slide),
        "freeze" => Ok(Contact::Freeze),
        _ => Err(PyValueError::new_err(format!(
            "contact must be 'slide' or 'freeze', got {contact:?}"
        ))),
    }
}

fn matrix<'py>(py: Python<'py>, data: Vec<f64>, rows: usize, cols: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, data).reshape([rows, cols])
}

/// The modulated dynamical system (eq 8-14).
#[pyclass(name = "DynamicalSystem", module = "reachrl._core", frozen)]
struct PyDynamicalSystem {
    inner: DynamicalSystem,
}

#[pymethods]
impl PyDynamicalSystem {
    #[new]
    #[pyo3(signature = (alpha, beta, dt, duration, lower, upper, contact = "slide"))]
    fn new(
        alpha: f64,
        beta: f64,
        dt: f64,
        duration: f64,
        lower: Vec<f64>,
        upper: Vec<f64>,
        contact: &str,
    ) -> PyResult<Self> {
        let params = DsParams {
            alpha,
            beta,
            dt,
            duration,
        };
        let limits = JointLimits::new(lower, upper).map_err(to_py)?;
        let inner = DynamicalSystem::new(params, limits, parse_contact(contact)?).map_err(to_py)?;
        Ok(Self { inner })
    }

    #[getter]
    fn n_samples(&self) -> usize {
        self.inner.n_samples()
    }

    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// Roll out from rest at `start`; returns (positions, velocities, blocked).
    #[pyo3(signature = (start, goal, modulation, mode = "ds"))]
    #[allow(clippy::type_complexity)]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        start: PyReadonlyArray1<'py, f64>,
        goal: PyReadonlyArray1<'py, f64>,
        modulation: PyReadonlyArray2<'py, f64>,
        mode: &str,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let mode = parse_mode(mode)?;
        let traj = self
            .inner
            .rollout(
                slice("start", &start)?,
                slice("goal", &goal)?,
                slice2("modulation", &modulation)?,
                mode,
                &mut Unobstructed,
            )
            .map_err(to_py)?;
        let (n, s) = (traj.len(), traj.dof);
        Ok((
            matrix(py, traj.positions, n, s)?,
            matrix(py, traj.velocities, n, s)?,
            PyArray1::from_vec(py, traj.blocked),
        ))
    }
}

/// Weight of the modulation at time t (eq 11).
#[pyfunction]
fn gamma(t: f64, duration: f64) -> f64 {
    ds::gamma(t, duration)
}

/// Joint-limit factor L (eq 13-14).
#[pyfunction]
fn joint_limit_factor(q: f64, qmin: f64, qmax: f64) -> f64 {
    ds::joint_limit_factor(q, qmin, qmax)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDynamicalSystem>()?;
    m.add_function(wrap_pyfunction!(gamma, m)?)?;
    m.add_function(wrap_pyfunction!(joint_limit_factor, m)?)?;
    Ok(())
}
