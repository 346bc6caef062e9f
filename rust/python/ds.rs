//! Bindings of the dynamical system (eq 8-14).

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;

use super::robot::{PyRobot, PyScene};
use super::{choice, matrix, slice, slice2, to_py};
use crate::collision::ArmInScene;
use crate::ds::{self, DsParams, DynamicalSystem, JointLimits, Reach, Reaches, Unobstructed};

/// The modulated dynamical system (eq 8-14).
#[pyclass(name = "DynamicalSystem", module = "reachrl._core", frozen)]
pub(crate) struct PyDynamicalSystem {
    pub(crate) inner: DynamicalSystem,
}

/// The arm in its scene, checked against the system's joint count.
fn checker<'a>(
    ds: &DynamicalSystem,
    robot: Option<&'a PyRobot>,
    scene: Option<&'a PyScene>,
) -> PyResult<Option<ArmInScene<'a>>> {
    match (robot, scene) {
        (Some(robot), Some(scene)) => {
            if robot.arm.dof() != ds.dof() {
                return Err(PyValueError::new_err(format!(
                    "robot has {} joints but the dynamical system {}",
                    robot.arm.dof(),
                    ds.dof()
                )));
            }
            Ok(Some(robot.arm.checker(&scene.scene)))
        }
        (None, Some(_)) => Err(PyValueError::new_err(
            "a scene needs the robot whose links it tests",
        )),
        _ => Ok(None),
    }
}

fn contiguous<'a>(name: &str, a: &'a PyReadonlyArrayDyn<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be C-contiguous float64")))
}

#[pymethods]
impl PyDynamicalSystem {
    #[new]
    #[pyo3(signature = (alpha, beta, dt, duration, lower, upper, contact, gamma_power=ds::QUADRATIC, velocity_limits=None, acceleration_limits=None))]
    #[allow(clippy::too_many_arguments)] // the arguments are the Python call's
    fn new(
        alpha: f64,
        beta: f64,
        dt: f64,
        duration: f64,
        lower: Vec<f64>,
        upper: Vec<f64>,
        contact: &str,
        gamma_power: f64,
        velocity_limits: Option<Vec<f64>>,
        acceleration_limits: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let params = DsParams {
            alpha,
            beta,
            dt,
            duration,
            gamma_power,
        };
        let limits = JointLimits::new(lower, upper).map_err(to_py)?;
        let s = limits.dof();
        let mut inner = DynamicalSystem::new(params, limits, choice(contact)?).map_err(to_py)?;
        if velocity_limits.is_some() || acceleration_limits.is_some() {
            let unlimited = || vec![f64::INFINITY; s];
            let motion = ds::MotionLimits::new(
                velocity_limits.unwrap_or_else(unlimited),
                acceleration_limits.unwrap_or_else(unlimited),
            )
            .map_err(to_py)?;
            inner = inner.with_motion_limits(motion).map_err(to_py)?;
        }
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
    #[pyo3(signature = (start, goal, modulation, mode, robot = None, scene = None))]
    // The arguments are the Python call's.
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        start: PyReadonlyArray1<'py, f64>,
        goal: PyReadonlyArray1<'py, f64>,
        modulation: PyReadonlyArray2<'py, f64>,
        mode: &str,
        robot: Option<&PyRobot>,
        scene: Option<&PyScene>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let reach = Reach {
            start: slice("start", &start)?,
            goal: slice("goal", &goal)?,
            modulation: slice2("modulation", &modulation)?,
            mode: choice(mode)?,
        };
        let traj = match checker(&self.inner, robot, scene)? {
            Some(mut check) => self.inner.rollout(reach, &mut check),
            None => self.inner.rollout(reach, &mut Unobstructed),
        }
        .map_err(to_py)?;
        let (n, s) = (traj.len(), traj.dof);
        Ok((
            matrix(py, traj.positions, n, s)?,
            matrix(py, traj.velocities, n, s)?,
            PyArray1::from_vec(py, traj.blocked),
        ))
    }

    /// The tail that brings a movement to rest from state `x` at velocity
    /// `v`; returns (positions, velocities, blocked) of the tail.
    #[pyo3(signature = (x, v, goal, rest_speed, max_steps, robot = None, scene = None))]
    // The arguments are the Python call's.
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn settle<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        v: PyReadonlyArray1<'py, f64>,
        goal: PyReadonlyArray1<'py, f64>,
        rest_speed: f64,
        max_steps: usize,
        robot: Option<&PyRobot>,
        scene: Option<&PyScene>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let (x, v, goal) = (slice("x", &x)?, slice("v", &v)?, slice("goal", &goal)?);
        let tail = match checker(&self.inner, robot, scene)? {
            Some(mut check) => self
                .inner
                .settle(x, v, goal, rest_speed, max_steps, &mut check),
            None => self
                .inner
                .settle(x, v, goal, rest_speed, max_steps, &mut Unobstructed),
        }
        .map_err(to_py)?;
        let (n, s) = (tail.len(), self.inner.dof());
        Ok((
            matrix(py, tail.positions, n, s)?,
            matrix(py, tail.velocities, n, s)?,
            PyArray1::from_vec(py, tail.blocked),
        ))
    }

    /// Many rollouts with the GIL released: starts (M, s), goals (M, s) or
    /// (s,), modulations (M, N, s) or (N, s); returns positions (M, N, s)
    /// and blocked (M, N-1).
    #[pyo3(signature = (starts, goals, modulations, mode, robot = None, scene = None))]
    // The arguments are the Python call's.
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn rollout_many<'py>(
        &self,
        py: Python<'py>,
        starts: PyReadonlyArray2<'py, f64>,
        goals: PyReadonlyArrayDyn<'py, f64>,
        modulations: PyReadonlyArrayDyn<'py, f64>,
        mode: &str,
        robot: Option<&PyRobot>,
        scene: Option<&PyScene>,
    ) -> PyResult<(Bound<'py, PyArray3<f64>>, Bound<'py, PyArray2<bool>>)> {
        let (s, n) = (self.inner.dof(), self.inner.n_samples());
        let m = starts.shape()[0];
        let starts = slice2("starts", &starts)?.to_vec();
        let goals = contiguous("goals", &goals)?.to_vec();
        let modulations = contiguous("modulations", &modulations)?.to_vec();
        let reaches = Reaches {
            starts: &starts,
            goals: &goals,
            modulations: &modulations,
            mode: choice(mode)?,
        };
        let mut positions = filled(m.checked_mul(n * s), 0.0, "positions")?;
        let mut blocked = filled(m.checked_mul(n - 1), false, "blocked steps")?;
        let ds = &self.inner;
        let check = checker(ds, robot, scene)?;
        py.detach(|| match check {
            Some(mut check) => ds.rollout_many(reaches, &mut check, &mut positions, &mut blocked),
            None => ds.rollout_many(reaches, &mut Unobstructed, &mut positions, &mut blocked),
        })
        .map_err(to_py)?;
        Ok((
            PyArray1::from_vec(py, positions).reshape([m, n, s])?,
            PyArray1::from_vec(py, blocked).reshape([m, n - 1])?,
        ))
    }
}

/// `len` copies of `value`, or a MemoryError (not an abort) when the
/// count overflows or the allocation fails.
fn filled<T: Clone>(len: Option<usize>, value: T, what: &str) -> PyResult<Vec<T>> {
    let too_big =
        || PyMemoryError::new_err(format!("the rollouts' {what} would not fit in memory"));
    let len = len.ok_or_else(too_big)?;
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| too_big())?;
    v.resize(len, value);
    Ok(v)
}

/// Weight of the modulation at time t (eq 11, or the family member of exponent `power`).
#[pyfunction]
#[pyo3(signature = (t, duration, power=ds::QUADRATIC))]
pub(crate) fn gamma(t: f64, duration: f64, power: f64) -> PyResult<f64> {
    let (lo, hi) = ds::POWER_RANGE;
    if !(power.is_finite() && (lo..=hi).contains(&power)) {
        return Err(PyValueError::new_err(format!(
            "power must lie in [{lo}, {hi}], got {power}"
        )));
    }
    Ok(ds::gamma(t, duration, power))
}

/// Joint-limit factor L (eq 13-14).
#[pyfunction]
pub(crate) fn joint_limit_factor(q: f64, qmin: f64, qmax: f64) -> f64 {
    ds::joint_limit_factor(q, qmin, qmax)
}
