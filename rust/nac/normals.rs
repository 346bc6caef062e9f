//! Standard normal draws for a trial's exploration noise (eq 15).
//!
//! Marsaglia's polar method: a point `(u, v)` uniform in the unit disc
//! (drawn in the square, kept when `0 < s = u^2 + v^2 < 1`) gives the two
//! independent normals `u f` and `v f`, `f = sqrt(-2 ln(s) / s)`.
//!
//! rand_distr's ziggurat would be faster, but it takes `exp` and `ln` from
//! the platform's libm (num-traits' `std`, which nalgebra turns on), and
//! glibc chooses those by CPU features at run time; with the `libm` crate's
//! logarithm a trial's noise has the same bits on any machine
//! (docs/design.md, "The same bits on any machine").

use rand::{Rng, RngExt};

/// Standard normals from a generator, the second of each pair kept for the
/// next call.
#[derive(Debug)]
pub struct Normals<R> {
    rng: R,
    spare: Option<f64>,
}

impl<R: Rng> Normals<R> {
    pub fn new(rng: R) -> Self {
        Self { rng, spare: None }
    }

    /// The next draw from N(0, 1).
    pub fn sample(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.rng.random::<f64>() - 1.0;
            let v = 2.0 * self.rng.random::<f64>() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * libm::log(s) / s).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The standard normal CDF.
    fn phi(x: f64) -> f64 {
        0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2))
    }

    /// 200 000 draws: the moments of N(0, 1) within their sampling error, a
    /// Kolmogorov-Smirnov distance below its 1 % critical value, and
    /// neighbouring draws uncorrelated.
    #[test]
    fn draws_are_standard_normal() {
        let n = 200_000;
        let mut normals = Normals::new(ChaCha8Rng::seed_from_u64(11));
        let mut z: Vec<f64> = (0..n).map(|_| normals.sample()).collect();
        let nf = n as f64;
        let mean = z.iter().sum::<f64>() / nf;
        let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / nf;
        let kurt = z.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / nf / (var * var);
        let lag = z.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / nf;
        // standard errors: 1/sqrt(n), sqrt(2/n), sqrt(24/n), 1/sqrt(n); 5 of them
        let se = 1.0 / nf.sqrt();
        assert!(mean.abs() < 5.0 * se, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 2f64.sqrt() * se, "variance {var}");
        assert!(
            (kurt - 3.0).abs() < 5.0 * 24f64.sqrt() * se,
            "kurtosis {kurt}"
        );
        assert!(lag.abs() < 5.0 * se, "lag-1 correlation {lag}");
        z.sort_by(f64::total_cmp);
        let ks = z
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let f = phi(*x);
                (f - i as f64 / nf)
                    .abs()
                    .max(((i + 1) as f64 / nf - f).abs())
            })
            .fold(0.0, f64::max);
        assert!(ks < 1.63 / nf.sqrt(), "Kolmogorov-Smirnov distance {ks}");
    }

    /// The same seed, the same draws.
    #[test]
    fn a_seed_gives_its_draws() {
        let draws = |seed| {
            let mut normals = Normals::new(ChaCha8Rng::seed_from_u64(seed));
            (0..9)
                .map(|_| normals.sample().to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(draws(3), draws(3));
        assert_ne!(draws(3), draws(4));
    }
}
