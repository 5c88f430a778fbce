//! The pieces of exact permutation tests on a sequence of steps cut into episodes: one random
//! bit per step for each resample (a swap of a pair, or a sign flip), the within-episode lag
//! products of an autocorrelation, the loop over the resamples that tallies each statistic
//! ([`tally`]), and what is made of the tallies: the two-sided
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

/// What a resampling test counts over its resamples, per unit (an action dimension) and
/// statistic: the resamples whose |T*| matched or beat the observed |T|, and the sum and sum
/// of squares of T* (for its [`spread`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Tallies {
    pub exceed: Vec<Vec<usize>>,
    pub sum: Vec<Vec<f64>>,
    pub sum_sq: Vec<Vec<f64>>,
}

/// Draw `resamples` resamples of one bit per step over `steps` steps, seeded `seed`, and tally
/// each tested unit's statistics against `observed` (one row per unit, `tested[u]` false to
/// skip unit u): `stat(bits, u, out)` writes unit u's resampled statistics, as many as
/// `observed[u]`, into `out`. With `finite_sums_only`, a statistic that is not finite still
/// counts against T but is left out of the sums.
pub fn tally(
    steps: usize,
    seed: u64,
    resamples: usize,
    tested: &[bool],
    observed: &[Vec<f64>],
    finite_sums_only: bool,
    mut stat: impl FnMut(&Flips, usize, &mut [f64]),
) -> Tallies {
    let zeros = |v: f64| -> Vec<Vec<f64>> { observed.iter().map(|o| vec![v; o.len()]).collect() };
    let mut t = Tallies {
        exceed: observed.iter().map(|o| vec![0; o.len()]).collect(),
        sum: zeros(0.0),
        sum_sq: zeros(0.0),
    };
    let mut bits = Flips::new(steps, seed);
    let mut out = Vec::new();
    for _ in 0..resamples {
        bits.draw();
        for u in (0..observed.len()).filter(|&u| tested[u]) {
            out.clear();
            out.resize(observed[u].len(), 0.0);
            stat(&bits, u, &mut out);
            for (i, &r) in out.iter().enumerate() {
                if r.abs() >= observed[u][i].abs() {
                    t.exceed[u][i] += 1;
                }
                if r.is_finite() || !finite_sums_only {
                    t.sum[u][i] += r;
                    t.sum_sq[u][i] += r * r;
                }
            }
        }
    }
    t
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

    #[test]
    fn tally_counts_what_reaches_the_observed_and_skips_untested_units() {
        // Statistic: the number of set bits among 4 steps, centred (T* in {-2, …, 2}).
        let centred = |b: &Flips| (0..4).filter(|&t| b.get(t)).count() as f64 - 2.0;
        let obs = vec![vec![2.0, f64::NAN], vec![0.0]];
        let t = tally(4, 3, 200, &[true, false], &obs, true, |b, _, out| {
            out[0] = centred(b);
            out[1] = f64::NAN;
        });
        let mut f = Flips::new(4, 3);
        let (mut extreme, mut s1) = (0, 0.0);
        for _ in 0..200 {
            f.draw();
            let c = centred(&f);
            extreme += usize::from(c.abs() >= 2.0);
            s1 += c;
        }
        assert_eq!(t.exceed, vec![vec![extreme, 0], vec![0]]);
        assert_eq!((t.sum[0][0], t.sum[0][1], t.sum[1][0]), (s1, 0.0, 0.0));
        let kept = tally(4, 3, 200, &[true, false], &obs, false, |_, _, out| {
            out.fill(f64::NAN)
        });
        assert!(kept.sum[0][0].is_nan() && kept.exceed[0] == [0, 0]);
    }
}
