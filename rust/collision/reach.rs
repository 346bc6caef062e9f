//! How far a link shape's core can move per unit of each joint's motion,
//! whatever the configuration: what lets a slide's subset take its verdict
//! from the step's candidate (see `in_scene.rs`).

use nalgebra::{Isometry3, Point3};

use crate::kinematics::{Chain, JointKind};

/// Per joint index, a bound on how far a core point of a shape on link `k`
/// (at `local`, with core points `core`) moves per unit of the joint's
/// motion, whatever the configuration. A rotation by `a` moves a point by at
/// most `a` times its distance from the axis, which is at most the chain's
/// length from the joint to the point: the joint origins' translations
/// between them, the travel of a prismatic joint among them, and the point's
/// distance from its link's origin. A translation by `d` moves every point
/// by `d`. Joints past the shape's link do not move it (0).
pub(crate) fn core_reach(
    chain: &Chain,
    k: usize,
    local: &Isometry3<f64>,
    core: &[Point3<f64>],
) -> Vec<f64> {
    let from_link = core
        .iter()
        .map(|c| (local * c).coords.norm())
        .fold(0.0, f64::max);
    let mut reach = vec![0.0; chain.dof()];
    // the chain's length from link j + 1's origin (joint j's frame) out to the point
    let mut length = from_link;
    for j in (0..k).rev() {
        let joint = &chain.joints[j];
        if let Some(d) = joint.q_index {
            reach[d] = match joint.kind {
                JointKind::Prismatic => 1.0,
                _ => length,
            };
            if joint.kind == JointKind::Prismatic {
                length += chain.lower[d].abs().max(chain.upper[d].abs());
            }
        }
        length += joint.origin.translation.vector.norm();
    }
    reach
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::collision::arm::Arm;
    use crate::collision::shapes::capsule_core;
    use crate::ds::set_bits;
    use crate::kinematics::ChainSpec;

    /// Joints about tilted and coordinate axes, a slide, a fixed joint and
    /// capsules placed at angles in their links.
    const MIXED: &str = r#"<robot name="mixed">
      <link name="base"/>
      <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
        <origin xyz="0 0 0.1" rpy="0.3 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="l1"><collision><origin xyz="0.02 0.01 0.05" rpy="0 0.4 0.2"/>
        <geometry><capsule radius="0.02" length="0.1"/></geometry></collision></link>
      <joint name="b" type="prismatic"><parent link="l1"/><child link="l2"/>
        <origin xyz="0.05 0 0.1"/><axis xyz="0.6 0 0.8"/>
        <limit lower="-0.2" upper="0.3" effort="1" velocity="1"/></joint>
      <link name="l2"/>
      <joint name="c" type="revolute"><parent link="l2"/><child link="l3"/>
        <origin xyz="0 0.07 0" rpy="0 1.2 -0.4"/><axis xyz="0.48 0.6 0.64"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="l3"><collision><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/>
        <geometry><capsule radius="0.01" length="0.2"/></geometry></collision></link>
      <joint name="f" type="fixed"><parent link="l3"/><child link="l4"/>
        <origin xyz="0.2 0.03 0" rpy="0.5 0 0"/></joint>
      <link name="l4"/>
      <joint name="d" type="continuous"><parent link="l4"/><child link="l5"/>
        <origin xyz="0 0 0.04"/><axis xyz="1 0 0"/></joint>
      <link name="l5"><collision><origin xyz="0 0.05 0.02" rpy="1 0 0"/>
        <geometry><capsule radius="0.01" length="0.08"/></geometry></collision></link>
    </robot>"#;

    #[test]
    fn a_core_moves_no_farther_than_its_reach_times_the_joints_steps() {
        let arm = Arm::new(Chain::from_urdf_str(MIXED, &ChainSpec::default()).unwrap()).unwrap();
        assert_eq!((arm.dof(), arm.shapes.len()), (4, 3));
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut poses = vec![Isometry3::identity(); arm.chain.links.len()];
        let core_points = |q: &[f64], poses: &mut Vec<Isometry3<f64>>| -> Vec<Point3<f64>> {
            arm.chain.link_poses_into(q, poses);
            arm.shapes
                .iter()
                .flat_map(|ls| {
                    let pose = ls.placed(&poses[ls.link]);
                    capsule_core(&ls.shape).unwrap().map(|c| pose * c)
                })
                .collect()
        };
        let (mut tight, mut pairs) = (0.0f64, 0);
        for n in 0..20_000 {
            let q: Vec<f64> = (0..4)
                .map(|d| {
                    rng.random_range(arm.chain.lower[d].max(-3.0)..arm.chain.upper[d].min(3.0))
                })
                .collect();
            let size = [0.5, 0.01][n % 2];
            let mut moved = q.clone();
            let changed = rng.random_range(1u32..16);
            for d in set_bits(changed) {
                moved[d] = (q[d] + rng.random_range(-size..size))
                    .clamp(arm.chain.lower[d], arm.chain.upper[d]);
            }
            let (before, after) = (core_points(&q, &mut poses), core_points(&moved, &mut poses));
            for (k, ls) in arm.shapes.iter().enumerate() {
                let bound: f64 = set_bits(changed)
                    .map(|d| ls.reach[d] * (moved[d] - q[d]).abs())
                    .sum();
                for e in 0..2 {
                    let shift = (after[2 * k + e] - before[2 * k + e]).norm();
                    assert!(
                        shift <= bound + 1e-12,
                        "shape {k}, {q:?} -> {moved:?}: {shift} > {bound}"
                    );
                    if bound > 0.0 {
                        tight = tight.max(shift / bound);
                        pairs += 1;
                    }
                }
            }
        }
        // the bound is not loose everywhere: some motions come near it
        assert!(
            pairs > 10_000 && tight > 0.8,
            "{pairs} pairs, at most {tight} of the bound"
        );
        // joints past a shape's link do not move it
        assert_eq!(arm.shapes[0].reach[1..], [0.0; 3]);
    }
}
