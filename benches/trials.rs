//! A fixed workload for instruction counting, which is repeatable on a noisy
//! machine where wall time is not:
//!
//!     cargo bench --bench trials --no-run
//!     valgrind --tool=callgrind target/release/deps/trials-<hash>
//!
//! Runs 1000 NAC trials of the box task (ds+rl, a success distance no
//! learner reaches, so every trial runs) and one rollout blocked by the plate
//! 1000 times, and prints their wall times.

use std::sync::atomic::{AtomicBool, AtomicU64};
use std::time::Instant;

use reachrl::ds::{Mode, Trajectory, Workspace};
use reachrl::nac::{Learner, NacConfig};

#[path = "fixture.rs"]
mod fixture;

fn main() {
    let f = fixture::fixture();
    let task = fixture::box_task(&f);
    let cfg = NacConfig {
        success_distance: 1e-9,
        max_trials: 1001,
        sigma_min: Some(0.0), // the box task explores with the demonstrations' spread alone
        ..NacConfig::default()
    };
    let clock = Instant::now();
    let result = Learner::new(&task, &cfg)
        .unwrap()
        .run(3, 0, &AtomicU64::new(0), &AtomicBool::new(false), None)
        .expect("nothing cancels it");
    println!(
        "{} trials, {} updates: {:.1} us a trial",
        result.trials,
        result.updates,
        clock.elapsed().as_secs_f64() * 1e6 / result.trials as f64
    );

    let arm = task.arm.as_ref().unwrap();
    let n = task.ds.n_samples();
    let u = fixture::demonstrated_modulation(&task.basis);
    let (mut ws, mut traj) = (Workspace::new(4), Trajectory::new(n, 4));
    let mut check = arm.checker(&task.scene);
    let clock = Instant::now();
    for _ in 0..1000 {
        task.ds
            .rollout_into(task.reach(&u, Mode::Ds), &mut check, &mut ws, &mut traj);
    }
    let blocked = traj.blocked_steps();
    println!(
        "blocked rollout ({blocked} of {} steps blocked): {:.1} us",
        n - 1,
        clock.elapsed().as_secs_f64() * 1e3
    );
}
