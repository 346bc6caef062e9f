//! A rollout's record.

/// `N` states of `s` joints (row-major) with their velocities, and whether
/// each of the `N - 1` steps was blocked (fully or partly) by an obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub dof: usize,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub blocked: Vec<bool>,
}

impl Trajectory {
    /// A zeroed record of `n` states of `dof` joints.
    pub fn new(n: usize, dof: usize) -> Self {
        Self {
            dof,
            positions: vec![0.0; n * dof],
            velocities: vec![0.0; n * dof],
            blocked: vec![false; n.saturating_sub(1)],
        }
    }

    /// Makes this a copy of `other`, reusing the buffers.
    pub fn copy_from(&mut self, other: &Self) {
        self.dof = other.dof;
        self.positions.clone_from(&other.positions);
        self.velocities.clone_from(&other.velocities);
        self.blocked.clone_from(&other.blocked);
    }

    /// Number of states `N`.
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

    /// Joint-space distance `||xs_T - xg||` of the last state to `goal`.
    pub fn final_distance(&self, goal: &[f64]) -> f64 {
        euclidean(self.last(), goal)
    }

    /// Empties the record, keeping its buffers.
    pub(crate) fn clear(&mut self) {
        self.positions.clear();
        self.velocities.clear();
        self.blocked.clear();
    }

    /// How many steps were blocked.
    pub fn blocked_steps(&self) -> usize {
        self.blocked.iter().filter(|&&b| b).count()
    }
}

/// The Euclidean distance between two vectors of equal length.
pub(crate) fn euclidean(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
