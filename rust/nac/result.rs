//! What a learner reports.

use crate::ds::Trajectory;

/// The outcome of one learner.
#[derive(Debug, Clone)]
pub struct LearningResult {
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
    /// The dynamical system's distance to the goal with the means at each
    /// evaluation (the DS test of the paper's whole system).
    pub evaluation_ds_distances: Vec<f64>,
    /// Final means `theta` (K x s, row-major).
    pub means: Vec<f64>,
    /// Final rollouts of the current means: dynamical system and modulation only.
    pub ds_trajectory: Trajectory,
    pub modulation_trajectory: Trajectory,
    /// Hand points (N x 3) of both, empty without a robot.
    pub ds_hand: Vec<f64>,
    pub modulation_hand: Vec<f64>,
    /// The smallest distance of the arm to an obstacle along each final
    /// rollout (0 in contact, infinity without a robot or obstacles).
    pub ds_clearance: f64,
    pub modulation_clearance: f64,
    /// Joint-space distance to the goal at the end of each final rollout.
    pub ds_distance: f64,
    pub modulation_distance: f64,
    pub wall_time: f64,
    /// Gamma's exponent the final rollouts used: learned with `learn_gamma`,
    /// else the system's.
    pub gamma_power: f64,
}
