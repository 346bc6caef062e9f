//! Bindings of the robot (URDF kinematics, collision) and the scene.

use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::{matrix, slice, slice2, to_py};
use crate::collision::{Arm, Body, Scene};
use crate::kinematics::{
    Chain, ChainSpec, IkOptions, IkResult, PoseOptions, PostureOptions, Primitive, HOAP3_URDF,
};
use crate::Error;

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
pub(crate) struct PyRobot {
    pub(crate) arm: Arc<Arm>,
}

impl PyRobot {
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
    #[pyo3(signature = (text, base_link, tip_link, tip_offset, ignore_meshes, base_dir, package_dirs, self_collision, fixed_joints=Vec::new()))]
    // The arguments are the Python call's.
    #[allow(clippy::too_many_arguments)]
    fn from_urdf_string(
        text: &str,
        base_link: Option<String>,
        tip_link: Option<String>,
        tip_offset: [f64; 3],
        ignore_meshes: bool,
        base_dir: Option<PathBuf>,
        package_dirs: Vec<PathBuf>,
        self_collision: bool,
        fixed_joints: Vec<(String, f64)>,
    ) -> PyResult<Self> {
        let spec = ChainSpec {
            base_link,
            tip_link,
            tip_offset,
            ignore_meshes,
            base_dir,
            package_dirs,
            fixed_joints,
        };
        let chain = Chain::from_urdf_str(text, &spec).map_err(to_py)?;
        let arm = Arm::new(chain).map_err(to_py)?;
        Ok(Self {
            arm: Arc::new(if self_collision {
                arm.with_self_collision()
            } else {
                arm
            }),
        })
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

    /// Every link collision shape: (link index, kind, sizes, 4x4 placement
    /// in the link frame as 16 row-major numbers, hull vertices).
    #[allow(clippy::type_complexity)]
    fn collision_shapes(&self) -> Vec<(usize, &'static str, Vec<f64>, Vec<f64>, Vec<[f64; 3]>)> {
        self.arm
            .outlines()
            .into_iter()
            .map(|o| {
                let points = o.points.iter().map(|p| [p.x, p.y, p.z]).collect();
                (o.link, o.kind, o.sizes, homogeneous(&o.local), points)
            })
            .collect()
    }

    #[getter]
    fn self_collision(&self) -> bool {
        self.arm.self_collision()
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
    #[pyo3(signature = (target, q0, tolerance, max_iterations, damping, restarts))]
    // The arguments are the Python call's.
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
        ik_tuple(py, sol)
    }

    /// IK resolving redundancy toward `rest`: (q, reached, residual, iterations).
    #[pyo3(signature = (target, q0, rest, gain, tolerance, max_iterations, damping))]
    // The arguments are the Python call's.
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
        let posture = PostureOptions {
            solver: IkOptions {
                tolerance,
                max_iterations,
                damping,
                restarts: 0,
            },
            gain,
        };
        let sol = self
            .arm
            .chain
            .ik_posture(&target, self.q(&q0)?, slice("rest", &rest)?, &posture)
            .map_err(to_py)?;
        ik_tuple(py, sol)
    }

    /// IK of the hand frame to a position and an orientation (quaternion
    /// x, y, z, w): (q, reached, residual, angle_residual, iterations).
    #[pyo3(signature = (position, orientation, q0, rest, tolerance, angle_tolerance, orientation_weight, gain, max_iterations, damping, restarts))]
    // The arguments are the Python call's.
    #[allow(clippy::too_many_arguments)]
    fn ik_pose<'py>(
        &self,
        py: Python<'py>,
        position: [f64; 3],
        orientation: [f64; 4],
        q0: PyReadonlyArray1<'py, f64>,
        rest: Option<PyReadonlyArray1<'py, f64>>,
        tolerance: f64,
        angle_tolerance: f64,
        orientation_weight: f64,
        gain: f64,
        max_iterations: usize,
        damping: f64,
        restarts: usize,
    ) -> PyResult<PoseTuple<'py>> {
        let [x, y, z, w] = orientation;
        let norm = (x * x + y * y + z * z + w * w).sqrt();
        if !(norm.is_finite() && norm > 1e-9) {
            return Err(PyValueError::new_err(format!(
                "orientation must be a quaternion (x, y, z, w) of non-zero finite length, got {orientation:?}"
            )));
        }
        let target = Isometry3::from_parts(
            Translation3::from(Vector3::from(position)),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        );
        let opts = PoseOptions {
            solver: IkOptions {
                tolerance,
                max_iterations,
                damping,
                restarts,
            },
            angle_tolerance,
            orientation_weight,
            gain,
        };
        let rest = match &rest {
            Some(r) => Some(slice("rest", r)?),
            None => None,
        };
        let sol = self
            .arm
            .chain
            .ik_pose(&target, self.q(&q0)?, rest, &opts)
            .map_err(to_py)?;
        Ok((
            PyArray1::from_vec(py, sol.q),
            sol.reached,
            sol.residual,
            sol.angle_residual,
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

    /// Distances (M, links, obstacles) of every tested link to every obstacle.
    fn link_distances<'py>(
        &self,
        py: Python<'py>,
        qs: PyReadonlyArray2<'py, f64>,
        scene: &PyScene,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let (m, data) = rows("q", &qs, self.arm.dof())?;
        let (links, obstacles) = (self.arm.collision_links().len(), scene.scene.n_obstacles());
        let mut out = Vec::with_capacity(m * links * obstacles);
        for q in data.chunks(self.arm.dof()) {
            out.extend(self.arm.link_distances(q, &scene.scene).map_err(to_py)?);
        }
        let flat = PyArray1::from_vec(py, out);
        flat.reshape([m, links, obstacles])
    }

    /// Links off the chain carried by a chain link: (link, carrier, [(joint, held value)]).
    #[getter]
    fn attached_links(&self) -> Vec<Attached> {
        self.arm
            .chain
            .attached
            .iter()
            .map(|a| (a.name.clone(), a.carrier.clone(), a.joints.clone()))
            .collect()
    }

    /// Each joint's URDF velocity limit (infinite when none is given).
    #[getter]
    fn velocity_limits(&self) -> Vec<f64> {
        self.arm.chain.velocity.clone()
    }

    /// Links fixed to the base that carry collision shapes (never tested: they never move).
    #[getter]
    fn base_links(&self) -> Vec<String> {
        self.arm.base_links()
    }

    /// (base link, obstacle) pairs in contact: they are so at every configuration.
    fn base_touches(&self, scene: &PyScene) -> Vec<(String, String)> {
        self.arm
            .base_touches(&scene.scene)
            .into_iter()
            .map(|t| (t.link, t.obstacle))
            .collect()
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
pub(crate) struct PyScene {
    pub(crate) scene: Arc<Scene>,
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

    /// Distances (M, forbidden volumes) of points (M, 3) to each forbidden volume, 0 inside.
    fn forbidden_distances<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (m, data) = rows("points", &points, 3)?;
        let f = self.scene.n_forbidden();
        let mut out = Vec::with_capacity(m * f);
        for p in data.chunks(3) {
            out.extend(
                self.scene
                    .forbidden_distances(&nalgebra::Point3::new(p[0], p[1], p[2])),
            );
        }
        matrix(py, out, m, f)
    }
}

/// An attached link for Python: (link, carrier, [(joint, held value)]).
type Attached = (String, String, Vec<(String, f64)>);

/// What `ik_pose` returns to Python: (q, reached, residual, angle_residual, iterations).
type PoseTuple<'py> = (Bound<'py, PyArray1<f64>>, bool, f64, f64, usize);

fn ik_tuple(
    py: Python<'_>,
    sol: IkResult,
) -> PyResult<(Bound<'_, PyArray1<f64>>, bool, f64, usize)> {
    Ok((
        PyArray1::from_vec(py, sol.q),
        sol.reached,
        sol.residual,
        sol.iterations,
    ))
}
