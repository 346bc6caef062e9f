//! Every constant of the learner, with its default.
//!
//! The defaults made both of the paper's tasks work in our trials; the
//! reasons for each are in `docs/design.md`.

use crate::error::{invalid, Error};

/// How exploration noise is drawn (eq 15).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exploration {
    /// One `eps_k ~ N(0, sigma_scale^2 S_k)` per component for the whole
    /// trial, `S_k` the component's conditional velocity covariance (default).
    Episode,
    /// eq 15 literally: white noise `eps[n] ~ N(0, sigma_scale^2 Sigma[n])` at every step.
    Step,
}

/// The actor's step rule (eq 30).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepRule {
    /// A step of length `alpha_j` in the Fisher metric,
    /// `alpha_j = alpha_learn / (1 + j / step_decay)` (default).
    Fisher,
    /// The paper's `theta_k += alpha_learn * w_k`.
    Plain,
}

/// What the success test rolls out.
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
    /// When the noise-free reward of the means has converged over the last
    /// `h_r` updates: mean `|R_u - R_{u-tau}|`, tau = 1..h_r, below `epsilon_r`.
    Convergence,
}

/// One critic per GMM component (the paper) or one over all K*s means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CriticKind {
    PerComponent,
    Joint,
}

/// Every constant of the episodic Natural Actor-Critic.
#[derive(Debug, Clone, PartialEq)]
pub struct NacConfig {
    pub exploration: Exploration,
    pub step: StepRule,
    pub critic: CriticKind,
    pub mode: LearnMode,
    pub stop: Stop,
    /// Scale of the exploration covariance.
    pub sigma_scale: f64,
    /// Floor of the exploration: every exploration covariance becomes
    /// `sigma_scale^2 S + sigma_min^2 I` (rad/s for revolute joints), so
    /// demonstrations that barely vary still explore. 0: the paper's
    /// exploration, the demonstrations' spread alone. None:
    /// [`DEFAULT_SIGMA_MIN`] in `ds+rl` mode, 0 in `rl` mode, where the
    /// modulation alone must land within `d` and a floor's noise on the
    /// last components keeps it from settling.
    pub sigma_min: Option<f64>,
    /// Actor step: exploration standard deviations (fisher) or a plain rate.
    pub alpha_learn: f64,
    /// Update count over which the fisher step halves; infinity for a constant step.
    pub step_decay: f64,
    /// Forgetting factor `beta` of eq 31-32.
    pub beta_f: f64,
    /// Window `h` of the gradient-angle test (eq 30's condition).
    pub h: usize,
    /// Angle threshold `epsilon` of that test, radians.
    pub epsilon: f64,
    /// Success distance in joint space, radians: the tested path must end this close to the goal.
    pub success_distance: f64,
    pub max_trials: usize,
    /// Discount `gamma` of the step-exploration basis (eq 25).
    pub gamma_d: f64,
    /// Window `h_r` (in updates) and threshold `epsilon_r` of the
    /// reward-convergence stop, applied to the noise-free reward of the means
    /// after every update.
    pub h_r: usize,
    pub epsilon_r: f64,
    /// With a robot: success also needs the hand within this many metres
    /// of the goal configuration's hand (off: None).
    pub hand_tolerance: Option<f64>,
    /// With a robot: success also needs the tested path to have no blocked
    /// step and to keep at least this many metres from every obstacle
    /// (default 0: a path that never touches; off: None, the paper's rule).
    pub clearance: Option<f64>,
    /// Judge success on the tested path brought to rest, as it is exported
    /// (`DynamicalSystem::settle` with [`crate::ds::REST_SPEED`] and
    /// [`crate::ds::MAX_SETTLE_TIME`]): the end tests (joint distance, hand)
    /// at the settled end, the path tests (forbidden states, clearance)
    /// over the tail too. Off (the paper's rule): at `T`.
    pub settle: bool,
    /// Weight `w` of a reward term `-w * c ||xs_T - xg||` (c the task's
    /// distance weight) for the dynamical-system rollout of each trial's
    /// command, and of the means' noise-free evaluation. None: 0 with the
    /// distance stop (the paper's reward), [`CONVERGENCE_DS_WEIGHT`] with the
    /// convergence stop, which otherwise optimises the modulation alone and
    /// loses the reproduction.
    pub ds_weight: Option<f64>,
    /// Learn gamma's exponent `p` (`gamma(t) = ((T - t)/T)^p`, eq 11: 2)
    /// with the means: each trial explores `ln p' = ln p + gamma_sigma z`,
    /// `z ~ N(0, 1)`, and a critic of its own steps `ln p` as the means'
    /// critics step theirs, within [0.25, 16]. Gamma only shapes the
    /// dynamical-system path, so this needs `ds+rl` mode and the reward's
    /// dynamical-system term (`ds_weight > 0`).
    pub learn_gamma: bool,
    /// The exploration's standard deviation on `ln p`.
    pub gamma_sigma: f64,
}

/// The exploration floor (rad/s) in `ds+rl` mode. The paper's experiments
/// set 0: their demonstrations vary enough (0.06-0.12 rad/s) to explore alone.
pub const DEFAULT_SIGMA_MIN: f64 = 0.1;

/// The largest floor: beyond 100 rad/s exploration is no longer a
/// perturbation of a reaching movement.
pub const MAX_SIGMA_MIN: f64 = 100.0;

/// The dynamical-system term's weight with the convergence stop.
pub const CONVERGENCE_DS_WEIGHT: f64 = 1.0;

impl NacConfig {
    /// The exploration floor this configuration uses.
    pub fn sigma_min(&self) -> f64 {
        self.sigma_min.unwrap_or(match self.mode {
            LearnMode::DsRl => DEFAULT_SIGMA_MIN,
            LearnMode::Rl => 0.0,
        })
    }

    /// The weight of the dynamical-system term this configuration uses.
    pub fn ds_weight(&self) -> f64 {
        self.ds_weight.unwrap_or(match self.stop {
            Stop::Distance => 0.0,
            Stop::Convergence => CONVERGENCE_DS_WEIGHT,
        })
    }
}

impl Default for NacConfig {
    fn default() -> Self {
        Self {
            exploration: Exploration::Episode,
            step: StepRule::Fisher,
            critic: CriticKind::PerComponent,
            mode: LearnMode::DsRl,
            stop: Stop::Distance,
            sigma_scale: 1.0,
            sigma_min: None,
            alpha_learn: 8.0,
            step_decay: 100.0,
            beta_f: 0.01,
            h: 5,
            epsilon: 0.1,
            success_distance: 0.05,
            max_trials: 10_000,
            gamma_d: 1.0,
            h_r: 20,
            epsilon_r: 5.0,
            hand_tolerance: None,
            clearance: Some(0.0),
            settle: false,
            ds_weight: None,
            learn_gamma: false,
            gamma_sigma: 0.3,
        }
    }
}

impl NacConfig {
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [
            ("sigma_scale", self.sigma_scale),
            ("alpha_learn", self.alpha_learn),
            ("epsilon", self.epsilon),
            ("success_distance", self.success_distance),
            ("epsilon_r", self.epsilon_r),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!(
                    "{name} must be positive and finite, got {v}"
                )));
            }
        }
        if self.step_decay.is_nan() || self.step_decay <= 0.0 {
            return Err(invalid(format!(
                "step_decay must be positive (inf: a constant step), got {}",
                self.step_decay
            )));
        }
        for (name, v) in [("beta_f", self.beta_f), ("gamma_d", self.gamma_d)] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(invalid(format!("{name} must lie in (0, 1], got {v}")));
            }
        }
        let floor = self.sigma_min();
        if !(floor.is_finite() && (0.0..=MAX_SIGMA_MIN).contains(&floor)) {
            return Err(invalid(format!(
                "sigma_min must lie in [0, {MAX_SIGMA_MIN}] (rad/s), got {floor}"
            )));
        }
        if let Some(t) = self.hand_tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(invalid(format!(
                    "hand_tolerance must be positive and finite (metres), got {t}"
                )));
            }
        }
        if let Some(w) = self.ds_weight {
            if !(w.is_finite() && (0.0..=1e3).contains(&w)) {
                return Err(invalid(format!("ds_weight must lie in [0, 1000], got {w}")));
            }
        }
        if !(self.gamma_sigma.is_finite() && self.gamma_sigma > 0.0 && self.gamma_sigma <= 2.0) {
            return Err(invalid(format!(
                "gamma_sigma must lie in (0, 2] (the deviation of ln p), got {}",
                self.gamma_sigma
            )));
        }
        if self.learn_gamma && (self.mode != LearnMode::DsRl || self.ds_weight() <= 0.0) {
            return Err(invalid(
                "learn_gamma needs ds+rl mode and ds_weight > 0: gamma shapes only the dynamical-system path, \
                 which only the reward's DS term scores",
            ));
        }
        if let Some(c) = self.clearance {
            if !(c.is_finite() && c >= 0.0) {
                return Err(invalid(format!(
                    "clearance must be non-negative and finite (metres), got {c}"
                )));
            }
        }
        for (name, v) in [
            ("h", self.h),
            ("h_r", self.h_r),
            ("max_trials", self.max_trials),
        ] {
            if v == 0 {
                return Err(invalid(format!("{name} must be at least 1, got 0")));
            }
        }
        // A race's key and the lanes' pieces number trials in 32 bits.
        if self.max_trials > MAX_TRIALS {
            return Err(invalid(format!(
                "max_trials must be at most {MAX_TRIALS}, got {}",
                self.max_trials
            )));
        }
        Ok(())
    }
}

/// The most trials a learner may run (2^31 - 1, as Python's `NACConfig` bounds it).
pub const MAX_TRIALS: usize = i32::MAX as usize;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_configs_are_errors() {
        let ok = NacConfig::default();
        assert!(ok.validate().is_ok());
        for bad in [
            NacConfig {
                sigma_scale: -1.0,
                ..ok.clone()
            },
            NacConfig {
                alpha_learn: f64::INFINITY,
                ..ok.clone()
            },
            NacConfig {
                step_decay: f64::NAN,
                ..ok.clone()
            },
            NacConfig {
                beta_f: 0.0,
                ..ok.clone()
            },
            NacConfig { h: 0, ..ok.clone() },
            NacConfig {
                sigma_min: Some(-0.1),
                ..ok.clone()
            },
            // gamma shapes only the DS path: learning it needs the DS term
            NacConfig {
                learn_gamma: true,
                ..ok.clone()
            },
            NacConfig {
                learn_gamma: true,
                ds_weight: Some(1.0),
                mode: LearnMode::Rl,
                ..ok.clone()
            },
            NacConfig {
                gamma_sigma: 0.0,
                ..ok.clone()
            },
            NacConfig {
                sigma_min: Some(f64::NAN),
                ..ok.clone()
            },
            NacConfig {
                max_trials: 0,
                ..ok.clone()
            },
            NacConfig {
                max_trials: MAX_TRIALS + 1,
                ..ok.clone()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        let constant = NacConfig {
            step_decay: f64::INFINITY,
            ..ok.clone()
        };
        assert!(constant.validate().is_ok());
        let learned_gamma = NacConfig {
            learn_gamma: true,
            ds_weight: Some(1.0),
            ..ok
        };
        assert!(learned_gamma.validate().is_ok());
    }
}
