//! How far the rest of a modulation can still move each joint, so that the
//! success test of RL without the dynamical system (section 3.1.3, Fig 9:
//! does xi_m reach the goal?) can stop as soon as its verdict is known:
//! once the goal lies farther than the success distance from every end the
//! remaining commands can reach, the test has failed.
//!
//! In [`Mode::Modulation`](super::Mode) a step moves joint `i` from `x_i` to
//! the candidate `clamp(x_i + L(x_i) u_i[n] dt)` (eq 12-14) or, when blocked,
//! to that or not at all (both contact models), and eq 14's factor lies in
//! (0, 1] inside the joint limits: `(x - centre) * 1.52 / range` stays within
//! ±0.76 < tanh(1) there, so `artanh^10 < 1`. Hence from step `n` on
//!
//! ```text
//! |x_i(N-1) - x_i(n)| <= R_i(n) = sum_{k >= n} |u_i[k]| dt,
//! ||x(N-1) - xg|| >= sqrt(sum_i max(0, |xg_i - x_i(n)| - R_i(n))^2).
//! ```
//!
//! Motion limits break the first line (an acceleration bound can keep a joint
//! moving after its command stops), and a settled tail moves the end on: the
//! learner uses the bound only without either.

/// An absolute allowance (radians or metres) for the rounding of a rollout's
/// positions, far above what 10^6 steps of it accumulate.
const ROUNDING: f64 = 1e-9;

/// Per step `n` and joint `i`, `R_i(n)` of a modulation (N x s, row-major).
#[derive(Debug, Clone)]
pub struct ReachLeft {
    s: usize,
    remaining: Vec<f64>,
}

impl ReachLeft {
    /// A table for `n` samples of `s` joints (all zero: nothing left to reach).
    pub fn new(n: usize, s: usize) -> Self {
        Self {
            s,
            remaining: vec![0.0; n * s],
        }
    }

    /// Sets the table for `modulation` (N x s, the table's size) executed
    /// with time step `dt`: row `n` sums the commands `u[n..N-2]` a rollout
    /// still executes after reaching sample `n`, rounded up.
    pub fn set(&mut self, modulation: &[f64], dt: f64) {
        assert_eq!(
            modulation.len(),
            self.remaining.len(),
            "one modulation row a sample"
        );
        let s = self.s;
        let n = self.remaining.len() / s.max(1);
        if n == 0 {
            return;
        }
        // the last sample executes no command
        self.remaining[(n - 1) * s..]
            .iter_mut()
            .for_each(|r| *r = 0.0);
        for k in (0..n - 1).rev() {
            let (row, after) = self.remaining[k * s..].split_at_mut(s);
            let u = &modulation[k * s..(k + 1) * s];
            for ((r, next), ui) in row.iter_mut().zip(&after[..s]).zip(u) {
                *r = next + ui.abs() * dt * (1.0 + 1e-12);
            }
        }
        self.remaining.iter_mut().for_each(|r| *r += ROUNDING);
    }

    /// Whether a rollout at state `x` after sample `n` can no longer end
    /// within `d` of `goal`: every end it can reach lies farther.
    pub fn out_of_reach(&self, n: usize, x: &[f64], goal: &[f64], d: f64) -> bool {
        let r = &self.remaining[n * self.s..(n + 1) * self.s];
        let gap2: f64 = x
            .iter()
            .zip(goal)
            .zip(r)
            .map(|((xi, gi), ri)| {
                let gap = ((gi - xi).abs() - ri).max(0.0);
                gap * gap
            })
            .sum();
        gap2 > d * d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ds::{
        Contact, DsParams, DynamicalSystem, JointLimits, Mode, Obstruction, Reach, Trajectory,
        Unobstructed, Workspace,
    };

    /// Blocks every candidate whose first joint passes `wall`.
    struct Wall(f64);

    impl Obstruction for Wall {
        fn blocks(&mut self, q: &[f64], _first_moved: usize) -> bool {
            q[0] > self.0
        }
    }

    fn system() -> DynamicalSystem {
        let limits = JointLimits::new(vec![-1.5, -2.0, -1.0], vec![1.5, 2.0, 2.5]).unwrap();
        DynamicalSystem::new(DsParams::default(), limits, Contact::Slide).unwrap()
    }

    fn modulation(n: usize, k: usize) -> Vec<f64> {
        (0..n * 3)
            .map(|i| {
                let (t, j) = ((i / 3) as f64 / n as f64, (i % 3 + k) as f64);
                (1.0 + j)
                    * libm::sin(std::f64::consts::PI * t)
                    * libm::cos(0.3 * j + 0.7 * k as f64)
            })
            .collect()
    }

    /// The bound holds at every sample of rollouts that press on a wall,
    /// run into the joint limits and run free: each later state lies within
    /// `R(n)` of the state at `n`, joint by joint.
    #[test]
    fn the_rest_of_a_rollout_stays_within_reach() {
        let ds = system();
        let n = ds.n_samples();
        let start = [0.1, -0.3, 0.4];
        let goal = [0.0; 3];
        let mut left = ReachLeft::new(n, 3);
        for k in 0..12 {
            let u = modulation(n, k);
            left.set(&u, ds.params.dt);
            let reach = Reach {
                start: &start,
                goal: &goal,
                modulation: &u,
                mode: Mode::Modulation,
            };
            let traj = if k % 3 == 0 {
                ds.rollout(reach, &mut Unobstructed).unwrap()
            } else {
                ds.rollout(reach, &mut Wall(0.1 + 0.05 * k as f64)).unwrap()
            };
            for a in 0..n {
                for b in a..n {
                    for i in 0..3 {
                        let moved = (traj.position(b)[i] - traj.position(a)[i]).abs();
                        assert!(
                            moved <= left.remaining[a * 3 + i],
                            "k {k}: joint {i} moved {moved} from sample {a} to {b}, reach {}",
                            left.remaining[a * 3 + i]
                        );
                    }
                }
            }
        }
    }

    /// A rollout abandoned by the bound ends, run to the end, farther than
    /// `d` from the goal; and the bound abandons rollouts pressed on a wall
    /// before their end.
    #[test]
    fn an_abandoned_rollout_would_have_failed() {
        let ds = system();
        let n = ds.n_samples();
        let start = [0.1, -0.3, 0.4];
        let (mut ws, mut part) = (Workspace::new(3), Trajectory::new(n, 3));
        let mut left = ReachLeft::new(n, 3);
        let mut abandoned = 0;
        for k in 0..12 {
            let u = modulation(n, k);
            left.set(&u, ds.params.dt);
            let free_end = ds
                .rollout(
                    Reach {
                        start: &start,
                        goal: &start,
                        modulation: &u,
                        mode: Mode::Modulation,
                    },
                    &mut Unobstructed,
                )
                .unwrap();
            // the goal is where the free rollout ends: only a wall keeps it away
            let goal = free_end.last().to_vec();
            let reach = Reach {
                start: &start,
                goal: &goal,
                modulation: &u,
                mode: Mode::Modulation,
            };
            let wall = 0.1 + 0.05 * k as f64;
            let full = ds.rollout(reach, &mut Wall(wall)).unwrap();
            // just beyond the end's distance the test passes: no stop may come first
            let end = full.final_distance(&goal);
            for d in [1e-6, 0.05, 0.2, 0.99 * end, 1.01 * end] {
                let mut at = None;
                let ended = ds.rollout_until(reach, &mut Wall(wall), &mut ws, &mut part, |m, x| {
                    let out = left.out_of_reach(m, x, &goal, d);
                    if out {
                        at = Some(m);
                    }
                    out
                });
                assert_eq!(ended, at.is_none());
                match at {
                    Some(m) => {
                        abandoned += 1;
                        assert!(m < n - 1, "the last sample has nothing left to abandon");
                        assert!(
                            full.final_distance(&goal) >= d,
                            "k {k}, d {d}: abandoned at {m}"
                        );
                        assert_eq!(part.positions[..(m + 1) * 3], full.positions[..(m + 1) * 3]);
                    }
                    None => assert_eq!(part, full),
                }
            }
        }
        assert!(abandoned >= 6, "only {abandoned} rollouts abandoned early");
    }
}
