//! A capsule's contact with a box at a blocked step's candidate,
//! carried to the slide's subsets to first order in the joints, with a
//! bound on the rest: what lets a subset that leaves some joints behind be
//! found blocked without forward kinematics or its exact test (see
//! `in_scene.rs`).
//!
//! At the candidate `q_c` let `w` be the point of the capsule's core
//! segment nearest the box (inside it when the core enters it). A subset moves the joints `B` it leaves behind back by
//! `Δ_d = q_c,d - x_d`, along `q(t) = q_c - t Δ_B`, `t` in `[0, 1]`. A
//! revolute joint `d` turns every point beyond it about its world axis
//! `ω_d` through its origin `o_d`, so
//!
//! ```text
//! w(1) = w + Σ_{d∈B} -Δ_d ω_d × (w - o_d) + R,   |R| <= E / 2,
//! E    = Σ_{d∈B} |Δ_d| (2 S_<d ρ_d + Σ_{e∈B, e>=d} |Δ_e| ρ_e),   S_<d = Σ_{e∈B, e<d} |Δ_e|
//! ```
//!
//! (Taylor's remainder, `|w''| <= E`: the axis `ω_d` turns at most at
//! `S_<d`, `w - o_d` changes at most at `S_<d ρ_d + Σ_{e>=d} |Δ_e| ρ_e`,
//! with `ρ_d` the chain's length from joint `d` to the core, which bounds
//! `|w - o_d|` in every configuration: [`super::reach::core_reach`]). The
//! distance to a box is 1-Lipschitz, so the moved point is within
//! `dist(w_lin, box) + E / 2` of the box, and the capsule touches it when
//! that is below its radius.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use super::shapes::BoxContact;
use crate::ds::set_bits;
use crate::kinematics::{Chain, JointKind};

/// A capsule's nearest core point to a box and the point's motion per
/// joint, in the box's frame.
#[derive(Debug, Clone)]
pub(crate) struct LinearContact {
    point: Vector3<f64>,
    /// Per configuration index up to the shape's last: `ω_d × (w - o_d)`,
    /// the point's velocity per unit of joint `d`, box frame.
    motion: Vec<Vector3<f64>>,
    half: Vector3<f64>,
    radius: f64,
}

impl LinearContact {
    /// Room for a shape moved by configuration indices `0..=last`.
    pub(crate) fn new(last: usize) -> Self {
        Self {
            point: Vector3::zeros(),
            motion: vec![Vector3::zeros(); last + 1],
            half: Vector3::zeros(),
            radius: 0.0,
        }
    }

    /// Whether the chain's joints that move link `link` all turn (a
    /// prismatic joint's motion has another remainder): only then may a
    /// contact of a shape on it be carried.
    pub(crate) fn carried_on(chain: &Chain, link: usize) -> bool {
        chain.joints[..link]
            .iter()
            .filter(|j| j.q_index.is_some())
            .all(|j| matches!(j.kind, JointKind::Revolute | JointKind::Continuous))
    }

    /// Takes `contact`, the core point nearest the box at `box_pose` of a
    /// capsule on link `link` placed at `shape_pose` (its core from `a` to
    /// `b` in its frame), with each link's pose from `pose_of`.
    pub(crate) fn take(
        &mut self,
        chain: &Chain,
        link: usize,
        mut pose_of: impl FnMut(usize) -> Isometry3<f64>,
        (shape_pose, a, b): (&Isometry3<f64>, Point3<f64>, Point3<f64>),
        box_pose: &Isometry3<f64>,
        contact: &BoxContact,
    ) {
        let w = (shape_pose * (a + (b - a) * contact.t)).coords;
        // the box's frame turned only when it is (a table's is not)
        let upright = box_pose.rotation == UnitQuaternion::identity();
        for (j, joint) in chain.joints[..link].iter().enumerate() {
            if let Some(d) = joint.q_index {
                // joint j turns link j + 1 about its axis through that link's origin
                let child = pose_of(j + 1);
                let v = (child.rotation * joint.axis).cross(&(w - child.translation.vector));
                self.motion[d] = if upright {
                    v
                } else {
                    box_pose.rotation.inverse_transform_vector(&v)
                };
            }
        }
        self.point = contact.point.coords;
        self.half = contact.half;
        self.radius = contact.radius;
    }

    /// Whether the capsule certainly still touches the box once the joints
    /// `joints` (a bit mask) move by `sign * step[d]`, with `reach` the
    /// shape's [`super::reach::core_reach`] and `margin` above the rounding.
    pub(crate) fn still_touches(
        &self,
        joints: u32,
        sign: f64,
        step: &[f64],
        reach: &[f64],
        margin: f64,
    ) -> bool {
        let mut p = self.point;
        let mut tail: f64 = set_bits(joints).map(|e| step[e].abs() * reach[e]).sum();
        let (mut bound, mut before) = (0.0, 0.0);
        for d in set_bits(joints) {
            p += self.motion[d] * (sign * step[d]);
            // |Δ_d| (2 S_<d ρ_d + Σ_{e>=d} |Δ_e| ρ_e)
            let size = step[d].abs();
            bound += size * (2.0 * before * reach[d] + tail);
            before += size;
            tail -= size * reach[d];
        }
        let room = self.radius - 0.5 * bound - margin;
        if room <= 0.0 {
            return false;
        }
        let sq: f64 = (0..3)
            .map(|i| {
                let out = (p[i].abs() - self.half[i]).max(0.0);
                out * out
            })
            .sum();
        sq < room * room
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::collision::arm::Arm;
    use crate::collision::scene::{Body, Scene};
    use crate::collision::shapes::{capsule_box_contact, capsule_core, touching};
    use crate::kinematics::{ChainSpec, Primitive};

    /// Four joints about tilted and coordinate axes, turned origins, a fixed
    /// joint, capsules placed at angles in their links.
    const TILTED: &str = r#"<robot name="tilted">
      <link name="base"/>
      <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
        <origin xyz="0 0 0.1" rpy="0.3 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="l1"><collision><origin xyz="0.02 0.01 0.08" rpy="0 0.4 0.2"/>
        <geometry><capsule radius="0.02" length="0.1"/></geometry></collision></link>
      <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/>
        <origin xyz="0.05 0 0.15" rpy="0 0.2 0"/><axis xyz="0.6 0 0.8"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="l2"><collision><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/>
        <geometry><capsule radius="0.015" length="0.2"/></geometry></collision></link>
      <joint name="f" type="fixed"><parent link="l2"/><child link="l3"/>
        <origin xyz="0.2 0.03 0" rpy="0.5 0 0"/></joint>
      <link name="l3"/>
      <joint name="c" type="continuous"><parent link="l3"/><child link="l4"/>
        <origin xyz="0 0 0.04"/><axis xyz="0.48 0.6 0.64"/></joint>
      <link name="l4"><collision><origin xyz="0.08 0 0" rpy="0 1.5707963 0.3"/>
        <geometry><capsule radius="0.01" length="0.14"/></geometry></collision></link>
      <joint name="d" type="revolute"><parent link="l4"/><child link="l5"/>
        <origin xyz="0.16 0 0" rpy="0 0 0.7"/><axis xyz="0 1 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="l5"><collision><origin xyz="0.05 0 0.01" rpy="1 0 0"/>
        <geometry><capsule radius="0.012" length="0.08"/></geometry></collision></link>
    </robot>"#;

    #[test]
    fn a_carried_contact_touches_where_the_arm_does() {
        let chain = Chain::from_urdf_str(TILTED, &ChainSpec::default()).unwrap();
        let arm = Arm::new(chain).unwrap();
        assert_eq!((arm.dof(), arm.shapes.len()), (4, 4));
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut poses = vec![Isometry3::identity(); arm.chain.links.len()];
        let mut contact: Vec<LinearContact> = arm
            .shapes
            .iter()
            .map(|ls| LinearContact::new(ls.last_q_index))
            .collect();
        let (mut certified, mut touching_subsets) = (0, 0);
        for n in 0..20_000 {
            // a box turned every way (upright every fourth), near the arm
            let rpy = match n % 4 {
                0 => [0.0; 3],
                _ => [0.0; 3].map(|_| rng.random_range(-3.0..3.0)),
            };
            let at = Vector3::from_fn(|_, _| rng.random_range(-0.3..0.3));
            let half = Vector3::from_fn(|_, _| rng.random_range(0.02..0.15));
            let body = Body::new("box", Primitive::Box { half_extents: half }, at.into(), rpy);
            let scene = Scene::new(&[body.unwrap()], &[]).unwrap();
            let ob = &scene.obstacles[0];
            let q: Vec<f64> = (0..4).map(|_| rng.random_range(-2.5..2.5)).collect();
            let size = [0.3, 0.05, 0.01][n % 3];
            let step: Vec<f64> = (0..4).map(|_| rng.random_range(-size..size)).collect();
            arm.chain.link_poses_into(&q, &mut poses);
            for (i, ls) in arm.shapes.iter().enumerate() {
                let pose = ls.placed(&poses[ls.link]);
                let c = capsule_box_contact(&pose, &ls.shape, &ob.pose, &ob.shape).unwrap();
                if c.depth <= 0.0 {
                    continue;
                }
                assert!(LinearContact::carried_on(&arm.chain, ls.link));
                let [a, b] = capsule_core(&ls.shape).unwrap();
                contact[i].take(
                    &arm.chain,
                    ls.link,
                    |l| poses[l],
                    (&pose, a, b),
                    &ob.pose,
                    &c,
                );
                let last = (2u32 << ls.last_q_index) - 1;
                for behind in 1..16u32 {
                    let behind = behind & last;
                    if !contact[i].still_touches(behind, -1.0, &step, &ls.reach, 1e-9) {
                        continue;
                    }
                    // the subset's configuration, the joints behind moved back
                    let moved: Vec<f64> = (0..4)
                        .map(|d| q[d] - if behind & (1 << d) != 0 { step[d] } else { 0.0 })
                        .collect();
                    let mut at = vec![Isometry3::identity(); poses.len()];
                    arm.chain.link_poses_into(&moved, &mut at);
                    let there = ls.placed(&at[ls.link]);
                    assert!(
                        touching(&there, &ls.shape, &ob.pose, &ob.shape),
                        "shape {i}, {q:?} back by {step:?} on {behind:b}"
                    );
                    certified += 1;
                    touching_subsets += usize::from(behind != 0);
                }
            }
        }
        // the certificate decides subsets that leave joints behind, not only the candidate
        assert!(
            certified > 5_000 && touching_subsets > 3_000,
            "{certified} certified, {touching_subsets} with joints left behind"
        );
    }
}
