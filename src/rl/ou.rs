//! Ornstein–Uhlenbeck exploration noise, as rllab's `OUStrategy` computes it.
//!
//! One step of the discretised process, per action dimension:
//! `x ← x + θ·(μ − x)·dt + σ·√dt·N(0, 1)`. rllab's defaults are μ = 0, θ = 0.15, σ = 0.3,
//! dt = 1 (in units of environment steps); the state is reset to μ at every episode start.
//! The noise is added to the actor's action in its [−1, 1] range, then clipped to it.

use crate::error::{Error, Result};
use rand::RngExt;
use rand_distr::StandardNormal;

/// Parameters of the OU process (dimensionless: they act on actions in [−1, 1]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OuParams {
    /// Long-run mean μ. Default 0.
    pub mu: f64,
    /// Mean-reversion rate θ per unit time. Default 0.15.
    pub theta: f64,
    /// Diffusion σ. Default 0.3.
    pub sigma: f64,
    /// Time step of one environment step. Default 1.
    pub dt: f64,
}

impl Default for OuParams {
    fn default() -> Self {
        OuParams {
            mu: 0.0,
            theta: 0.15,
            sigma: 0.3,
            dt: 1.0,
        }
    }
}

impl OuParams {
    /// Check that every parameter is finite, θ, σ ≥ 0 and dt > 0; `path` prefixes field names.
    pub fn validate(&self, path: &str) -> Result<()> {
        for (f, v, ok) in [
            ("mu", self.mu, self.mu.is_finite()),
            ("theta", self.theta, self.theta.is_finite() && self.theta >= 0.0),
            ("sigma", self.sigma, self.sigma.is_finite() && self.sigma >= 0.0),
            ("dt", self.dt, self.dt.is_finite() && self.dt > 0.0),
        ] {
            if !ok {
                return Err(Error::out_of_range(
                    &format!("{path}.{f}"),
                    v,
                    "finite; theta, sigma >= 0; dt > 0",
                ));
            }
        }
        Ok(())
    }
}

/// The state of an OU process over `dim` action dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct OuNoise {
    params: OuParams,
    state: Vec<f64>,
}

impl OuNoise {
    /// A process at its mean.
    pub fn new(params: OuParams, dim: usize) -> OuNoise {
        OuNoise {
            params,
            state: vec![params.mu; dim],
        }
    }

    /// Back to the mean (episode start).
    pub fn reset(&mut self) {
        self.state.fill(self.params.mu);
    }

    /// Advance one step and return the new state.
    pub fn sample<R: rand::Rng + ?Sized>(&mut self, rng: &mut R) -> &[f64] {
        let p = self.params;
        let s = p.sigma * p.dt.sqrt();
        for x in &mut self.state {
            let n: f64 = rng.sample(StandardNormal);
            *x += p.theta * (p.mu - *x) * p.dt + s * n;
        }
        &self.state
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn stationary_variance_matches_theory_and_reset_returns_to_mean() {
        // Stationary variance of x_{t+1} = (1 − θ)x_t + σ·n is σ²/(1 − (1 − θ)²) = 0.09/0.2775.
        // Seed 3, 200,000 steps after a 1,000-step burn-in; the lag-1 autocorrelation 0.85 makes
        // the effective sample about 16,000, so the variance estimate has a relative sd of
        // about 1.1 %; we allow 5 % (over 4 sd: a false failure below 1e-4).
        let mut ou = OuNoise::new(OuParams::default(), 1);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for _ in 0..1000 {
            ou.sample(&mut rng);
        }
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = ou.sample(&mut rng)[0];
            s += x;
            s2 += x * x;
        }
        let var = s2 / n as f64 - (s / n as f64).powi(2);
        let want = 0.09 / (1.0 - 0.85f64 * 0.85);
        assert!((var / want - 1.0).abs() < 0.05, "variance {var}, theory {want}");
        ou.reset();
        assert_eq!(ou.state(), &[0.0]);
        assert!(
            OuParams {
                dt: 0.0,
                ..Default::default()
            }
            .validate("ou")
            .is_err()
        );
    }
}
