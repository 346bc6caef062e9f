//! The modulated dynamical system (paper section 2.2, eq 8-14; SPEC section 3).
//!
//! A spring-damper attractor pulls the simulated arm toward the goal `xg`
//! (eq 8-9); its velocity is blended with a learned modulation speed `u`
//! whose weight `gamma` decays to zero at the end of the movement (eq 10-11),
//! so the arm always converges to the goal. Each joint's step is damped near
//! its limits by the joint-limit factor `L` (eq 12-14), and a step that would
//! put the arm into an obstacle is blocked (`freeze`) or reduced to the
//! largest subset of joints that can still move (`slide`).
//!
//! Every buffer a rollout needs lives in a [`Workspace`] sized once, so the
//! per-step loop allocates nothing.

use crate::error::{check_vector, invalid, Error};

/// Largest number of joints the `slide` contact model enumerates subsets for.
pub const MAX_SLIDE_JOINTS: usize = 16;

/// Weight of the modulation at time `t` of a movement of duration `T` (eq 11):
/// `gamma(t) = ((T - t) / T)^2`, 1 at the start and 0 at the end. Times outside
/// `[0, T]` are clamped to it.
pub fn gamma(t: f64, duration: f64) -> f64 {
    let r = ((duration - t) / duration).clamp(0.0, 1.0);
    r * r
}

/// The joint-limit factor of eq 14 (with eq 13 outside the limits):
/// `L = 1 - |artanh(1.52 (q - qmean) / (qmax - qmin))|^10` for `q` in
/// `[qmin, qmax]`, 0 outside. It is 1 at the centre and about 0.037 at a
/// limit. A joint without finite limits is never slowed (`L = 1`).
pub fn joint_limit_factor(q: f64, qmin: f64, qmax: f64) -> f64 {
    if !(qmin.is_finite() && qmax.is_finite()) {
        return if q >= qmin && q <= qmax { 1.0 } else { 0.0 };
    }
    if q < qmin || q > qmax {
        return 0.0;
    }
    limit_factor_of(1.52 * (q - 0.5 * (qmin + qmax)) / (qmax - qmin))
}

/// `1 - |artanh(x)|^10` for the scaled offset `x = 1.52 (q - qmean) / (qmax - qmin)`.
#[inline]
fn limit_factor_of(x: f64) -> f64 {
    // artanh(x) = ln((1 + x) / (1 - x)) / 2: one ln, cheaper than libm's atanh;
    // its rounding near x = 0 vanishes in the tenth power.
    let a = 0.5 * ((1.0 + x) / (1.0 - x)).ln();
    let a2 = a * a;
    let a4 = a2 * a2;
    1.0 - a4 * a4 * a2
}

/// How the arm responds when a step would put it into an obstacle (SPEC 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Keep the step of the largest collision-free subset of joints (ties: the
    /// one that moves farthest); freeze only if no subset is free. Default.
    Slide,
    /// The literal reading of "the arm is blocked": keep the position, zero the
    /// velocity.
    Freeze,
}

/// Which command the rollout integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The whole system: attractor blended with the modulation (eq 8-10).
    Ds,
    /// The modulation alone (`vd = u`, gamma = 1): the paper's xi_m and xi_r
    /// trajectories and RL without the dynamical system.
    Modulation,
}

/// A test that can block a step: a later stage brings collision checking
/// against a scene; [`Unobstructed`] never blocks.
pub trait Obstruction {
    /// Whether the arm at configuration `q` is blocked. `first_moved` is the
    /// lowest index of a joint that differs from the last free configuration:
    /// links before it have not moved and need not be tested again.
    fn blocks(&mut self, q: &[f64], first_moved: usize) -> bool;

    /// Called when a blocked step starts trying subsets of its joints: every
    /// configuration [`Self::blocks_subset`] then sees takes each joint from
    /// either `xs` or `cand`, so an implementation may share work between them.
    fn begin_subsets(&mut self, _xs: &[f64], _cand: &[f64]) {}

    /// Whether the arm is blocked at `trial`: joint i at `cand[i]` if bit i of
    /// `mask` is set, else at `xs[i]` (the pair given to `begin_subsets`).
    fn blocks_subset(&mut self, trial: &[f64], _mask: u32, first_moved: usize) -> bool {
        self.blocks(trial, first_moved)
    }
}

/// Free space: nothing ever blocks the arm.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unobstructed;

impl Obstruction for Unobstructed {
    fn blocks(&mut self, _q: &[f64], _first_moved: usize) -> bool {
        false
    }
}

/// Joint limits `[lower, upper]` of every joint, with the centre and range of
/// eq 14 precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl JointLimits {
    /// Limits from per-joint bounds; infinite bounds mean "unlimited".
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Self, Error> {
        if lower.len() != upper.len() {
            return Err(invalid(format!(
                "joint_limits: {} lower bounds but {} upper bounds",
                lower.len(),
                upper.len()
            )));
        }
        for (i, (lo, hi)) in lower.iter().zip(&upper).enumerate() {
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(invalid(format!(
                    "joint_limits[{i}] must satisfy lower < upper, got [{lo}, {hi}]"
                )));
            }
        }
        Ok(Self { lower, upper })
    }

    /// No limits on `s` joints.
    pub fn unlimited(s: usize) -> Self {
        Self {
            lower: vec![f64::NEG_INFINITY; s],
            upper: vec![f64::INFINITY; s],
        }
    }

    pub fn dof(&self) -> usize {
        self.lower.len()
    }

    /// Whether `q` lies inside the limits.
    pub fn contains(&self, q: &[f64]) -> bool {
        q.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .all(|(x, (lo, hi))| x >= lo && x <= hi)
    }
}

/// Constants of the attractor and the time grid (eq 8-11).
///
/// `alpha` and `beta` are rates in 1/s (SPEC 3: the paper's per-step constants
/// are `alpha * dt` and `beta * dt`). `alpha = 4 beta` is critically damped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DsParams {
    pub alpha: f64,
    pub beta: f64,
    pub dt: f64,
    pub duration: f64,
}

impl Default for DsParams {
    /// SPEC 4: the weakest critically damped pair that converges within T.
    fn default() -> Self {
        Self {
            alpha: 16.0,
            beta: 4.0,
            dt: 0.02,
            duration: 2.0,
        }
    }
}

impl DsParams {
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
        if self.duration < self.dt {
            return Err(invalid(format!(
                "duration ({}) must be at least one time step dt ({})",
                self.duration, self.dt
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

/// A rollout's record: `N` states of `s` joints, row-major, and whether each of
/// the `N - 1` steps was blocked (fully or partly) by an obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub dof: usize,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub blocked: Vec<bool>,
}

impl Trajectory {
    pub fn new(n: usize, dof: usize) -> Self {
        Self {
            dof,
            positions: vec![0.0; n * dof],
            velocities: vec![0.0; n * dof],
            blocked: vec![false; n.saturating_sub(1)],
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len() / self.dof.max(1)
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The state at sample `n`.
    pub fn position(&self, n: usize) -> &[f64] {
        &self.positions[n * self.dof..(n + 1) * self.dof]
    }

    /// The last state, `xs_T`.
    pub fn last(&self) -> &[f64] {
        self.position(self.len() - 1)
    }

    /// Joint-space distance of the last state to `goal` (SPEC 3).
    pub fn final_distance(&self, goal: &[f64]) -> f64 {
        euclidean(self.last(), goal)
    }
}

pub(crate) fn euclidean(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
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
}

impl Workspace {
    pub fn new(s: usize) -> Self {
        Self {
            xs: vec![0.0; s],
            vs: vec![0.0; s],
            cand: vec![0.0; s],
            trial: vec![0.0; s],
            ranked: Vec::with_capacity(binomial_max(s)),
        }
    }
}

fn binomial_max(s: usize) -> usize {
    let k = s / 2;
    (0..k).fold(1usize, |acc, i| acc * (s - i) / (i + 1))
}

/// The modulated dynamical system of one arm: attractor constants, joint
/// limits and contact model. Reusable across rollouts and threads.
#[derive(Debug, Clone)]
pub struct DynamicalSystem {
    pub params: DsParams,
    pub limits: JointLimits,
    pub contact: Contact,
    /// Proper non-empty subsets of the joints as bit masks, grouped by size,
    /// largest first: `subset_groups[i]` is the range of `subsets` of one size.
    subsets: Vec<u32>,
    subset_groups: Vec<(usize, usize)>,
    /// Per joint, eq 14's centre and `1.52 / (qmax - qmin)` (0 when unlimited, so L = 1).
    limit_centre: Vec<f64>,
    limit_scale: Vec<f64>,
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
        let (subsets, subset_groups) = proper_subsets(s.min(MAX_SLIDE_JOINTS));
        let bounded = |i: usize| limits.lower[i].is_finite() && limits.upper[i].is_finite();
        let limit_centre = (0..s)
            .map(|i| {
                if bounded(i) {
                    0.5 * (limits.lower[i] + limits.upper[i])
                } else {
                    0.0
                }
            })
            .collect();
        let limit_scale = (0..s)
            .map(|i| {
                if bounded(i) {
                    1.52 / (limits.upper[i] - limits.lower[i])
                } else {
                    0.0
                }
            })
            .collect();
        Ok(Self {
            params,
            limits,
            contact,
            subsets,
            subset_groups,
            limit_centre,
            limit_scale,
        })
    }

    pub fn dof(&self) -> usize {
        self.limits.dof()
    }

    pub fn n_samples(&self) -> usize {
        self.params.n_samples()
    }

    /// Checks the inputs of a rollout, naming the offending argument.
    pub fn check_inputs(
        &self,
        start: &[f64],
        goal: &[f64],
        modulation: &[f64],
    ) -> Result<(), Error> {
        let s = self.dof();
        let n = self.n_samples();
        check_vector("start", start, s)?;
        check_vector("goal", goal, s)?;
        if modulation.len() != n * s {
            return Err(invalid(format!(
                "modulation must have shape ({n}, {s}) (N = round(duration/dt) + 1 samples), got {} values",
                modulation.len()
            )));
        }
        if let Some(i) = modulation.iter().position(|v| !v.is_finite()) {
            return Err(invalid(format!(
                "modulation[{}, {}] is not finite",
                i / s,
                i % s
            )));
        }
        if !self.limits.contains(start) {
            return Err(invalid(format!(
                "start {start:?} lies outside the joint limits"
            )));
        }
        Ok(())
    }

    /// Validated rollout: checks the inputs, then runs [`Self::rollout_into`].
    pub fn rollout<O: Obstruction>(
        &self,
        start: &[f64],
        goal: &[f64],
        modulation: &[f64],
        mode: Mode,
        obstruction: &mut O,
    ) -> Result<Trajectory, Error> {
        self.check_inputs(start, goal, modulation)?;
        let mut ws = Workspace::new(self.dof());
        let mut traj = Trajectory::new(self.n_samples(), self.dof());
        self.rollout_into(
            start,
            goal,
            modulation,
            mode,
            obstruction,
            &mut ws,
            &mut traj,
        );
        Ok(traj)
    }

    /// Many rollouts, one per row of `starts` (M x s), toward the matching
    /// row of `goals` (M x s, or one goal of s values for all), each with
    /// its own modulation (M x N x s) or one for all (N x s). Writes the
    /// positions (M x N x s) and blocked flags (M x (N-1)) into `positions`
    /// and `blocked`, reusing one workspace.
    #[allow(clippy::too_many_arguments)]
    pub fn rollout_many<O: Obstruction>(
        &self,
        starts: &[f64],
        goals: &[f64],
        modulations: &[f64],
        mode: Mode,
        obstruction: &mut O,
        positions: &mut [f64],
        blocked: &mut [bool],
    ) -> Result<(), Error> {
        let (s, n) = (self.dof(), self.n_samples());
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
        // Row i of a table that has either one row for all or one per rollout.
        let row = |rows: usize, len: usize, i: usize| {
            let r = if rows == 1 { 0 } else { i };
            r * len..(r + 1) * len
        };
        for i in 0..m {
            let (st, gl, md) = (
                &starts[i * s..(i + 1) * s],
                &goals[row(goal_rows, s, i)],
                &modulations[row(mod_rows, n * s, i)],
            );
            self.check_inputs(st, gl, md)
                .map_err(|e| invalid(format!("rollout {i}: {e}")))?;
        }
        let mut ws = Workspace::new(s);
        let mut traj = Trajectory::new(n, s);
        for i in 0..m {
            let goal = &goals[row(goal_rows, s, i)];
            let u = &modulations[row(mod_rows, n * s, i)];
            self.rollout_into(
                &starts[i * s..(i + 1) * s],
                goal,
                u,
                mode,
                obstruction,
                &mut ws,
                &mut traj,
            );
            positions[i * n * s..(i + 1) * n * s].copy_from_slice(&traj.positions);
            blocked[i * (n - 1)..(i + 1) * (n - 1)].copy_from_slice(&traj.blocked);
        }
        Ok(())
    }

    /// One rollout from rest at `start` (SPEC 3), written into `traj`.
    ///
    /// `modulation` holds `N` rows of `s` speeds (row-major); the `N - 1`
    /// commands `u[0..N-2]` are executed. Inputs must have passed
    /// [`Self::check_inputs`]; no allocation happens here.
    #[allow(clippy::too_many_arguments)]
    pub fn rollout_into<O: Obstruction>(
        &self,
        start: &[f64],
        goal: &[f64],
        modulation: &[f64],
        mode: Mode,
        obstruction: &mut O,
        ws: &mut Workspace,
        traj: &mut Trajectory,
    ) {
        let s = self.dof();
        let n = self.n_samples();
        let DsParams {
            alpha,
            beta,
            dt,
            duration,
        } = self.params;
        let inv_dt = 1.0 / dt;
        ws.xs.copy_from_slice(start);
        ws.vs.iter_mut().for_each(|v| *v = 0.0);
        traj.positions[..s].copy_from_slice(&ws.xs);
        traj.velocities[..s].copy_from_slice(&ws.vs);

        for step in 0..n - 1 {
            let u = &modulation[step * s..(step + 1) * s];
            let g = match mode {
                Mode::Ds => gamma(step as f64 * dt, duration),
                Mode::Modulation => 1.0,
            };
            for i in 0..s {
                let (lo, hi) = (self.limits.lower[i], self.limits.upper[i]);
                let vd = if g == 1.0 {
                    u[i]
                } else {
                    let acc = alpha * (-ws.vs[i] + beta * (goal[i] - ws.xs[i])); // eq 8
                    let v = ws.vs[i] + acc * dt; // eq 9
                    (1.0 - g) * v + g * u[i] // eq 10
                };
                // eq 14; xs stays inside the limits (checked start, clamped steps)
                let l = limit_factor_of((ws.xs[i] - self.limit_centre[i]) * self.limit_scale[i]);
                ws.cand[i] = (ws.xs[i] + l * vd * dt).clamp(lo, hi); // eq 12, clamped
            }

            let first_moved = ws.cand.iter().zip(&ws.xs).position(|(c, x)| c != x);
            let blocked = match first_moved {
                None => false,
                Some(first) => obstruction.blocks(&ws.cand, first),
            };
            if blocked {
                let moved = match self.contact {
                    Contact::Freeze => false,
                    Contact::Slide => self.slide(ws, obstruction),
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
        }
    }

    /// The `slide` contact model: among the proper subsets of joints, largest
    /// first, find a collision-free partial step; of equal-size free subsets the
    /// one that moves farthest wins. Leaves it in `ws.trial`; false if none.
    fn slide<O: Obstruction>(&self, ws: &mut Workspace, obstruction: &mut O) -> bool {
        obstruction.begin_subsets(&ws.xs, &ws.cand);
        for &(begin, end) in &self.subset_groups {
            ws.ranked.clear();
            for &mask in &self.subsets[begin..end] {
                let len2: f64 = (0..ws.xs.len())
                    .filter(|i| mask & (1 << i) != 0)
                    .map(|i| (ws.cand[i] - ws.xs[i]).powi(2))
                    .sum();
                if len2 > 0.0 {
                    ws.ranked.push((len2, mask));
                }
            }
            // Farthest first; equal lengths keep enumeration order (stable sort).
            ws.ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
            for k in 0..ws.ranked.len() {
                let mask = ws.ranked[k].1;
                let mut first_moved = usize::MAX;
                for i in 0..ws.xs.len() {
                    let moves = mask & (1 << i) != 0;
                    ws.trial[i] = if moves { ws.cand[i] } else { ws.xs[i] };
                    if moves && ws.trial[i] != ws.xs[i] && first_moved == usize::MAX {
                        first_moved = i;
                    }
                }
                if !obstruction.blocks_subset(&ws.trial, mask, first_moved) {
                    return true;
                }
            }
        }
        false
    }
}

/// All proper non-empty subsets of `s` joints as masks, grouped by size from
/// `s - 1` down to 1, each group in increasing mask order.
fn proper_subsets(s: usize) -> (Vec<u32>, Vec<(usize, usize)>) {
    let mut masks = Vec::new();
    let mut groups = Vec::new();
    for size in (1..s).rev() {
        let begin = masks.len();
        masks.extend((1u32..(1u32 << s) - 1).filter(|m| m.count_ones() as usize == size));
        groups.push((begin, masks.len()));
    }
    (masks, groups)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system(s: usize, contact: Contact) -> DynamicalSystem {
        let limits = JointLimits::new(vec![-2.0; s], vec![2.0; s]).unwrap();
        DynamicalSystem::new(DsParams::default(), limits, contact).unwrap()
    }

    #[test]
    fn gamma_is_one_at_start_and_zero_at_end() {
        assert_eq!(gamma(0.0, 2.0), 1.0);
        assert_eq!(gamma(2.0, 2.0), 0.0);
        assert!((gamma(1.0, 2.0) - 0.25).abs() < 1e-15);
        assert_eq!(gamma(3.0, 2.0), 0.0);
    }

    #[test]
    fn joint_limit_factor_shape() {
        assert_eq!(joint_limit_factor(0.5, -1.0, 2.0), 1.0);
        let at_limit = joint_limit_factor(2.0, -1.0, 2.0);
        assert!((at_limit - 0.0372).abs() < 1e-3, "{at_limit}");
        assert_eq!(joint_limit_factor(2.1, -1.0, 2.0), 0.0);
        assert_eq!(
            joint_limit_factor(5.0, f64::NEG_INFINITY, f64::INFINITY),
            1.0
        );
        // Symmetric about the centre and decreasing toward the limits.
        let a = joint_limit_factor(1.9, -1.0, 2.0);
        let b = joint_limit_factor(-0.9, -1.0, 2.0);
        assert!((a - b).abs() < 1e-12 && a < 1.0 && a > at_limit);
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
                .rollout(&start, &goal, &zero, Mode::Ds, &mut Unobstructed)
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
                &[0.1, -0.2],
                &[0.0, 0.0],
                &u,
                Mode::Modulation,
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
                &[0.0; 3],
                &[0.0; 3],
                &u,
                Mode::Modulation,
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
                .rollout(&[0.0, 0.0], &goal, &zero, Mode::Ds, &mut Wall)
                .unwrap();
            assert!(traj.positions.chunks(2).all(|q| q[0] <= 0.5));
            assert!(traj.blocked.iter().any(|&b| b));
            let q1 = traj.last()[1];
            if expect_q1 {
                assert!((q1 - 1.0).abs() < 0.02, "slide reaches q1 goal: {q1}");
            } else {
                assert!(q1 < 0.9, "freeze stops q1 too: {q1}");
            }
        }
    }

    #[test]
    fn subsets_are_ordered_largest_first() {
        let (masks, groups) = proper_subsets(3);
        assert_eq!(masks, vec![0b011, 0b101, 0b110, 0b001, 0b010, 0b100]);
        assert_eq!(groups, vec![(0, 3), (3, 6)]);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let ds = system(2, Contact::Slide);
        let n = ds.n_samples();
        let u = vec![0.0; n * 2];
        assert!(ds
            .rollout(&[0.0], &[0.0, 0.0], &u, Mode::Ds, &mut Unobstructed)
            .is_err());
        assert!(ds
            .rollout(
                &[f64::NAN, 0.0],
                &[0.0, 0.0],
                &u,
                Mode::Ds,
                &mut Unobstructed
            )
            .is_err());
        assert!(ds
            .rollout(
                &[0.0, 0.0],
                &[0.0, 0.0],
                &u[1..],
                Mode::Ds,
                &mut Unobstructed
            )
            .is_err());
        assert!(ds
            .rollout(&[3.0, 0.0], &[0.0, 0.0], &u, Mode::Ds, &mut Unobstructed)
            .is_err());
        let bad = DsParams {
            dt: -1.0,
            ..DsParams::default()
        };
        assert!(DynamicalSystem::new(bad, JointLimits::unlimited(2), Contact::Slide).is_err());
        assert!(JointLimits::new(vec![1.0], vec![0.0]).is_err());
    }
}
