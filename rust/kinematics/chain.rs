//! A serial kinematic chain: forward kinematics of every link and the hand
//! point's position Jacobian.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::rotation::from_half_angle;

use crate::error::{check_vector, Error};
use crate::libm4;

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
    /// Unit axis of rotation or translation, in the joint frame.
    pub axis: Vector3<f64>,
    /// Index in `q` of a movable joint, None for a fixed one.
    pub q_index: Option<usize>,
    /// What `origin` is, so that forward kinematics skips the arithmetic of
    /// its identity parts.
    pub origin_kind: OriginKind,
    /// For a revolute or continuous joint about a coordinate axis (`axis` is
    /// plus or minus x, y or z), that axis's index: its motion's quaternion
    /// then has two zero components (see [`about_axis`]).
    pub axis_index: Option<usize>,
}

/// How many joints' half-angle sines and cosines forward kinematics takes
/// four at a time (on the stack): more than any arm's.
const GROUPED: usize = 16;

/// What a joint's fixed origin is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OriginKind {
    Identity,
    /// A translation only (its rotation is exactly the identity).
    Translation,
    General,
}

impl ChainJoint {
    /// A joint; `axis` must already be a unit vector for a moving joint.
    pub fn new(
        name: String,
        kind: JointKind,
        origin: Isometry3<f64>,
        axis: Vector3<f64>,
        q_index: Option<usize>,
    ) -> Self {
        let origin_kind = if origin == Isometry3::identity() {
            OriginKind::Identity
        } else if origin.rotation == UnitQuaternion::identity() {
            OriginKind::Translation
        } else {
            OriginKind::General
        };
        let rotates = matches!(kind, JointKind::Revolute | JointKind::Continuous);
        Self {
            axis_index: rotates.then(|| coordinate_axis(&axis)).flatten(),
            name,
            kind,
            origin,
            axis,
            q_index,
            origin_kind,
        }
    }

    /// The joint's motion at value `q`: a rotation about (revolute,
    /// continuous) or a translation along (prismatic) its unit axis.
    #[inline]
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        self.motion_of(&JointValue::new(q))
    }

    /// [`Self::motion`] at `v`.
    #[inline(always)]
    fn motion_of(&self, v: &JointValue) -> Isometry3<f64> {
        match self.kind {
            JointKind::Prismatic => {
                Isometry3::translation(self.axis.x * v.q, self.axis.y * v.q, self.axis.z * v.q)
            }
            // `axis` is a unit vector (normalised at load)
            _ => Isometry3::from_parts(
                Translation3::identity(),
                from_half_angle(&self.axis, v.sin, v.cos),
            ),
        }
    }
}

/// A movable joint's value `q` with the sine and cosine of `q/2`: all its
/// motion is made of (the rotation's quaternion is `(axis sin, cos)`), in
/// three numbers where the motion's isometry takes seven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointValue {
    pub q: f64,
    pub sin: f64,
    pub cos: f64,
}

impl JointValue {
    /// The value `q`, with its half angle's sine and cosine from `libm`.
    pub fn new(q: f64) -> Self {
        let (sin, cos) = libm::sincos(0.5 * q);
        Self { q, sin, cos }
    }
}

/// The index of the coordinate axis `v` lies on, if it does (one nonzero
/// component).
fn coordinate_axis(v: &Vector3<f64>) -> Option<usize> {
    (v.iter().filter(|c| **c != 0.0).count() == 1).then(|| v.iamax())
}

/// The coordinate axis a rotation turns about, if one: the axis its
/// quaternion's vector part lies on ([`about_axis`] multiplies by it).
pub fn axis_of(r: &UnitQuaternion<f64>) -> Option<usize> {
    coordinate_axis(&r.as_ref().vector().into())
}

/// `p * m` for a rotation `m` about coordinate axis `k`, whose vector part is
/// zero but for component `k`: the eight products of nalgebra's Hamilton
/// product (coordinates x, y, z, w) that do not vanish, summed in its order.
#[inline(always)]
pub fn about_axis(
    p: &UnitQuaternion<f64>,
    m: &UnitQuaternion<f64>,
    k: usize,
) -> UnitQuaternion<f64> {
    let m = m.as_ref();
    about_axis_by(p, m[k], m[3], k)
}

/// [`about_axis`] given `m`'s components `m[k]` and `m[3]` (its others are zero).
#[inline(always)]
fn about_axis_by(p: &UnitQuaternion<f64>, mk: f64, m3: f64, k: usize) -> UnitQuaternion<f64> {
    let p = p.as_ref();
    let (p0, p1, p2, p3) = (p[0], p[1], p[2], p[3]);
    let [x, y, z, w] = match k {
        0 => [
            p3 * mk + p0 * m3,
            p1 * m3 + p2 * mk,
            -(p1 * mk) + p2 * m3,
            p3 * m3 - p0 * mk,
        ],
        1 => [
            p0 * m3 - p2 * mk,
            p3 * mk + p1 * m3,
            p0 * mk + p2 * m3,
            p3 * m3 - p1 * mk,
        ],
        _ => [
            p0 * m3 + p1 * mk,
            -(p0 * mk) + p1 * m3,
            p3 * mk + p2 * m3,
            p3 * m3 - p2 * mk,
        ],
    };
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z))
}

/// The smallest size, radius or length a shape may have, metres: smaller
/// positive numbers (down to denormals) would round to a zero half-size.
pub const MIN_SIZE: f64 = 1e-9;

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
    /// The convex hull of a mesh's vertices (already scaled).
    ConvexHull {
        points: Vec<nalgebra::Point3<f64>>,
    },
}

/// One collision primitive, placed in the frame of the chain link it moves
/// with, and the URDF link it belongs to: the chain link itself, or a link
/// on a branch off the chain (a gripper's finger) carried rigidly by it.
#[derive(Debug, Clone)]
pub struct LinkCollision {
    pub primitive: Primitive,
    pub placement: Isometry3<f64>,
    pub link: String,
}

/// A link of the chain with its collision primitives.
#[derive(Debug, Clone)]
pub struct ChainLink {
    pub name: String,
    pub collisions: Vec<LinkCollision>,
    /// The highest configuration index that moves this link, None for links
    /// fixed to the base.
    pub last_q_index: Option<usize>,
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
    /// Each movable joint's `<limit velocity>` (rad/s or m/s; infinite when
    /// the URDF gives none or 0).
    pub velocity: Vec<f64>,
    pub tip_offset: Vector3<f64>,
    /// Links whose collision geometry was a mesh and is not tested.
    pub ignored_mesh_links: Vec<String>,
    /// Links on branches off the chain, each with the chain link that carries
    /// it and the values its joints are held at.
    pub attached: Vec<AttachedLink>,
}

/// A link off the base-tip chain, moving rigidly with a chain link.
#[derive(Debug, Clone, PartialEq)]
pub struct AttachedLink {
    pub name: String,
    /// The chain link it hangs from.
    pub carrier: String,
    /// The branch's movable joints between them and the value each is held at.
    pub joints: Vec<(String, f64)>,
}

impl Chain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.lower.len()
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.joints
            .iter()
            .filter(|j| j.q_index.is_some())
            .map(|j| j.name.clone())
            .collect()
    }

    pub fn check_q(&self, q: &[f64]) -> Result<(), Error> {
        check_vector("q", q, self.dof())
    }

    /// World poses of every link (`poses.len() == links.len()`), written into
    /// `poses` without allocating. `q` must have `dof()` entries.
    pub fn link_poses_into(&self, q: &[f64], poses: &mut [Isometry3<f64>]) {
        self.poses_with(q, poses, |_, _| {});
    }

    /// [`Self::link_poses_into`] that also keeps each movable joint's
    /// value with its half angle's sine and cosine (`values.len() == dof()`).
    pub fn link_poses_and_values_into(
        &self,
        q: &[f64],
        poses: &mut [Isometry3<f64>],
        values: &mut [JointValue],
    ) {
        self.poses_with(q, poses, |d, v| values[d] = *v);
    }

    /// Forward kinematics, handing each movable joint's value to `keep`.
    /// The half angles' sines and cosines of the first [`GROUPED`] joints
    /// are taken four at a time first ([`libm4::sincos`]), the same bits as
    /// [`JointValue::new`]'s.
    #[inline(always)]
    fn poses_with(
        &self,
        q: &[f64],
        poses: &mut [Isometry3<f64>],
        mut keep: impl FnMut(usize, &JointValue),
    ) {
        let (mut sin, mut cos) = ([0.0; GROUPED], [0.0; GROUPED]);
        let grouped = q.len().min(GROUPED);
        for g in (0..grouped).step_by(4) {
            let half = std::array::from_fn(|i| if g + i < grouped { 0.5 * q[g + i] } else { 0.0 });
            let (s, c) = libm4::sincos(half);
            sin[g..g + 4].copy_from_slice(&s);
            cos[g..g + 4].copy_from_slice(&c);
        }
        poses[0] = Isometry3::identity();
        for (j, joint) in self.joints.iter().enumerate() {
            let value = joint.q_index.map(|d| {
                let v = if d < GROUPED {
                    JointValue {
                        q: q[d],
                        sin: sin[d],
                        cos: cos[d],
                    }
                } else {
                    JointValue::new(q[d])
                };
                keep(d, &v);
                v
            });
            poses[j + 1] = self.place(&poses[j], joint, value.as_ref());
        }
    }

    /// The pose of `joint`'s child link from its parent's pose and the joint's
    /// value (None for a fixed joint): `parent * origin * motion`, leaving
    /// out the products by the identity parts of `origin` and of a
    /// rotation's motion (its zero translation) and [`about_axis`]'s zero
    /// terms. Each term left out is a product with an exact 0 or 1, so the
    /// numbers are the full product's (up to the sign of an exact zero).
    #[inline(always)]
    pub fn place(
        &self,
        parent: &Isometry3<f64>,
        joint: &ChainJoint,
        value: Option<&JointValue>,
    ) -> Isometry3<f64> {
        let pose = match joint.origin_kind {
            OriginKind::Identity => *parent,
            OriginKind::Translation => Isometry3::from_parts(
                Translation3::from(
                    parent.translation.vector + parent.rotation * joint.origin.translation.vector,
                ),
                parent.rotation,
            ),
            OriginKind::General => parent * joint.origin,
        };
        match (value, joint.axis_index) {
            (None, _) => pose,
            // the motion's quaternion (axis sin, cos) about coordinate axis k
            (Some(v), Some(k)) => Isometry3::from_parts(
                pose.translation,
                about_axis_by(&pose.rotation, joint.axis[k] * v.sin, v.cos, k),
            ),
            (Some(v), None) => pose * joint.motion_of(v),
        }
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
    /// `jac`, 3 rows), computed from link poses: column d is `a x (p - o)`
    /// for a rotation about the world axis `a` through `o`, and `a` for a
    /// translation.
    pub fn jacobian_from(&self, poses: &[Isometry3<f64>], jac: &mut [f64]) {
        let hand = self.hand_pose_from(poses).translation.vector;
        for (j, joint) in self.joints.iter().enumerate() {
            let Some(d) = joint.q_index else { continue };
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
}

#[cfg(test)]
// tests build inputs and references with the platform's functions
#[allow(clippy::disallowed_methods)]
pub(crate) mod tests {
    use crate::kinematics::{ChainSpec, HOAP3_URDF};

    use super::*;

    pub(crate) fn hoap3() -> Chain {
        Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap()
    }

    fn hand(chain: &Chain, q_deg: [f64; 4]) -> Vector3<f64> {
        let q: Vec<f64> = q_deg.iter().map(|d| d.to_radians()).collect();
        chain.fk(&q).unwrap().translation.vector
    }

    #[test]
    fn the_shortened_products_are_nalgebras_numbers() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut angle = || rng.random_range(-4.0..4.0);
        for _ in 0..2000 {
            let p = UnitQuaternion::from_euler_angles(angle(), angle(), angle());
            let (q, t) = (angle(), Vector3::new(angle(), angle(), angle()));
            for (k, sign) in [
                (0, 1.0),
                (1, 1.0),
                (2, 1.0),
                (0, -1.0),
                (1, -1.0),
                (2, -1.0),
            ] {
                let mut axis = Vector3::zeros();
                axis[k] = sign;
                let joint = ChainJoint::new(
                    "j".into(),
                    JointKind::Revolute,
                    Isometry3::translation(t.x, t.y, t.z),
                    axis,
                    Some(0),
                );
                assert_eq!(
                    (joint.origin_kind, joint.axis_index),
                    (OriginKind::Translation, Some(k))
                );
                let parent = Isometry3::from_parts(Translation3::from(-t), p);
                let full = parent * joint.origin * joint.motion(q);
                // == on floats: equal numbers, a zero's sign aside
                assert_eq!(
                    hoap3().place(&parent, &joint, Some(&JointValue::new(q))),
                    full
                );
            }
        }
        let tilted = ChainJoint::new(
            "j".into(),
            JointKind::Revolute,
            Isometry3::rotation(Vector3::x()),
            Vector3::new(0.6, 0.8, 0.0),
            Some(0),
        );
        assert_eq!(
            (tilted.origin_kind, tilted.axis_index),
            (OriginKind::General, None)
        );
        let slider = ChainJoint::new(
            "j".into(),
            JointKind::Prismatic,
            Isometry3::identity(),
            Vector3::z(),
            Some(0),
        );
        assert_eq!(
            (slider.origin_kind, slider.axis_index),
            (OriginKind::Identity, None)
        );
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
    fn wrong_configurations_are_errors() {
        assert!(hoap3().fk(&[0.0; 3]).is_err());
        assert!(hoap3().fk(&[0.0, f64::NAN, 0.0, 0.0]).is_err());
    }
}
