//! Criterion benchmarks of the Rust core on the box task (benches/box_task.txt,
//! written by benches/export_box_task.py). Figures go to docs/benchmarks.md.

use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicU64};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::Isometry3;
use reachrl::collision::Scene;
use reachrl::ds::{DynamicalSystem, Mode, Obstruction, Reach, Trajectory, Unobstructed, Workspace};
use reachrl::nac::{learn, Learner, NacConfig};

#[path = "fixture.rs"]
mod fixture;
use fixture::{
    arm, basis, box_task, demonstrated_modulation, far_spheres, fixture, resampled,
    scene_without_plate, system, Fixture,
};

/// One rollout of `u` (the benchmarks' inner loop), returning a value of it.
fn one_rollout<O: Obstruction>(
    ds: &DynamicalSystem,
    f: &Fixture,
    u: &[f64],
    obstruction: &mut O,
    ws: &mut Workspace,
    traj: &mut Trajectory,
) -> f64 {
    let reach = Reach {
        start: black_box(&f.start),
        goal: &f.goal,
        modulation: black_box(u),
        mode: Mode::Ds,
    };
    ds.rollout_into(reach, obstruction, ws, traj);
    black_box(traj.last()[0])
}

/// One 200-step rollout of the 4-joint HOAP-3 arm along the demonstrated
/// modulation: free space, one obstacle, the box scene without the plate
/// (nothing is touched), and that scene with 10 far obstacles added.
fn rollout(c: &mut Criterion) {
    let f = fixture();
    let arm = arm();
    let params = resampled(&f, 200);
    let ds = system(&arm, params);
    let n = ds.n_samples();
    let b = basis(&Fixture {
        params,
        ..fixture()
    });
    let u = demonstrated_modulation(&b);
    let (mut ws, mut traj) = (Workspace::new(4), Trajectory::new(n, 4));
    let mut group = c.benchmark_group("rollout_200_steps");
    group.bench_function("free", |bch| {
        bch.iter(|| one_rollout(&ds, &f, &u, &mut Unobstructed, &mut ws, &mut traj))
    });
    let without_plate = scene_without_plate(&f);
    for (name, bodies) in [
        (
            "1_obstacle",
            vec![f.boxes.iter().find(|b| b.name == "box").unwrap().clone()],
        ),
        ("scene_3_obstacles", without_plate.clone()),
        (
            "scene_plus_10_far",
            [without_plate.clone(), far_spheres(10)].concat(),
        ),
    ] {
        let scene = Scene::new(&bodies, &[]).unwrap();
        let mut check = arm.checker(&scene);
        ds.rollout_into(
            Reach {
                start: &f.start,
                goal: &f.goal,
                modulation: &u,
                mode: Mode::Ds,
            },
            &mut check,
            &mut ws,
            &mut traj,
        );
        assert!(
            traj.blocked_steps() == 0,
            "{name}: the benchmark path must be free"
        );
        group.bench_function(name, |bch| {
            bch.iter(|| one_rollout(&ds, &f, &u, &mut check, &mut ws, &mut traj))
        });
    }
    group.finish();
}

/// Rollout cost against the number of steps (should be linear).
fn rollout_scaling(c: &mut Criterion) {
    let f = fixture();
    let arm = arm();
    let scene = Scene::new(&scene_without_plate(&f), &[]).unwrap();
    let mut group = c.benchmark_group("rollout_steps");
    for steps in [100usize, 200, 400, 800] {
        let params = resampled(&f, steps);
        let ds = system(&arm, params);
        let b = basis(&Fixture {
            params,
            ..fixture()
        });
        let n = ds.n_samples();
        let u = demonstrated_modulation(&b);
        let (mut ws, mut traj) = (Workspace::new(4), Trajectory::new(n, 4));
        let mut check = arm.checker(&scene);
        group.bench_with_input(BenchmarkId::from_parameter(steps), &steps, |bch, _| {
            bch.iter(|| one_rollout(&ds, &f, &u, &mut check, &mut ws, &mut traj))
        });
    }
    group.finish();
}

fn kinematics(c: &mut Criterion) {
    let arm = arm();
    let q = [1.2, -0.4, 0.3, -1.1];
    let mut poses = vec![Isometry3::identity(); arm.chain.links.len()];
    c.bench_function("fk_hoap3", |b| {
        b.iter(|| {
            arm.chain.link_poses_into(black_box(&q), &mut poses);
            black_box(arm.chain.hand_pose_from(&poses).translation.x)
        })
    });
    let f = fixture();
    let box_only = Scene::new(
        &[f.boxes.iter().find(|b| b.name == "plate").unwrap().clone()],
        &[],
    )
    .unwrap();
    let ten = Scene::new(&[f.boxes.clone(), far_spheres(6)].concat(), &[]).unwrap();
    for (name, scene) in [
        ("collision_query_1_obstacle", &box_only),
        ("collision_query_10_obstacles", &ten),
    ] {
        let mut check = arm.checker(scene);
        c.bench_function(name, |b| {
            b.iter(|| black_box(check.blocks(black_box(&f.start), 0)))
        });
    }
}

/// One NAC trial (noise, rollout, reward, basis, critic update) on the box
/// task, and one box-task learner to success (ds+rl).
fn nac(c: &mut Criterion) {
    let f = fixture();
    let task = box_task(&f);
    let cfg = NacConfig {
        success_distance: 1e-9,
        max_trials: 1001,
        sigma_min: Some(0.0), // the box task explores with the demonstrations' spread alone
        ..NacConfig::default()
    };
    let (p, stop) = (AtomicU64::new(0), AtomicBool::new(false));
    c.bench_function("nac_1000_trials_box", |b| {
        b.iter(|| {
            let learner = Learner::new(&task, &cfg).unwrap();
            black_box(learner.run(3, 0, &p, &stop, None).map(|r| r.trials))
        })
    });
    let cfg = NacConfig::default();
    let mut seed = 0;
    c.bench_function("learner_to_success_box_ds_rl", |b| {
        b.iter(|| {
            seed += 1;
            let r = learn(&task, &cfg, seed, 0, &p, &stop).unwrap();
            black_box(r.map(|r| r.trials))
        })
    });
}

criterion_group!(benches, rollout, rollout_scaling, kinematics, nac);
criterion_main!(benches);
