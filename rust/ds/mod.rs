//! The modulated dynamical system (paper section 2.2, eq 8-14).
//!
//! A spring-damper attractor pulls the simulated arm toward the goal `xg`
//! (eq 8-9); its velocity is blended with a learned modulation speed `u`
//! whose weight `gamma` decays to zero at the end of the movement (eq 10-11),
//! so the arm always converges to the goal. Each joint's step is damped near
//! its limits by the joint-limit factor `L` (eq 12-14), and a step that would
//! put the arm into an obstacle is blocked ([`Contact`]).
//!
//! Every buffer a rollout needs lives in a [`Workspace`] sized once, so the
//! per-step loop allocates nothing.

mod contact;
mod gamma;
mod limits;
mod motion;
mod reach_left;
mod settle;
mod trajectory;

pub use contact::{Contact, Obstruction, Unobstructed, MAX_SLIDE_JOINTS};
pub use gamma::{gamma, log_power_range, power_of_log, POWER_RANGE, QUADRATIC};
pub use limits::{joint_limit_factor, JointLimits};
pub use motion::MotionLimits;
pub use reach_left::ReachLeft;
pub use settle::{MAX_SETTLE_TIME, REST_SPEED};
pub use trajectory::Trajectory;

pub(crate) use contact::{each_subset, first_moved, moved_joints, set_bits};
pub(crate) use trajectory::euclidean;

use contact::{largest_group, SlideSubsets};
use limits::limit_factors_of;

use crate::error::{check_vector, invalid, Error};

/// Which command the rollout integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The whole system: attractor blended with the modulation (eq 8-10).
    Ds,
    /// The modulation alone (`vd = u`, gamma = 1): the paper's xi_m and xi_r
    /// trajectories and RL without the dynamical system.
    Modulation,
}

/// Constants of the attractor and the time grid (eq 8-11).
///
/// `alpha` and `beta` are rates in 1/s: the paper's constants belong to a
/// loop with unit time step, so its per-step values are `alpha * dt` and
/// `beta * dt`. `alpha = 4 beta` is critically damped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DsParams {
    pub alpha: f64,
    pub beta: f64,
    pub dt: f64,
    pub duration: f64,
    /// The exponent `p` of the modulation's weight `((T - t)/T)^p` (eq 11: 2).
    pub gamma_power: f64,
}

impl Default for DsParams {
    /// The weakest critically damped pair that brings the unmodulated arm to
    /// the goal within the shipped tasks' 2 s.
    fn default() -> Self {
        Self {
            alpha: 16.0,
            beta: 4.0,
            dt: 0.02,
            duration: 2.0,
            gamma_power: gamma::QUADRATIC,
        }
    }
}

impl DsParams {
    /// Checks the constants. The paper's `alpha` and `beta` are per-step
    /// constants in [0, 1]; here they are rates, so `alpha * dt` and
    /// `beta * dt` must lie in (0, 1]: beyond that the explicit Euler step
    /// of eq 8-9 overshoots, and beyond 2 it diverges.
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [
            ("alpha", self.alpha),
            ("beta", self.beta),
            ("dt", self.dt),
            ("duration", self.duration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!(
                    "{name} must be positive and finite, got {v}"
                )));
            }
        }
        for (name, v) in [("alpha", self.alpha), ("beta", self.beta)] {
            if v * self.dt > 1.0 {
                return Err(invalid(format!(
                    "{name} * dt must be at most 1 (the paper's per-step constant), got {name} = {v} /s with dt = {} s",
                    self.dt
                )));
            }
        }
        let (lo, hi) = gamma::POWER_RANGE;
        if !(self.gamma_power.is_finite() && (lo..=hi).contains(&self.gamma_power)) {
            return Err(invalid(format!(
                "gamma_power must lie in [{lo}, {hi}], got {}",
                self.gamma_power
            )));
        }
        if self.duration < self.dt {
            return Err(invalid(format!(
                "duration ({}) must be at least one time step dt ({})",
                self.duration, self.dt
            )));
        }
        // Checked before `n_samples` casts it (a saturating cast would wrap);
        // duration and dt are positive and finite, so `steps` is not NaN.
        let steps = (self.duration / self.dt).round();
        if steps >= MAX_SAMPLES as f64 {
            return Err(invalid(format!(
                "duration / dt = {:?} s / {:?} s makes {steps:e} steps; a rollout has at most {} samples",
                self.duration,
                self.dt,
                MAX_SAMPLES
            )));
        }
        Ok(())
    }

    /// Number of samples `N = round(T / dt) + 1` of a rollout (and of the
    /// modulation tables); the rollout executes the `N - 1` commands `u[0..N-2]`.
    pub fn n_samples(&self) -> usize {
        (self.duration / self.dt).round() as usize + 1
    }
}

/// The most samples a rollout (and a modulation table) may have: 1 000 000,
/// over five hours at the paper's 20 ms step. Tables of `N` rows of joint
/// speeds, covariances and responsibilities are allocated per sample.
pub const MAX_SAMPLES: usize = 1_000_000;

/// One rollout's inputs: from rest at `start` toward `goal`, executing the
/// modulation `modulation` (`N` rows of `s` speeds, row-major) in `mode`.
#[derive(Debug, Clone, Copy)]
pub struct Reach<'a> {
    pub start: &'a [f64],
    pub goal: &'a [f64],
    pub modulation: &'a [f64],
    pub mode: Mode,
}

/// Many rollouts' inputs: `starts` (M x s); `goals` (M x s, or one goal of
/// s values for all); `modulations` (M x N x s, or one N x s for all).
#[derive(Debug, Clone, Copy)]
pub struct Reaches<'a> {
    pub starts: &'a [f64],
    pub goals: &'a [f64],
    pub modulations: &'a [f64],
    pub mode: Mode,
}

/// Scratch buffers of a rollout, sized once for `s` joints.
#[derive(Debug, Clone)]
pub struct Workspace {
    xs: Vec<f64>,
    vs: Vec<f64>,
    cand: Vec<f64>,
    trial: Vec<f64>,
    /// Subsets of one size with their squared step lengths, for `slide`.
    ranked: Vec<(f64, u32)>,
    /// Their masks, farthest first.
    order: Vec<u32>,
    /// Each joint's squared step from `xs` to `cand`, for `slide`.
    step2: Vec<f64>,
    /// Each joint's limit factor (eq 14) at `xs`, four at a time.
    limit: Vec<f64>,
}

impl Workspace {
    pub fn new(s: usize) -> Self {
        Self {
            xs: vec![0.0; s],
            vs: vec![0.0; s],
            cand: vec![0.0; s],
            trial: vec![0.0; s],
            ranked: Vec::with_capacity(largest_group(s)),
            order: Vec::with_capacity(largest_group(s)),
            step2: vec![0.0; s],
            limit: vec![0.0; s],
        }
    }
}

/// The modulated dynamical system of one arm: attractor constants, joint
/// limits and contact model. Reusable across rollouts and threads.
#[derive(Debug, Clone)]
pub struct DynamicalSystem {
    pub params: DsParams,
    pub limits: JointLimits,
    pub contact: Contact,
    subsets: SlideSubsets,
    /// Per joint, eq 14's centre and `1.52 / (qmax - qmin)` (0 when unlimited, so L = 1).
    limit_centre: Vec<f64>,
    limit_scale: Vec<f64>,
    /// Velocity and acceleration bounds of the executed movement (the
    /// paper's system has none).
    pub motion: Option<MotionLimits>,
}

impl DynamicalSystem {
    pub fn new(params: DsParams, limits: JointLimits, contact: Contact) -> Result<Self, Error> {
        params.validate()?;
        let s = limits.dof();
        if s == 0 {
            return Err(invalid("the system needs at least one joint"));
        }
        if contact == Contact::Slide && s > MAX_SLIDE_JOINTS {
            return Err(invalid(format!(
                "contact 'slide' enumerates joint subsets and supports at most {MAX_SLIDE_JOINTS} joints, got {s}; use 'freeze'"
            )));
        }
        let subsets = SlideSubsets::new(s.min(MAX_SLIDE_JOINTS));
        let (limit_centre, limit_scale) = limits.factor_terms();
        Ok(Self {
            params,
            limits,
            contact,
            subsets,
            limit_centre,
            limit_scale,
            motion: None,
        })
    }

    /// The same system with the executed movement's velocity and acceleration bounded.
    pub fn with_motion_limits(mut self, motion: MotionLimits) -> Result<Self, Error> {
        if motion.dof() != self.dof() {
            return Err(invalid(format!(
                "motion limits for {} joints, the system has {}",
                motion.dof(),
                self.dof()
            )));
        }
        self.motion = Some(motion);
        Ok(self)
    }

    pub fn dof(&self) -> usize {
        self.limits.dof()
    }

    pub fn n_samples(&self) -> usize {
        self.params.n_samples()
    }

    /// Checks the inputs of a rollout, naming the offending argument.
    pub fn check_inputs(&self, reach: &Reach) -> Result<(), Error> {
        let s = self.dof();
        let n = self.n_samples();
        check_vector("start", reach.start, s)?;
        check_vector("goal", reach.goal, s)?;
        if reach.modulation.len() != n * s {
            return Err(invalid(format!(
                "modulation must have shape ({n}, {s}) (N = round(duration/dt) + 1 samples), got {} values",
                reach.modulation.len()
            )));
        }
        if let Some(i) = reach.modulation.iter().position(|v| !v.is_finite()) {
            return Err(invalid(format!(
                "modulation[{}, {}] is not finite",
                i / s,
                i % s
            )));
        }
        if !self.limits.contains(reach.start) {
            return Err(invalid(format!(
                "start {:?} lies outside the joint limits",
                reach.start
            )));
        }
        Ok(())
    }

    /// Validated rollout: checks the inputs, then runs [`Self::rollout_into`].
    pub fn rollout<O: Obstruction>(
        &self,
        reach: Reach,
        obstruction: &mut O,
    ) -> Result<Trajectory, Error> {
        self.check_inputs(&reach)?;
        obstruction.check_start(reach.start)?;
        let mut ws = Workspace::new(self.dof());
        let mut traj = Trajectory::new(self.n_samples(), self.dof());
        self.rollout_into(reach, obstruction, &mut ws, &mut traj);
        Ok(traj)
    }

    /// Many rollouts, one per row of `reaches.starts`. Writes the positions
    /// (M x N x s) and blocked flags (M x (N-1)) into `positions` and
    /// `blocked`, reusing one workspace.
    pub fn rollout_many<O: Obstruction>(
        &self,
        reaches: Reaches,
        obstruction: &mut O,
        positions: &mut [f64],
        blocked: &mut [bool],
    ) -> Result<(), Error> {
        let (s, n) = (self.dof(), self.n_samples());
        let Reaches {
            starts,
            goals,
            modulations,
            mode,
        } = reaches;
        if s == 0 || starts.len() % s != 0 {
            return Err(invalid(format!(
                "starts must have shape (M, {s}), got {} values",
                starts.len()
            )));
        }
        let m = starts.len() / s;
        let goal_rows = if goals.len() == s { 1 } else { m };
        if goals.len() != goal_rows * s {
            return Err(invalid(format!(
                "goals must have shape ({m}, {s}) or ({s},), got {} values",
                goals.len()
            )));
        }
        let mod_rows = if modulations.len() == n * s { 1 } else { m };
        if modulations.len() != mod_rows * n * s {
            return Err(invalid(format!(
                "modulations must have shape ({m}, {n}, {s}) or ({n}, {s}), got {} values",
                modulations.len()
            )));
        }
        if positions.len() != m * n * s || blocked.len() != m * (n - 1) {
            return Err(invalid("output buffers have the wrong size"));
        }
        // Rollout i's inputs, from tables of one row for all or one per rollout.
        let reach = |i: usize| {
            let row = |rows: usize, len: usize| {
                let r = if rows == 1 { 0 } else { i };
                r * len..(r + 1) * len
            };
            Reach {
                start: &starts[i * s..(i + 1) * s],
                goal: &goals[row(goal_rows, s)],
                modulation: &modulations[row(mod_rows, n * s)],
                mode,
            }
        };
        for i in 0..m {
            self.check_inputs(&reach(i))
                .and_then(|_| obstruction.check_start(reach(i).start))
                .map_err(|e| invalid(format!("rollout {i}: {e}")))?;
        }
        let mut ws = Workspace::new(s);
        let mut traj = Trajectory::new(n, s);
        for i in 0..m {
            // Validated above; called again so that what a start sets up (the
            // self pairs touching there) belongs to this rollout.
            obstruction.check_start(reach(i).start)?;
            self.rollout_into(reach(i), obstruction, &mut ws, &mut traj);
            positions[i * n * s..(i + 1) * n * s].copy_from_slice(&traj.positions);
            blocked[i * (n - 1)..(i + 1) * (n - 1)].copy_from_slice(&traj.blocked);
        }
        Ok(())
    }

    /// One rollout from rest, written into `traj`. For `t = n dt`,
    /// `n = 0 .. N-2`, every joint i takes
    ///
    /// ```text
    /// acc   = alpha (-vs + beta (xg - xs))            (eq 8)
    /// v     = vs + acc dt                             (eq 9)
    /// vd    = (1 - gamma(t)) v + gamma(t) u[n]        (eq 10; vd = u[n] in Mode::Modulation)
    /// v     = L(xs) vd, bounded by the motion limits  ([`MotionLimits`], if any)
    /// cand  = clamp(xs + v dt, qmin, qmax)            (eq 12-14)
    /// ```
    ///
    /// then the contact model settles a blocked candidate and
    /// `vs = (x_new - xs) / dt`. Eq 13 would set L = 0 outside the limits and
    /// freeze the joint for good; clamping the candidate keeps every state
    /// inside, so L is always eq 14's value and a joint can come back.
    ///
    /// Inputs must have passed [`Self::check_inputs`]; no allocation happens here.
    pub fn rollout_into<O: Obstruction>(
        &self,
        reach: Reach,
        obstruction: &mut O,
        ws: &mut Workspace,
        traj: &mut Trajectory,
    ) {
        self.rollout_until(reach, obstruction, ws, traj, |_, _| false);
    }

    /// [`Self::rollout_into`], abandoned after sample `m` (`m < N - 1`,
    /// before the commands left) when `abandon(m, state)` says so; the
    /// records after `m` are then left as they were. Returns whether the
    /// rollout ran to the end.
    pub fn rollout_until<O: Obstruction, F: FnMut(usize, &[f64]) -> bool>(
        &self,
        reach: Reach,
        obstruction: &mut O,
        ws: &mut Workspace,
        traj: &mut Trajectory,
        mut abandon: F,
    ) -> bool {
        let Reach {
            start,
            goal,
            modulation,
            mode,
        } = reach;
        let s = self.dof();
        let n = self.n_samples();
        let DsParams {
            alpha,
            beta,
            dt,
            duration,
            gamma_power,
        } = self.params;
        let inv_dt = 1.0 / dt;
        obstruction.begin_rollout();
        ws.xs.copy_from_slice(start);
        ws.vs.iter_mut().for_each(|v| *v = 0.0);
        traj.positions[..s].copy_from_slice(&ws.xs);
        traj.velocities[..s].copy_from_slice(&ws.vs);

        for step in 0..n - 1 {
            let u = &modulation[step * s..(step + 1) * s];
            let g = match mode {
                Mode::Ds => gamma(step as f64 * dt, duration, gamma_power),
                Mode::Modulation => 1.0,
            };
            // eq 14; xs stays inside the limits (checked start, clamped steps)
            for (group, out) in ws.limit.chunks_mut(4).enumerate() {
                let x = std::array::from_fn(|k| {
                    let i = 4 * group + k;
                    match ws.xs.get(i) {
                        Some(x) => (x - self.limit_centre[i]) * self.limit_scale[i],
                        None => 0.0,
                    }
                });
                // element by element: a slice copy of up to four calls memcpy
                for (o, l) in out.iter_mut().zip(limit_factors_of(x)) {
                    *o = l;
                }
            }
            // every slice of length s: the loop's indices need no checks
            let (lower, upper) = (&self.limits.lower[..s], &self.limits.upper[..s]);
            let (xs, vs, limit) = (&ws.xs[..s], &ws.vs[..s], &ws.limit[..s]);
            let (cand, goal) = (&mut ws.cand[..s], &goal[..s]);
            for i in 0..s {
                let vd = if g == 1.0 {
                    u[i]
                } else {
                    let acc = alpha * (-vs[i] + beta * (goal[i] - xs[i])); // eq 8
                    let v = vs[i] + acc * dt; // eq 9
                    (1.0 - g) * v + g * u[i] // eq 10
                };
                let mut v = limit[i] * vd;
                if let Some(m) = &self.motion {
                    v = m.bound(i, v, vs[i], dt);
                }
                cand[i] = (xs[i] + v * dt).clamp(lower[i], upper[i]); // eq 12, clamped
            }

            let first_moved = ws.cand.iter().zip(&ws.xs).position(|(c, x)| c != x);
            let blocked = match first_moved {
                None => false,
                Some(first) => obstruction.blocks(&ws.cand, first),
            };
            if blocked {
                let moved = match self.contact {
                    Contact::Freeze => false,
                    Contact::Slide => self.subsets.slide(ws, obstruction),
                };
                if moved {
                    for i in 0..s {
                        ws.vs[i] = (ws.trial[i] - ws.xs[i]) * inv_dt;
                    }
                    ws.xs.copy_from_slice(&ws.trial);
                } else {
                    ws.vs.iter_mut().for_each(|v| *v = 0.0);
                }
            } else {
                for i in 0..s {
                    ws.vs[i] = (ws.cand[i] - ws.xs[i]) * inv_dt;
                }
                ws.xs.copy_from_slice(&ws.cand);
            }
            traj.blocked[step] = blocked;
            let row = (step + 1) * s..(step + 2) * s;
            traj.positions[row.clone()].copy_from_slice(&ws.xs);
            traj.velocities[row].copy_from_slice(&ws.vs);
            if step + 2 < n && abandon(step + 1, &ws.xs) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
// tests build inputs and references with the platform's functions
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    fn system(s: usize, contact: Contact) -> DynamicalSystem {
        let limits = JointLimits::new(vec![-2.0; s], vec![2.0; s]).unwrap();
        DynamicalSystem::new(DsParams::default(), limits, contact).unwrap()
    }

    fn reach<'a>(start: &'a [f64], goal: &'a [f64], u: &'a [f64], mode: Mode) -> Reach<'a> {
        Reach {
            start,
            goal,
            modulation: u,
            mode,
        }
    }

    #[test]
    fn unmodulated_system_converges_to_goal() {
        // Far from the limits and with time to settle, the attractor wins.
        let limits = JointLimits::new(vec![-3.0; 4], vec![3.0; 4]).unwrap();
        let params = DsParams {
            duration: 4.0,
            ..DsParams::default()
        };
        let ds = DynamicalSystem::new(params, limits, Contact::Slide).unwrap();
        let n = ds.n_samples();
        let zero = vec![0.0; n * 4];
        for k in 0..20 {
            let start: Vec<f64> = (0..4)
                .map(|i| ((k * 7 + i * 3) % 11) as f64 * 0.3 - 1.5)
                .collect();
            let goal = [0.3, -0.4, 0.8, -1.0];
            let traj = ds
                .rollout(reach(&start, &goal, &zero, Mode::Ds), &mut Unobstructed)
                .unwrap();
            assert!(
                traj.final_distance(&goal) < 1e-3,
                "start {start:?}: {}",
                traj.final_distance(&goal)
            );
        }
    }

    #[test]
    fn modulation_mode_integrates_modulation_near_centre() {
        let limits = JointLimits::new(vec![-50.0; 2], vec![50.0; 2]).unwrap();
        let ds = DynamicalSystem::new(DsParams::default(), limits, Contact::Slide).unwrap();
        let n = ds.n_samples();
        let u: Vec<f64> = (0..n * 2).map(|i| ((i as f64) * 0.37).sin()).collect();
        let traj = ds
            .rollout(
                reach(&[0.1, -0.2], &[0.0, 0.0], &u, Mode::Modulation),
                &mut Unobstructed,
            )
            .unwrap();
        let mut x = [0.1, -0.2];
        for step in 0..n - 1 {
            for i in 0..2 {
                x[i] += u[step * 2 + i] * 0.02;
            }
        }
        for (got, want) in traj.last().iter().zip(x) {
            assert!((got - want).abs() < 1e-9);
        }
    }

    #[test]
    fn positions_stay_inside_limits() {
        let ds = system(3, Contact::Slide);
        let n = ds.n_samples();
        let u = vec![40.0; n * 3];
        let traj = ds
            .rollout(
                reach(&[0.0; 3], &[0.0; 3], &u, Mode::Modulation),
                &mut Unobstructed,
            )
            .unwrap();
        assert!(traj.positions.iter().all(|&q| (-2.0..=2.0).contains(&q)));
        assert!(traj.last().iter().all(|&q| q > 1.9));
    }

    /// A wall at q0 = 0.5 in joint space.
    struct Wall;
    impl Obstruction for Wall {
        fn blocks(&mut self, q: &[f64], _first: usize) -> bool {
            q[0] > 0.5
        }
    }

    #[test]
    fn freeze_stops_at_the_wall_and_slide_moves_along_it() {
        let goal = [1.0, 1.0];
        for (contact, expect_q1) in [(Contact::Freeze, false), (Contact::Slide, true)] {
            let ds = system(2, contact);
            let zero = vec![0.0; ds.n_samples() * 2];
            let traj = ds
                .rollout(reach(&[0.0, 0.0], &goal, &zero, Mode::Ds), &mut Wall)
                .unwrap();
            assert!(traj.positions.chunks(2).all(|q| q[0] <= 0.5));
            assert!(traj.blocked_steps() > 0);
            let q1 = traj.last()[1];
            if expect_q1 {
                assert!((q1 - 1.0).abs() < 0.02, "slide reaches q1 goal: {q1}");
            } else {
                assert!(q1 < 0.9, "freeze stops q1 too: {q1}");
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let ds = system(2, Contact::Slide);
        let n = ds.n_samples();
        let u = vec![0.0; n * 2];
        let zero2 = [0.0, 0.0];
        for (start, modulation) in [
            (&[0.0][..], &u[..]),
            (&[f64::NAN, 0.0][..], &u[..]),
            (&zero2[..], &u[1..]),
            (&[3.0, 0.0][..], &u[..]),
        ] {
            let r = reach(start, &zero2, modulation, Mode::Ds);
            assert!(ds.rollout(r, &mut Unobstructed).is_err());
        }
        for bad in [
            DsParams {
                dt: -1.0,
                ..DsParams::default()
            },
            // alpha * dt = 2: the Euler step of eq 8-9 no longer settles
            DsParams {
                alpha: 100.0,
                ..DsParams::default()
            },
            DsParams {
                beta: f64::NAN,
                ..DsParams::default()
            },
            // 2e300 steps: the sample count would wrap to 0 in a cast
            DsParams {
                dt: 1e-300,
                ..DsParams::default()
            },
            DsParams {
                dt: 1e-7,
                ..DsParams::default()
            },
            DsParams {
                duration: 1e6,
                ..DsParams::default()
            },
        ] {
            assert!(DynamicalSystem::new(bad, JointLimits::unlimited(2), Contact::Slide).is_err());
        }
        let longest = DsParams {
            duration: (MAX_SAMPLES - 1) as f64 * DsParams::default().dt,
            ..DsParams::default()
        };
        assert!(DynamicalSystem::new(longest, JointLimits::unlimited(2), Contact::Slide).is_ok());
    }
}
