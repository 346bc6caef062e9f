//! Criterion benchmarks of the Rust core. Figures go to docs/benchmarks.md.

use criterion::{criterion_group, criterion_main, Criterion};
use reachrl::ds::{Contact, DsParams, DynamicalSystem, JointLimits, Mode, Trajectory, Unobstructed, Workspace};
use std::hint::black_box;

/// One 200-step rollout of a 4-joint arm in free space (T = 4 s, dt = 0.02 s).
fn rollout_free(c: &mut Criterion) {
    let params = DsParams { duration: 4.0, ..DsParams::default() };
    let limits = JointLimits::new(vec![-1.6, -1.7, -1.6, -2.0], vec![2.6, 0.02, 1.6, 0.02]).unwrap();
    let ds = DynamicalSystem::new(params, limits, Contact::Slide).unwrap();
    let n = ds.n_samples();
    let u: Vec<f64> = (0..n * 4).map(|i| 0.3 * ((i as f64) * 0.01).sin()).collect();
    let (start, goal) = ([0.1, -0.2, 0.0, -0.5], [0.9, -0.6, 0.3, -1.2]);
    let mut ws = Workspace::new(4);
    let mut traj = Trajectory::new(n, 4);
    c.bench_function("rollout_200_steps_4_joints_free", |b| {
        b.iter(|| {
            ds.rollout_into(black_box(&start), &goal, black_box(&u), Mode::Ds, &mut Unobstructed, &mut ws, &mut traj);
            black_box(traj.last()[0])
        })
    });
}

criterion_group!(benches, rollout_free);
criterion_main!(benches);
