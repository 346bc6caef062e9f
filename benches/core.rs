//! Criterion benchmarks of the Rust core on the box task (benches/box_task.txt,
//! written by benches/export_box_task.py). Figures go to docs/benchmarks.md.

use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{Isometry3, Vector3};
use reachrl::collision::{Arm, Body, Scene};
use reachrl::ds::{
    Contact, DsParams, DynamicalSystem, JointLimits, Mode, Trajectory, Unobstructed, Workspace,
};
use reachrl::kinematics::{Chain, ChainSpec, Primitive, HOAP3_URDF};
use reachrl::nac::{learn, Learner, ModulationBasis, NacConfig, Reward, Task};

/// The box task's numbers.
struct Fixture {
    params: DsParams,
    start: Vec<f64>,
    goal: Vec<f64>,
    boxes: Vec<Body>,
    /// GMM over [t, velocities]: (prior, mean (1+s), covariance (1+s)^2).
    components: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

fn fixture() -> Fixture {
    let text = include_str!("box_task.txt");
    let mut f = Fixture {
        params: DsParams::default(),
        start: vec![],
        goal: vec![],
        boxes: vec![],
        components: vec![],
    };
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut it = line.split_whitespace();
        let key = it.next().unwrap();
        let name = if key == "box" {
            it.next().unwrap().to_string()
        } else {
            String::new()
        };
        let v: Vec<f64> = it.map(|x| x.parse().unwrap()).collect();
        match key {
            "ds" => {
                f.params = DsParams {
                    alpha: v[0],
                    beta: v[1],
                    dt: v[2],
                    duration: v[3],
                }
            }
            "start" => f.start = v,
            "goal" => f.goal = v,
            "box" => f.boxes.push(
                Body::new(
                    name,
                    Primitive::Box {
                        half_extents: Vector3::new(v[3], v[4], v[5]) * 0.5,
                    },
                    [v[0], v[1], v[2]],
                    [v[6], v[7], v[8]],
                )
                .unwrap(),
            ),
            "component" => {
                let d = ((v.len() - 1) as f64).sqrt() as usize; // 1 + d + d*d values
                let d = (1..=d).find(|d| 1 + d + d * d == v.len()).unwrap();
                f.components
                    .push((v[0], v[1..1 + d].to_vec(), v[1 + d..].to_vec()));
            }
            _ => panic!("unknown line {key}"),
        }
    }
    f
}

/// GMR of the fixture's GMM at the rollout's time samples (SPEC 2), the
/// tables the learner runs on.
fn basis(f: &Fixture) -> ModulationBasis {
    let n = f.params.n_samples();
    let k = f.components.len();
    let d = f.components[0].1.len();
    let s = d - 1;
    let (mut h, mut c, mut sigma) = (vec![0.0; n * k], vec![0.0; n * k * s], vec![0.0; n * s * s]);
    let mut cond = vec![0.0; k * s * s];
    for (j, (_, _, cov)) in f.components.iter().enumerate() {
        for a in 0..s {
            for b in 0..s {
                cond[j * s * s + a * s + b] =
                    cov[(1 + a) * d + 1 + b] - cov[(1 + a) * d] * cov[1 + b] / cov[0];
            }
        }
    }
    for t in 0..n {
        let time = t as f64 * f.params.dt;
        let logs: Vec<f64> = f
            .components
            .iter()
            .map(|(p, m, cov)| {
                p.ln()
                    - 0.5
                        * ((2.0 * std::f64::consts::PI * cov[0]).ln()
                            + (time - m[0]).powi(2) / cov[0])
            })
            .collect();
        let max = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let total: f64 = logs.iter().map(|l| (l - max).exp()).sum();
        for (j, (_, m, cov)) in f.components.iter().enumerate() {
            let hj = (logs[j] - max).exp() / total;
            h[t * k + j] = hj;
            for a in 0..s {
                c[(t * k + j) * s + a] = cov[(1 + a) * d] / cov[0] * (time - m[0]);
                for b in 0..s {
                    sigma[t * s * s + a * s + b] += hj * hj * cond[j * s * s + a * s + b];
                }
            }
        }
    }
    let mu = f
        .components
        .iter()
        .flat_map(|(_, m, _)| m[1..].to_vec())
        .collect();
    ModulationBasis {
        n,
        k,
        s,
        h,
        c,
        sigma,
        mu,
        component_cov: cond,
    }
}

fn arm() -> Arc<Arm> {
    Arc::new(Arm::new(Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap()).unwrap())
}

fn system(arm: &Arm, params: DsParams) -> DynamicalSystem {
    let limits = JointLimits::new(arm.chain.lower.clone(), arm.chain.upper.clone()).unwrap();
    DynamicalSystem::new(params, limits, Contact::Slide).unwrap()
}

/// The box task's scene without the plate: the demonstrated path is free.
fn scene_without_plate(f: &Fixture) -> Vec<Body> {
    f.boxes
        .iter()
        .filter(|b| b.name != "plate")
        .cloned()
        .collect()
}

/// Spheres far from the arm (2 m away), to measure the bounding-box pruning.
fn far_spheres(n: usize) -> Vec<Body> {
    (0..n)
        .map(|i| {
            Body::new(
                format!("far{i}"),
                Primitive::Sphere { radius: 0.05 },
                [2.0, i as f64 * 0.2, 0.0],
                [0.0; 3],
            )
            .unwrap()
        })
        .collect()
}

/// The box task's movement sampled with `steps` steps (dt = T / steps).
fn resampled(f: &Fixture, steps: usize) -> DsParams {
    DsParams {
        dt: f.params.duration / steps as f64,
        ..f.params
    }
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
    let mut u = vec![0.0; n * 4];
    b.modulation_into(&b.mu, &mut u);
    let (mut ws, mut traj) = (Workspace::new(4), Trajectory::new(n, 4));
    let mut group = c.benchmark_group("rollout_200_steps");
    group.bench_function("free", |bch| {
        bch.iter(|| {
            ds.rollout_into(
                black_box(&f.start),
                &f.goal,
                black_box(&u),
                Mode::Ds,
                &mut Unobstructed,
                &mut ws,
                &mut traj,
            );
            black_box(traj.last()[0])
        })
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
            &f.start,
            &f.goal,
            &u,
            Mode::Ds,
            &mut check,
            &mut ws,
            &mut traj,
        );
        assert!(
            !traj.blocked.iter().any(|&x| x),
            "{name}: the benchmark path must be free"
        );
        group.bench_function(name, |bch| {
            bch.iter(|| {
                ds.rollout_into(
                    black_box(&f.start),
                    &f.goal,
                    black_box(&u),
                    Mode::Ds,
                    &mut check,
                    &mut ws,
                    &mut traj,
                );
                black_box(traj.last()[0])
            })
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
        let mut u = vec![0.0; n * 4];
        b.modulation_into(&b.mu, &mut u);
        let (mut ws, mut traj) = (Workspace::new(4), Trajectory::new(n, 4));
        let mut check = arm.checker(&scene);
        group.bench_with_input(BenchmarkId::from_parameter(steps), &steps, |bch, _| {
            bch.iter(|| {
                ds.rollout_into(
                    &f.start,
                    &f.goal,
                    black_box(&u),
                    Mode::Ds,
                    &mut check,
                    &mut ws,
                    &mut traj,
                );
                black_box(traj.last()[0])
            })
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
    use reachrl::ds::Obstruction;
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

fn box_task(f: &Fixture) -> Task {
    let arm = arm();
    Task {
        ds: system(&arm, f.params),
        scene: Arc::new(Scene::new(&f.boxes, &[]).unwrap()),
        arm: Some(arm),
        basis: Arc::new(basis(f)),
        start: f.start.clone(),
        goal: f.goal.clone(),
        reward: Reward::Reach { c1: 1.0, c2: 100.0 },
    }
}

/// One NAC trial (noise, rollout, reward, basis, critic update) on the box
/// task, and one box-task learner to success (ds+rl).
fn nac(c: &mut Criterion) {
    let f = fixture();
    let task = box_task(&f);
    let cfg = NacConfig {
        d: 1e-9,
        max_trials: 1001,
        ..NacConfig::default()
    };
    let (p, stop) = (AtomicU64::new(0), AtomicBool::new(false));
    c.bench_function("nac_1000_trials_box", |b| {
        b.iter(|| {
            let learner = Learner::new(&task, &cfg).unwrap();
            black_box(learner.run(3, 0, &p, &stop).trials)
        })
    });
    let cfg = NacConfig::default();
    let mut seed = 0;
    c.bench_function("learner_to_success_box_ds_rl", |b| {
        b.iter(|| {
            seed += 1;
            let r = learn(&task, &cfg, seed, 0, &p, &stop).unwrap();
            black_box(r.trials)
        })
    });
}

criterion_group!(benches, rollout, rollout_scaling, kinematics, nac);
criterion_main!(benches);
