//! Random mutants of a real URDF through the whole path a user's file takes
//! (parse, chain, collision shapes, forward kinematics, Jacobian, IK,
//! collision queries): every mutant is refused with an error or gives finite
//! numbers, and none panics. `REACHRL_FUZZ_CASES` sets the count (default
//! 3000; the harness was run once with 100 000).

use std::panic::{catch_unwind, AssertUnwindSafe};

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use reachrl::collision::{Arm, Body, Scene};
use reachrl::kinematics::{Chain, ChainSpec, IkOptions, Primitive, HOAP3_URDF};

const NUMBERS: [&str; 12] = [
    "nan", "inf", "-inf", "-1", "0", "1e308", "-0", "", "1e-320", "3 4", "x", "1 2 3 4",
];

/// One mutant: a few edits of numbers, spans and tags.
fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut s = text.to_string();
    for _ in 0..rng.random_range(1..4) {
        let len = s.len();
        if len == 0 {
            break;
        }
        let at = rng.random_range(0..len);
        let at = (0..=at).rev().find(|&i| s.is_char_boundary(i)).unwrap_or(0);
        match rng.random_range(0..6) {
            // replace the number (or word) at a quote with a hostile one
            0 => {
                if let Some(q) = s[at..].find('"').map(|q| q + at + 1) {
                    let end = s[q..].find('"').map_or(s.len(), |e| e + q);
                    let pick = NUMBERS[rng.random_range(0..NUMBERS.len())];
                    s.replace_range(q..end, pick);
                }
            }
            // delete a span
            1 => {
                let end = (at + rng.random_range(1..40)).min(len);
                let end = (end..=len).find(|&i| s.is_char_boundary(i)).unwrap_or(len);
                s.replace_range(at..end, "");
            }
            // duplicate an element
            2 => {
                if let Some(open) = s[at..].find('<').map(|o| o + at) {
                    if let Some(close) = s[open..].find('>').map(|c| c + open + 1) {
                        let piece = s[open..close].to_string();
                        s.insert_str(close, &piece);
                    }
                }
            }
            // rename a link or joint to an existing name
            3 => s = s.replacen("forearm", "upper_arm", 1),
            // flip a joint's type
            4 => {
                let kinds = ["fixed", "continuous", "prismatic", "floating", "planar"];
                s = s.replacen("revolute", kinds[rng.random_range(0..kinds.len())], 1);
            }
            // a stray byte
            _ => s.insert(at, ['<', '>', '"', '&', '\0', 'é'][rng.random_range(0..6)]),
        }
    }
    s
}

/// The queries a user runs on an accepted chain; every number finite.
fn exercise(chain: Chain, rng: &mut ChaCha8Rng) {
    let q: Vec<f64> = (0..chain.dof())
        .map(|d| {
            let (lo, hi) = (chain.lower[d].max(-3.0), chain.upper[d].min(3.0));
            lo + (hi - lo) * rng.random::<f64>()
        })
        .collect();
    for pose in chain.link_poses(&q).unwrap() {
        assert!(pose.translation.vector.iter().all(|v| v.is_finite()));
        assert!(pose.rotation.coords.iter().all(|v| v.is_finite()));
    }
    assert!(chain.jacobian(&q).unwrap().iter().all(|v| v.is_finite()));
    let opts = IkOptions {
        restarts: 1,
        max_iterations: 20,
        ..IkOptions::default()
    };
    let ik = chain.ik(&[0.1, -0.1, 0.0], &q, &opts).unwrap();
    assert!(ik.q.iter().all(|v| v.is_finite()));
    if let Ok(arm) = Arm::new(chain) {
        let wall = Body::new(
            "wall",
            Primitive::Box {
                half_extents: Vector3::new(0.1, 0.1, 0.01),
            },
            [0.1, -0.1, -0.05],
            [0.0; 3],
        )
        .unwrap();
        let scene = Scene::new(&[wall], &[]).unwrap();
        let d = arm.distance(&q, &scene).unwrap();
        assert!(d >= 0.0 && !d.is_nan());
        arm.in_collision(&q, &scene).unwrap();
    }
}

#[test]
fn mutated_urdfs_are_refused_or_give_finite_numbers_and_never_panic() {
    let cases: usize = std::env::var("REACHRL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..cases {
        let text = mutate(HOAP3_URDF, &mut rng);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            match Chain::from_urdf_str(&text, &ChainSpec::default()) {
                Ok(chain) => {
                    exercise(chain, &mut rng);
                    true
                }
                Err(_) => false,
            }
        }));
        match outcome {
            Ok(true) => accepted += 1,
            Ok(false) => refused += 1,
            Err(_) => panic!("mutant {case} panicked:\n{text}"),
        }
    }
    eprintln!("{cases} URDF mutants: {accepted} accepted, {refused} refused");
    assert!(
        accepted > 0 && refused > 0,
        "{accepted} accepted, {refused} refused"
    );
}
