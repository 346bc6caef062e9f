//! Batched evaluation for black-box policy search over the GMM means.
//!
//! A black-box optimiser (PI-BB, PoWER, CMA-ES) proposes `P` sets of means
//! a generation and needs their rewards: each is scored exactly as a NAC
//! trial scores its noisy command (the modulation of the means, rolled out
//! with the modulation alone, joint limits and contact, eq 16 or 33 with
//! the terms beyond the paper). The samples are independent, so they are
//! scored in parallel; each worker keeps one learner's buffers for all the
//! samples it takes, and the scores do not depend on the thread count.

use rayon::prelude::*;

use super::config::NacConfig;
use super::learner::Learner;
use super::task::Task;
use crate::error::{invalid, Error};

/// The rewards of `thetas` (`P` sets of K x s means, concatenated) on
/// `task`, in order.
pub fn score_many(task: &Task, cfg: &NacConfig, thetas: &[f64]) -> Result<Vec<f64>, Error> {
    let size = task.basis.k * task.basis.s;
    if thetas.is_empty() || thetas.len() % size != 0 {
        return Err(invalid(format!(
            "means must be whole sets of K x s = {size} values, got {}",
            thetas.len()
        )));
    }
    if let Some(i) = thetas.iter().position(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "means of sample {} are not finite",
            i / size
        )));
    }
    Learner::new(task, cfg)?; // every error before the workers start
    Ok(thetas
        .par_chunks(size)
        .map_init(
            || Learner::new(task, cfg).expect("validated above"),
            |learner, theta| learner.score(theta),
        )
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nac::config::LearnMode;

    #[test]
    fn a_sample_scores_as_the_nac_trial_of_its_exploration() {
        let task = crate::nac::tests::toy_task();
        let cfg = NacConfig {
            mode: LearnMode::Rl,
            ..NacConfig::default()
        };
        let mu = task.basis.mu.clone();
        let shifted: Vec<f64> = mu.iter().map(|v| v + 0.1).collect();
        let both: Vec<f64> = mu.iter().chain(&shifted).copied().collect();
        let scores = score_many(&task, &cfg, &both).unwrap();
        let mut one = Learner::new(&task, &cfg).unwrap();
        assert_eq!(scores, vec![one.score(&mu), one.score(&shifted)]);
        // the demonstrated means score as trial 1 (no exploration): the
        // similarity term is 0, so the reward is the distance term alone
        let (_, r1, _) = one.test(&mu);
        assert_eq!(scores[0], r1);
        assert!(score_many(&task, &cfg, &both[..3]).is_err());
        assert!(score_many(&task, &cfg, &[f64::NAN; 4]).is_err());
    }
}
