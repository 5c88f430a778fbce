//! Multi-lane tests: splitting a cycle-major stream into per-lane sequences, cross-lane
//! correlation (common-mode noise couples lanes) and per-lane bias (process variation gives
//! each lane its own p_i).

use super::verdict::TestResult;
use crate::stats::tails::chi2_sf;
use serde_json::json;

/// Above this many lanes the cross-lane test uses neighbouring pairs (i, i+1) only, to keep
/// the pair count (and cost) linear in L.
pub const ALL_PAIRS_MAX_LANES: usize = 128;

/// Split `n_bits` cycle-major bits (bit t·L + i = lane i at cycle t) into L sequences of
/// n_bits / L bits each, LSB-first words, zero-padded.
pub(crate) fn split_lanes(words: &[u64], n_bits: u64, lanes: usize) -> Vec<Vec<u64>> {
    let cycles = n_bits / lanes as u64;
    let lane_words = cycles.div_ceil(64) as usize;
    let mut out = vec![vec![0u64; lane_words]; lanes];
    if lanes <= 64 && 64 % lanes == 0 {
        split_aligned(words, cycles, lanes, &mut out);
    } else {
        // General L: bit by bit.
        for t in 0..cycles {
            for (i, lane) in out.iter_mut().enumerate() {
                let k = t * lanes as u64 + i as u64;
                let b = words[(k / 64) as usize] >> (k % 64) & 1;
                lane[(t / 64) as usize] |= b << (t % 64);
            }
        }
    }
    out
}

/// L divides 64: every word holds 64/L whole cycles; gather each lane's bits of a word
/// (a parallel bit extract) and append them.
fn split_aligned(words: &[u64], cycles: u64, lanes: usize, out: &mut [Vec<u64>]) {
    let per = 64 / lanes; // cycles per word
    let n_words = (cycles * lanes as u64).div_ceil(64) as usize;
    let masks: Vec<u64> = (0..lanes)
        .map(|i| (0..per).fold(0u64, |m, c| m | 1u64 << (i + lanes * c)))
        .collect();
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("bmi2") {
            // SAFETY: BMI2 support was just checked.
            unsafe { split_pext(words, n_words, per, &masks, out) };
            return;
        }
    }
    for (w, &word) in words[..n_words].iter().enumerate() {
        let at = w * per;
        for (i, lane) in out.iter_mut().enumerate() {
            let mut g = 0u64;
            for c in 0..per {
                g |= (word >> (i + lanes * c) & 1) << c;
            }
            lane[at / 64] |= g << (at % 64);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "bmi2")]
fn split_pext(words: &[u64], n_words: usize, per: usize, masks: &[u64], out: &mut [Vec<u64>]) {
    use std::arch::x86_64::_pext_u64;
    for (w, &word) in words[..n_words].iter().enumerate() {
        let at = w * per;
        for (lane, &m) in out.iter_mut().zip(masks) {
            lane[at / 64] |= _pext_u64(word, m) << (at % 64);
        }
    }
}

/// Ones per lane.
pub(crate) fn lane_ones(lanes: &[Vec<u64>]) -> Vec<u64> {
    lanes.iter().map(|l| super::bits::popcount(l)).collect()
}

/// Homogeneity of the lanes' keep rates: χ² = Σ_i (k_i − n·p̂)² / (n·p̂·(1−p̂)) with L − 1
/// degrees of freedom, p̂ the pooled rate. It asks whether lanes differ from each other,
/// not whether the pooled rate is right (that is the binomial test's job).
pub fn per_lane_bias(ones: &[u64], cycles: u64, alpha: f64) -> TestResult {
    let name = "per_lane_bias";
    let l = ones.len();
    if l < 2 {
        return TestResult::skipped(name, "single lane");
    }
    if cycles < 20 {
        return TestResult::skipped(name, "needs at least 20 cycles per lane");
    }
    let n = cycles as f64;
    let total: u64 = ones.iter().sum();
    let ph = total as f64 / (n * l as f64);
    let v = n * ph * (1.0 - ph);
    if v <= 0.0 {
        return TestResult::skipped(name, "constant lanes (no variance)");
    }
    let chi2: f64 = ones.iter().map(|&k| (k as f64 - n * ph).powi(2) / v).sum();
    let rates: Vec<f64> = ones.iter().map(|&k| k as f64 / n).collect();
    let (lo, hi) = rates
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| {
            (a.min(r), b.max(r))
        });
    let dof = (l - 1) as f64;
    TestResult::ran(
        name,
        "chi2",
        chi2,
        Some(dof),
        chi2_sf(chi2, dof),
        alpha,
        format!("{l} lanes × {cycles} cycles; lane keep rates in [{lo:.5}, {hi:.5}], pooled {ph:.5}"),
        json!({ "lane_keep_rate": rates, "pooled_keep_rate": ph }),
    )
}

/// Correlation between lanes at the same cycle: for each tested pair (i, j),
/// r_ij = (n₁₁/n − p̂_i·p̂_j) / √(p̂_i(1−p̂_i)·p̂_j(1−p̂_j)); T = Σ n·r_ij² is χ² with one
/// degree of freedom per pair for independent lanes. All pairs up to
/// [`ALL_PAIRS_MAX_LANES`] lanes, neighbouring pairs beyond.
pub(crate) fn cross_lane(lanes: &[Vec<u64>], cycles: u64, alpha: f64) -> TestResult {
    let name = "cross_lane_correlation";
    let l = lanes.len();
    if l < 2 {
        return TestResult::skipped(name, "single lane");
    }
    if cycles < 100 {
        return TestResult::skipped(name, "needs at least 100 cycles per lane");
    }
    let n = cycles as f64;
    let ones = lane_ones(lanes);
    let rate: Vec<f64> = ones.iter().map(|&k| k as f64 / n).collect();
    let pairs: Vec<(usize, usize)> = if l <= ALL_PAIRS_MAX_LANES {
        (0..l).flat_map(|i| (i + 1..l).map(move |j| (i, j))).collect()
    } else {
        (0..l - 1).map(|i| (i, i + 1)).collect()
    };
    let (mut t, mut used, mut sum_r) = (0.0, 0usize, 0.0);
    let mut max_r: f64 = 0.0;
    for &(i, j) in &pairs {
        let vi = rate[i] * (1.0 - rate[i]);
        let vj = rate[j] * (1.0 - rate[j]);
        if vi <= 0.0 || vj <= 0.0 {
            continue;
        }
        let n11 = super::bits::and_popcount(&lanes[i], &lanes[j]);
        let r = (n11 as f64 / n - rate[i] * rate[j]) / (vi * vj).sqrt();
        t += n * r * r;
        sum_r += r;
        if r.abs() > max_r.abs() {
            max_r = r;
        }
        used += 1;
    }
    if used == 0 {
        return TestResult::skipped(name, "every lane is constant");
    }
    let dof = used as f64;
    let mean_r = sum_r / dof;
    TestResult::ran(
        name,
        "chi2",
        t,
        Some(dof),
        chi2_sf(t, dof),
        alpha,
        format!(
            "{used} lane pairs; mean r = {mean_r:+.5}, largest |r| = {:.5}",
            max_r.abs()
        ),
        json!({ "pairs": used, "mean_r": mean_r, "max_abs_r": max_r.abs(), "all_pairs": l <= ALL_PAIRS_MAX_LANES }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle_major(lane_bits: &[Vec<bool>]) -> (Vec<u64>, u64) {
        let l = lane_bits.len();
        let t = lane_bits[0].len();
        let n = (l * t) as u64;
        let mut w = vec![0u64; (n as usize).div_ceil(64)];
        for c in 0..t {
            for (i, lane) in lane_bits.iter().enumerate() {
                if lane[c] {
                    let k = c * l + i;
                    w[k / 64] |= 1 << (k % 64);
                }
            }
        }
        (w, n)
    }

    #[test]
    fn split_recovers_each_lane() {
        for l in [1usize, 2, 3, 4, 5, 8, 32, 64, 96] {
            let t = 301;
            let lanes: Vec<Vec<bool>> = (0..l)
                .map(|i| (0..t).map(|c| (c * 7 + i * 13) % 5 < 2).collect())
                .collect();
            let (w, n) = cycle_major(&lanes);
            let got = split_lanes(&w, n, l);
            for (i, lane) in lanes.iter().enumerate() {
                for (c, &b) in lane.iter().enumerate() {
                    assert_eq!(got[i][c / 64] >> (c % 64) & 1 == 1, b, "L={l} lane {i} cycle {c}");
                }
                assert_eq!(got[i][t / 64] >> (t % 64), 0, "padding of lane {i}");
            }
        }
    }

    #[test]
    fn identical_lanes_fail_cross_lane() {
        let base: Vec<bool> = (0..2000).map(|c| (c * 2654435761u64 as usize) % 7 < 3).collect();
        let lanes = vec![base.clone(), base.clone(), base];
        let (w, n) = cycle_major(&lanes);
        let s = split_lanes(&w, n, 3);
        assert!(!cross_lane(&s, 2000, 0.01).passed());
        // Identical lanes have identical rates: no bias.
        assert!(per_lane_bias(&lane_ones(&s), 2000, 0.01).passed());
    }
}
