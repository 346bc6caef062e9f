//! Collision tests of the arm's links against a scene.
//!
//! Every query tests bounding boxes first and runs the exact test (parry's,
//! or the closed-form segment-box distance) only where they overlap.

mod arm;
mod hull;
mod in_scene;
mod linear;
mod reach;
mod scene;
mod segment_box;
mod shapes;
mod subset_memo;

pub use arm::{Arm, ShapeOutline, Touch};
pub use in_scene::ArmInScene;
pub use scene::{Body, Scene};
pub use shapes::hull_triangles;

#[cfg(test)]
// tests build inputs and references with the platform's functions
#[allow(clippy::disallowed_methods)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::ds::{Contact, DsParams, DynamicalSystem, JointLimits, Mode, Reach};
    use crate::kinematics::{Chain, ChainSpec, Primitive, HOAP3_URDF};

    fn arm() -> Arm {
        Arm::new(Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap()).unwrap()
    }

    fn cube(center: [f64; 3], half: f64) -> Body {
        Body::new(
            "cube",
            Primitive::Box {
                half_extents: Vector3::repeat(half),
            },
            center,
            [0.0; 3],
        )
        .unwrap()
    }
    /// The unmodulated dynamical system of `arm` from `start` to `goal` in `scene`.
    fn unmodulated(
        arm: &Arm,
        scene: &Scene,
        contact: Contact,
        start: &[f64],
        goal: &[f64],
    ) -> Result<crate::ds::Trajectory, crate::Error> {
        let limits = JointLimits::new(arm.chain.lower.clone(), arm.chain.upper.clone())?;
        let ds = DynamicalSystem::new(DsParams::default(), limits, contact)?;
        let zero = vec![0.0; ds.n_samples() * start.len()];
        let reach = Reach {
            start,
            goal,
            modulation: &zero,
            mode: Mode::Ds,
        };
        ds.rollout(reach, &mut arm.checker(scene))
    }

    #[test]
    fn outlines_give_each_shape_as_the_urdf_places_it() {
        let arm = arm();
        let outlines = arm.outlines();
        // the torso is fixed to the base: only the upper arm and forearm move
        assert_eq!(outlines.len(), 2);
        let fore = &outlines[1];
        assert_eq!(arm.chain.links[fore.link].name, "forearm");
        assert_eq!(fore.kind, "capsule");
        assert!((fore.sizes[0] - 0.022).abs() < 1e-15 && (fore.sizes[1] - 0.171).abs() < 1e-15);
        // the capsule's axis (z in its own frame) lies along the link's x, centred 8.55 cm out
        let centre = fore.local * nalgebra::Point3::origin();
        let axis = fore.local * Vector3::z();
        assert!((centre - nalgebra::Point3::new(0.0855, 0.0, 0.0)).norm() < 1e-12);
        assert!((axis - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn a_shape_is_placed_as_nalgebra_multiplies() {
        use nalgebra::{Isometry3, UnitQuaternion};
        let arm = arm();
        // both capsules turn about the link's y axis: the shortened product
        assert!(arm.shapes.iter().all(|s| s.placed_about_axis()));
        for n in 0..200 {
            let a = f64::from(n) * 0.1;
            let link = Isometry3::from_parts(
                Vector3::new(a.sin(), a.cos(), 0.3 * a).into(),
                UnitQuaternion::from_euler_angles(a, -0.7 * a, 1.3 * a),
            );
            for s in &arm.shapes {
                // == on floats: equal numbers, a zero's sign aside
                assert_eq!(s.placed(&link), link * s.local);
            }
        }
    }

    #[test]
    fn forearm_capsule_against_boxes_at_known_distances() {
        let arm = arm();
        // At q = 0 the forearm axis runs along x from 0.111 to 0.282 at y = -0.111, z = 0, radius 0.022.
        let q = [0.0; 4];
        let above =
            |gap: f64| Scene::new(&[cube([0.2, -0.111, 0.022 + gap + 0.01], 0.01)], &[]).unwrap();
        assert!((arm.distance(&q, &above(0.03)).unwrap() - 0.03).abs() < 1e-9);
        assert!(!arm.in_collision(&q, &above(0.001)).unwrap());
        assert!(arm.in_collision(&q, &above(-0.001)).unwrap());
        let inside = Scene::new(&[cube([0.2, -0.111, 0.0], 0.005)], &[]).unwrap();
        assert!(arm.in_collision(&q, &inside).unwrap());
        assert_eq!(
            arm.touches(&q, &inside).unwrap(),
            vec![Touch {
                link: "forearm".into(),
                obstacle: "cube".into()
            }]
        );
        // The torso (a base-link shape) is never tested: it does not move.
        assert_eq!(
            arm.collision_links(),
            vec!["upper_arm".to_string(), "forearm".to_string()]
        );
    }

    #[test]
    fn forbidden_volumes_test_the_hand_point_only() {
        let arm = arm();
        let vol = cube([0.282, -0.111, 0.0], 0.01);
        let scene = Scene::new(&[], &[vol]).unwrap();
        assert!(arm.hand_in_forbidden(&[0.0; 4], &scene).unwrap());
        assert!(!arm.in_collision(&[0.0; 4], &scene).unwrap());
        assert!(!arm
            .hand_in_forbidden(&[0.3, 0.0, 0.0, 0.0], &scene)
            .unwrap());
    }

    #[test]
    fn rollout_into_a_wall_stops_or_slides_and_never_enters() {
        let arm = arm();
        // Swing the straight arm down (shoulder pitch 0 -> 1.4) and out (roll -> -1.0)
        // through a plate below it; only by rolling out first can it pass the plate.
        let wall = Body::new(
            "wall",
            Primitive::Box {
                half_extents: Vector3::new(0.05, 0.15, 0.005),
            },
            [0.25, -0.111, -0.12],
            [0.0; 3],
        )
        .unwrap();
        let scene = Scene::new(&[wall], &[]).unwrap();
        let start = [0.0, -0.05, 0.0, -0.05];
        let goal = [1.4, -1.0, 0.0, -0.05];
        for contact in [Contact::Freeze, Contact::Slide] {
            let traj = unmodulated(&arm, &scene, contact, &start, &goal).unwrap();
            assert!(
                traj.blocked_steps() > 0,
                "{contact:?} should touch the wall"
            );
            for n in 0..traj.len() {
                assert!(
                    !arm.in_collision(traj.position(n), &scene).unwrap(),
                    "{contact:?} inside at {n}"
                );
            }
            let pitch_end = traj.last()[0];
            match contact {
                Contact::Freeze => {
                    assert!(pitch_end < 0.7, "freeze stops at the plate: {pitch_end}")
                }
                Contact::Slide => assert!(
                    (pitch_end - 1.4).abs() < 0.05,
                    "slide gets past the plate: {pitch_end}"
                ),
            }
        }
    }

    #[test]
    fn the_slides_shared_verdicts_are_the_direct_tests() {
        use crate::ds::Obstruction;
        use rand::{RngExt, SeedableRng};
        use rand_chacha::ChaCha8Rng;

        // Subsets in a scrambled order after the candidate's own test, as a
        // slide asks them: the seeded memo, the last blocker and the verdicts
        // taken from the candidate's overlap or its carried contact must not
        // change a verdict.
        let arm = arm();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // cubes all round the arm, so that every link blocks some steps
        let cubes: Vec<Body> = (0..12)
            .map(|_| {
                let d = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)).normalize();
                let at = d * rng.random_range(0.1..0.25);
                cube([at.x, at.y, at.z], 0.03)
            })
            .collect();
        let scene = Scene::new(&cubes, &[]).unwrap();
        let mut checker = arm.checker(&scene);
        let (mut steps, mut asked) = (0, 0);
        for _ in 0..20_000 {
            let xs: Vec<f64> = (0..4).map(|_| rng.random_range(-1.5..1.5)).collect();
            // large steps and small ones, as a rollout presses on an obstacle
            let size = [0.3, 0.03][steps as usize % 2];
            let cand: Vec<f64> = xs
                .iter()
                .map(|x| x + rng.random_range(-size..size))
                .collect();
            if arm.in_collision(&xs, &scene).unwrap() || !checker.blocks(&cand, 0) {
                continue;
            }
            steps += 1;
            checker.begin_subsets(&xs, &cand);
            let mut masks: Vec<u32> = (1..15).collect();
            masks.sort_by_key(|m| (m * 7 + steps) % 15);
            let at = |mask: u32| -> Vec<f64> {
                (0..4)
                    .map(|i| if mask & (1 << i) != 0 { cand[i] } else { xs[i] })
                    .collect()
            };
            // the masks answered together (every other step, before the
            // single ones fill the memo) find the first directly free one
            let first_free = masks
                .iter()
                .copied()
                .find(|&m| !arm.in_collision(&at(m), &scene).unwrap());
            let mut room = [0.0; 4];
            if steps % 2 == 0 {
                assert_eq!(
                    checker.first_free(&xs, &cand, &masks, &mut room),
                    first_free
                );
            }
            for &mask in &masks {
                let trial = at(mask);
                let first = (0..4).find(|&i| trial[i] != xs[i]).unwrap_or(4);
                let direct = arm.in_collision(&trial, &scene).unwrap();
                assert_eq!(
                    checker.blocks_subset(&trial, mask, first),
                    direct,
                    "{xs:?} {cand:?} {mask:b}"
                );
                asked += usize::from(direct);
            }
            if steps % 2 == 1 {
                assert_eq!(
                    checker.first_free(&xs, &cand, &masks, &mut room),
                    first_free
                );
            }
        }
        assert!(
            steps > 200 && asked > 1000 && checker.by_overlap > 100 && checker.by_contact > 100,
            "{steps} blocked steps, {asked} blocked subsets, {} by the overlap, {} by the contact",
            checker.by_overlap,
            checker.by_contact
        );
    }

    /// A serial arm of `n` revolute joints about y, each link a 5 cm capsule.
    fn long_arm(n: usize) -> Arm {
        let mut text = String::from(r#"<robot name="snake"><link name="l0"/>"#);
        for i in 1..=n {
            text += &format!(
                r#"<link name="l{i}"><collision><origin xyz="0.025 0 0"/>
                   <geometry><capsule radius="0.005" length="0.04"/></geometry></collision></link>
                   <joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/>
                   <origin xyz="0.05 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#,
                p = i - 1
            );
        }
        text += "</robot>";
        Arm::new(Chain::from_urdf_str(&text, &ChainSpec::default()).unwrap()).unwrap()
    }

    #[test]
    fn freeze_on_a_long_arm_needs_no_subset_memory() {
        // 32 joints: a subset memo would need 2^33 poses for the last link.
        let n = 32;
        let arm = long_arm(n);
        let wall = Body::new(
            "wall",
            Primitive::Box {
                half_extents: Vector3::new(2.0, 2.0, 0.01),
            },
            [0.0, 0.0, -0.3],
            [0.0; 3],
        )
        .unwrap();
        let scene = Scene::new(&[wall], &[]).unwrap();
        let traj =
            unmodulated(&arm, &scene, Contact::Freeze, &vec![0.0; n], &vec![0.3; n]).unwrap();
        assert!(traj.blocked_steps() > 0, "the arm curls down into the wall");
        assert!(!arm.in_collision(traj.last(), &scene).unwrap());
    }

    #[test]
    fn a_rollout_from_a_start_in_collision_is_refused_with_the_pair_named() {
        let arm = arm();
        let pea = cube([0.2, -0.111, 0.0], 0.003);
        let scene = Scene::new(&[pea], &[]).unwrap();
        let (start, goal) = ([0.0, -0.05, 0.0, -0.05], [1.4, -1.0, 0.0, -0.05]);
        let err = unmodulated(&arm, &scene, Contact::Slide, &start, &goal).unwrap_err();
        assert!(
            err.to_string().contains("\"forearm\" touches \"cube\""),
            "{err}"
        );
    }

    #[test]
    fn a_path_distance_is_the_least_of_its_states_distances() {
        use rand::{RngExt, SeedableRng};
        use rand_chacha::ChaCha8Rng;
        let arm = arm();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (lo, hi) = (arm.chain.lower.clone(), arm.chain.upper.clone());
        let mut poses = vec![nalgebra::Isometry3::identity(); arm.chain.links.len()];
        let mut tight = false;
        for trial in 0..60 {
            // cubes around the arm's reach, some close enough to touch
            let scene = Scene::new(
                &(0..3)
                    .map(|_| {
                        let c = [
                            rng.random_range(-0.15..0.25),
                            rng.random_range(-0.3..0.1),
                            rng.random_range(-0.2..0.2),
                        ];
                        cube(c, rng.random_range(0.01..0.05))
                    })
                    .collect::<Vec<_>>(),
                &[],
            )
            .unwrap();
            let mut q: Vec<f64> = (0..4).map(|d| rng.random_range(lo[d]..hi[d])).collect();
            let mut path = Vec::new();
            for _ in 0..150 {
                for d in 0..4 {
                    let step = rng.random_range(-0.03..0.03) * (1.0 + trial as f64 / 20.0);
                    q[d] = (q[d] + step).clamp(lo[d], hi[d]);
                }
                path.push(q.clone());
            }
            let each: Vec<f64> = path
                .iter()
                .map(|q| arm.distance(q, &scene).unwrap())
                .collect();
            let least = each.iter().copied().fold(f64::INFINITY, f64::min);
            let got = arm.path_distance(path.iter().map(|q| &q[..]), &mut poses, &scene, None);
            assert_eq!(got.to_bits(), least.to_bits(), "path {trial}");
            // seeing every state's poses changes nothing, and they are the states'
            let mut hands = Vec::new();
            let mut record =
                |p: &[nalgebra::Isometry3<f64>]| hands.push(arm.chain.hand_pose_from(p));
            let seen = arm.path_distance(
                path.iter().map(|q| &q[..]),
                &mut poses,
                &scene,
                Some(&mut record),
            );
            assert_eq!(seen.to_bits(), least.to_bits(), "path {trial}");
            let fk: Vec<_> = path.iter().map(|q| arm.chain.fk(q).unwrap()).collect();
            assert_eq!(hands, fk, "path {trial}");
            // the bound the skips rest on: no state is nearer than a
            // computed one less its joints' reach times their motion
            for _ in 0..200 {
                let (a, b) = (
                    rng.random_range(0..path.len()),
                    rng.random_range(0..path.len()),
                );
                let moved: f64 = (0..4)
                    .map(|d| arm.distance_reach[d] * (path[a][d] - path[b][d]).abs())
                    .sum();
                if each[a].is_finite() && each[a] > 0.0 {
                    assert!(
                        each[b] >= each[a] - moved - 1e-12,
                        "path {trial}: {a} -> {b}"
                    );
                    tight |= each[b] < each[a] - 0.5 * moved;
                }
            }
        }
        assert!(tight, "the bound was never within a factor 2 of a change");
    }
}
