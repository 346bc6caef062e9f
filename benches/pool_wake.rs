//! How long a kept worker pool of two threads takes to start its second
//! task after the pool has been idle, which is what a race of two learners
//! pays before both run (docs/benchmarks.md, "Time to a clear path"):
//!
//!     cargo bench --bench pool_wake
//!
//! Each round sleeps, then starts two tasks of 10 ms busy work on the pool
//! and records when the later of the two began; prints the median and the
//! largest of 20 rounds for each idle time.

use std::time::{Duration, Instant};

use rayon::prelude::*;

fn main() {
    let pool = reachrl::batch::pool(Some(2)).expect("two worker threads");
    println!("| idle before | second task starts after (median, max of 20) |");
    println!("|---|---|");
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
        println!(
            "| {idle_ms} ms | {:.0} us, {:.0} us |",
            starts[starts.len() / 2],
            starts[starts.len() - 1]
        );
    }
}
