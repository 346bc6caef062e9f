//! The pyo3 bindings: `reachrl._core`. This module only converts arguments
//! and results and maps [`Error`] to Python exceptions; every computation is
//! delegated to the plain-Rust core.

use std::sync::Arc;

use nalgebra::{Isometry3, Vector3};
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::Mutex;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::batch::{Batch, Job};
use crate::nac::{
    self, Critic, Exploration, LearnMode, Learner, LearnerResult, ModulationBasis, NacConfig,
    Reward, StepRule, Stop, Task,
};

use crate::collision::{Arm, Body, Scene};
use crate::ds::{self, Contact, DsParams, DynamicalSystem, JointLimits, Mode, Unobstructed};
use crate::kinematics::{Chain, ChainSpec, IkOptions, Primitive, HOAP3_URDF};
use crate::Error;

pyo3::create_exception!(
    _core,
    URDFError,
    PyValueError,
    "A robot description that cannot be read or used."
);

fn to_py(err: Error) -> PyErr {
    match err {
        Error::InvalidArgument(m) => PyValueError::new_err(m),
        Error::Urdf(m) => URDFError::new_err(m),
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
    choice(
        "mode",
        mode,
        &[("ds", Mode::Ds), ("modulation", Mode::Modulation)],
    )
}

fn parse_contact(contact: &str) -> PyResult<Contact> {
    choice(
        "contact",
        contact,
        &[("slide", Contact::Slide), ("freeze", Contact::Freeze)],
    )
}

fn matrix<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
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
    #[pyo3(signature = (start, goal, modulation, mode = "ds", robot = None, scene = None))]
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
        let mode = parse_mode(mode)?;
        let (start, goal, modulation) = (
            slice("start", &start)?,
            slice("goal", &goal)?,
            slice2("modulation", &modulation)?,
        );
        let traj = match (robot, scene) {
            (Some(robot), Some(scene)) => {
                if robot.arm.dof() != self.inner.dof() {
                    return Err(PyValueError::new_err(format!(
                        "robot has {} joints but the dynamical system {}",
                        robot.arm.dof(),
                        self.inner.dof()
                    )));
                }
                let mut check = robot.arm.checker(&scene.scene);
                self.inner
                    .rollout(start, goal, modulation, mode, &mut check)
            }
            (None, Some(_)) => {
                return Err(PyValueError::new_err(
                    "a scene needs the robot whose links it tests",
                ))
            }
            _ => self
                .inner
                .rollout(start, goal, modulation, mode, &mut Unobstructed),
        }
        .map_err(to_py)?;
        let (n, s) = (traj.len(), traj.dof);
        Ok((
            matrix(py, traj.positions, n, s)?,
            matrix(py, traj.velocities, n, s)?,
            PyArray1::from_vec(py, traj.blocked),
        ))
    }

    /// Many rollouts with the GIL released: starts (M, s), goals (M, s) or
    /// (s,), modulations (M, N, s) or (N, s); returns positions (M, N, s)
    /// and blocked (M, N-1).
    #[pyo3(signature = (starts, goals, modulations, mode = "ds", robot = None, scene = None))]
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
        let mode = parse_mode(mode)?;
        let (s, n) = (self.inner.dof(), self.inner.n_samples());
        let m = starts.shape()[0];
        let starts = slice2("starts", &starts)?.to_vec();
        let goals = goals
            .as_slice()
            .map_err(|_| PyValueError::new_err("goals must be C-contiguous float64"))?
            .to_vec();
        let mods = modulations
            .as_slice()
            .map_err(|_| PyValueError::new_err("modulations must be C-contiguous float64"))?
            .to_vec();
        let mut positions = vec![0.0; m * n * s];
        let mut blocked = vec![false; m * (n - 1)];
        let ds = &self.inner;
        let result = match (robot, scene) {
            (Some(robot), Some(scene)) => {
                if robot.arm.dof() != s {
                    return Err(PyValueError::new_err(format!(
                        "robot has {} joints but the dynamical system {s}",
                        robot.arm.dof()
                    )));
                }
                let (arm, sc) = (robot.arm.clone(), scene.scene.clone());
                py.detach(|| {
                    let mut check = arm.checker(&sc);
                    ds.rollout_many(
                        &starts,
                        &goals,
                        &mods,
                        mode,
                        &mut check,
                        &mut positions,
                        &mut blocked,
                    )
                })
            }
            (None, Some(_)) => {
                return Err(PyValueError::new_err(
                    "a scene needs the robot whose links it tests",
                ))
            }
            _ => py.detach(|| {
                ds.rollout_many(
                    &starts,
                    &goals,
                    &mods,
                    mode,
                    &mut Unobstructed,
                    &mut positions,
                    &mut blocked,
                )
            }),
        };
        result.map_err(to_py)?;
        Ok((
            PyArray1::from_vec(py, positions).reshape([m, n, s])?,
            PyArray1::from_vec(py, blocked).reshape([m, n - 1])?,
        ))
    }
}

fn homogeneous(iso: &Isometry3<f64>) -> Vec<f64> {
    iso.to_homogeneous().transpose().as_slice().to_vec()
}

fn rows<'a>(
    name: &str,
    a: &'a PyReadonlyArray2<'_, f64>,
    cols: usize,
) -> PyResult<(usize, &'a [f64])> {
    let shape = a.shape();
    if shape[1] != cols {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (M, {cols}), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    Ok((shape[0], slice2(name, a)?))
}

/// A serial chain from a URDF with its links' collision shapes.
#[pyclass(name = "Robot", module = "reachrl._core", frozen)]
struct PyRobot {
    arm: Arc<Arm>,
}

impl PyRobot {
    fn build(
        text: &str,
        base_link: Option<String>,
        tip_link: Option<String>,
        tip_offset: [f64; 3],
        ignore_meshes: bool,
    ) -> PyResult<Self> {
        let spec = ChainSpec {
            base_link,
            tip_link,
            tip_offset,
            ignore_meshes,
        };
        let chain = Chain::from_urdf_str(text, &spec).map_err(to_py)?;
        Ok(Self {
            arm: Arc::new(Arm::new(chain).map_err(to_py)?),
        })
    }

    /// `query` applied to each row of an (M, dof) array.
    fn per_config<'py, T: numpy::Element>(
        &self,
        py: Python<'py>,
        qs: &PyReadonlyArray2<'py, f64>,
        query: impl Fn(&[f64]) -> Result<T, Error>,
    ) -> PyResult<Bound<'py, PyArray1<T>>> {
        let (_, data) = rows("q", qs, self.arm.dof())?;
        let out: Result<Vec<T>, Error> = data.chunks(self.arm.dof()).map(query).collect();
        Ok(PyArray1::from_vec(py, out.map_err(to_py)?))
    }

    fn q<'a>(&self, q: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
        let q = slice("q", q)?;
        self.arm.chain.check_q(q).map_err(to_py)?;
        Ok(q)
    }
}

#[pymethods]
impl PyRobot {
    #[staticmethod]
    #[pyo3(signature = (text, base_link = None, tip_link = None, tip_offset = [0.0, 0.0, 0.0], ignore_meshes = false))]
    fn from_urdf_string(
        text: &str,
        base_link: Option<String>,
        tip_link: Option<String>,
        tip_offset: [f64; 3],
        ignore_meshes: bool,
    ) -> PyResult<Self> {
        Self::build(text, base_link, tip_link, tip_offset, ignore_meshes)
    }

    #[staticmethod]
    fn hoap3_urdf() -> &'static str {
        HOAP3_URDF
    }

    #[getter]
    fn name(&self) -> String {
        self.arm.chain.name.clone()
    }

    #[getter]
    fn dof(&self) -> usize {
        self.arm.dof()
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.arm.chain.joint_names()
    }

    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.arm
            .chain
            .links
            .iter()
            .map(|l| l.name.clone())
            .collect()
    }

    #[getter]
    fn collision_links(&self) -> Vec<String> {
        self.arm.collision_links()
    }

    #[getter]
    fn ignored_mesh_links(&self) -> Vec<String> {
        self.arm.chain.ignored_mesh_links.clone()
    }

    #[getter]
    fn lower(&self) -> Vec<f64> {
        self.arm.chain.lower.clone()
    }

    #[getter]
    fn upper(&self) -> Vec<f64> {
        self.arm.chain.upper.clone()
    }

    #[getter]
    fn tip_offset(&self) -> [f64; 3] {
        self.arm.chain.tip_offset.into()
    }

    /// The 4 x 4 pose of the hand frame.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pose = self.arm.chain.fk(self.q(&q)?).map_err(to_py)?;
        matrix(py, homogeneous(&pose), 4, 4)
    }

    /// 4 x 4 world poses of every link of the chain, base first.
    fn link_poses<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let poses = self.arm.chain.link_poses(self.q(&q)?).map_err(to_py)?;
        let flat: Vec<f64> = poses.iter().flat_map(homogeneous).collect();
        PyArray1::from_vec(py, flat).reshape([poses.len(), 4, 4])
    }

    /// Hand points of many configurations, (M, dof) -> (M, 3).
    fn hand_positions<'py>(
        &self,
        py: Python<'py>,
        qs: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (m, data) = rows("q", &qs, self.arm.dof())?;
        let chain = &self.arm.chain;
        let mut poses = vec![Isometry3::identity(); chain.links.len()];
        let mut out = Vec::with_capacity(3 * m);
        for q in data.chunks(chain.dof()) {
            chain.check_q(q).map_err(to_py)?;
            chain.link_poses_into(q, &mut poses);
            out.extend_from_slice(chain.hand_pose_from(&poses).translation.vector.as_slice());
        }
        matrix(py, out, m, 3)
    }

    /// The 3 x dof position Jacobian of the hand point.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let jac = self.arm.chain.jacobian(self.q(&q)?).map_err(to_py)?;
        matrix(py, jac, 3, self.arm.dof())
    }

    /// Damped least-squares IK: (q, reached, residual, iterations).
    #[pyo3(signature = (target, q0, tolerance = 1e-5, max_iterations = 200, damping = 1e-3, restarts = 16))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target: [f64; 3],
        q0: PyReadonlyArray1<'py, f64>,
        tolerance: f64,
        max_iterations: usize,
        damping: f64,
        restarts: usize,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, bool, f64, usize)> {
        if !(tolerance > 0.0 && damping >= 0.0) {
            return Err(PyValueError::new_err(
                "tolerance must be positive and damping non-negative",
            ));
        }
        let opts = IkOptions {
            tolerance,
            max_iterations,
            damping,
            restarts,
        };
        let sol = self
            .arm
            .chain
            .ik(&target, self.q(&q0)?, &opts)
            .map_err(to_py)?;
        Ok((
            PyArray1::from_vec(py, sol.q),
            sol.reached,
            sol.residual,
            sol.iterations,
        ))
    }

    /// IK resolving redundancy toward `rest`: (q, reached, residual, iterations).
    #[pyo3(signature = (target, q0, rest, gain = 0.2, tolerance = 1e-6, max_iterations = 500, damping = 1e-3))]
    #[allow(clippy::too_many_arguments)]
    fn ik_posture<'py>(
        &self,
        py: Python<'py>,
        target: [f64; 3],
        q0: PyReadonlyArray1<'py, f64>,
        rest: PyReadonlyArray1<'py, f64>,
        gain: f64,
        tolerance: f64,
        max_iterations: usize,
        damping: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, bool, f64, usize)> {
        if !(tolerance > 0.0 && damping >= 0.0) {
            return Err(PyValueError::new_err(
                "tolerance must be positive and damping non-negative",
            ));
        }
        let opts = IkOptions {
            tolerance,
            max_iterations,
            damping,
            restarts: 0,
        };
        let sol = self
            .arm
            .chain
            .ik_posture(&target, self.q(&q0)?, slice("rest", &rest)?, gain, &opts)
            .map_err(to_py)?;
        Ok((
            PyArray1::from_vec(py, sol.q),
            sol.reached,
            sol.residual,
            sol.iterations,
        ))
    }

    /// Whether each configuration (M, dof) touches an obstacle of the scene.
    fn in_collision<'py>(
        &self,
        py: Python<'py>,
        qs: PyReadonlyArray2<'py, f64>,
        scene: &PyScene,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        self.per_config(py, &qs, |q| self.arm.in_collision(q, &scene.scene))
    }

    /// Smallest link-obstacle distance of each configuration (M, dof).
    fn distance<'py>(
        &self,
        py: Python<'py>,
        qs: PyReadonlyArray2<'py, f64>,
        scene: &PyScene,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.per_config(py, &qs, |q| self.arm.distance(q, &scene.scene))
    }

    /// Whether each configuration's hand point is inside a forbidden volume.
    fn hand_in_forbidden<'py>(
        &self,
        py: Python<'py>,
        qs: PyReadonlyArray2<'py, f64>,
        scene: &PyScene,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        self.per_config(py, &qs, |q| self.arm.hand_in_forbidden(q, &scene.scene))
    }

    /// (link, obstacle) pairs in contact at one configuration.
    fn touches(
        &self,
        q: PyReadonlyArray1<'_, f64>,
        scene: &PyScene,
    ) -> PyResult<Vec<(String, String)>> {
        let touches = self.arm.touches(self.q(&q)?, &scene.scene).map_err(to_py)?;
        Ok(touches.into_iter().map(|t| (t.link, t.obstacle)).collect())
    }
}

type BodySpec = (String, String, Vec<f64>, [f64; 3], [f64; 3]);

fn body(spec: &BodySpec) -> PyResult<Body> {
    let (name, kind, dims, center, rpy) = spec;
    let need = |n: usize| -> PyResult<()> {
        if dims.len() == n {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!(
                "{kind} {name:?} needs {n} dimensions, got {}",
                dims.len()
            )))
        }
    };
    let shape = match kind.as_str() {
        "box" => {
            need(3)?;
            Primitive::Box {
                half_extents: Vector3::new(dims[0], dims[1], dims[2]) * 0.5,
            }
        }
        "sphere" => {
            need(1)?;
            Primitive::Sphere { radius: dims[0] }
        }
        "cylinder" => {
            need(2)?;
            Primitive::Cylinder {
                radius: dims[0],
                length: dims[1],
            }
        }
        "capsule" => {
            need(2)?;
            Primitive::Capsule {
                radius: dims[0],
                length: dims[1],
            }
        }
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown shape kind {other:?}"
            )))
        }
    };
    Body::new(name.clone(), shape, *center, *rpy)
        .map_err(|e| PyValueError::new_err(format!("{kind} {name:?}: {e}")))
}

/// Obstacles and forbidden volumes: each (name, kind, dims, center, rpy).
#[pyclass(name = "Scene", module = "reachrl._core", frozen)]
struct PyScene {
    scene: Arc<Scene>,
}

#[pymethods]
impl PyScene {
    #[new]
    #[pyo3(signature = (obstacles, forbidden))]
    fn new(obstacles: Vec<BodySpec>, forbidden: Vec<BodySpec>) -> PyResult<Self> {
        let obs: PyResult<Vec<Body>> = obstacles.iter().map(body).collect();
        let forb: PyResult<Vec<Body>> = forbidden.iter().map(body).collect();
        let scene = Scene::new(&obs?, &forb?).map_err(to_py)?;
        Ok(Self {
            scene: Arc::new(scene),
        })
    }

    fn in_forbidden(&self, point: [f64; 3]) -> bool {
        self.scene.in_forbidden(&point.into())
    }
}

fn choice<T: Copy>(name: &str, value: &str, options: &[(&str, T)]) -> PyResult<T> {
    options
        .iter()
        .find(|(k, _)| *k == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = options.iter().map(|(k, _)| *k).collect();
            PyValueError::new_err(format!("{name} must be one of {names:?}, got {value:?}"))
        })
}

/// Every constant of the learner (SPEC 4); see reachrl.NACConfig.
#[pyclass(name = "NacConfig", module = "reachrl._core", frozen)]
struct PyNacConfig {
    inner: Arc<NacConfig>,
}

#[pymethods]
impl PyNacConfig {
    #[new]
    #[pyo3(signature = (*, exploration, step, critic, mode, stop, sigma_scale, alpha_learn, step_decay, beta_f, window, epsilon, d, max_trials, gamma_d, conv_window, conv_epsilon))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        exploration: &str,
        step: &str,
        critic: &str,
        mode: &str,
        stop: &str,
        sigma_scale: f64,
        alpha_learn: f64,
        step_decay: f64,
        beta_f: f64,
        window: usize,
        epsilon: f64,
        d: f64,
        max_trials: usize,
        gamma_d: f64,
        conv_window: usize,
        conv_epsilon: f64,
    ) -> PyResult<Self> {
        let cfg = NacConfig {
            exploration: choice(
                "exploration",
                exploration,
                &[
                    ("episode", Exploration::Episode),
                    ("step", Exploration::Step),
                ],
            )?,
            step: choice(
                "step",
                step,
                &[("fisher", StepRule::Fisher), ("plain", StepRule::Plain)],
            )?,
            critic: choice(
                "critic",
                critic,
                &[
                    ("component", Critic::PerComponent),
                    ("joint", Critic::Joint),
                ],
            )?,
            mode: choice(
                "mode",
                mode,
                &[("ds+rl", LearnMode::DsRl), ("rl", LearnMode::Rl)],
            )?,
            stop: choice(
                "stop",
                stop,
                &[
                    ("distance", Stop::Distance),
                    ("convergence", Stop::Convergence),
                ],
            )?,
            sigma_scale,
            alpha_learn,
            step_decay,
            beta_f,
            window,
            epsilon,
            d,
            max_trials,
            gamma_d,
            conv_window,
            conv_epsilon,
        };
        cfg.validate().map_err(to_py)?;
        Ok(Self {
            inner: Arc::new(cfg),
        })
    }
}

fn dyn_table(name: &str, a: &PyReadonlyArrayDyn<'_, f64>, shape: &[usize]) -> PyResult<Vec<f64>> {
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
struct PyTask {
    inner: Arc<Task>,
}

#[pymethods]
impl PyTask {
    #[new]
    #[pyo3(signature = (ds, robot, scene, h, c, sigma, mu, component_cov, start, goal, reward, c1, c2, c3))]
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
        c1: f64,
        c2: f64,
        c3: f64,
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
            h: dyn_table("h", &h, &[n, k])?,
            c: dyn_table("c", &c, &[n, k, s])?,
            sigma: dyn_table("sigma", &sigma, &[n, s, s])?,
            mu: dyn_table("mu", &mu, &[k, s])?,
            component_cov: dyn_table("component_cov", &component_cov, &[k, s, s])?,
        };
        let reward = match reward {
            "reach" => Reward::Reach { c1, c2 },
            "forbidden" => Reward::Forbidden { c1, c2, c3 },
            other => {
                return Err(PyValueError::new_err(format!(
                    "reward must be 'reach' or 'forbidden', got {other:?}"
                )))
            }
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
            reward,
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
}

fn result_dict<'py>(
    py: Python<'py>,
    r: LearnerResult,
    basis: &ModulationBasis,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (n, s) = (r.ds_trajectory.len(), r.ds_trajectory.dof);
    d.set_item("success", r.success)?;
    d.set_item("trials", r.trials)?;
    d.set_item("updates", r.updates)?;
    d.set_item("rewards", PyArray1::from_vec(py, r.rewards))?;
    let (eval_trials, eval_rewards): (Vec<usize>, Vec<f64>) = r.evaluations.into_iter().unzip();
    d.set_item("evaluation_trials", PyArray1::from_vec(py, eval_trials))?;
    d.set_item("evaluation_rewards", PyArray1::from_vec(py, eval_rewards))?;
    d.set_item("means", matrix(py, r.means, basis.k, basis.s)?)?;
    d.set_item("ds_positions", matrix(py, r.ds_trajectory.positions, n, s)?)?;
    d.set_item(
        "ds_blocked",
        PyArray1::from_vec(py, r.ds_trajectory.blocked),
    )?;
    d.set_item(
        "modulation_positions",
        matrix(py, r.modulation_trajectory.positions, n, s)?,
    )?;
    d.set_item(
        "modulation_blocked",
        PyArray1::from_vec(py, r.modulation_trajectory.blocked),
    )?;
    let hand = |v: Vec<f64>| {
        if v.is_empty() {
            Ok(None)
        } else {
            matrix(py, v, n, 3).map(Some)
        }
    };
    d.set_item("ds_hand", hand(r.ds_hand)?)?;
    d.set_item("modulation_hand", hand(r.modulation_hand)?)?;
    d.set_item("ds_distance", r.ds_distance)?;
    d.set_item("modulation_distance", r.modulation_distance)?;
    d.set_item("wall_time", r.wall_time)?;
    Ok(d)
}

/// Runs one learner with the GIL released; returns a dict of its result.
#[pyfunction]
#[pyo3(signature = (task, config, seed, learner = 0))]
fn learn<'py>(
    py: Python<'py>,
    task: &PyTask,
    config: &PyNacConfig,
    seed: u64,
    learner: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let (t, c) = (task.inner.clone(), config.inner.clone());
    let result = py
        .detach(move || {
            nac::learn(
                &t,
                &c,
                seed,
                learner,
                &AtomicU64::new(0),
                &AtomicBool::new(false),
            )
        })
        .map_err(to_py)?;
    result_dict(py, result, &task.inner.basis)
}

/// A batch of learners running on a background rayon pool.
#[pyclass(name = "BatchRun", module = "reachrl._core", frozen)]
struct PyBatchRun {
    batch: Arc<Batch>,
    handle: Mutex<Option<JoinHandle<Result<(), Error>>>>,
}

#[pymethods]
impl PyBatchRun {
    #[new]
    #[pyo3(signature = (tasks, configs, seeds, learners, threads = None))]
    fn new(
        tasks: Vec<PyRef<'_, PyTask>>,
        configs: Vec<PyRef<'_, PyNacConfig>>,
        seeds: Vec<u64>,
        learners: Vec<u64>,
        threads: Option<usize>,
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
        let batch = Arc::new(Batch::new(jobs).map_err(to_py)?);
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1"));
        }
        let runner = batch.clone();
        let handle = std::thread::spawn(move || runner.run(threads));
        Ok(Self {
            batch,
            handle: Mutex::new(Some(handle)),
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
        py.detach(|| loop {
            if self.is_done() {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        })
    }

    fn cancel(&self) {
        self.batch.cancel();
    }

    /// Results finished since the last call, as (index, result) pairs.
    fn take_finished<'py>(&self, py: Python<'py>) -> PyResult<Vec<(usize, Bound<'py, PyDict>)>> {
        let jobs = self.batch.jobs();
        self.batch
            .take_finished()
            .into_iter()
            .map(|(i, r)| Ok((i, result_dict(py, r, &jobs[i].task.basis)?)))
            .collect()
    }

    /// Waits for the workers to end and returns the results not taken yet,
    /// as (index, result) pairs.
    fn join<'py>(&self, py: Python<'py>) -> PyResult<Vec<(usize, Bound<'py, PyDict>)>> {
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
        self.batch
            .take_results()
            .into_iter()
            .enumerate()
            .filter_map(|(i, r)| r.map(|r| result_dict(py, r, &jobs[i].task.basis).map(|d| (i, d))))
            .collect()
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
    m.add_class::<PyRobot>()?;
    m.add_class::<PyScene>()?;
    m.add_class::<PyNacConfig>()?;
    m.add_class::<PyTask>()?;
    m.add_class::<PyBatchRun>()?;
    m.add_function(wrap_pyfunction!(learn, m)?)?;
    m.add("URDFError", m.py().get_type::<URDFError>())?;
    m.add_function(wrap_pyfunction!(gamma, m)?)?;
    m.add_function(wrap_pyfunction!(joint_limit_factor, m)?)?;
    Ok(())
}
