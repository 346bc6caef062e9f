//! Building a [`Chain`] from a URDF robot description (read by urdf-rs).

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Vector3};

use super::chain::MIN_SIZE;
use super::chain::{
    AttachedLink, Chain, ChainJoint, ChainLink, JointKind, LinkCollision, Primitive,
};
use super::mesh;
use super::rotation::from_rpy;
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
    /// Skip mesh collision geometry (and list the links) instead of loading it.
    pub ignore_meshes: bool,
    /// The folder relative mesh names are read from (the URDF file's).
    pub base_dir: Option<PathBuf>,
    /// Folders that hold the packages `package://` mesh names point into.
    pub package_dirs: Vec<PathBuf>,
    /// Values of joints off the chain (a gripper's); the others are held at 0
    /// clamped into their limits, and mimic joints follow the joint they mimic.
    pub fixed_joints: Vec<(String, f64)>,
}

/// A URDF `origin`: translation `xyz`, then roll-pitch-yaw `rpy`; `what`
/// names the element in the error a non-finite value gets.
fn pose(origin: &urdf_rs::Pose, what: &str) -> Result<Isometry3<f64>, Error> {
    let (xyz, rpy) = (origin.xyz.0, origin.rpy.0);
    if !xyz.iter().chain(&rpy).all(|v| v.is_finite()) {
        return Err(Error::Urdf(format!(
            "{what} has a non-finite origin (xyz {xyz:?}, rpy {rpy:?})"
        )));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        from_rpy(rpy[0], rpy[1], rpy[2]),
    ))
}

/// A collision primitive's size: positive and finite (a capsule's length may be 0).
fn size(v: f64, what: &str, zero_ok: bool) -> Result<f64, Error> {
    if v.is_finite() && (v >= MIN_SIZE || (zero_ok && v == 0.0)) {
        Ok(v)
    } else {
        Err(Error::Urdf(format!(
            "{what} must be {} and finite, got {v}",
            if zero_ok {
                format!("0 or at least {MIN_SIZE:e} m")
            } else {
                format!("at least {MIN_SIZE:e} m")
            }
        )))
    }
}

/// The links of a URDF by name and, for every child link, its parent joint.
struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, Error> {
        let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
        for l in &robot.links {
            if links.insert(l.name.as_str(), l).is_some() {
                return Err(Error::Urdf(format!("two links are named {:?}", l.name)));
            }
        }
        let mut joint_names = HashSet::new();
        for j in &robot.joints {
            if !joint_names.insert(j.name.as_str()) {
                return Err(Error::Urdf(format!("two joints are named {:?}", j.name)));
            }
        }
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
        if kind != JointKind::Continuous && !(lo.is_finite() && hi.is_finite()) {
            return Err(Error::Urdf(format!(
                "joint {:?} has non-finite limits [{lo}, {hi}]",
                j.name
            )));
        }
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            return Err(Error::Urdf(format!(
                "joint {:?} needs limits with lower < upper, got [{lo}, {hi}] (a missing <limit> reads as [0, 0])",
                j.name
            )));
        }
        Some((lo, hi))
    };
    let origin = pose(&j.origin, &format!("joint {:?}", j.name))?;
    let axis = if axis.norm() > 0.0 {
        axis.normalize()
    } else {
        axis
    };
    let joint = ChainJoint::new(
        j.name.clone(),
        kind,
        origin,
        axis,
        limits.map(|_| next_index),
    );
    Ok((joint, limits))
}

/// A URDF link with its collision primitives; meshes are refused, or
/// skipped and listed in `ignored` when `ignore_meshes`.
fn chain_link(
    link: &urdf_rs::Link,
    last_q_index: Option<usize>,
    spec: &ChainSpec,
    ignored: &mut Vec<String>,
) -> Result<ChainLink, Error> {
    let mut collisions = Vec::new();
    for c in &link.collision {
        let what = |field: &str| format!("link {:?}: collision {field}", link.name);
        let prim = match &c.geometry {
            urdf_rs::Geometry::Box { size: s } => {
                for v in s.0 {
                    size(v, &what("box size"), false)?;
                }
                Primitive::Box {
                    half_extents: Vector3::from(s.0) * 0.5,
                }
            }
            urdf_rs::Geometry::Sphere { radius } => Primitive::Sphere {
                radius: size(*radius, &what("sphere radius"), false)?,
            },
            urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Cylinder {
                radius: size(*radius, &what("cylinder radius"), false)?,
                length: size(*length, &what("cylinder length"), false)?,
            },
            urdf_rs::Geometry::Capsule { radius, length } => Primitive::Capsule {
                radius: size(*radius, &what("capsule radius"), false)?,
                length: size(*length, &what("capsule length"), true)?,
            },
            urdf_rs::Geometry::Mesh { filename, scale } => {
                if spec.ignore_meshes {
                    if !ignored.contains(&link.name) {
                        ignored.push(link.name.clone());
                    }
                    continue;
                }
                let scale = scale.map_or([1.0; 3], |s| s.0);
                for v in scale {
                    size(v.abs(), &what("mesh scale"), false)?;
                }
                let path = mesh::resolve(filename, spec.base_dir.as_deref(), &spec.package_dirs)
                    .map_err(|e| Error::Urdf(format!("link {:?}: {e}", link.name)))?;
                let points = mesh::vertices(&path, scale)
                    .map_err(|e| Error::Urdf(format!("link {:?}: {e}", link.name)))?;
                Primitive::ConvexHull { points }
            }
        };
        let placement = pose(
            &c.origin,
            &format!("a collision element of link {:?}", link.name),
        )?;
        collisions.push(LinkCollision {
            primitive: prim,
            placement,
            link: link.name.clone(),
        });
    }
    Ok(ChainLink {
        name: link.name.clone(),
        collisions,
        last_q_index,
    })
}

/// The value a joint off the chain is held at: `fixed_joints`' value, else
/// the mimicked joint's `multiplier * value + offset`, else 0; clamped into
/// the joint's limits. `seen` guards against mimic cycles.
fn branch_value(
    tree: &Tree,
    joint: &urdf_rs::Joint,
    spec: &ChainSpec,
    chain_joints: &[ChainJoint],
    seen: &mut Vec<String>,
) -> Result<f64, Error> {
    if seen.contains(&joint.name) {
        return Err(Error::Urdf(format!(
            "joint {:?}: its mimic joints form a cycle",
            joint.name
        )));
    }
    seen.push(joint.name.clone());
    let given = spec
        .fixed_joints
        .iter()
        .find(|(n, _)| *n == joint.name)
        .map(|(_, v)| *v);
    let value = match (given, &joint.mimic) {
        (Some(v), _) => v,
        (None, Some(m)) => {
            if chain_joints.iter().any(|j| j.name == m.joint) {
                return Err(Error::Urdf(format!(
                    "joint {:?} off the chain mimics the chain's joint {:?}; a link that moves with the chain's joints \
                     but is not on the chain is not supported",
                    joint.name, m.joint
                )));
            }
            let Some(other) = tree.robot.joints.iter().find(|j| j.name == m.joint) else {
                return Err(Error::Urdf(format!(
                    "joint {:?} mimics {:?}, which is not in the URDF",
                    joint.name, m.joint
                )));
            };
            let base = branch_value(tree, other, spec, chain_joints, seen)?;
            m.multiplier.unwrap_or(1.0) * base + m.offset.unwrap_or(0.0)
        }
        (None, None) => 0.0,
    };
    if !value.is_finite() {
        return Err(Error::Urdf(format!(
            "joint {:?} would be held at {value}",
            joint.name
        )));
    }
    Ok(match joint.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic => value.clamp(
            joint.limit.lower.min(joint.limit.upper),
            joint.limit.upper.max(joint.limit.lower),
        ),
        _ => value,
    })
}

/// A link reached on a branch: its name, its pose in the carrier's frame
/// and the branch joints held between them.
type Branch = (String, Isometry3<f64>, Vec<(String, f64)>);

/// Hangs every link off the chain on the chain link it branches from, at
/// its joints' held values: its collision primitives join that link's, so
/// they move rigidly with it. Returns what was attached.
fn attach_branches(
    tree: &Tree,
    links: &mut [ChainLink],
    chain_joints: &[ChainJoint],
    spec: &ChainSpec,
    ignored: &mut Vec<String>,
) -> Result<Vec<AttachedLink>, Error> {
    let on_chain: Vec<String> = links.iter().map(|l| l.name.clone()).collect();
    for (name, v) in &spec.fixed_joints {
        let Some(j) = tree.robot.joints.iter().find(|j| j.name == *name) else {
            return Err(invalid(format!(
                "fixed_joints names {name:?}, which is not a joint of the URDF"
            )));
        };
        if chain_joints.iter().any(|c| c.name == *name) {
            return Err(invalid(format!(
                "fixed_joints names {name:?}, a joint of the chain from base to tip; only joints off it can be held"
            )));
        }
        if !v.is_finite() || matches!(j.joint_type, urdf_rs::JointType::Fixed) {
            return Err(invalid(format!(
                "fixed_joints {name:?} = {v}: expected a finite value for a movable joint"
            )));
        }
    }
    let mut attached = Vec::new();
    for carrier in links.iter_mut() {
        // Depth-first over the subtree below this chain link, off the chain.
        let mut stack: Vec<Branch> =
            vec![(carrier.name.clone(), Isometry3::identity(), Vec::new())];
        let mut extra = Vec::new();
        while let Some((parent, pose, held)) = stack.pop() {
            for j in tree.robot.joints.iter().filter(|j| j.parent.link == parent) {
                if on_chain.contains(&j.child.link) {
                    continue;
                }
                let value = branch_value(tree, j, spec, chain_joints, &mut Vec::new())?;
                let (cj, _) = chain_joint(j, 0).map_err(|e| match e {
                    Error::Urdf(m) => Error::Urdf(format!("{m} (on a branch off the chain)")),
                    other => other,
                })?;
                let mut child_pose = pose * cj.origin;
                let mut child_held = held.clone();
                if cj.q_index.is_some() {
                    child_pose *= cj.motion(value);
                    child_held.push((j.name.clone(), value));
                }
                let link = tree.links[j.child.link.as_str()];
                let branch = chain_link(link, None, spec, ignored)?;
                if !branch.collisions.is_empty() {
                    for c in branch.collisions {
                        extra.push(LinkCollision {
                            placement: child_pose * c.placement,
                            ..c
                        });
                    }
                    attached.push(AttachedLink {
                        name: link.name.clone(),
                        carrier: carrier.name.clone(),
                        joints: child_held.clone(),
                    });
                }
                stack.push((link.name.clone(), child_pose, child_held));
            }
        }
        carrier.collisions.extend(extra);
    }
    Ok(attached)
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
        let spec = ChainSpec {
            base_dir: spec
                .base_dir
                .clone()
                .or_else(|| Path::new(path).parent().map(Path::to_path_buf)),
            ..spec.clone()
        };
        Self::from_urdf_str(&text, &spec)
    }

    fn from_robot(robot: &urdf_rs::Robot, spec: &ChainSpec) -> Result<Self, Error> {
        let tree = Tree::new(robot)?;
        let tip = tree.tip(spec.tip_link.as_ref())?;
        let (path, base) = tree.path(spec.base_link.as_ref(), &tip)?;

        let mut ignored = Vec::new();
        let mut links = vec![chain_link(
            tree.links[base.as_str()],
            None,
            spec,
            &mut ignored,
        )?];
        let mut joints = Vec::new();
        let (mut lower, mut upper, mut velocity) = (Vec::new(), Vec::new(), Vec::new());
        let mut last_q_index: Option<usize> = None;
        for j in path {
            let (joint, limits) = chain_joint(j, lower.len())?;
            if let Some((lo, hi)) = limits {
                lower.push(lo);
                upper.push(hi);
                let v = j.limit.velocity;
                velocity.push(if v.is_finite() && v > 0.0 {
                    v
                } else {
                    f64::INFINITY
                });
                last_q_index = joint.q_index;
            }
            joints.push(joint);
            links.push(chain_link(
                tree.links[j.child.link.as_str()],
                last_q_index,
                spec,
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
        let attached = attach_branches(&tree, &mut links, &joints, spec, &mut ignored)?;
        Ok(Self {
            name: robot.name.clone(),
            joints,
            links,
            lower,
            upper,
            velocity,
            tip_offset: Vector3::from(off),
            ignored_mesh_links: ignored,
            attached,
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

    /// A hand on one joint with two fingers off the chain, the second
    /// mimicking the first mirrored, and a tip link beyond the hand.
    const GRIPPER: &str = r#"<robot name="g"><link name="base"/><link name="tip"/>
      <link name="hand"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
      <link name="left"><collision><origin xyz="0 0 0.02"/><geometry><box size="0.01 0.01 0.04"/></geometry></collision></link>
      <link name="right"><collision><origin xyz="0 0 0.02"/><geometry><box size="0.01 0.01 0.04"/></geometry></collision></link>
      <joint name="wrist" type="revolute"><parent link="base"/><child link="hand"/><origin xyz="0 0 0.5"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="to_tip" type="fixed"><parent link="hand"/><child link="tip"/><origin xyz="0 0 0.1"/></joint>
      <joint name="f1" type="prismatic"><parent link="hand"/><child link="left"/><origin xyz="0 0 0.01"/>
        <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
      <joint name="f2" type="prismatic"><parent link="hand"/><child link="right"/><origin xyz="0 0 0.01"/>
        <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/><mimic joint="f1"/></joint>
    </robot>"#;

    #[test]
    fn links_off_the_chain_ride_on_their_carrier_at_their_held_values() {
        let spec = ChainSpec {
            tip_link: Some("tip".into()),
            fixed_joints: vec![("f1".into(), 0.03)],
            ..ChainSpec::default()
        };
        let c = Chain::from_urdf_str(GRIPPER, &spec).unwrap();
        assert_eq!(c.dof(), 1);
        let mut names: Vec<&str> = c.attached.iter().map(|a| a.name.as_str()).collect();
        names.sort_unstable();
        assert_eq!(names, ["left", "right"]);
        assert!(c.attached.iter().all(|a| a.carrier == "hand"));
        let hand = &c.links[1];
        assert_eq!(hand.name, "hand");
        let y_of = |link: &str| {
            let col = hand.collisions.iter().find(|k| k.link == link).unwrap();
            (
                col.placement.translation.vector.y,
                col.placement.translation.vector.z,
            )
        };
        // f1 = 0.03 along +y; f2 mimics it along -y; both 0.01 + 0.02 up
        assert!((y_of("left").0 - 0.03).abs() < 1e-12 && (y_of("left").1 - 0.03).abs() < 1e-12);
        assert!((y_of("right").0 + 0.03).abs() < 1e-12);
        // the default is 0 clamped into the limits; a value outside them is clamped
        let c0 = Chain::from_urdf_str(
            GRIPPER,
            &ChainSpec {
                fixed_joints: vec![],
                ..spec.clone()
            },
        )
        .unwrap();
        assert!(c0
            .attached
            .iter()
            .all(|a| a.joints.iter().all(|(_, v)| *v == 0.0)));
        let wide = ChainSpec {
            fixed_joints: vec![("f1".into(), 0.5)],
            ..spec.clone()
        };
        let cw = Chain::from_urdf_str(GRIPPER, &wide).unwrap();
        assert!(cw
            .attached
            .iter()
            .all(|a| a.joints.iter().all(|(_, v)| *v == 0.04)));
        for (bad, needle) in [
            ("wrist", "a joint of the chain"),
            ("f9", "not a joint of the URDF"),
        ] {
            let s = ChainSpec {
                fixed_joints: vec![(bad.into(), 0.0)],
                ..spec.clone()
            };
            let err = Chain::from_urdf_str(GRIPPER, &s).unwrap_err();
            assert!(err.to_string().contains(needle), "{err}");
        }
    }

    /// A two-link arm whose pieces a test replaces.
    fn arm(origin: &str, limit: &str, geometry: &str, second_joint: &str) -> String {
        format!(
            r#"<robot name="r"><link name="a"/>
            <link name="b"><collision><geometry>{geometry}</geometry></collision></link>
            <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
              <origin {origin}/><axis xyz="0 0 1"/><limit {limit} effort="1" velocity="1"/></joint>
            {second_joint}</robot>"#
        )
    }

    fn refused(text: &str, needle: &str) {
        match Chain::from_urdf_str(text, &ChainSpec::default()) {
            Err(Error::Urdf(m)) => assert!(m.contains(needle), "{m:?} should name {needle:?}"),
            other => panic!("accepted, or the wrong error: {other:?}"),
        }
    }

    #[test]
    fn non_finite_values_duplicates_and_bad_sizes_are_refused_with_the_element_named() {
        let ok = (
            r#"xyz="0 0 0.1" rpy="0 0 0""#,
            r#"lower="-1" upper="1""#,
            r#"<capsule radius="0.01" length="0.1"/>"#,
        );
        assert!(Chain::from_urdf_str(&arm(ok.0, ok.1, ok.2, ""), &ChainSpec::default()).is_ok());
        refused(
            &arm(r#"xyz="0 -inf 0""#, ok.1, ok.2, ""),
            "joint \"j\" has a non-finite origin",
        );
        refused(
            &arm(r#"xyz="0 0 0" rpy="nan 0 0""#, ok.1, ok.2, ""),
            "non-finite origin",
        );
        refused(
            &arm(ok.0, r#"lower="-inf" upper="1""#, ok.2, ""),
            "non-finite limits",
        );
        refused(
            &arm(ok.0, r#"lower="1" upper="-1""#, ok.2, ""),
            "lower < upper",
        );
        refused(
            &arm(ok.0, ok.1, r#"<capsule radius="0.01" length="-0.1"/>"#, ""),
            "capsule length must be 0 or at least",
        );
        refused(
            &arm(ok.0, ok.1, r#"<sphere radius="0"/>"#, ""),
            "sphere radius must be at least",
        );
        refused(
            &arm(ok.0, ok.1, r#"<box size="0.1 nan 0.1"/>"#, ""),
            "box size",
        );
        refused(
            &arm(ok.0, ok.1, r#"<cylinder radius="0.1" length="-2"/>"#, ""),
            "link \"b\": collision cylinder length",
        );
        let twin = r#"<link name="c"/><joint name="j" type="fixed"><parent link="b"/><child link="c"/></joint>"#;
        refused(&arm(ok.0, ok.1, ok.2, twin), "two joints are named \"j\"");
        let twin_link = r#"<link name="b"/>"#;
        refused(
            &arm(ok.0, ok.1, ok.2, twin_link),
            "two links are named \"b\"",
        );
    }
}
