//! How long a kept worker pool of two threads takes to start its second
//! task after the pool has been idle, which is what a race of two learners
//! pays before both run, and how long a helper spawned in place takes to
//! start while the spawning thread works, which is what a lone learner's
//! second lane waits for (docs/benchmarks.md, "Time to a clear path",
//! "Lanes"):
//!
//!     cargo bench --bench pool_wake
//!
//! Each round sleeps, then starts two tasks of 10 ms busy work on the pool
//! and records when the later of the two began; then, from the main
//! thread, spawns a task in place on the pool (`in_place_scope`) and works
//! 5 ms itself, recording when the task began (5 ms or more: only once the
//! main thread was done). Prints the median and the largest of 20 rounds
//! for each idle time.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

fn main() {
    let pool = reachrl::batch::pool(Some(2)).expect("two worker threads");
    println!("| idle before | second task starts after (median, max of 20) | task spawned in place starts after (median, max of 20) |");
    println!("|---|---|---|");
    for idle_ms in [0u64, 1, 5, 20, 100] {
        let mut starts: Vec<f64> = (0..20)
            .map(|_| {
                std::thread::sleep(Duration::from_millis(idle_ms));
                let t0 = Instant::now();
                let begun: Vec<f64> = pool.install(|| {
                    (0..2)
                        .into_par_iter()
                        .with_max_len(1)
                        .map(|_| {
                            let begun = t0.elapsed().as_secs_f64() * 1e6;
                            let busy = Instant::now();
                            while busy.elapsed() < Duration::from_millis(10) {
                                std::hint::spin_loop();
                            }
                            begun
                        })
                        .collect()
                });
                begun[0].max(begun[1])
            })
            .collect();
        starts.sort_by(f64::total_cmp);
        let mut in_place: Vec<f64> = (0..20)
            .map(|_| {
                std::thread::sleep(Duration::from_millis(idle_ms));
                let begun = AtomicU64::new(u64::MAX);
                let t0 = Instant::now();
                pool.in_place_scope(|scope| {
                    scope.spawn(|_| begun.store(t0.elapsed().as_nanos() as u64, Ordering::Relaxed));
                    while t0.elapsed() < Duration::from_millis(5) {
                        std::hint::spin_loop();
                    }
                });
                begun.load(Ordering::Relaxed) as f64 / 1e3
            })
            .collect();
        in_place.sort_by(f64::total_cmp);
        println!(
            "| {idle_ms} ms | {:.0} us, {:.0} us | {:.0} us, {:.0} us |",
            starts[starts.len() / 2],
            starts[starts.len() - 1],
            in_place[in_place.len() / 2],
            in_place[in_place.len() - 1]
        );
    }
}
