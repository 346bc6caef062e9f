//! The GMR tables that link the regression to the learner.
//!
//! The modulation of eq 5 is linear in the GMM means the learner adapts:
//!
//! ```text
//! xi_dot_m(t_n) = sum_k h[n,k] (mu_k + c[n,k]),   c[n,k] = S_k,xdt S_kt^-1 (t_n - mu_kt)
//! ```
//!
//! with `h[n,k]` the responsibilities of eq 6. The Python side fits the
//! model and hands over these tables once; the core never sees the GMM.

use crate::error::{invalid, Error};

/// The GMR tables (row-major): responsibilities `h (N,K)`, offsets
/// `c (N,K,s)`, the regression covariance `sigma (N,s,s)` of eq 7, the
/// demonstrated means `mu (K,s)` and the components' conditional velocity
/// covariances `component_cov (K,s,s)`, `S_k = S_k,xd - S_k,xdt S_kt^-1 S_k,txd`.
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

    /// The modulation of means `theta` (eq 5), `m[n] = sum_k h[n,k] (theta_k + c[n,k])`,
    /// written into `out` (N x s).
    pub fn modulation_into(&self, theta: &[f64], out: &mut [f64]) {
        let (k, s) = (self.k, self.s);
        // a short table would only shorten the zip below: refuse it as indexing did
        assert!(
            theta.len() == k * s && out.len() == self.n * s,
            "theta is K x s and out N x s"
        );
        // row by row, component by component, in chunks (no index checked in the loop)
        let rows = out.chunks_exact_mut(s).zip(self.h.chunks_exact(k));
        for ((row, h), c) in rows.zip(self.c.chunks_exact(k * s)).take(self.n) {
            row.iter_mut().for_each(|x| *x = 0.0);
            let parts = h.iter().zip(theta.chunks_exact(s)).zip(c.chunks_exact(s));
            for ((&hj, theta_j), c_j) in parts {
                for ((r, &t), &cj) in row.iter_mut().zip(theta_j).zip(c_j) {
                    *r += hj * (t + cj);
                }
            }
        }
    }
}
