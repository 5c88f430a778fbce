//! The signature of a column of Δa, and rllab's OU noise measured the same way.
//!
//! # The signature
//!
//! Per action dimension: mean, variance (1/(N−1)) and mean |Δa|, and the autocorrelation at
//! lags 1 … [`MAX_LAG`] computed **within episodes and pooled**: r_k = γ_k / c_0 with
//! γ_k = Σ over pairs (t, t+k) inside one episode of (x_t − x̄)(x_{t+k} − x̄), divided by the
//! number of such pairs, c_0 = Σ (x_t − x̄)² / N and x̄ the mean over all N steps. Pairs across
//! a reset are left out: the state jumps there, and a run resets its OU noise there. The
//! reference is rllab's OU process (θ 0.15, σ 0.3, dt 1), analytically ρ_k = (1 − θ·dt)^k with
//! stationary variance σ²·dt / (1 − (1 − θ·dt)²), and sampled on the same episodes (reset to

use super::path::StatePath;
use crate::rl::ou::{OuNoise, OuParams};
use crate::stats::permutation::{lag_sums, pairs_per_lag};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

/// Largest lag of the autocorrelations (lags 1 ..= MAX_LAG).
pub const MAX_LAG: usize = 10;
/// A perturbation below this (action units, a millionth of the range) is rounding, not
/// exploration: a step *moved* the action when |Δa| exceeds it, and an action dimension whose
/// Δa has an rms below it under both sources compared is *frozen* (a saturated tanh output):
/// it is reported but left out of the tests and their families.
pub const MOVE_EPS: f64 = 1e-6;

/// Root mean square of `x` (0 for an empty column).
pub(super) fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// The signature of one action dimension of Δa (action units: the actor's output in [−1, 1]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimSignature {
    /// Mean of Δa.
    pub mean: f64,
    /// Variance of Δa (1/(N−1)).
    pub var: f64,
    /// Mean of |Δa|.
    pub mean_abs: f64,
    /// Fraction of steps at which the mask moved the action (|Δa| > [`MOVE_EPS`]); a saturated
    /// tanh output leaves it at 0.
    pub moved: f64,
    /// Autocorrelation at lags 1 ..= [`MAX_LAG`], within episodes, pooled (module docs).
    pub acf: Vec<f64>,
}

/// Mean, variance (1/(N−1)) and the pooled within-episode autocorrelation of `x` into `acf`;
/// `scratch` holds the centred values (same length as `x`).
pub(super) fn moments(
    x: &[f64],
    episodes: &[(usize, usize)],
    pairs: &[usize],
    scratch: &mut Vec<f64>,
    acf: &mut [f64],
) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    scratch.clear();
    scratch.extend(x.iter().map(|v| v - m));
    let c0: f64 = scratch.iter().map(|c| c * c).sum();
    let mut g = [0.0f64; MAX_LAG];
    lag_sums(scratch, episodes, &mut g);
    for (k, r) in acf.iter_mut().enumerate() {
        *r = if pairs[k] > 0 && c0 > 0.0 {
            (g[k] / pairs[k] as f64) / (c0 / n)
        } else {
            f64::NAN
        };
    }
    (m, c0 / (n - 1.0))
}

impl StatePath {
    /// Pairs (t, t+k) inside one episode, for k = 1 ..= [`MAX_LAG`].
    pub fn pairs_per_lag(&self) -> Vec<usize> {
        pairs_per_lag(&self.episodes, MAX_LAG)
    }
}

/// The signature of one column of Δa over `episodes`.
pub fn signature(x: &[f64], episodes: &[(usize, usize)]) -> DimSignature {
    let pairs = pairs_per_lag(episodes, MAX_LAG);
    let mut acf = vec![0.0; MAX_LAG];
    let (mean, var) = moments(x, episodes, &pairs, &mut Vec::new(), &mut acf);
    DimSignature {
        mean,
        var,
        mean_abs: x.iter().map(|v| v.abs()).sum::<f64>() / x.len() as f64,
        moved: x.iter().filter(|v| v.abs() > MOVE_EPS).count() as f64 / x.len() as f64,
        acf,
    }
}

/// rllab's OU exploration noise beside the masks: analytically, and sampled on the path's
/// episodes with the same estimator.
#[derive(Debug, Clone, Serialize)]
pub struct OuReference {
    pub theta: f64,
    pub sigma: f64,
    pub dt: f64,
    /// Stationary variance σ²·dt / (1 − (1 − θ·dt)²), action units².
    pub var_stationary: f64,
    /// ρ_k = (1 − θ·dt)^k, k = 1 ..= [`MAX_LAG`].
    pub acf_analytic: Vec<f64>,
    /// Seed of the sampled process.
    pub seed: u64,
    /// The sampled process per action dimension (reset to μ at every episode start).
    pub sampled: Vec<DimSignature>,
}

/// [`OuReference`] for `path` with rllab's parameters, sampled from `seed`.
pub fn ou_reference(path: &StatePath, seed: u64) -> OuReference {
    let p = OuParams::default();
    let a = 1.0 - p.theta * p.dt;
    let mut ou = OuNoise::new(p, path.action_dim);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut cols = vec![Vec::with_capacity(path.len()); path.action_dim];
    for &(s, e) in &path.episodes {
        ou.reset();
        for _ in s..e {
            for (c, &v) in cols.iter_mut().zip(ou.sample(&mut rng)) {
                c.push(v);
            }
        }
    }
    OuReference {
        theta: p.theta,
        sigma: p.sigma,
        dt: p.dt,
        var_stationary: p.sigma * p.sigma * p.dt / (1.0 - a * a),
        acf_analytic: (1..=MAX_LAG).map(|k| a.powi(k as i32)).collect(),
        seed,
        sampled: cols.iter().map(|c| signature(c, &path.episodes)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn pooled_autocorrelation_leaves_out_pairs_across_resets() {
        // Two episodes of an alternating sequence: within each, lag-1 products are all −1.
        let x = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let sig = signature(&x, &[(0, 4), (4, 8)]);
        assert_eq!(sig.moved, 1.0);
        assert!((sig.acf[0] + 1.0).abs() < 1e-12, "{:?}", sig.acf);
        assert!((sig.acf[1] - 1.0).abs() < 1e-12);
        assert_eq!(pairs_per_lag(&[(0, 4), (4, 8)], MAX_LAG)[..4], [6, 4, 2, 0]);
        assert!(sig.acf[3].is_nan(), "no pairs at lag 4 inside episodes of 4");
    }

    #[test]
    fn ar1_sequence_shows_its_coefficient_and_ou_matches_theory() {
        // AR(1) with ρ = 0.6, 200,000 steps in episodes of 1,000, seed 5: sd of r_1 ≈ 0.002.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let n = 200_000;
        let mut x = Vec::with_capacity(n);
        let mut a = 0.0;
        for _ in 0..n {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            a = 0.6 * a + 0.8 * z;
            x.push(a);
        }
        let eps: Vec<(usize, usize)> = (0..200).map(|i| (i * 1000, (i + 1) * 1000)).collect();
        let sig = signature(&x, &eps);
        assert!((sig.acf[0] - 0.6).abs() < 0.02, "{:?}", sig.acf);
        assert!((sig.acf[1] - 0.36).abs() < 0.02);
        let path = super::super::path::StatePath {
            obs: vec![0.0; n],
            clean: vec![0.0; n],
            episodes: eps,
            returns: vec![],
            obs_dim: 1,
            action_dim: 1,
        };
        let ou = ou_reference(&path, 3);
        assert!((ou.acf_analytic[0] - 0.85).abs() < 1e-15);
        // From a reset at μ the process is not yet stationary; over episodes of 1,000 steps the
        // pooled estimate sits within a few hundredths of theory.
        assert!(
            (ou.sampled[0].acf[0] - 0.85).abs() < 0.03,
            "{:?}",
            ou.sampled[0].acf
        );
        assert!((ou.sampled[0].var / ou.var_stationary - 1.0).abs() < 0.1);
    }
}
