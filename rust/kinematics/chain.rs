//! A serial kinematic chain: forward kinematics of every link and the hand
//! point's position Jacobian.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{check_vector, Error};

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
        let mut current = Isometry3::identity();
        poses[0] = current;
        for (j, joint) in self.joints.iter().enumerate() {
            // The same products, in the same order, as `place`.
            if !joint.origin_is_identity {
                current *= joint.origin;
            }
            if let Some(d) = joint.q_index {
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
