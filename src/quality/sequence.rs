//! Tests of one Bernoulli(p) sequence (any p): exact binomial count, blocked χ², pair
//! frequencies, run lengths against the geometric law, and autocorrelation at lags 1–16.
//!
//! A multi-lane source is tested lane by lane in time order (each lane's own sequence), and
//! the counts of all lanes are pooled before each test: under the null hypothesis every lane
//! is an i.i.d. Bernoulli(p) sequence, so pooled counts follow the same laws, and a lane's
//! temporal correlation shows at lag 1 of its own sequence rather than at lag L of the
//! interleaved stream. Every count is gathered word-parallel (popcounts and shifts).

use super::bits::Bits;
use super::verdict::TestResult;
use crate::stats::tails::{binom_two_sided, chi2_gof, chi2_gof_pooled, chi2_sf, clopper_pearson};
use serde_json::json;

/// Largest autocorrelation lag tested.
pub const MAX_LAG: usize = 16;
/// Run lengths are tallied individually up to `RUN_CAP − 1`; longer runs share the last cell.
pub const RUN_CAP: usize = 64;
/// Block length of the blocked χ², bits (one word).
pub const BLOCK_BITS: usize = 64;

/// Counts of a set of sequences, pooled (see the module docs).
#[derive(Debug, Clone)]
pub struct SeqCounts {
    /// Bits seen.
    pub bits: u64,
    /// Ones seen.
    pub ones: u64,
    /// Histogram of ones per complete 64-bit block.
    pub block_hist: [u64; BLOCK_BITS + 1],
    /// Non-overlapping pairs (b_{2i}, b_{2i+1}) by `first + 2·second`: 00, 10, 01, 11.
    pub pairs: [u64; 4],
    /// Complete runs of ones by length (index = length, last cell = length ≥ RUN_CAP). The
    /// first and last run of each sequence are censored and not counted.
    pub runs_ones: [u64; RUN_CAP + 1],
    /// Complete runs of zeros, as `runs_ones`.
    pub runs_zeros: [u64; RUN_CAP + 1],
    /// Σ_t b_t·b_{t+k} by lag k (index 0 unused).
    pub lag_prod: [u64; MAX_LAG + 1],
    /// Σ_{t < n−k} b_t by lag.
    pub lag_head: [u64; MAX_LAG + 1],
    /// Σ_{t < n−k} b_{t+k} by lag.
    pub lag_tail: [u64; MAX_LAG + 1],
    /// Number of products n − k by lag.
    pub lag_n: [u64; MAX_LAG + 1],
}

impl Default for SeqCounts {
    fn default() -> Self {
        SeqCounts {
            bits: 0,
            ones: 0,
            block_hist: [0; BLOCK_BITS + 1],
            pairs: [0; 4],
            runs_ones: [0; RUN_CAP + 1],
            runs_zeros: [0; RUN_CAP + 1],
            lag_prod: [0; MAX_LAG + 1],
            lag_head: [0; MAX_LAG + 1],
            lag_tail: [0; MAX_LAG + 1],
            lag_n: [0; MAX_LAG + 1],
        }
    }
}

const EVEN: u64 = 0x5555_5555_5555_5555;

impl SeqCounts {
    /// Add one sequence's counts (`s`'s bits past `s.len` must be zero).
    pub fn add(&mut self, s: Bits<'_>) {
        #[cfg(target_arch = "x86_64")]
        if super::bits::has_bit_instructions() {
            // SAFETY: the CPU has just been checked to support the enabled features.
            unsafe { self.add_bitops(s) };
            return;
        }
        self.add_body(s)
    }

    /// [`Self::add`] compiled with POPCNT / BMI / LZCNT (popcounts and bit scans are most of
    /// the battery's work; the portable build emulates them in ~12 instructions each).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "popcnt,bmi1,bmi2,lzcnt")]
    fn add_bitops(&mut self, s: Bits<'_>) {
        self.add_body(s)
    }

    #[inline(always)]
    fn add_body(&mut self, s: Bits<'_>) {
        let n = s.len;
        if n == 0 {
            return;
        }
        let words = &s.words[..n.div_ceil(64) as usize];
        let ones: u64 = words.iter().map(|w| u64::from(w.count_ones())).sum();
        self.bits += n;
        self.ones += ones;
        let full = (n / 64) as usize;
        for &w in &words[..full] {
            self.block_hist[w.count_ones() as usize] += 1;
        }
        // Pairs.
        for (i, &w) in words.iter().enumerate() {
            let valid = (n - 64 * i as u64).min(64) as u32;
            let npairs = valid / 2;
            if npairs == 0 {
                continue;
            }
            let m = if npairs == 32 {
                EVEN
            } else {
                EVEN & ((1u64 << (2 * npairs)) - 1)
            };
            let e = w & m;
            let o = (w >> 1) & m;
            let n11 = u64::from((e & o).count_ones());
            let n10 = u64::from((e & !o & m).count_ones());
            let n01 = u64::from((!e & o & m).count_ones());
            self.pairs[3] += n11;
            self.pairs[1] += n10;
            self.pairs[2] += n01;
            self.pairs[0] += u64::from(npairs) - n11 - n10 - n01;
        }
        // Lag products: b_t & b_{t+k} for all t at once, from the word and its successor.
        for (i, &w) in words.iter().enumerate() {
            let next = words.get(i + 1).copied().unwrap_or(0);
            for k in 1..=MAX_LAG {
                let sh = (w >> k) | (next << (64 - k));
                self.lag_prod[k] += u64::from((w & sh).count_ones());
            }
        }
        let (mut first, mut last) = (0u64, 0u64);
        for k in 1..=MAX_LAG as u64 {
            if n <= k {
                break;
            }
            first += u64::from(s.get(k - 1));
            last += u64::from(s.get(n - k));
            self.lag_head[k as usize] += ones - last;
            self.lag_tail[k as usize] += ones - first;
            self.lag_n[k as usize] += n - k;
        }
        self.add_runs(s, words);
    }

    #[inline(always)]
    fn add_runs(&mut self, s: Bits<'_>, words: &[u64]) {
        // Run boundaries are the positions j ≥ 1 with b_j ≠ b_{j−1}: bit j of
        // w ^ (w << 1 | carry). Walking the set bits of that word visits one boundary per
        // run; the run ending there has the value of the bit before it, and values alternate.
        let n = s.len;
        // hist[c][v][len]: v = value of the run; four copies c, used in turn, so consecutive
        // increments of the same cell (short runs are the common case) do not wait on each
        // other's stores.
        let mut hist = [[[0u64; RUN_CAP + 1]; 2]; 4];
        let mut k = 0usize;
        let mut val = s.get(0) as usize;
        let mut start = 0u64;
        let mut first_run = true;
        let mut carry = words[0] & 1; // b_{-1} := b_0, so position 0 is never a boundary
        for (i, &w) in words.iter().enumerate() {
            let base = 64 * i as u64;
            let valid = (n - base).min(64);
            let mut t = w ^ ((w << 1) | carry);
            if valid < 64 {
                t &= (1u64 << valid) - 1;
            }
            carry = w >> 63;
            while t != 0 {
                let pos = base + u64::from(t.trailing_zeros());
                if !first_run {
                    hist[k & 3][val][((pos - start) as usize).min(RUN_CAP)] += 1;
                    k += 1;
                }
                first_run = false;
                val ^= 1;
                start = pos;
                t &= t - 1;
            }
        }
        // The last run is censored by the end of the sequence: not counted.
        for h in &hist {
            for (acc, &c) in self.runs_zeros.iter_mut().zip(&h[0]) {
                *acc += c;
            }
            for (acc, &c) in self.runs_ones.iter_mut().zip(&h[1]) {
                *acc += c;
            }
        }
    }
}

/// Exact two-sided binomial test of the number of ones, with the Clopper–Pearson interval of
/// the keep rate at confidence 1 − α.
pub fn binomial(c: &SeqCounts, p: f64, alpha: f64) -> TestResult {
    let name = "binomial";
    if c.bits == 0 {
        return TestResult::skipped(name, "no bits");
    }
    let pv = binom_two_sided(c.bits, c.ones, p);
    let (lo, hi) = clopper_pearson(c.bits, c.ones, alpha);
    let rate = c.ones as f64 / c.bits as f64;
    TestResult::ran(
        name,
        "ones",
        c.ones as f64,
        None,
        pv,
        alpha,
        format!(
            "keep rate {rate:.6} in [{lo:.6}, {hi:.6}] ({:.0}% Clopper–Pearson), expected {p}",
            100.0 * (1.0 - alpha)
        ),
        json!({ "keep_rate": rate, "ci_low": lo, "ci_high": hi, "bits": c.bits, "expected_p": p }),
    )
}

fn binom_pmf_row(m: usize, p: f64) -> Vec<f64> {
    // Binomial(m, p) probabilities by the multiplicative recurrence from k = 0, in log space.
    let q = 1.0 - p;
    let mut ln = vec![0.0f64; m + 1];
    ln[0] = m as f64 * q.ln();
    for k in 1..=m {
        ln[k] = ln[k - 1] + ((m - k + 1) as f64 / k as f64).ln() + (p / q).ln();
    }
    ln.iter().map(|l| l.exp()).collect()
}

/// Least expected count of a pooled cell of the blocked χ². With the textbook 5, its ~23
/// cells at p = 0.8 put 1.6 % of perfect streams below α = 0.01 (1,000 seeds; the bound is
/// 1.94 %) and three times too many below α/10; pooling to 20 brings both back (the
/// calibration table in docs/quality.md).
pub const BLOCKED_MIN_EXPECTED: f64 = 20.0;

/// χ² of the ones per 64-bit block against Binomial(64, p).
pub(crate) fn blocked_chi2(c: &SeqCounts, p: f64, alpha: f64) -> TestResult {
    let name = "blocked_chi2";
    if p >= 1.0 {
        return TestResult::skipped(name, "p = 1: every block is all ones");
    }
    let probs = binom_pmf_row(BLOCK_BITS, p);
    match chi2_gof_pooled(&c.block_hist, &probs, BLOCKED_MIN_EXPECTED) {
        Some(g) => TestResult::of_gof(
            &g,
            name,
            alpha,
            format!(
                "{} blocks of {BLOCK_BITS} bits, {} pooled cells",
                c.block_hist.iter().sum::<u64>(),
                g.cells
            ),
            json!({ "blocks": c.block_hist.iter().sum::<u64>(), "block_bits": BLOCK_BITS, "cells": g.cells }),
        ),
        None => TestResult::skipped(
            name,
            "too few 64-bit blocks (each pooled cell needs ≥ 5 expected)",
        ),
    }
}

/// χ² of non-overlapping pairs against (1−p)², p(1−p), (1−p)p, p².
pub fn pairs(c: &SeqCounts, p: f64, alpha: f64) -> TestResult {
    let name = "pairs";
    if p >= 1.0 {
        return TestResult::skipped(name, "p = 1: every pair is 11");
    }
    let q = 1.0 - p;
    let probs = [q * q, p * q, q * p, p * p];
    match chi2_gof(&c.pairs, &probs) {
        Some(g) => TestResult::of_gof(
            &g,
            name,
            alpha,
            format!(
                "pairs 00/10/01/11 = {}/{}/{}/{}",
                c.pairs[0], c.pairs[1], c.pairs[2], c.pairs[3]
            ),
            json!({ "n00": c.pairs[0], "n10": c.pairs[1], "n01": c.pairs[2], "n11": c.pairs[3] }),
        ),
        None => TestResult::skipped(name, "too few pairs"),
    }
}

/// χ² of the lengths of complete runs of `value` against the geometric law:
/// P(length = ℓ) = r^{ℓ−1}(1 − r), r = P(bit = value).
pub(crate) fn run_lengths(c: &SeqCounts, p: f64, value: bool, alpha: f64) -> TestResult {
    let name = if value { "runs_ones" } else { "runs_zeros" };
    let r = if value { p } else { 1.0 - p };
    if p >= 1.0 {
        return TestResult::skipped(name, "p = 1: a single run");
    }
    let hist = if value { &c.runs_ones } else { &c.runs_zeros };
    let mut probs = vec![0.0; RUN_CAP];
    for l in 1..RUN_CAP {
        probs[l - 1] = r.powi(l as i32 - 1) * (1.0 - r);
    }
    probs[RUN_CAP - 1] = r.powi(RUN_CAP as i32 - 1);
    let runs: u64 = hist[1..].iter().sum();
    let mean_len = hist[1..]
        .iter()
        .enumerate()
        .map(|(i, &h)| (i + 1) as f64 * h as f64)
        .sum::<f64>()
        / runs.max(1) as f64;
    match chi2_gof(&hist[1..], &probs) {
        Some(g) => TestResult::of_gof(
            &g,
            name,
            alpha,
            format!(
                "{runs} runs, mean length {mean_len:.4} (geometric: {:.4}), {} pooled cells",
                1.0 / (1.0 - r),
                g.cells
            ),
            json!({ "runs": runs, "mean_length": mean_len, "expected_mean_length": 1.0 / (1.0 - r), "cells": g.cells }),
        ),
        None => TestResult::skipped(name, "too few complete runs"),
    }
}

/// Autocorrelation at lags 1–16 about the sample mean, combined into the Box–Pierce
/// statistic Q = Σ_k z_k², z_k = Σ_t (b_t − p̂)(b_{t+k} − p̂) / (√(n−k)·p̂(1−p̂)), which is
/// χ²(16) for an i.i.d. sequence. Using p̂ (not p) keeps this a test of dependence only.
pub fn autocorrelation(c: &SeqCounts, alpha: f64) -> TestResult {
    let name = "autocorrelation";
    if c.bits == 0 || c.lag_n[MAX_LAG] < 100 {
        return TestResult::skipped(name, "needs at least 100 products at lag 16");
    }
    let ph = c.ones as f64 / c.bits as f64;
    let v = ph * (1.0 - ph);
    if v <= 0.0 {
        return TestResult::skipped(name, "constant sequence (no variance)");
    }
    let mut q = 0.0;
    let mut rho = Vec::with_capacity(MAX_LAG);
    let mut zs = Vec::with_capacity(MAX_LAG);
    for k in 1..=MAX_LAG {
        let nk = c.lag_n[k] as f64;
        let cov = c.lag_prod[k] as f64 - ph * (c.lag_head[k] + c.lag_tail[k]) as f64 + nk * ph * ph;
        let z = cov / (nk.sqrt() * v);
        q += z * z;
        rho.push(cov / (nk * v));
        zs.push(z);
    }
    let (kmax, zmax) = zs
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(i, z)| (i + 1, *z))
        .unwrap_or((1, 0.0));
    TestResult::ran(
        name,
        "chi2",
        q,
        Some(MAX_LAG as f64),
        chi2_sf(q, MAX_LAG as f64),
        alpha,
        format!(
            "lag-1 ρ = {:+.5}; largest |z| = {:.3} at lag {kmax}",
            rho[0],
            zmax.abs()
        ),
        json!({ "rho_by_lag": rho, "z_by_lag": zs }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts_of(bits: &[bool]) -> SeqCounts {
        let mut w = vec![0u64; bits.len().div_ceil(64)];
        for (i, &b) in bits.iter().enumerate() {
            if b {
                w[i / 64] |= 1 << (i % 64);
            }
        }
        let mut c = SeqCounts::default();
        c.add(Bits {
            words: &w,
            len: bits.len() as u64,
        });
        c
    }

    #[test]
    fn word_parallel_counts_match_a_bit_by_bit_reference() {
        // A fixed pseudo-random sequence of awkward length (not a multiple of 64).
        let mut x = 0x1234_5678u64;
        let bits: Vec<bool> = (0..1000)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x % 10 < 7
            })
            .collect();
        let c = counts_of(&bits);
        let n = bits.len();
        assert_eq!(c.ones, bits.iter().filter(|&&b| b).count() as u64);
        let mut pairs = [0u64; 4];
        for i in 0..n / 2 {
            pairs[bits[2 * i] as usize + 2 * bits[2 * i + 1] as usize] += 1;
        }
        assert_eq!(c.pairs, pairs);
        for k in 1..=MAX_LAG {
            let prod = (0..n - k).filter(|&t| bits[t] && bits[t + k]).count() as u64;
            let head = (0..n - k).filter(|&t| bits[t]).count() as u64;
            let tail = (0..n - k).filter(|&t| bits[t + k]).count() as u64;
            assert_eq!(c.lag_prod[k], prod, "lag {k}");
            assert_eq!(c.lag_head[k], head, "lag {k}");
            assert_eq!(c.lag_tail[k], tail, "lag {k}");
        }
        // Runs: split into maximal runs, drop the first and last.
        let mut runs: Vec<(bool, usize)> = Vec::new();
        for &b in &bits {
            match runs.last_mut() {
                Some((v, l)) if *v == b => *l += 1,
                _ => runs.push((b, 1)),
            }
        }
        let mut ones = [0u64; RUN_CAP + 1];
        let mut zeros = [0u64; RUN_CAP + 1];
        for &(v, l) in &runs[1..runs.len() - 1] {
            if v {
                ones[l.min(RUN_CAP)] += 1
            } else {
                zeros[l.min(RUN_CAP)] += 1
            }
        }
        assert_eq!(c.runs_ones, ones);
        assert_eq!(c.runs_zeros, zeros);
        let mut blocks = [0u64; 65];
        for b in 0..n / 64 {
            blocks[bits[64 * b..64 * b + 64].iter().filter(|&&x| x).count()] += 1;
        }
        assert_eq!(c.block_hist, blocks);
    }

    #[test]
    fn runs_cross_word_boundaries() {
        // 0, then 100 ones, then 0, then 70 zeros, then 1: one complete run of each.
        let mut bits = vec![false];
        bits.extend(std::iter::repeat_n(true, 100));
        bits.extend(std::iter::repeat_n(false, 70));
        bits.push(true);
        let c = counts_of(&bits);
        assert_eq!(c.runs_ones[RUN_CAP], 1);
        assert_eq!(c.runs_zeros[RUN_CAP], 1);
        assert_eq!(c.runs_ones.iter().sum::<u64>(), 1);
    }

    #[test]
    fn alternating_sequence_fails_autocorrelation_and_runs() {
        let bits: Vec<bool> = (0..4096).map(|i| i % 2 == 0).collect();
        let c = counts_of(&bits);
        assert!(!autocorrelation(&c, 0.01).passed());
        assert!(!run_lengths(&c, 0.5, true, 0.01).passed());
        assert!(!pairs(&c, 0.5, 0.01).passed());
        assert!(binomial(&c, 0.5, 0.01).passed());
    }
}
