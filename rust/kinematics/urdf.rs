//! Building a [`Chain`] from a URDF robot description (read by urdf-rs).

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::chain::{Chain, ChainJoint, ChainLink, JointKind, Primitive};
use crate::error::{invalid, Error};

/// How a chain is cut out of a URDF tree.
#[derive(Debug, Clone, Default)]
pub struct ChainSpec {
    /// The chain's first link; default: the root of the tree.
    pub base_link: Option<String>,
    /// The chain's last link; default: the tree's only leaf.
    pub tip_link: Option<String>,
    /// The hand point in the tip link's frame.
    pub tip_offset: [f64; 3],
    /// Skip mesh collision geometry instead of refusing it.
    pub ignore_meshes: bool,
}

/// A URDF `origin`: translation `xyz`, then roll-pitch-yaw `rpy`.
fn pose(xyz: &[f64; 3], rpy: &[f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The links of a URDF by name and, for every child link, its parent joint.
struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, Error> {
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &robot.joints {
            for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(link.as_str()) {
                    return Err(Error::Urdf(format!(
                        "joint {:?} names a {role} link {link:?} that does not exist",
                        j.name
                    )));
                }
            }
            if parent_joint.insert(j.child.link.as_str(), j).is_some() {
                return Err(Error::Urdf(format!(
                    "link {:?} has more than one parent joint",
                    j.child.link
                )));
            }
        }
        Ok(Self {
            robot,
            links,
            parent_joint,
        })
    }

    /// The tip link: the one named, else the tree's only leaf.
    fn tip(&self, named: Option<&String>) -> Result<String, Error> {
        if let Some(t) = named {
            if !self.links.contains_key(t.as_str()) {
                return Err(Error::Urdf(format!("tip link {t:?} is not in the URDF")));
            }
            return Ok(t.clone());
        }
        let has_children: HashSet<&str> = self
            .robot
            .joints
            .iter()
            .map(|j| j.parent.link.as_str())
            .collect();
        let leaves: Vec<&str> = self
            .robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !has_children.contains(n))
            .collect();
        match leaves.as_slice() {
            [one] => Ok(one.to_string()),
            [] => Err(Error::Urdf(
                "the URDF has no leaf link to use as tip".into(),
            )),
            many => Err(Error::Urdf(format!(
                "the URDF tree has {} leaf links ({}); name the tip link",
                many.len(),
                many.join(", ")
            ))),
        }
    }

    /// The joints from the base (the one named, else the root) down to
    /// `tip`, and the base link's name.
    fn path(
        &self,
        base: Option<&String>,
        tip: &str,
    ) -> Result<(Vec<&'a urdf_rs::Joint>, String), Error> {
        if let Some(b) = base {
            if !self.links.contains_key(b.as_str()) {
                return Err(Error::Urdf(format!("base link {b:?} is not in the URDF")));
            }
        }
        let mut path = Vec::new();
        let mut link = tip;
        loop {
            if base.map(String::as_str) == Some(link) {
                break;
            }
            match self.parent_joint.get(link) {
                Some(j) => {
                    path.push(*j);
                    link = j.parent.link.as_str();
                    if path.len() > self.robot.joints.len() {
                        return Err(Error::Urdf("the URDF's joints form a cycle".into()));
                    }
                }
                None => {
                    if let Some(b) = base {
                        return Err(Error::Urdf(format!(
                            "there is no chain from base link {b:?} to tip link {tip:?}"
                        )));
                    }
                    break;
                }
            }
        }
        path.reverse();
        Ok((path, link.to_string()))
    }
}

/// A URDF joint as a chain joint; `next_index` is the configuration index it
/// gets if it moves. Returns the joint and its limits (None when fixed).
fn chain_joint(
    j: &urdf_rs::Joint,
    next_index: usize,
) -> Result<(ChainJoint, Option<(f64, f64)>), Error> {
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
    let limits = if kind == JointKind::Fixed {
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
        Some((lo, hi))
    };
    let origin = pose(&j.origin.xyz.0, &j.origin.rpy.0);
    let joint = ChainJoint {
        name: j.name.clone(),
        kind,
        origin_is_identity: origin == Isometry3::identity(),
        origin,
        axis: if axis.norm() > 0.0 {
            axis.normalize()
        } else {
            axis
        },
        q_index: limits.map(|_| next_index),
    };
    Ok((joint, limits))
}

/// A URDF link with its collision primitives; meshes are refused, or
/// skipped and listed in `ignored` when `ignore_meshes`.
fn chain_link(
    link: &urdf_rs::Link,
    last_q_index: Option<usize>,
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
        last_q_index,
    })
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
        let tree = Tree::new(robot)?;
        let tip = tree.tip(spec.tip_link.as_ref())?;
        let (path, base) = tree.path(spec.base_link.as_ref(), &tip)?;

        let mut ignored = Vec::new();
        let mut links = vec![chain_link(
            tree.links[base.as_str()],
            None,
            spec.ignore_meshes,
            &mut ignored,
        )?];
        let mut joints = Vec::new();
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        let mut last_q_index: Option<usize> = None;
        for j in path {
            let (joint, limits) = chain_joint(j, lower.len())?;
            if let Some((lo, hi)) = limits {
                lower.push(lo);
                upper.push(hi);
                last_q_index = joint.q_index;
            }
            joints.push(joint);
            links.push(chain_link(
                tree.links[j.child.link.as_str()],
                last_q_index,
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
            links,
            lower,
            upper,
            tip_offset: Vector3::from(off),
            ignored_mesh_links: ignored,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::HOAP3_URDF;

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
    }
}
