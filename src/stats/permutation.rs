//! The pieces of exact permutation tests on a sequence of steps cut into episodes: one random
//! bit per step for each resample (a swap of a pair, or a sign flip), the within-episode lag
//! products of an autocorrelation, and what is tallied over the resamples: the two-sided
//! p-value (1 + #{|T*| ≥ |T|}) / (B + 1), the spread of T*, and the smallest effect a family of
//! such tests detects at its first Holm step (normal approximation).

use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use statrs::distribution::{ContinuousCDF, Normal};

/// One random bit per step for each resample, drawn 64 steps to a xoshiro256++ word.
pub struct Flips {
    rng: Xoshiro256PlusPlus,
    words: Vec<u64>,
}

impl Flips {
    /// Bits for `steps` steps from seed `seed`.
    pub fn new(steps: usize, seed: u64) -> Self {
        Flips {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            words: vec![0; steps.div_ceil(64)],
        }
    }

    /// Draw the next resample's bits.
    pub fn draw(&mut self) {
        for w in self.words.iter_mut() {
            *w = self.rng.next_u64();
        }
    }

    /// Whether step `t` is swapped (or flipped) in the current resample.
    pub fn get(&self, t: usize) -> bool {
        (self.words[t >> 6] >> (t & 63)) & 1 == 1
    }
}

/// Σ e_t·e_{t+k} over the pairs (t, t+k) inside one episode, for k = 1 ..= `out.len()`, into
/// `out`; `episodes` are step ranges [start, end).
pub fn lag_sums(e: &[f64], episodes: &[(usize, usize)], out: &mut [f64]) {
    out.fill(0.0);
    for &(s, end) in episodes {
        let ep = &e[s..end];
        for (k, o) in out.iter_mut().enumerate().take(ep.len().saturating_sub(1)) {
            let lag = k + 1;
            let mut acc = 0.0;
            for t in 0..ep.len() - lag {
                acc += ep[t] * ep[t + lag];
            }
            *o += acc;
        }
    }
}

/// The pairs (t, t+k) inside one episode, for k = 1 ..= `max_lag`.
pub fn pairs_per_lag(episodes: &[(usize, usize)], max_lag: usize) -> Vec<usize> {
    (1..=max_lag)
        .map(|k| episodes.iter().map(|&(s, e)| (e - s).saturating_sub(k)).sum())
        .collect()
}

/// The two-sided p-value of a statistic that `exceed` of `resamples` resamples matched or
/// beat in absolute value.
pub fn p_value(exceed: usize, resamples: usize) -> f64 {
    (1.0 + exceed as f64) / (resamples as f64 + 1.0)
}

/// The standard deviation over `resamples` resamples of a statistic whose sum is `s1` and
/// sum of squares `s2`.
pub fn spread(s1: f64, s2: f64, resamples: usize) -> f64 {
    let b = resamples as f64;
    let m = s1 / b;
    (s2 / b - m * m).max(0.0).sqrt()
}

/// The multiple of a test's null spread that a family of `family` two-sided tests at
/// family-wise level α detects with `power` at its first Holm step: z_{1−α/(2m)} + z_power.
pub fn detectable_z(alpha: f64, family: usize, power: f64) -> Result<f64> {
    let normal = Normal::new(0.0, 1.0).map_err(|e| Error::internal(e.to_string()))?;
    Ok(normal.inverse_cdf(1.0 - alpha / (2.0 * family.max(1) as f64)) + normal.inverse_cdf(power))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag_sums_stay_inside_episodes() {
        let e = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let mut out = [0.0; 4];
        lag_sums(&e, &[(0, 4), (4, 8)], &mut out);
        assert_eq!(out, [-6.0, 4.0, -2.0, 0.0]);
        assert_eq!(pairs_per_lag(&[(0, 4), (4, 8)], 4), [6, 4, 2, 0]);
    }

    #[test]
    fn tallies() {
        assert_eq!(p_value(0, 99), 0.01);
        assert_eq!(spread(0.0, 4.0, 4), 1.0);
        let mut f = Flips::new(100, 7);
        f.draw();
        let ones = (0..100).filter(|&t| f.get(t)).count();
        assert!(ones > 30 && ones < 70, "{ones}");
        assert!((detectable_z(0.05, 1, 0.5).unwrap() - 1.959963984540054).abs() < 1e-9);
    }
}
