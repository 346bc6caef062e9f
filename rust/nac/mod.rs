//! The episodic Natural Actor-Critic over the GMM means (paper section 2.3,
//! eq 15-32 and the appendix).
//!
//! The policy parameters are the velocity means `theta_k = mu[k]`. A trial
//! draws exploration noise around the modulation ([`exploration`], eq 15),
//! rolls the noisy command out (modulation only, with joint limits and
//! blocking), lets the [`Task`] score it (eq 16 or 33), and feeds the
//! per-component basis (eq 25) into the critics' LSTD-Q statistics
//! ([`critic`], eq 27-29). When a component's natural-gradient estimate has
//! settled, its mean moves (eq 30) and its statistics are partly forgotten
//! (eq 31-32); after every update the success test runs ([`learner`]).

mod basis;
mod config;
mod critic;
mod evaluation;
mod exploration;
mod learner;
mod normals;
mod result;
mod task;

pub use basis::ModulationBasis;
pub use config::{
    CriticKind, Exploration, LearnMode, NacConfig, StepRule, Stop, CONVERGENCE_DS_WEIGHT,
    DEFAULT_SIGMA_MIN, MAX_SIGMA_MIN,
};
pub use evaluation::score_many;
pub use exploration::trial_seed;
pub use learner::{learn, race_key, Learner, Probe, RunRecord, MAX_LANES};
pub use result::LearningResult;
pub use task::{Reward, Task, TaskScene, DEFAULT_CONTACT_WEIGHT, MAX_WEIGHT};

#[cfg(test)]
pub(crate) mod tests {
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    use std::sync::Arc;

    use super::*;
    use crate::collision::Scene;
    use crate::ds::{Contact, DsParams, DynamicalSystem, JointLimits};
    use crate::options::RewardKind;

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
            reward: Reward::default_for(RewardKind::Reach),
            contact_weight: 0.0,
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
        let res = learn(&task, &cfg, 7, 0, &p, &c).unwrap().unwrap();
        assert!(
            res.success,
            "trials {} dist {}",
            res.trials, res.modulation_distance
        );
        assert!(res.modulation_distance < cfg.success_distance);
        assert_eq!(res.rewards.len(), res.trials);
        assert_eq!(p.load(Ordering::Relaxed) as usize, res.trials);
        // The same seed repeats bit for bit.
        let again = learn(&task, &cfg, 7, 0, &AtomicU64::new(0), &c)
            .unwrap()
            .unwrap();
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
        .unwrap()
        .unwrap();
        assert!(res.success && res.trials == 1 && res.updates == 0);
    }

    #[test]
    fn bad_configs_and_tasks_are_errors() {
        let task = toy_task();
        let bad_cfg = NacConfig {
            alpha_learn: -1.0,
            ..NacConfig::default()
        };
        assert!(Learner::new(&task, &bad_cfg).is_err());
        let mut bad = toy_task();
        Arc::make_mut(&mut bad.basis).h.pop();
        assert!(Learner::new(&bad, &NacConfig::default()).is_err());
    }
}
