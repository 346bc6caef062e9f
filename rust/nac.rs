//! The episodic Natural Actor-Critic over the GMM means (paper section 2.3,
//! eq 15-32 and the appendix; SPEC sections 4 and 6).
//!
//! The policy parameters are the velocity means `theta_k = mu[k]`. A trial
//! draws exploration noise around the modulation (eq 15), rolls the noisy
//! command out (modulation only, with joint limits and blocking), scores it
//! (eq 16 or 33), and feeds the per-component basis (eq 25) into the LSTD-Q
//! statistics (eq 27-28). When a component's natural-gradient estimate `w_k`
//! (eq 29) has settled, its mean moves (eq 30) and its statistics are partly
//! forgotten (eq 31-32). After every update the success test of SPEC 6 runs.
//!
//! All buffers live in a [`Learner`] sized once; a trial allocates nothing.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use nalgebra::{DMatrix, Point3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::collision::{Arm, ArmInScene, Scene};
use crate::ds::{
    euclidean, DynamicalSystem, Mode, Obstruction, Trajectory, Unobstructed, Workspace,
};
use crate::error::{check_vector, invalid, Error};

/// How exploration noise is drawn (SPEC 4, step 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exploration {
    /// One `eps_k ~ N(0, sigma_scale^2 S_k)` per component for the whole trial (default).
    Episode,
    /// eq 15 literally: white noise `eps[n] ~ N(0, sigma_scale^2 Sigma[n])` at every step.
    Step,
}

/// The actor's step rule (eq 30).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepRule {
    /// A step of length `alpha_j` in the Fisher metric, `alpha_j = alpha_learn / (1 + j / step_decay)` (default).
    Fisher,
    /// The paper's `theta_k += alpha_learn * w_k`.
    Plain,
}

/// What the success test rolls out (SPEC 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LearnMode {
    /// The dynamical system modulated by the current means (the paper's whole system).
    DsRl,
    /// The modulation alone (RL without the dynamical system).
    Rl,
}

/// When learning ends (besides `max_trials`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// As soon as the success test passes after an update.
    Distance,
    /// When the noise-free reward of the means has converged over the last h_r
    /// updates: mean `|R_u - R_{u-tau}|`, tau = 1..h_r, below epsilon_r.
    Convergence,
}

/// One critic per component (the paper) or one over all K*s means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Critic {
    PerComponent,
    Joint,
}

/// Every constant of SPEC section 4 with its default.
#[derive(Debug, Clone, PartialEq)]
pub struct NacConfig {
    pub exploration: Exploration,
    pub step: StepRule,
    pub critic: Critic,
    pub mode: LearnMode,
    pub stop: Stop,
    /// Scale of the exploration covariance.
    pub sigma_scale: f64,
    /// Actor step: exploration standard deviations (fisher) or a plain rate.
    pub alpha_learn: f64,
    /// Update count over which the fisher step halves; infinity for a constant step.
    pub step_decay: f64,
    /// Forgetting factor of eq 31-32.
    pub beta_f: f64,
    /// Window h of the gradient-angle test.
    pub window: usize,
    /// Angle threshold epsilon of that test, radians.
    pub epsilon: f64,
    /// Success distance d in joint space, radians.
    pub d: f64,
    pub max_trials: usize,
    /// Discount gamma_d of the step-exploration basis (eq 25).
    pub gamma_d: f64,
    /// Window h_r (in updates) and threshold epsilon_r of the reward-convergence
    /// stop, applied to the noise-free reward of the means after every update.
    pub conv_window: usize,
    pub conv_epsilon: f64,
}

impl Default for NacConfig {
    fn default() -> Self {
        Self {
            exploration: Exploration::Episode,
            step: StepRule::Fisher,
            critic: Critic::PerComponent,
            mode: LearnMode::DsRl,
            stop: Stop::Distance,
            sigma_scale: 1.0,
            alpha_learn: 8.0,
            step_decay: 100.0,
            beta_f: 0.01,
            window: 5,
            epsilon: 0.1,
            d: 0.05,
            max_trials: 10_000,
            gamma_d: 1.0,
            conv_window: 20,
            conv_epsilon: 5.0,
        }
    }
}

impl NacConfig {
    pub fn validate(&self) -> Result<(), Error> {
        let positive = |name: &str, v: f64| {
            if v.is_nan() || v <= 0.0 {
                Err(invalid(format!("{name} must be positive, got {v}")))
            } else {
                Ok(())
            }
        };
        positive("sigma_scale", self.sigma_scale)?;
        positive("alpha_learn", self.alpha_learn)?;
        positive("step_decay", self.step_decay)?;
        positive("epsilon", self.epsilon)?;
        positive("d", self.d)?;
        positive("conv_epsilon", self.conv_epsilon)?;
        for (name, v) in [
            ("sigma_scale", self.sigma_scale),
            ("alpha_learn", self.alpha_learn),
            ("epsilon", self.epsilon),
            ("d", self.d),
        ] {
            if !v.is_finite() {
                return Err(invalid(format!("{name} must be finite, got {v}")));
            }
        }
        if !(self.beta_f > 0.0 && self.beta_f <= 1.0) {
            return Err(invalid(format!(
                "beta_f must lie in (0, 1], got {}",
                self.beta_f
            )));
        }
        if !(self.gamma_d > 0.0 && self.gamma_d <= 1.0) {
            return Err(invalid(format!(
                "gamma_d must lie in (0, 1], got {}",
                self.gamma_d
            )));
        }
        if self.window == 0 {
            return Err(invalid("window (h) must be at least 1"));
        }
        if self.conv_window == 0 {
            return Err(invalid("conv_window (h_r) must be at least 1"));
        }
        if self.max_trials == 0 {
            return Err(invalid("max_trials must be at least 1"));
        }
        Ok(())
    }
}

/// The episodic reward (eq 16 for the box task, eq 33 for the chess task).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reward {
    /// `R = sum_n -c1 ||r[n] - m1[n]|| - c2 ||x_T - xg||`.
    Reach { c1: f64, c2: f64 },
    /// `R = sum_n (-c1 ||r[n] - m1[n]|| + c2 P[n]) - c3 ||x_T - xg||`, `P[n] = -1` when
    /// the hand is inside a forbidden volume at state n.
    Forbidden { c1: f64, c2: f64, c3: f64 },
}

impl Reward {
    fn validate(&self) -> Result<(), Error> {
        let cs: &[f64] = match self {
            Reward::Reach { c1, c2 } => &[*c1, *c2],
            Reward::Forbidden { c1, c2, c3 } => &[*c1, *c2, *c3],
        };
        if cs.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(invalid(format!(
                "reward weights must be non-negative and finite, got {cs:?}"
            )));
        }
        Ok(())
    }

    fn uses_forbidden(&self) -> bool {
        matches!(self, Reward::Forbidden { .. })
    }
}

/// The GMR tables of SPEC 2 (row-major): `h (N,K)`, `c (N,K,s)`,
/// `sigma (N,s,s)`, `mu (K,s)` and the components' conditional covariances
/// `component_cov (K,s,s)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModulationBasis {
    pub n: usize,
    pub k: usize,
    pub s: usize,
    pub h: Vec<f64>,
    pub c: Vec<f64>,
    pub sigma: Vec<f64>,
    pub mu: Vec<f64>,
    pub component_cov: Vec<f64>,
}

impl ModulationBasis {
    pub fn validate(&self) -> Result<(), Error> {
        let (n, k, s) = (self.n, self.k, self.s);
        if n < 2 || k == 0 || s == 0 {
            return Err(invalid(format!(
                "modulation basis needs N >= 2, K >= 1, s >= 1, got N={n}, K={k}, s={s}"
            )));
        }
        for (name, v, len, shape) in [
            ("h", &self.h, n * k, format!("({n}, {k})")),
            ("c", &self.c, n * k * s, format!("({n}, {k}, {s})")),
            ("sigma", &self.sigma, n * s * s, format!("({n}, {s}, {s})")),
            ("mu", &self.mu, k * s, format!("({k}, {s})")),
            (
                "component_cov",
                &self.component_cov,
                k * s * s,
                format!("({k}, {s}, {s})"),
            ),
        ] {
            if v.len() != len {
                return Err(invalid(format!(
                    "basis table {name} must have shape {shape}, got {} values",
                    v.len()
                )));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(invalid(format!(
                    "basis table {name} has a non-finite value at flat index {i}"
                )));
            }
        }
        Ok(())
    }

    /// `m[n] = sum_k h[n,k] (theta_k + c[n,k])`, written into `out` (N x s).
    pub fn modulation_into(&self, theta: &[f64], out: &mut [f64]) {
        let (k, s) = (self.k, self.s);
        for n in 0..self.n {
            let row = &mut out[n * s..(n + 1) * s];
            row.iter_mut().for_each(|x| *x = 0.0);
            for j in 0..k {
                let hj = self.h[n * k + j];
                let c = &self.c[(n * k + j) * s..(n * k + j + 1) * s];
                for i in 0..s {
                    row[i] += hj * (theta[j * s + i] + c[i]);
                }
            }
        }
    }
}

/// One learning problem: the arm and its world, the GMR tables, the start and
/// goal, the dynamical system and the reward.
#[derive(Clone)]
pub struct Task {
    pub ds: DynamicalSystem,
    pub arm: Option<Arc<Arm>>,
    pub scene: Arc<Scene>,
    pub basis: Arc<ModulationBasis>,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub reward: Reward,
}

impl Task {
    pub fn validate(&self) -> Result<(), Error> {
        self.basis.validate()?;
        self.reward.validate()?;
        let s = self.ds.dof();
        if self.basis.s != s {
            return Err(invalid(format!(
                "basis has {} joints but the dynamical system {s}",
                self.basis.s
            )));
        }
        if self.basis.n != self.ds.n_samples() {
            return Err(invalid(format!(
                "basis has N = {} rows but the dynamical system rolls out N = {} samples (round(duration/dt) + 1)",
                self.basis.n,
                self.ds.n_samples()
            )));
        }
        if let Some(arm) = &self.arm {
            if arm.dof() != s {
                return Err(invalid(format!(
                    "robot has {} joints but the dynamical system {s}",
                    arm.dof()
                )));
            }
        } else if self.scene.n_obstacles() + self.scene.n_forbidden() > 0 {
            return Err(invalid(
                "a scene with obstacles or forbidden volumes needs a robot",
            ));
        }
        if self.reward.uses_forbidden() && self.arm.is_none() {
            return Err(invalid("the forbidden-volume reward needs a robot"));
        }
        check_vector("start", &self.start, s)?;
        check_vector("goal", &self.goal, s)?;
        self.ds
            .check_inputs(&self.start, &self.goal, &vec![0.0; self.ds.n_samples() * s])?;
        if let Some(arm) = &self.arm {
            if arm.in_collision(&self.start, &self.scene)? {
                return Err(invalid(
                    "the start configuration is in collision with the scene",
                ));
            }
        }
        Ok(())
    }
}

/// What a learner reports (SPEC 6).
#[derive(Debug, Clone)]
pub struct LearnerResult {
    pub success: bool,
    /// Rollouts evaluated: 1 if the demonstrated means succeed at once, else 1 + noisy trials.
    pub trials: usize,
    /// Trials after which at least one mean moved (each followed by a success test).
    pub updates: usize,
    /// Reward of every trial; `rewards[0]` is the noiseless demonstrated command's.
    pub rewards: Vec<f64>,
    /// (trial, noise-free reward of the means) at trial 1 and, with the
    /// convergence stop, after every update (also at a distance stop's success).
    pub evaluations: Vec<(usize, f64)>,
    /// Final means `theta` (K x s, row-major).
    pub means: Vec<f64>,
    /// Final rollouts of the current means: dynamical system and modulation only.
    pub ds_trajectory: Trajectory,
    pub modulation_trajectory: Trajectory,
    /// Hand points (N x 3) of both, empty without a robot.
    pub ds_hand: Vec<f64>,
    pub modulation_hand: Vec<f64>,
    /// Joint-space distance to the goal at the end of each final rollout.
    pub ds_distance: f64,
    pub modulation_distance: f64,
    pub wall_time: f64,
    /// Stopped early by a cancel request.
    pub cancelled: bool,
}

/// One probed trial: the noisy command (N x s), its reward, each critic's basis vector.
pub type Probe = (Vec<f64>, f64, Vec<Vec<f64>>);

/// The obstruction of a task: free space or the arm in its scene.
enum Blocker<'a> {
    Free(Unobstructed),
    Arm(ArmInScene<'a>),
}

impl Obstruction for Blocker<'_> {
    fn blocks(&mut self, q: &[f64], first_moved: usize) -> bool {
        match self {
            Blocker::Free(u) => u.blocks(q, first_moved),
            Blocker::Arm(a) => a.blocks(q, first_moved),
        }
    }
}

impl Blocker<'_> {
    /// Number of states whose hand point lies in a forbidden volume.
    fn forbidden_states(&mut self, traj: &Trajectory) -> usize {
        match self {
            Blocker::Free(_) => 0,
            Blocker::Arm(a) => (0..traj.len())
                .filter(|&n| {
                    let p = a.hand(traj.position(n));
                    a.scene().in_forbidden(&Point3::from(p))
                })
                .count(),
        }
    }
}

/// Seed of trial `trial` of learner `learner` under `seed`: a SplitMix64 mix,
/// so each trial has its own stream whatever the thread count or batching.
pub fn trial_seed(seed: u64, learner: u64, trial: u64) -> u64 {
    let mut x = seed;
    for v in [learner, trial] {
        x = splitmix64(x ^ splitmix64(v.wrapping_add(0x9E37_79B9_7F4A_7C15)));
    }
    x
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// In-place Cholesky solve of the small SPD system `a x = b` (p x p,
/// row-major); `l` is scratch of p*p. Returns false if `a` is not positive
/// definite. Hand-written because the per-trial critic solve must not allocate.
fn cholesky_solve(a: &[f64], b: &[f64], p: usize, l: &mut [f64], x: &mut [f64]) -> bool {
    for i in 0..p {
        for j in 0..=i {
            let mut sum = a[i * p + j];
            for k in 0..j {
                sum -= l[i * p + k] * l[j * p + k];
            }
            if i == j {
                if sum <= 0.0 || !sum.is_finite() {
                    return false;
                }
                l[i * p + i] = sum.sqrt();
            } else {
                l[i * p + j] = sum / l[j * p + j];
            }
        }
    }
    for i in 0..p {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i * p + k] * x[k];
        }
        x[i] = sum / l[i * p + i];
    }
    for i in (0..p).rev() {
        let mut sum = x[i];
        for k in i + 1..p {
            sum -= l[k * p + i] * x[k];
        }
        x[i] = sum / l[i * p + i];
    }
    true
}

fn angle(a: &[f64], b: &[f64]) -> f64 {
    let (mut dot, mut na, mut nb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        dot += x * y;
        na += x * x;
        nb += y * y;
    }
    if na == 0.0 || nb == 0.0 {
        return f64::INFINITY;
    }
    (dot / (na.sqrt() * nb.sqrt())).clamp(-1.0, 1.0).acos()
}

/// Lower Cholesky factor of a symmetric positive-definite `p x p` block.
fn cholesky_factor(block: &[f64], p: usize, what: &str) -> Result<DMatrix<f64>, Error> {
    let m = DMatrix::from_row_slice(p, p, block);
    let sym = (&m + m.transpose()) * 0.5;
    sym.cholesky()
        .map(|c| c.l())
        .ok_or_else(|| invalid(format!("{what} is not positive definite")))
}

/// One critic: LSTD-Q statistics and the window of recent gradients.
struct CriticState {
    /// Parameters it covers: component index range (all for the joint critic).
    first: usize,
    count: usize,
    p: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    phi: Vec<f64>,
    vw: Vec<f64>,
    /// Ring of the last `window` gradients w (each p - 1 long).
    history: Vec<f64>,
    filled: usize,
    head: usize,
    updates: usize,
    /// Fisher information of the covered means ((p-1) x (p-1), row-major).
    fisher: Vec<f64>,
}

impl CriticState {
    fn new(first: usize, count: usize, s: usize, window: usize, fisher: Vec<f64>) -> Self {
        let p = 1 + count * s;
        let mut a = vec![0.0; p * p];
        for i in 0..p {
            a[i * p + i] = 1.0; // A_1 = I (eq 27)
        }
        Self {
            first,
            count,
            p,
            a,
            b: vec![0.0; p],
            phi: vec![0.0; p],
            vw: vec![0.0; p],
            history: vec![0.0; window * (p - 1)],
            filled: 0,
            head: 0,
            updates: 0,
            fisher,
        }
    }

    /// Adds the trial with basis `self.phi` and reward `r` to the sufficient
    /// statistics (eq 27-28) and solves for `[v, w]` (eq 29) by Cholesky.
    fn observe(&mut self, r: f64, scratch: &mut [f64]) -> bool {
        let p = self.p;
        for i in 0..p {
            for j in 0..p {
                self.a[i * p + j] += self.phi[i] * self.phi[j];
            }
            self.b[i] += self.phi[i] * r;
        }
        cholesky_solve(&self.a, &self.b, p, &mut scratch[..p * p], &mut self.vw)
    }
}

/// A learner with all its buffers: create once per task, run with [`Learner::run`].
pub struct Learner<'a> {
    task: &'a Task,
    cfg: &'a NacConfig,
    blocker: Blocker<'a>,
    ws: Workspace,
    traj: Trajectory,
    test_traj: Trajectory,
    theta: Vec<f64>,
    m: Vec<f64>,
    m1: Vec<f64>,
    r_cmd: Vec<f64>,
    /// Episode: eps (K x s); step: eps (N x s).
    eps: Vec<f64>,
    /// Score pieces: episode S'^-1 eps_k (K x s); step Sigma'^-1 eps[n] (N x s).
    score: Vec<f64>,
    z: Vec<f64>,
    /// Lower Cholesky factors (scaled by sigma_scale) of the exploration covariances
    /// and the inverses of those covariances: K blocks (episode) or N blocks (step).
    chol: Vec<f64>,
    inv: Vec<f64>,
    critics: Vec<CriticState>,
    scratch_l: Vec<f64>,
}

impl<'a> Learner<'a> {
    pub fn new(task: &'a Task, cfg: &'a NacConfig) -> Result<Self, Error> {
        cfg.validate()?;
        task.validate()?;
        let b = &*task.basis;
        let (n, k, s) = (b.n, b.k, b.s);
        let blocks = match cfg.exploration {
            Exploration::Episode => k,
            Exploration::Step => n,
        };
        let (src, what) = match cfg.exploration {
            Exploration::Episode => (&b.component_cov, "component covariance S_k"),
            Exploration::Step => (&b.sigma, "regression covariance Sigma[n]"),
        };
        let mut chol = vec![0.0; blocks * s * s];
        let mut inv = vec![0.0; blocks * s * s];
        for blk in 0..blocks {
            let block = &src[blk * s * s..(blk + 1) * s * s];
            let l = cholesky_factor(block, s, &format!("{what} {blk}"))? * cfg.sigma_scale;
            let cov = &l * l.transpose();
            let covinv = cov
                .clone()
                .cholesky()
                .map(|c| c.inverse())
                .ok_or_else(|| invalid(format!("{what} {blk} is not invertible")))?;
            for r in 0..s {
                for c in 0..s {
                    chol[blk * s * s + r * s + c] = l[(r, c)];
                    inv[blk * s * s + r * s + c] = covinv[(r, c)];
                }
            }
        }
        // Fisher information of theta_k (SPEC 4, step 6), then per critic.
        let fisher_k = |j: usize, l: usize| -> Vec<f64> {
            // block (j, l) of the joint Fisher matrix, s x s
            let mut f = vec![0.0; s * s];
            match cfg.exploration {
                Exploration::Episode => {
                    if j == l {
                        f.copy_from_slice(&inv[j * s * s..(j + 1) * s * s]);
                    }
                }
                Exploration::Step => {
                    let mut g = 1.0;
                    for t in 0..n - 1 {
                        let w = g * b.h[t * k + j] * b.h[t * k + l];
                        for e in 0..s * s {
                            f[e] += w * inv[t * s * s + e];
                        }
                        g *= cfg.gamma_d;
                    }
                }
            }
            f
        };
        let groups: Vec<(usize, usize)> = match cfg.critic {
            Critic::PerComponent => (0..k).map(|j| (j, 1)).collect(),
            Critic::Joint => vec![(0, k)],
        };
        let critics = groups
            .into_iter()
            .map(|(first, count)| {
                let q = count * s;
                let mut fisher = vec![0.0; q * q];
                for a in 0..count {
                    for bb in 0..count {
                        let blk = fisher_k(first + a, first + bb);
                        for r in 0..s {
                            for c in 0..s {
                                fisher[(a * s + r) * q + bb * s + c] = blk[r * s + c];
                            }
                        }
                    }
                }
                CriticState::new(first, count, s, cfg.window, fisher)
            })
            .collect::<Vec<_>>();
        let pmax = critics.iter().map(|c| c.p).max().unwrap_or(1);
        let blocker = match &task.arm {
            Some(arm) => Blocker::Arm(arm.checker(&task.scene)),
            None => Blocker::Free(Unobstructed),
        };
        let eps_len = match cfg.exploration {
            Exploration::Episode => k * s,
            Exploration::Step => n * s,
        };
        let mut learner = Self {
            task,
            cfg,
            blocker,
            ws: Workspace::new(s),
            traj: Trajectory::new(n, s),
            test_traj: Trajectory::new(n, s),
            theta: b.mu.clone(),
            m: vec![0.0; n * s],
            m1: vec![0.0; n * s],
            r_cmd: vec![0.0; n * s],
            eps: vec![0.0; eps_len],
            score: vec![0.0; eps_len],
            z: vec![0.0; s],
            chol,
            inv,
            critics,
            scratch_l: vec![0.0; pmax * pmax],
        };
        b.modulation_into(&learner.theta, &mut learner.m1);
        learner.m.copy_from_slice(&learner.m1);
        Ok(learner)
    }

    fn rollout(&mut self, mode: Mode, command_is_noisy: bool, into_test: bool) {
        let t = self.task;
        let u = if command_is_noisy {
            &self.r_cmd
        } else {
            &self.m
        };
        let traj = if into_test {
            &mut self.test_traj
        } else {
            &mut self.traj
        };
        t.ds.rollout_into(
            &t.start,
            &t.goal,
            u,
            mode,
            &mut self.blocker,
            &mut self.ws,
            traj,
        );
    }

    /// Reward of the command (noisy or not) whose rollout is in `self.traj`
    /// (or `self.test_traj` when `on_test`).
    fn reward(&mut self, noisy: bool, on_test: bool) -> f64 {
        let s = self.task.basis.s;
        let n = self.task.basis.n;
        let u = if noisy { &self.r_cmd } else { &self.m };
        let traj = if on_test { &self.test_traj } else { &self.traj };
        let mut similarity = 0.0;
        for step in 0..n - 1 {
            let row = step * s..(step + 1) * s;
            similarity += euclidean(&u[row.clone()], &self.m1[row]);
        }
        let dist = traj.final_distance(&self.task.goal);
        match self.task.reward {
            Reward::Reach { c1, c2 } => -c1 * similarity - c2 * dist,
            Reward::Forbidden { c1, c2, c3 } => {
                let inside = self.blocker.forbidden_states(traj) as f64;
                -c1 * similarity - c2 * inside - c3 * dist
            }
        }
    }

    /// The success test of SPEC 6 with the current means (into `test_traj`).
    fn success_test(&mut self) -> bool {
        let mode = match self.cfg.mode {
            LearnMode::DsRl => Mode::Ds,
            LearnMode::Rl => Mode::Modulation,
        };
        self.rollout(mode, false, true);
        let close = self.test_traj.final_distance(&self.task.goal) < self.cfg.d;
        close
            && (!self.task.reward.uses_forbidden()
                || self.blocker.forbidden_states(&self.test_traj) == 0)
    }

    /// The noise-free reward of the current means: the modulation-only
    /// rollout of `m` scored by eq 16/33 (the paper's r_q(xi^s) of its
    /// convergence criterion). Call right after [`Self::success_test`]: in
    /// `rl` mode that test already rolled this trajectory out.
    fn evaluate(&mut self) -> f64 {
        match self.cfg.mode {
            LearnMode::Rl => self.reward(false, true),
            LearnMode::DsRl => {
                self.rollout(Mode::Modulation, false, false);
                self.reward(false, false)
            }
        }
    }

    /// Draws this trial's noise and builds the noisy command and score pieces.
    fn explore(&mut self, rng: &mut ChaCha8Rng) {
        self.explore_with(|| rng.sample(StandardNormal));
    }

    /// As [`Self::explore`], with standard normals from `normal`.
    fn explore_with(&mut self, mut normal: impl FnMut() -> f64) {
        let b = &*self.task.basis;
        let (n, k, s) = (b.n, b.k, b.s);
        let blocks = self.eps.len() / s;
        for blk in 0..blocks {
            for zi in self.z.iter_mut() {
                *zi = normal();
            }
            let l = &self.chol[blk * s * s..(blk + 1) * s * s];
            let inv = &self.inv[blk * s * s..(blk + 1) * s * s];
            let e = &mut self.eps[blk * s..(blk + 1) * s];
            for r in 0..s {
                e[r] = (0..=r).map(|c| l[r * s + c] * self.z[c]).sum();
            }
            let sc = &mut self.score[blk * s..(blk + 1) * s];
            for r in 0..s {
                sc[r] = (0..s).map(|c| inv[r * s + c] * e[c]).sum();
            }
        }
        self.r_cmd.copy_from_slice(&self.m);
        match self.cfg.exploration {
            Exploration::Episode => {
                for t in 0..n {
                    for j in 0..k {
                        let hj = b.h[t * k + j];
                        for i in 0..s {
                            self.r_cmd[t * s + i] += hj * self.eps[j * s + i];
                        }
                    }
                }
            }
            Exploration::Step => {
                for (r, e) in self.r_cmd.iter_mut().zip(&self.eps) {
                    *r += e;
                }
            }
        }
    }

    /// Fills each critic's basis vector phi (eq 25).
    fn basis_vectors(&mut self) {
        let b = &*self.task.basis;
        let (n, k, s) = (b.n, b.k, b.s);
        for cr in &mut self.critics {
            cr.phi.iter_mut().for_each(|x| *x = 0.0);
            match self.cfg.exploration {
                Exploration::Episode => {
                    cr.phi[0] = 1.0;
                    for a in 0..cr.count {
                        let j = cr.first + a;
                        cr.phi[1 + a * s..1 + (a + 1) * s]
                            .copy_from_slice(&self.score[j * s..(j + 1) * s]);
                    }
                }
                Exploration::Step => {
                    let mut g = 1.0;
                    for t in 0..n - 1 {
                        cr.phi[0] += g;
                        for a in 0..cr.count {
                            let w = g * b.h[t * k + cr.first + a];
                            for i in 0..s {
                                cr.phi[1 + a * s + i] += w * self.score[t * s + i];
                            }
                        }
                        g *= self.cfg.gamma_d;
                    }
                }
            }
        }
    }

    /// Critic and actor for one trial of reward `r`; true if any mean moved.
    fn learn_from(&mut self, r: f64) -> bool {
        let s = self.task.basis.s;
        let cfg = self.cfg;
        let mut moved = false;
        for cr in &mut self.critics {
            if !cr.observe(r, &mut self.scratch_l) {
                continue; // eq 29 has no solution this trial; keep gathering
            }
            let q = cr.p - 1;
            let w = &cr.vw[1..];
            let settled = cr.filled == cfg.window
                && (0..cfg.window).all(|i| angle(w, &cr.history[i * q..(i + 1) * q]) < cfg.epsilon);
            if settled {
                let scale = match cfg.step {
                    StepRule::Plain => cfg.alpha_learn,
                    StepRule::Fisher => {
                        let mut wfw = 0.0;
                        for i in 0..q {
                            for j in 0..q {
                                wfw += w[i] * cr.fisher[i * q + j] * w[j];
                            }
                        }
                        if wfw > 0.0 && wfw.is_finite() {
                            cfg.alpha_learn
                                / (1.0 + cr.updates as f64 / cfg.step_decay)
                                / wfw.sqrt()
                        } else {
                            0.0
                        }
                    }
                };
                let first = cr.first * s;
                for (t, wi) in self.theta[first..first + q].iter_mut().zip(w) {
                    *t += scale * wi; // eq 30
                }
                cr.updates += 1;
                moved = true;
                for x in cr.a.iter_mut().chain(cr.b.iter_mut()) {
                    *x *= cfg.beta_f; // eq 31-32
                }
                cr.filled = 0;
                cr.head = 0;
            } else {
                let slot = cr.head;
                cr.history[slot * q..(slot + 1) * q].copy_from_slice(w);
                cr.head = (cr.head + 1) % cfg.window;
                cr.filled = (cr.filled + 1).min(cfg.window);
            }
        }
        moved
    }

    /// One noisy trial from given standard normals (K*s for episode, N*s for
    /// step exploration) with the demonstrated means: the noisy command, its
    /// reward and each critic's basis vector. For checking against a reference.
    pub fn probe_trial(&mut self, normals: &[f64]) -> Result<Probe, Error> {
        if normals.len() != self.eps.len() {
            return Err(invalid(format!(
                "normals must have {} values, got {}",
                self.eps.len(),
                normals.len()
            )));
        }
        let mut it = normals.iter();
        self.explore_with(|| *it.next().unwrap_or(&0.0));
        self.rollout(Mode::Modulation, true, false);
        let r = self.reward(true, false);
        self.basis_vectors();
        Ok((
            self.r_cmd.clone(),
            r,
            self.critics.iter().map(|c| c.phi.clone()).collect(),
        ))
    }

    /// Learn until success, `max_trials`, reward convergence (if chosen) or a cancel request.
    pub fn run(
        mut self,
        seed: u64,
        learner: u64,
        progress: &AtomicU64,
        cancel: &AtomicBool,
    ) -> LearnerResult {
        let clock = Instant::now();
        let cfg = self.cfg;
        let mut rewards = Vec::with_capacity(cfg.max_trials.min(100_000));
        // Trial 1: the demonstrated means, no noise.
        let mut success = self.success_test();
        rewards.push(self.evaluate());
        let mut evaluations = vec![(1, rewards[0])];
        progress.fetch_add(1, Ordering::Relaxed);
        let mut updates = 0;
        let mut cancelled = false;
        let mut trials = 1;
        let stop_on_success = cfg.stop == Stop::Distance;
        if !(success && stop_on_success) {
            for trial in 2..=cfg.max_trials {
                if cancel.load(Ordering::Relaxed) {
                    cancelled = true;
                    break;
                }
                trials = trial;
                let mut rng = ChaCha8Rng::seed_from_u64(trial_seed(seed, learner, trial as u64));
                self.explore(&mut rng);
                self.rollout(Mode::Modulation, true, false);
                let r = self.reward(true, false);
                rewards.push(r);
                self.basis_vectors();
                let moved = self.learn_from(r);
                progress.fetch_add(1, Ordering::Relaxed);
                if !moved {
                    continue;
                }
                updates += 1;
                self.task.basis.modulation_into(&self.theta, &mut self.m);
                success = self.success_test();
                if success && stop_on_success {
                    evaluations.push((trial, self.evaluate()));
                    break;
                }
                if cfg.stop == Stop::Convergence {
                    evaluations.push((trial, self.evaluate()));
                    if converged(&evaluations, cfg.conv_window, cfg.conv_epsilon) {
                        break;
                    }
                }
            }
        }
        self.finish(
            success,
            trials,
            updates,
            rewards,
            evaluations,
            clock,
            cancelled,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        mut self,
        success: bool,
        trials: usize,
        updates: usize,
        rewards: Vec<f64>,
        evaluations: Vec<(usize, f64)>,
        clock: Instant,
        cancelled: bool,
    ) -> LearnerResult {
        self.task.basis.modulation_into(&self.theta, &mut self.m);
        self.rollout(Mode::Ds, false, true);
        let ds_trajectory = self.test_traj.clone();
        self.rollout(Mode::Modulation, false, true);
        let modulation_trajectory = self.test_traj.clone();
        let hands = |blocker: &mut Blocker, traj: &Trajectory| -> Vec<f64> {
            match blocker {
                Blocker::Free(_) => Vec::new(),
                Blocker::Arm(a) => (0..traj.len())
                    .flat_map(|n| a.hand(traj.position(n)).as_slice().to_vec())
                    .collect(),
            }
        };
        let ds_hand = hands(&mut self.blocker, &ds_trajectory);
        let modulation_hand = hands(&mut self.blocker, &modulation_trajectory);
        let goal = &self.task.goal;
        LearnerResult {
            success,
            trials,
            updates,
            rewards,
            evaluations,
            means: self.theta.clone(),
            ds_distance: ds_trajectory.final_distance(goal),
            modulation_distance: modulation_trajectory.final_distance(goal),
            ds_trajectory,
            modulation_trajectory,
            ds_hand,
            modulation_hand,
            wall_time: clock.elapsed().as_secs_f64(),
            cancelled,
        }
    }
}

/// The reward-convergence criterion: the mean `|R_u - R_{u-tau}|` over
/// `tau = 1..window` of the latest evaluations is below `epsilon`.
fn converged(evaluations: &[(usize, f64)], window: usize, epsilon: f64) -> bool {
    let n = evaluations.len();
    if n <= window {
        return false;
    }
    let last = evaluations[n - 1].1;
    let mean: f64 = evaluations[n - 1 - window..n - 1]
        .iter()
        .map(|(_, r)| (last - r).abs())
        .sum::<f64>()
        / window as f64;
    mean < epsilon
}

/// Runs one learner (index `learner` of its batch) to the end.
pub fn learn(
    task: &Task,
    cfg: &NacConfig,
    seed: u64,
    learner: u64,
    progress: &AtomicU64,
    cancel: &AtomicBool,
) -> Result<LearnerResult, Error> {
    Ok(Learner::new(task, cfg)?.run(seed, learner, progress, cancel))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::ds::{Contact, DsParams, JointLimits};

    #[test]
    fn cholesky_solve_matches_known_solution() {
        let a = [4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let x_true = [1.0, -2.0, 0.5];
        let b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[i * 3 + j] * x_true[j]).sum())
            .collect();
        let (mut l, mut x) = ([0.0; 9], [0.0; 3]);
        assert!(cholesky_solve(&a, &b, 3, &mut l, &mut x));
        for i in 0..3 {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
        assert!(!cholesky_solve(
            &[1.0, 2.0, 2.0, 1.0],
            &[1.0, 1.0],
            2,
            &mut l[..4],
            &mut x[..2]
        ));
    }

    /// Linear-Gaussian episodic toy: action a = theta + eps, eps ~ N(0, S),
    /// reward R = -(a - a*)^T Q (a - a*). Its natural gradient is known:
    /// F^-1 grad J = S * (-2 Q (theta - a*)), and the critic's w must converge to it.
    #[test]
    fn critic_converges_to_the_closed_form_natural_gradient() {
        let s = 2;
        let sc = [[0.09, 0.02], [0.02, 0.04]];
        let l = cholesky_factor(&[sc[0][0], sc[0][1], sc[1][0], sc[1][1]], 2, "S").unwrap();
        let sinv = DMatrix::from_row_slice(2, 2, &[sc[0][0], sc[0][1], sc[1][0], sc[1][1]])
            .try_inverse()
            .unwrap();
        let q = [[2.0, 0.5], [0.5, 1.0]];
        let (theta, target) = ([0.4, -0.3], [0.0, 0.2]);
        let mut cr = CriticState::new(0, 1, s, 5, vec![0.0; 4]);
        let mut scratch = vec![0.0; 9];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200_000 {
            let z = [
                rng.sample::<f64, _>(StandardNormal),
                rng.sample::<f64, _>(StandardNormal),
            ];
            let eps = [l[(0, 0)] * z[0], l[(1, 0)] * z[0] + l[(1, 1)] * z[1]];
            let d = [theta[0] + eps[0] - target[0], theta[1] + eps[1] - target[1]];
            let r = -(d[0] * (q[0][0] * d[0] + q[0][1] * d[1])
                + d[1] * (q[1][0] * d[0] + q[1][1] * d[1]));
            let score = &sinv * nalgebra::Vector2::new(eps[0], eps[1]);
            cr.phi.copy_from_slice(&[1.0, score[0], score[1]]);
            assert!(cr.observe(r, &mut scratch));
        }
        let dtheta = [theta[0] - target[0], theta[1] - target[1]];
        let grad = [
            -2.0 * (q[0][0] * dtheta[0] + q[0][1] * dtheta[1]),
            -2.0 * (q[1][0] * dtheta[0] + q[1][1] * dtheta[1]),
        ];
        let natural = [
            sc[0][0] * grad[0] + sc[0][1] * grad[1],
            sc[1][0] * grad[0] + sc[1][1] * grad[1],
        ];
        for i in 0..2 {
            assert!(
                (cr.vw[1 + i] - natural[i]).abs() < 0.01,
                "w {:?} vs natural gradient {natural:?}",
                &cr.vw[1..]
            );
        }
    }

    #[test]
    fn trial_seeds_differ_and_repeat() {
        assert_eq!(trial_seed(1, 2, 3), trial_seed(1, 2, 3));
        assert_ne!(trial_seed(1, 2, 3), trial_seed(1, 3, 2));
        assert_ne!(trial_seed(1, 2, 3), trial_seed(2, 2, 3));
    }

    /// A 2-joint point "arm" in free space whose demonstrated modulation
    /// overshoots: RL alone must learn to land within d.
    pub(crate) fn toy_task() -> Task {
        let params = DsParams {
            duration: 1.0,
            ..DsParams::default()
        };
        let ds = DynamicalSystem::new(
            params,
            JointLimits::new(vec![-3.0; 2], vec![3.0; 2]).unwrap(),
            Contact::Slide,
        )
        .unwrap();
        let n = ds.n_samples();
        let k = 2;
        let mut h = vec![0.0; n * k];
        for t in 0..n {
            let a = t as f64 / (n - 1) as f64;
            h[t * k] = 1.0 - a;
            h[t * k + 1] = a;
        }
        let basis = ModulationBasis {
            n,
            k,
            s: 2,
            h,
            c: vec![0.0; n * k * 2],
            sigma: (0..n).flat_map(|_| [0.04, 0.0, 0.0, 0.04]).collect(),
            mu: vec![1.0, 0.5, 1.0, 0.5],
            component_cov: vec![0.04, 0.0, 0.0, 0.04, 0.04, 0.0, 0.0, 0.04],
        };
        Task {
            ds,
            arm: None,
            scene: Arc::new(Scene::empty()),
            basis: Arc::new(basis),
            start: vec![0.0, 0.0],
            goal: vec![0.3, 0.6],
            reward: Reward::Reach { c1: 1.0, c2: 100.0 },
        }
    }

    #[test]
    fn rl_alone_learns_to_land_on_the_goal() {
        let task = toy_task();
        let cfg = NacConfig {
            mode: LearnMode::Rl,
            ..NacConfig::default()
        };
        let (p, c) = (AtomicU64::new(0), AtomicBool::new(false));
        let res = learn(&task, &cfg, 7, 0, &p, &c).unwrap();
        assert!(
            res.success,
            "trials {} dist {}",
            res.trials, res.modulation_distance
        );
        assert!(res.modulation_distance < cfg.d);
        assert_eq!(res.rewards.len(), res.trials);
        assert_eq!(p.load(Ordering::Relaxed) as usize, res.trials);
        // The same seed repeats bit for bit.
        let again = learn(&task, &cfg, 7, 0, &AtomicU64::new(0), &c).unwrap();
        assert_eq!(res.rewards, again.rewards);
        assert_eq!(res.means, again.means);
    }

    #[test]
    fn success_at_once_means_one_trial_and_no_update() {
        let mut task = toy_task();
        task.goal = vec![1.0, 0.5]; // where the constant modulation (1, 0.5) rad/s ends after 1 s
        let cfg = NacConfig {
            mode: LearnMode::Rl,
            ..NacConfig::default()
        };
        let res = learn(
            &task,
            &cfg,
            1,
            0,
            &AtomicU64::new(0),
            &AtomicBool::new(false),
        )
        .unwrap();
        assert!(res.success && res.trials == 1 && res.updates == 0);
    }

    #[test]
    fn bad_configs_and_tasks_are_errors() {
        let task = toy_task();
        for cfg in [
            NacConfig {
                alpha_learn: -1.0,
                ..NacConfig::default()
            },
            NacConfig {
                window: 0,
                ..NacConfig::default()
            },
            NacConfig {
                sigma_scale: 0.0,
                ..NacConfig::default()
            },
            NacConfig {
                beta_f: 0.0,
                ..NacConfig::default()
            },
        ] {
            assert!(Learner::new(&task, &cfg).is_err());
        }
        let mut bad = toy_task();
        Arc::make_mut(&mut bad.basis).h.pop();
        assert!(Learner::new(&bad, &NacConfig::default()).is_err());
    }
}
