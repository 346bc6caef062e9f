//! The `trials` bench's workload learns exactly what it learned when its
//! instruction counts in docs/benchmarks.md were taken: a speed-up that moved
//! one collision verdict or reordered one floating-point operation of the
//! dynamics or the learner would change the update count or the digests.

use std::sync::atomic::{AtomicBool, AtomicU64};

use reachrl::ds::{Mode, Trajectory, Workspace};
use reachrl::nac::{Learner, NacConfig};

#[path = "../../benches/fixture.rs"]
mod fixture;

/// FNV-1a over the numbers' bits: equal only when bit-identical.
fn digest(values: &[f64]) -> u64 {
    values.iter().fold(0xcbf2_9ce4_8422_2325, |h, v| {
        v.to_bits()
            .to_le_bytes()
            .iter()
            .fold(h, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
    })
}

fn workload_config() -> NacConfig {
    NacConfig {
        success_distance: 1e-9,
        max_trials: 1001,
        sigma_min: Some(0.0),
        ..NacConfig::default()
    }
}

#[test]
fn the_trials_workload_is_bit_identical() {
    let f = fixture::fixture();
    let task = fixture::box_task(&f);
    let cfg = workload_config();
    let result = Learner::new(&task, &cfg)
        .unwrap()
        .run(3, 0, &AtomicU64::new(0), &AtomicBool::new(false), None)
        .expect("nothing cancels it");
    assert_eq!((result.trials, result.updates), (1001, 181));
    assert_eq!(digest(&result.means), MEANS);
    assert_eq!(digest(&result.rewards), REWARDS);

    let arm = task.arm.as_ref().unwrap();
    let u = fixture::demonstrated_modulation(&task.basis);
    let (mut ws, mut traj) = (Workspace::new(4), Trajectory::new(task.ds.n_samples(), 4));
    task.ds.rollout_into(
        task.reach(&u, Mode::Ds),
        &mut arm.checker(&task.scene),
        &mut ws,
        &mut traj,
    );
    assert_eq!(traj.blocked_steps(), 65);
    assert_eq!(digest(&traj.positions), POSITIONS);
}

#[test]
fn the_trials_workload_learns_the_same_on_any_lanes_and_threads() {
    // 181 updates in 1001 trials: most rounds of two or more lanes hold a
    // trial run ahead of an update, which must be dropped and run again.
    let f = fixture::fixture();
    let task = fixture::box_task(&f);
    let cfg = workload_config();
    for (lanes, threads) in [(2, 2), (3, 2), (4, 2), (2, 1)] {
        let pool = reachrl::batch::pool(Some(threads)).unwrap();
        let progress = AtomicU64::new(0);
        let result = pool
            .install(|| {
                Learner::new(&task, &cfg)
                    .unwrap()
                    .with_lanes(lanes, None)
                    .unwrap()
                    .run(3, 0, &progress, &AtomicBool::new(false), None)
            })
            .expect("nothing cancels it");
        let what = format!("{lanes} lanes on {threads} threads");
        assert_eq!((result.trials, result.updates), (1001, 181), "{what}");
        assert_eq!(digest(&result.means), MEANS, "{what}");
        assert_eq!(digest(&result.rewards), REWARDS, "{what}");
        assert_eq!(
            progress.into_inner(),
            1001,
            "{what}: every trial counted once"
        );
    }
}

const MEANS: u64 = 14_645_170_899_552_816_788;
const REWARDS: u64 = 4_115_821_412_635_101_703;
const POSITIONS: u64 = 11_253_504_628_487_604_162;
