//! The learner: the critics and the actor's step (eq 30). Its run to a stop
//! is in `run`; a rollout engine with its trials and success test in
//! `lane`; trials run ahead on several lanes in `lanes`.
//!
//! Trial 1 is the success test of the demonstrated means. Every later trial
//! draws exploration noise (eq 15), rolls the noisy command out with the
//! modulation alone, asks the task for its reward (eq 16 or 33), and feeds
//! the critics (eq 25-29). When a critic's gradient has settled, its means
//! take the step
//!
//! ```text
//! theta_k = theta_k + alpha_j w_k / sqrt(w_k^T F_k w_k),  alpha_j = alpha_learn / (1 + j / step_decay)
//! ```
//!
//! (`fisher`, a step of fixed length in the Fisher metric) or eq 30's
//! `theta_k = theta_k + alpha_learn w_k` (`plain`), and the success test
//! runs again: the dynamical system modulated by the new means (`ds+rl`)
//! or the modulation alone (`rl`) must end within `d` of the goal, and, for
//! the forbidden-volume reward, keep the hand out of the volumes.
//!
//! All buffers live in a [`Learner`] and its lanes, sized once; a trial
//! allocates nothing.

mod lane;
mod lanes;
mod run;

pub use lanes::MAX_LANES;
pub use run::{learn, race_key, RunRecord};

use std::sync::Arc;

use rayon::ThreadPool;

use super::config::{CriticKind, NacConfig, StepRule};
use super::critic::Critic;
use super::exploration::ExplorationNoise;
use super::task::Task;
use crate::error::{invalid, Error};
use lane::Lane;

/// One probed trial: the noisy command (N x s), its reward, each critic's basis vector.
pub type Probe = (Vec<f64>, f64, Vec<Vec<f64>>);

/// A learner with all its buffers: create once per task, run with [`Learner::run`].
pub struct Learner<'a> {
    task: &'a Task,
    cfg: &'a NacConfig,
    /// Its rollout engines: one, or more to run trials ahead ([`Self::with_lanes`]).
    lanes: Vec<Lane<'a>>,
    /// The means being learned (K x s).
    theta: Vec<f64>,
    critics: Vec<Critic>,
    /// Scratch of the critics' Cholesky solve.
    scratch_l: Vec<f64>,
    /// With a learned gamma: `ln p` of the means and the exponent's critic.
    log_gamma: f64,
    gamma_critic: Option<Critic>,
    /// Where the lanes' helpers run (None: the pool the learner runs in).
    helpers: Option<Arc<ThreadPool>>,
}

impl<'a> Learner<'a> {
    pub fn new(task: &'a Task, cfg: &'a NacConfig) -> Result<Self, Error> {
        cfg.validate()?;
        task.validate()?;
        // Without a robot nothing blocks: the clearance test passes, but
        // there is no hand to measure.
        if task.arm.is_none() && cfg.hand_tolerance.is_some() {
            return Err(invalid(
                "hand_tolerance measures the hand, so the task needs a robot",
            ));
        }
        let b = &*task.basis;
        let (n, k, s) = (b.n, b.k, b.s);
        let noise = ExplorationNoise::new(b, cfg)?;
        let groups: Vec<(usize, usize)> = match cfg.critic {
            CriticKind::PerComponent => (0..k).map(|j| (j, 1)).collect(),
            CriticKind::Joint => vec![(0, k)],
        };
        check_memory(&groups, s, cfg.h)?;
        let critics = groups
            .into_iter()
            .map(|(first, count)| {
                // The covered means' Fisher information, assembled from blocks.
                let q = count * s;
                let mut fisher = vec![0.0; q * q];
                for a in 0..count {
                    for bb in 0..count {
                        let blk = noise.fisher_block(b, cfg.gamma_d, first + a, first + bb);
                        for r in 0..s {
                            for c in 0..s {
                                fisher[(a * s + r) * q + bb * s + c] = blk[r * s + c];
                            }
                        }
                    }
                }
                Critic::new(first, count, s, cfg.h, fisher)
            })
            .collect::<Vec<_>>();
        let pmax = critics.iter().map(|c| c.n_params()).max().unwrap_or(1);
        let mut m1 = vec![0.0; n * s];
        b.modulation_into(&b.mu, &mut m1);
        Ok(Self {
            task,
            cfg,
            lanes: vec![Lane::new(task, cfg, noise, &m1)?],
            theta: b.mu.clone(),
            critics,
            scratch_l: vec![0.0; pmax * pmax],
            log_gamma: libm::log(task.ds.params.gamma_power),
            gamma_critic: cfg.learn_gamma.then(|| {
                Critic::new(
                    0,
                    1,
                    1,
                    cfg.h,
                    vec![1.0 / (cfg.gamma_sigma * cfg.gamma_sigma)],
                )
            }),
            helpers: None,
        })
    }

    /// The same learner with `lanes` rollout engines (1 to [`MAX_LANES`]):
    /// [`Self::run`] then runs the next jobs of its loop side by side, its
    /// own lane on the calling thread and the others on helper threads of
    /// `pool` (None: the pool it runs in) where they are free. The result
    /// does not depend on the lanes: a trial run ahead of an update of the
    /// means is dropped and run again after it.
    pub fn with_lanes(
        mut self,
        lanes: usize,
        pool: Option<Arc<ThreadPool>>,
    ) -> Result<Self, Error> {
        if !(1..=MAX_LANES).contains(&lanes) {
            return Err(invalid(format!(
                "a learner takes 1 to {MAX_LANES} lanes, got {lanes}"
            )));
        }
        let first = &self.lanes[0];
        let (noise, m1) = (first.noise.clone(), first.m.clone());
        while self.lanes.len() < lanes {
            let lane = Lane::new(self.task, self.cfg, noise.clone(), &m1)?;
            self.lanes.push(lane);
        }
        self.lanes.truncate(lanes);
        self.helpers = pool;
        Ok(self)
    }

    /// Sets the means' modulation and `ln p` in `lane` from the learner's.
    fn set_means(&self, lane: &mut Lane) {
        self.task.basis.modulation_into(&self.theta, &mut lane.m);
        lane.log_gamma = self.log_gamma;
    }

    /// The critics' basis vectors from a trial's noise score and gamma normal.
    fn fill_bases(&mut self, score: &[f64], gamma_z: f64) {
        let b = &*self.task.basis;
        let kind = self.cfg.exploration;
        for cr in &mut self.critics {
            cr.fill_basis(kind, score, b, self.cfg.gamma_d);
        }
        if let Some(cr) = &mut self.gamma_critic {
            cr.set_basis(&[gamma_z / self.cfg.gamma_sigma]); // the score of N(ln p, sigma^2) in ln p
        }
    }

    /// The reward of a trial whose command is the modulation of the means
    /// `theta` (K x s, row-major): with episode exploration, the NAC trial
    /// of exploration `theta - means` scores exactly this. What a
    /// black-box optimiser's sample costs.
    pub fn score(&mut self, theta: &[f64]) -> f64 {
        let lane = &mut self.lanes[0];
        self.task.basis.modulation_into(theta, &mut lane.r_cmd);
        lane.score_command()
    }

    /// Takes `theta` as the means and runs the success test and the
    /// noise-free evaluation: (success, reward, DS test distance).
    pub fn test(&mut self, theta: &[f64]) -> (bool, f64, f64) {
        self.theta.copy_from_slice(theta);
        let mut lanes = std::mem::take(&mut self.lanes);
        self.set_means(&mut lanes[0]);
        let success = lanes[0].success_test(false); // the evaluation reads the tested path
        let (r, ds) = lanes[0].evaluate();
        self.lanes = lanes;
        (success, r, ds)
    }

    /// The actor's step length for a settled critic (eq 30).
    fn step_scale(&self, cr: &Critic) -> f64 {
        let cfg = self.cfg;
        match cfg.step {
            StepRule::Plain => cfg.alpha_learn,
            StepRule::Fisher => {
                let wfw = cr.fisher_norm_sq();
                if wfw > 0.0 && wfw.is_finite() {
                    cfg.alpha_learn / (1.0 + cr.updates as f64 / cfg.step_decay) / wfw.sqrt()
                } else {
                    0.0
                }
            }
        }
    }

    /// Critics and actor for one trial of reward `r`; true if any mean moved.
    fn learn_from(&mut self, r: f64) -> bool {
        let s = self.task.basis.s;
        let (h, epsilon) = (self.cfg.h, self.cfg.epsilon);
        let mut moved = false;
        for i in 0..self.critics.len() {
            if !self.critics[i].observe(r, &mut self.scratch_l) {
                continue; // eq 29 has no solution this trial; keep gathering
            }
            if !self.critics[i].settled(h, epsilon) {
                self.critics[i].remember(h);
                continue;
            }
            let scale = self.step_scale(&self.critics[i]);
            let cr = &mut self.critics[i];
            let first = cr.first_component * s;
            let w = cr.gradient();
            for (t, wi) in self.theta[first..first + w.len()].iter_mut().zip(w) {
                *t += scale * wi; // eq 30
            }
            cr.updates += 1;
            cr.forget(self.cfg.beta_f);
            moved = true;
        }
        if let Some(mut cr) = self.gamma_critic.take() {
            if cr.observe(r, &mut self.scratch_l) {
                if cr.settled(h, epsilon) {
                    let scale = self.step_scale(&cr);
                    let (lo, hi) = crate::ds::log_power_range();
                    self.log_gamma = (self.log_gamma + scale * cr.gradient()[0]).clamp(lo, hi);
                    cr.updates += 1;
                    cr.forget(self.cfg.beta_f);
                    moved = true;
                } else {
                    cr.remember(h);
                }
            }
            self.gamma_critic = Some(cr);
        }
        moved
    }

    /// One noisy trial from given standard normals (K*s for episode, N*s for
    /// step exploration) with the demonstrated means: the noisy command, its
    /// reward and each critic's basis vector. For checking against a reference.
    pub fn probe_trial(&mut self, normals: &[f64]) -> Result<Probe, Error> {
        if normals.len() != self.lanes[0].noise.n_normals() {
            return Err(invalid(format!(
                "normals must have {} values, got {}",
                self.lanes[0].noise.n_normals(),
                normals.len()
            )));
        }
        let mut it = normals.iter();
        let mut lanes = std::mem::take(&mut self.lanes);
        let r = lanes[0].noisy_trial(|| *it.next().unwrap_or(&0.0));
        self.fill_bases(&lanes[0].noise.score, lanes[0].gamma_z);
        let probe = (
            lanes[0].r_cmd.clone(),
            r,
            self.critics
                .iter()
                .map(|c| c.basis_vector().to_vec())
                .collect(),
        );
        self.lanes = lanes;
        Ok(probe)
    }
}

/// The most memory one learner's critics may take, bytes: their statistics
/// (`p^2` for `A`) and their window of `h` gradients (`h (p - 1)`) grow with
/// the settings, so a window or a component count far beyond any run is
/// refused here rather than aborting the process when it is allocated.
pub const MAX_LEARNER_BYTES: u128 = 1 << 30;

fn check_memory(groups: &[(usize, usize)], s: usize, h: usize) -> Result<(), Error> {
    let floats: u128 = groups
        .iter()
        .map(|&(_, count)| {
            let p = 1 + count as u128 * s as u128;
            p * p + h as u128 * (p - 1) + p * 4
        })
        .sum();
    let bytes = floats * 8;
    if bytes > MAX_LEARNER_BYTES {
        return Err(invalid(format!(
            "the critics of h = {h} over {} component group(s) of {s} joints would take {bytes} bytes; \
             at most {MAX_LEARNER_BYTES} (1 GiB) a learner",
            groups.len()
        )));
    }
    Ok(())
}
