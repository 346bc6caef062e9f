//! Robot kinematics from URDF (SPEC section 5): a serial chain from a base link
//! to a tip link, forward kinematics of every link, the hand point's position
//! Jacobian and damped least-squares inverse kinematics within joint limits.
//!
//! Parsing is urdf-rs's; the math is nalgebra's, the same types parry uses,
//! so link poses go to the collision tests without conversion.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{check_vector, invalid, Error};

/// The kind of a joint on the chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

/// One joint of the chain: its fixed placement in the parent link, its axis
/// and, for a movable joint, its index in the configuration vector.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    pub name: String,
    pub kind: JointKind,
    pub origin: Isometry3<f64>,
    pub axis: Vector3<f64>,
    /// Index in `q` of a movable joint, None for a fixed one.
    pub dof: Option<usize>,
    /// Whether `origin` is exactly the identity (then FK skips the product).
    pub origin_is_identity: bool,
}

impl ChainJoint {
    /// The joint's motion at value `q`: a rotation about (revolute,
    /// continuous) or a translation along (prismatic) its unit axis.
    #[inline]
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Prismatic => {
                Isometry3::translation(self.axis.x * q, self.axis.y * q, self.axis.z * q)
            }
            // `axis` is a unit vector (normalised at load), so one sin_cos of q/2 suffices.
            _ => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Unit::new_unchecked(self.axis), q),
            ),
        }
    }
}

/// A collision primitive of a link, in the link's frame. Cylinders and
/// capsules run along their local z axis (the URDF convention).
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    Box {
        half_extents: Vector3<f64>,
    },
    Sphere {
        radius: f64,
    },
    /// `length` is the length of the cylinder along z.
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// `length` is the distance between the centres of the two hemispheres.
    Capsule {
        radius: f64,
        length: f64,
    },
}

/// A link of the chain with its collision primitives.
#[derive(Debug, Clone)]
pub struct ChainLink {
    pub name: String,
    pub collisions: Vec<(Primitive, Isometry3<f64>)>,
    /// The highest configuration index that moves this link, None for links
    /// fixed to the base.
    pub last_dof: Option<usize>,
}

/// A serial kinematic chain: `links[0]` is the base, `links[j + 1]` the child
/// of `joints[j]`; the hand point is the tip link's origin plus `tip_offset`.
#[derive(Debug, Clone)]
pub struct Chain {
    pub name: String,
    pub joints: Vec<ChainJoint>,
    pub links: Vec<ChainLink>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub tip_offset: Vector3<f64>,
    /// Links whose collision geometry was a mesh and is not tested.
    pub ignored_mesh_links: Vec<String>,
}

/// How a chain is cut out of a URDF tree.
#[derive(Debug, Clone, Default)]
pub struct ChainSpec {
    pub base_link: Option<String>,
    pub tip_link: Option<String>,
    pub tip_offset: [f64; 3],
    pub ignore_meshes: bool,
}

/// The outcome of an inverse-kinematics solve.
#[derive(Debug, Clone)]
pub struct IkSolution {
    pub q: Vec<f64>,
    /// Whether the hand is within the tolerance of the target.
    pub reached: bool,
    /// Cartesian distance of the hand from the target, metres.
    pub residual: f64,
    pub iterations: usize,
}

/// Options of the damped least-squares solver.
#[derive(Debug, Clone, Copy)]
pub struct IkOptions {
    pub tolerance: f64,
    pub max_iterations: usize,
    pub damping: f64,
    /// Extra starts spread over the limits when the first solve stalls.
    pub restarts: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-5,
            max_iterations: 200,
            damping: 1e-3,
            restarts: 16,
        }
    }
}

fn pose(xyz: &[f64; 3], rpy: &[f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

impl Chain {
    /// Parses URDF text and cuts the chain `spec` asks for.
    pub fn from_urdf_str(text: &str, spec: &ChainSpec) -> Result<Self, Error> {
        let robot = urdf_rs::read_from_string(text)
            .map_err(|e| Error::Urdf(format!("cannot read URDF: {e}")))?;
        Self::from_robot(&robot, spec)
    }

    /// Reads a URDF file and cuts the chain `spec` asks for.
    pub fn from_urdf_file(path: &str, spec: &ChainSpec) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Urdf(format!("cannot read URDF file {path:?}: {e}")))?;
        Self::from_urdf_str(&text, spec)
    }

    fn from_robot(robot: &urdf_rs::Robot, spec: &ChainSpec) -> Result<Self, Error> {
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &robot.joints {
            if !links.contains_key(j.parent.link.as_str()) {
                return Err(Error::Urdf(format!(
                    "joint {:?} names a parent link {:?} that does not exist",
                    j.name, j.parent.link
                )));
            }
            if !links.contains_key(j.child.link.as_str()) {
                return Err(Error::Urdf(format!(
                    "joint {:?} names a child link {:?} that does not exist",
                    j.name, j.child.link
                )));
            }
            if parent_joint.insert(j.child.link.as_str(), j).is_some() {
                return Err(Error::Urdf(format!(
                    "link {:?} has more than one parent joint",
                    j.child.link
                )));
            }
        }
        let has_children: std::collections::HashSet<&str> = robot
            .joints
            .iter()
            .map(|j| j.parent.link.as_str())
            .collect();

        let tip = match &spec.tip_link {
            Some(t) => {
                if !links.contains_key(t.as_str()) {
                    return Err(Error::Urdf(format!("tip link {t:?} is not in the URDF")));
                }
                t.clone()
            }
            None => {
                let leaves: Vec<&str> = robot
                    .links
                    .iter()
                    .map(|l| l.name.as_str())
                    .filter(|n| !has_children.contains(n))
                    .collect();
                match leaves.as_slice() {
                    [one] => one.to_string(),
                    [] => {
                        return Err(Error::Urdf(
                            "the URDF has no leaf link to use as tip".into(),
                        ))
                    }
                    many => {
                        return Err(Error::Urdf(format!(
                            "the URDF tree has {} leaf links ({}); name the tip link",
                            many.len(),
                            many.join(", ")
                        )))
                    }
                }
            }
        };
        if let Some(b) = &spec.base_link {
            if !links.contains_key(b.as_str()) {
                return Err(Error::Urdf(format!("base link {b:?} is not in the URDF")));
            }
        }

        // Walk from the tip up to the base (or the root).
        let mut path: Vec<&urdf_rs::Joint> = Vec::new();
        let mut link = tip.as_str();
        loop {
            if spec.base_link.as_deref() == Some(link) {
                break;
            }
            match parent_joint.get(link) {
                Some(j) => {
                    path.push(j);
                    link = j.parent.link.as_str();
                    if path.len() > robot.joints.len() {
                        return Err(Error::Urdf("the URDF's joints form a cycle".into()));
                    }
                }
                None => {
                    if let Some(b) = &spec.base_link {
                        return Err(Error::Urdf(format!(
                            "there is no chain from base link {b:?} to tip link {tip:?}"
                        )));
                    }
                    break;
                }
            }
        }
        path.reverse();
        let base = link.to_string();

        let mut ignored = Vec::new();
        let mut chain_links = vec![Self::link_of(
            links[base.as_str()],
            None,
            spec.ignore_meshes,
            &mut ignored,
        )?];
        let mut joints = Vec::new();
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        let mut last_dof: Option<usize> = None;
        for j in path {
            let kind = match j.joint_type {
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                ref other => {
                    return Err(Error::Urdf(format!(
                        "joint {:?} has unsupported type {other:?}",
                        j.name
                    )));
                }
            };
            let axis = Vector3::from(j.axis.xyz.0);
            let dof = if kind == JointKind::Fixed {
                None
            } else {
                if axis.norm() < 1e-12 || !axis.iter().all(|a| a.is_finite()) {
                    return Err(Error::Urdf(format!(
                        "joint {:?} has a zero or invalid axis",
                        j.name
                    )));
                }
                let (lo, hi) = match kind {
                    JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                    _ => (j.limit.lower, j.limit.upper),
                };
                if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
                    return Err(Error::Urdf(format!(
                        "joint {:?} needs limits with lower < upper, got [{lo}, {hi}] (a missing <limit> reads as [0, 0])",
                        j.name
                    )));
                }
                lower.push(lo);
                upper.push(hi);
                last_dof = Some(lower.len() - 1);
                last_dof
            };
            let origin = pose(&j.origin.xyz.0, &j.origin.rpy.0);
            joints.push(ChainJoint {
                name: j.name.clone(),
                kind,
                origin_is_identity: origin == Isometry3::identity(),
                origin,
                axis: if axis.norm() > 0.0 {
                    axis.normalize()
                } else {
                    axis
                },
                dof,
            });
            chain_links.push(Self::link_of(
                links[j.child.link.as_str()],
                last_dof,
                spec.ignore_meshes,
                &mut ignored,
            )?);
        }
        if lower.is_empty() {
            return Err(Error::Urdf(format!(
                "the chain from {base:?} to {tip:?} has no movable joint"
            )));
        }
        let off = spec.tip_offset;
        if !off.iter().all(|v| v.is_finite()) {
            return Err(invalid("tip_offset must be finite"));
        }
        Ok(Self {
            name: robot.name.clone(),
            joints,
            links: chain_links,
            lower,
            upper,
            tip_offset: Vector3::from(off),
            ignored_mesh_links: ignored,
        })
    }

    fn link_of(
        link: &urdf_rs::Link,
        last_dof: Option<usize>,
        ignore_meshes: bool,
        ignored: &mut Vec<String>,
    ) -> Result<ChainLink, Error> {
        let mut collisions = Vec::new();
        for c in &link.collision {
            let prim = match &c.geometry {
                urdf_rs::Geometry::Box { size } => Primitive::Box {
                    half_extents: Vector3::from(size.0) * 0.5,
                },
                urdf_rs::Geometry::Sphere { radius } => Primitive::Sphere { radius: *radius },
                urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Cylinder {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Capsule { radius, length } => Primitive::Capsule {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Mesh { filename, .. } => {
                    if ignore_meshes {
                        if !ignored.contains(&link.name) {
                            ignored.push(link.name.clone());
                        }
                        continue;
                    }
                    return Err(Error::Urdf(format!(
                        "link {:?} has mesh collision geometry ({filename}); only box, sphere, cylinder and capsule are tested (pass ignore_meshes to skip such links)",
                        link.name
                    )));
                }
            };
            collisions.push((prim, pose(&c.origin.xyz.0, &c.origin.rpy.0)));
        }
        Ok(ChainLink {
            name: link.name.clone(),
            collisions,
            last_dof,
        })
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.lower.len()
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.joints
            .iter()
            .filter(|j| j.dof.is_some())
            .map(|j| j.name.clone())
            .collect()
    }

    pub fn check_q(&self, q: &[f64]) -> Result<(), Error> {
        check_vector("q", q, self.dof())
    }

    /// World poses of every link (`poses.len() == links.len()`), written into
    /// `poses` without allocating. `q` must have `dof()` entries.
    pub fn link_poses_into(&self, q: &[f64], poses: &mut [Isometry3<f64>]) {
        let mut current = Isometry3::identity();
        poses[0] = current;
        for (j, joint) in self.joints.iter().enumerate() {
            // The same products, in the same order, as `place`.
            if !joint.origin_is_identity {
                current *= joint.origin;
            }
            if let Some(d) = joint.dof {
                current *= joint.motion(q[d]);
            }
            poses[j + 1] = current;
        }
    }

    /// The pose of `joint`'s child link from its parent's pose and the joint's
    /// motion at its value (None for a fixed joint): `parent * origin * motion`.
    #[inline]
    pub fn place(
        &self,
        parent: &Isometry3<f64>,
        joint: &ChainJoint,
        motion: Option<&Isometry3<f64>>,
    ) -> Isometry3<f64> {
        let mut pose = if joint.origin_is_identity {
            *parent
        } else {
            parent * joint.origin
        };
        if let Some(m) = motion {
            pose *= m;
        }
        pose
    }

    /// World poses of every link.
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, Error> {
        self.check_q(q)?;
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        self.link_poses_into(q, &mut poses);
        Ok(poses)
    }

    /// The hand frame: the tip link's pose moved by `tip_offset` in its frame.
    pub fn hand_pose_from(&self, poses: &[Isometry3<f64>]) -> Isometry3<f64> {
        poses[poses.len() - 1] * Translation3::from(self.tip_offset)
    }

    /// The hand frame at `q`.
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>, Error> {
        Ok(self.hand_pose_from(&self.link_poses(q)?))
    }

    /// The 3 x dof position Jacobian of the hand point (column-major in
    /// `jac`, 3 rows), computed from link poses.
    pub fn jacobian_from(&self, poses: &[Isometry3<f64>], jac: &mut [f64]) {
        let hand = self.hand_pose_from(poses).translation.vector;
        for (j, joint) in self.joints.iter().enumerate() {
            let Some(d) = joint.dof else { continue };
            // poses[j + 1] is the joint frame after its motion; the axis is the same before and after.
            let frame = poses[j + 1];
            let axis = frame.rotation * joint.axis;
            let col = match joint.kind {
                JointKind::Prismatic => axis,
                _ => axis.cross(&(hand - frame.translation.vector)),
            };
            jac[3 * d..3 * d + 3].copy_from_slice(col.as_slice());
        }
    }

    /// The 3 x dof position Jacobian of the hand point, row-major.
    pub fn jacobian(&self, q: &[f64]) -> Result<Vec<f64>, Error> {
        let poses = self.link_poses(q)?;
        let mut colmajor = vec![0.0; 3 * self.dof()];
        self.jacobian_from(&poses, &mut colmajor);
        let n = self.dof();
        Ok((0..3)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| colmajor[3 * c + r])
            .collect())
    }

    /// Damped least-squares IK of the hand point to `target` from `q0`, within
    /// the joint limits.
    ///
    /// Each iteration takes `dq = J^T (J J^T + lambda^2 I)^-1 e` clamped to the
    /// limits and keeps it only if the error shrinks, adapting `lambda`
    /// (Levenberg-Marquardt). When the solve from `q0` stalls (a limit or a
    /// singularity), it restarts from `restarts` seeds spread over the limits
    /// and returns the best; the search is deterministic.
    pub fn ik(&self, target: &[f64; 3], q0: &[f64], opts: &IkOptions) -> Result<IkSolution, Error> {
        self.check_q(q0)?;
        check_vector("target", target, 3)?;
        let mut best = self.ik_from(target, q0, opts);
        let mut total = best.iterations;
        for k in 1..=opts.restarts {
            if best.reached {
                break;
            }
            let seed: Vec<f64> = (0..self.dof())
                .map(|d| {
                    let (lo, hi) = (
                        self.lower[d].max(-std::f64::consts::PI),
                        self.upper[d].min(std::f64::consts::PI),
                    );
                    lo + (hi - lo) * radical_inverse(k, PRIMES[d % PRIMES.len()])
                })
                .collect();
            let sol = self.ik_from(target, &seed, opts);
            total += sol.iterations;
            if sol.residual < best.residual {
                best = sol;
            }
        }
        best.iterations = total;
        Ok(best)
    }

    /// IK that also resolves the arm's redundancy: resolved-rate steps
    /// `dq = J+ e + (I - J+ J) gain (rest - q)` (damped pseudo-inverse `J+`),
    /// so among the configurations reaching `target` it drifts to the one
    /// nearest the posture `rest` along the self-motion manifold. Starting
    /// from the previous sample of a path, it follows the path on one branch.
    pub fn ik_posture(
        &self,
        target: &[f64; 3],
        q0: &[f64],
        rest: &[f64],
        gain: f64,
        opts: &IkOptions,
    ) -> Result<IkSolution, Error> {
        self.check_q(q0)?;
        check_vector("rest", rest, self.dof())?;
        check_vector("target", target, 3)?;
        if !(gain >= 0.0 && gain.is_finite()) {
            return Err(invalid(format!(
                "posture gain must be non-negative, got {gain}"
            )));
        }
        let n = self.dof();
        let mut q: Vec<f64> = q0
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(x, (lo, hi))| x.clamp(*lo, *hi))
            .collect();
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        let mut jac = vec![0.0; 3 * n];
        let mut pull = vec![0.0; n];
        let target = Vector3::from(*target);
        let mut residual = f64::INFINITY;
        for it in 0..opts.max_iterations {
            self.link_poses_into(&q, &mut poses);
            let err = target - self.hand_pose_from(&poses).translation.vector;
            residual = err.norm();
            self.jacobian_from(&poses, &mut jac);
            let mut jjt = Matrix3::identity() * opts.damping * opts.damping;
            for c in 0..n {
                let col = Vector3::new(jac[3 * c], jac[3 * c + 1], jac[3 * c + 2]);
                jjt += col * col.transpose();
            }
            let Some(ch) = jjt.cholesky() else { break };
            let col = |c: usize| Vector3::new(jac[3 * c], jac[3 * c + 1], jac[3 * c + 2]);
            // Null-space part: pull - J+ J pull.
            for c in 0..n {
                pull[c] = gain * (rest[c] - q[c]);
            }
            let jpull: Vector3<f64> = (0..n).map(|c| col(c) * pull[c]).sum();
            let y = ch.solve(&(err - jpull));
            let mut step2 = 0.0;
            for c in 0..n {
                let dq = col(c).dot(&y) + pull[c];
                let new = (q[c] + dq).clamp(self.lower[c], self.upper[c]);
                step2 += (new - q[c]).powi(2);
                q[c] = new;
            }
            if residual < opts.tolerance && step2.sqrt() < opts.tolerance {
                return Ok(IkSolution {
                    q,
                    reached: true,
                    residual,
                    iterations: it,
                });
            }
        }
        self.link_poses_into(&q, &mut poses);
        residual = residual.min((target - self.hand_pose_from(&poses).translation.vector).norm());
        Ok(IkSolution {
            reached: residual < opts.tolerance,
            q,
            residual,
            iterations: opts.max_iterations,
        })
    }

    fn ik_from(&self, target: &[f64; 3], q0: &[f64], opts: &IkOptions) -> IkSolution {
        let n = self.dof();
        let clamp = |q: &mut [f64]| {
            for (x, (lo, hi)) in q.iter_mut().zip(self.lower.iter().zip(&self.upper)) {
                *x = x.clamp(*lo, *hi);
            }
        };
        let mut q = q0.to_vec();
        clamp(&mut q);
        let mut trial = q.clone();
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        let mut jac = vec![0.0; 3 * n];
        let target = Vector3::from(*target);
        let error_at = |q: &[f64], poses: &mut [Isometry3<f64>]| {
            self.link_poses_into(q, poses);
            target - self.hand_pose_from(poses).translation.vector
        };
        let mut err = error_at(&q, &mut poses);
        let mut lambda = opts.damping;
        for it in 0..opts.max_iterations {
            if err.norm() < opts.tolerance {
                return IkSolution {
                    q,
                    reached: true,
                    residual: err.norm(),
                    iterations: it,
                };
            }
            self.link_poses_into(&q, &mut poses);
            self.jacobian_from(&poses, &mut jac);
            let mut jjt = Matrix3::identity() * lambda * lambda;
            for c in 0..n {
                let col = Vector3::new(jac[3 * c], jac[3 * c + 1], jac[3 * c + 2]);
                jjt += col * col.transpose();
            }
            let Some(y) = jjt.cholesky().map(|ch| ch.solve(&err)) else {
                break;
            };
            for c in 0..n {
                trial[c] = q[c] + jac[3 * c] * y.x + jac[3 * c + 1] * y.y + jac[3 * c + 2] * y.z;
            }
            clamp(&mut trial);
            let trial_err = error_at(&trial, &mut poses);
            if trial_err.norm() < err.norm() {
                q.copy_from_slice(&trial);
                err = trial_err;
                lambda = (lambda * 0.5).max(opts.damping);
            } else {
                lambda *= 4.0;
                if lambda > 1e3 {
                    break; // no descent direction within the limits
                }
            }
        }
        let residual = err.norm();
        IkSolution {
            reached: residual < opts.tolerance,
            q,
            residual,
            iterations: opts.max_iterations,
        }
    }
}

const PRIMES: [usize; 8] = [2, 3, 5, 7, 11, 13, 17, 19];

/// The van der Corput radical inverse of `k` in `base`: a low-discrepancy
/// sequence in [0, 1) for deterministic IK restarts.
fn radical_inverse(mut k: usize, base: usize) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / base as f64);
    while k > 0 {
        inv += (k % base) as f64 * f;
        k /= base;
        f /= base as f64;
    }
    inv
}

/// The HOAP-3 right arm of the paper's experiments, shipped in the crate.
pub const HOAP3_URDF: &str = include_str!("../urdf/hoap3_right_arm.urdf");

#[cfg(test)]
mod tests {
    use super::*;

    fn hoap3() -> Chain {
        Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap()
    }

    fn hand(chain: &Chain, q_deg: [f64; 4]) -> Vector3<f64> {
        let q: Vec<f64> = q_deg.iter().map(|d| d.to_radians()).collect();
        chain.fk(&q).unwrap().translation.vector
    }

    #[test]
    fn hoap3_matches_the_manual() {
        let c = hoap3();
        assert_eq!(c.dof(), 4);
        let close = |a: Vector3<f64>, b: [f64; 3]| (a - Vector3::from(b)).norm() < 1e-12;
        assert!(close(hand(&c, [0.0; 4]), [0.282, -0.111, 0.0]));
        assert!(close(
            hand(&c, [90.0, 0.0, 0.0, 0.0]),
            [0.0, -0.111, -0.282]
        ));
        assert!(close(hand(&c, [0.0, -90.0, 0.0, 0.0]), [0.0, -0.393, 0.0]));
        assert!(close(
            hand(&c, [0.0, 0.0, 0.0, -90.0]),
            [0.111, -0.111, 0.171]
        ));
        let deg: Vec<f64> = c
            .lower
            .iter()
            .chain(&c.upper)
            .map(|r| r.to_degrees().round())
            .collect();
        assert_eq!(
            deg,
            vec![-90.0, -95.0, -90.0, -114.0, 150.0, 0.0, 90.0, 0.0]
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let c = hoap3();
        let q = [0.3, -0.4, 0.5, -0.8];
        let jac = c.jacobian(&q).unwrap();
        let h = 1e-6;
        for d in 0..4 {
            let (mut qp, mut qm) = (q, q);
            qp[d] += h;
            qm[d] -= h;
            let fd = (c.fk(&qp).unwrap().translation.vector
                - c.fk(&qm).unwrap().translation.vector)
                / (2.0 * h);
            for r in 0..3 {
                assert!((jac[r * 4 + d] - fd[r]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn ik_reaches_a_reachable_target() {
        let c = hoap3();
        let goal_q = [0.6, -0.5, 0.3, -1.0];
        let target = c.fk(&goal_q).unwrap().translation.vector;
        let sol = c
            .ik(
                &[target.x, target.y, target.z],
                &[0.0, -0.2, 0.0, -0.3],
                &IkOptions::default(),
            )
            .unwrap();
        assert!(sol.reached && sol.residual < 1e-4, "{sol:?}");
        let far = c
            .ik(&[1.0, 0.0, 0.0], &[0.0; 4], &IkOptions::default())
            .unwrap();
        assert!(!far.reached && far.residual > 0.5);
    }

    #[test]
    fn posture_ik_reaches_and_prefers_the_rest_posture() {
        let c = hoap3();
        let target = c.fk(&[1.2, -0.5, 0.4, -1.2]).unwrap().translation.vector;
        let t = [target.x, target.y, target.z];
        let opts = IkOptions {
            max_iterations: 2000,
            ..IkOptions::default()
        };
        let rest_a = [1.4, -0.2, 0.6, -1.0];
        let rest_b = [1.0, -0.9, -0.2, -1.4];
        let a = c
            .ik_posture(&t, &[1.2, -0.5, 0.4, -1.2], &rest_a, 0.2, &opts)
            .unwrap();
        let b = c
            .ik_posture(&t, &[1.2, -0.5, 0.4, -1.2], &rest_b, 0.2, &opts)
            .unwrap();
        assert!(a.reached && b.reached, "{a:?} {b:?}");
        let dist =
            |q: &[f64], r: &[f64]| q.iter().zip(r).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
        // each lands nearer its own rest posture than the other's solution does
        assert!(dist(&a.q, &rest_a) < dist(&b.q, &rest_a));
        assert!(dist(&b.q, &rest_b) < dist(&a.q, &rest_b));
    }

    #[test]
    fn bad_urdfs_are_errors() {
        assert!(Chain::from_urdf_str("<robot", &ChainSpec::default()).is_err());
        let spec = ChainSpec {
            tip_link: Some("nope".into()),
            ..ChainSpec::default()
        };
        assert!(
            matches!(Chain::from_urdf_str(HOAP3_URDF, &spec), Err(Error::Urdf(m)) if m.contains("nope"))
        );
        let no_limit = r#"<robot name="r"><link name="a"/><link name="b"/>
            <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#;
        assert!(
            matches!(Chain::from_urdf_str(no_limit, &ChainSpec::default()), Err(Error::Urdf(m)) if m.contains("limits"))
        );
        assert!(hoap3().fk(&[0.0; 3]).is_err());
        assert!(hoap3().fk(&[0.0, f64::NAN, 0.0, 0.0]).is_err());
    }
}
