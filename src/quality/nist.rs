//! NIST SP 800-22 rev. 1a tests for p = ½ sequences: frequency (monobit), frequency within a
//! block, runs, longest run of ones in a block, serial, approximate entropy and cumulative
//! sums. They assume an unbiased source, so the battery runs them only when p = ½.
//!
//! Parameters are chosen from n as SP 800-22 recommends: block frequency M is the smallest
//! multiple of 64 with N = ⌊n/M⌋ ≤ 99 blocks (at least 128); longest run uses M = 8, 128 or
//! 10⁴ by n; serial m = min(16, ⌊log₂ n⌋ − 4) (< ⌊log₂ n⌋ − 2) and approximate entropy
//! m − 2 (< ⌊log₂ n⌋ − 5). Departures from the reference code, for accuracy: the
//! longest-run category probabilities are computed exactly (by dynamic programming) instead
//! of the 4-decimal table, and ψ² is computed in exact integer arithmetic.

use super::bits::Bits;
use super::verdict::TestResult;
use crate::physics::erfc;
use crate::stats::tails::chi2_sf;

fn ones_in(s: Bits<'_>) -> u64 {
    super::bits::popcount(&s.words[..s.len.div_ceil(64) as usize])
}

/// 2.1 Frequency (monobit).
pub(crate) fn monobit(s: Bits<'_>, alpha: f64) -> TestResult {
    let name = "nist_monobit";
    if s.len < 100 {
        return TestResult::skipped(name, "needs n ≥ 100");
    }
    let n = s.len as f64;
    let sum = 2.0 * ones_in(s) as f64 - n;
    let sobs = sum.abs() / n.sqrt();
    let pv = erfc(sobs / std::f64::consts::SQRT_2);
    TestResult::ran(
        name,
        "s_obs",
        sobs,
        None,
        pv,
        alpha,
        format!("S_n = {sum}"),
        serde_json::json!({ "s_n": sum }),
    )
}

/// 2.2 Frequency within a block.
pub(crate) fn block_frequency(s: Bits<'_>, alpha: f64) -> TestResult {
    let name = "nist_block_frequency";
    let n = s.len;
    if n < 128 {
        return TestResult::skipped(name, "needs n ≥ 128");
    }
    let m = (64 * n.div_ceil(64 * 99)).max(128);
    let blocks = n / m;
    let wpb = (m / 64) as usize;
    let mut chi2 = 0.0;
    for b in 0..blocks as usize {
        let ones = super::bits::popcount(&s.words[b * wpb..(b + 1) * wpb]);
        let pi = ones as f64 / m as f64;
        chi2 += (pi - 0.5) * (pi - 0.5);
    }
    chi2 *= 4.0 * m as f64;
    TestResult::ran(
        name,
        "chi2",
        chi2,
        Some(blocks as f64),
        chi2_sf(chi2, blocks as f64),
        alpha,
        format!("M = {m}, N = {blocks}"),
        serde_json::json!({ "block_bits": m, "blocks": blocks }),
    )
}

/// 2.3 Runs (number of runs, after the frequency prerequisite).
pub fn runs(s: Bits<'_>, alpha: f64) -> TestResult {
    let name = "nist_runs";
    let n = s.len;
    if n < 100 {
        return TestResult::skipped(name, "needs n ≥ 100");
    }
    let nf = n as f64;
    let pi = ones_in(s) as f64 / nf;
    if (pi - 0.5).abs() >= 2.0 / nf.sqrt() {
        // SP 800-22: the prerequisite frequency test fails, the runs test is not applicable
        // and its p-value is 0.
        return TestResult::ran(
            name,
            "v_obs",
            f64::NAN,
            None,
            0.0,
            alpha,
            format!("prerequisite failed: |π − ½| = {:.6} ≥ 2/√n", (pi - 0.5).abs()),
            serde_json::json!({ "pi": pi }),
        );
    }
    let nw = n.div_ceil(64) as usize;
    let transitions = super::bits::with_bit_instructions!(u64, {
        let mut transitions = 0u64;
        for i in 0..nw {
            let w = s.words[i];
            let next = if i + 1 < nw { s.words[i + 1] } else { 0 };
            let mut x = w ^ ((w >> 1) | (next << 63));
            // Only positions t < n − 1 compare two real bits.
            let lo = 64 * i as u64;
            if lo + 64 > n - 1 {
                let valid = (n - 1).saturating_sub(lo);
                x &= if valid == 0 { 0 } else { u64::MAX >> (64 - valid) };
            }
            transitions += u64::from(x.count_ones());
        }
        transitions
    });
    let v = (transitions + 1) as f64;
    let num = (v - 2.0 * nf * pi * (1.0 - pi)).abs();
    let den = 2.0 * (2.0 * nf).sqrt() * pi * (1.0 - pi);
    TestResult::ran(
        name,
        "v_obs",
        v,
        None,
        erfc(num / den),
        alpha,
        format!("π = {pi:.6}"),
        serde_json::json!({ "pi": pi }),
    )
}

/// Longest run of ones in bits [start, start + len) of `words`.
#[inline(always)]
fn longest_run(words: &[u64], start: u64, len: u64) -> u32 {
    let (mut best, mut carry) = (0u32, 0u32);
    let end = start + len;
    let mut pos = start;
    while pos < end {
        let wi = (pos / 64) as usize;
        let off = (pos % 64) as u32;
        let take = (64 - u64::from(off)).min(end - pos) as u32;
        let mask = if take == 64 { u64::MAX } else { (1u64 << take) - 1 };
        let x = (words[wi] >> off) & mask;
        if x == mask {
            carry += take;
        } else {
            best = best.max(carry + x.trailing_ones());
            let mut y = x;
            let mut inner = 0;
            while y != 0 {
                y &= y >> 1;
                inner += 1;
            }
            best = best.max(inner);
            carry = (x << (64 - take)).leading_ones();
        }
        best = best.max(carry);
        pos += u64::from(take);
    }
    best
}

/// P(longest run of ones ≤ r) in m fair bits, by dynamic programming over the length of the
/// current run of ones.
fn p_longest_at_most(m: usize, r: usize) -> f64 {
    let mut f = vec![0.0f64; r + 1];
    f[0] = 1.0;
    for _ in 0..m {
        let total: f64 = f.iter().sum();
        let mut g = vec![0.0f64; r + 1];
        g[0] = 0.5 * total;
        for j in 1..=r {
            g[j] = 0.5 * f[j - 1];
        }
        f = g;
    }
    f.iter().sum()
}

/// 2.4 Longest run of ones in a block.
pub(crate) fn longest_run_of_ones(s: Bits<'_>, alpha: f64) -> TestResult {
    let name = "nist_longest_run";
    let n = s.len;
    let (m, lo, hi) = if n < 128 {
        return TestResult::skipped(name, "needs n ≥ 128");
    } else if n < 6272 {
        (8u64, 1u32, 4u32)
    } else if n < 750_000 {
        (128, 4, 9)
    } else {
        (10_000, 10, 16)
    };
    let cats = (hi - lo + 1) as usize;
    let blocks = n / m;
    let counts = super::bits::with_bit_instructions!(Vec<u64>, {
        let mut counts = vec![0u64; cats];
        for b in 0..blocks {
            let v = longest_run(s.words, b * m, m).clamp(lo, hi);
            counts[(v - lo) as usize] += 1;
        }
        counts
    });
    let mut probs = vec![0.0; cats];
    let mut prev = 0.0;
    for (c, p) in probs.iter_mut().enumerate() {
        let v = lo as usize + c;
        let cum = if c + 1 == cats {
            1.0
        } else {
            p_longest_at_most(m as usize, v)
        };
        *p = cum - prev;
        prev = cum;
    }
    let nb = blocks as f64;
    let chi2: f64 = counts
        .iter()
        .zip(&probs)
        .map(|(&o, &p)| (o as f64 - nb * p).powi(2) / (nb * p))
        .sum();
    let dof = (cats - 1) as f64;
    TestResult::ran(
        name,
        "chi2",
        chi2,
        Some(dof),
        chi2_sf(chi2, dof),
        alpha,
        format!("M = {m}, N = {blocks}, categories {lo}..{hi}"),
        serde_json::json!({ "block_bits": m, "blocks": blocks, "counts": counts, "probabilities": probs }),
    )
}

/// Counts of every overlapping m-bit pattern of the cyclic sequence (pattern value =
/// Σ_j b_{i+j}·2^j), m ≤ 16.
fn pattern_counts(s: Bits<'_>, m: u32) -> Vec<u64> {
    let n = s.len;
    let nw = n.div_ceil(64) as usize;
    // The sequence followed by its first m − 1 bits (the cyclic wrap), plus a zero word so
    // every window can read two words.
    let mut ext = vec![0u64; (n + u64::from(m)).div_ceil(64) as usize + 1];
    ext[..nw].copy_from_slice(&s.words[..nw]);
    for j in 0..u64::from(m - 1) {
        let b = s.get(j % n) as u64;
        let k = n + j;
        ext[(k / 64) as usize] |= b << (k % 64);
    }
    let mask = (1u64 << m) - 1;
    let mut counts = vec![0u32; 1 << m];
    let full = (n / 64) as usize;
    for i in 0..full {
        let (lo, hi) = (ext[i], ext[i + 1] << 1);
        // Window at bit offset sh: lo >> sh, continued by hi's bits (pre-shifted by one so the
        // shift count 63 − sh stays below 64 for every sh).
        for sh in 0..64 {
            counts[(((lo >> sh) | (hi << (63 - sh))) & mask) as usize] += 1;
        }
    }
    for i in (64 * full as u64)..n {
        let wi = (i / 64) as usize;
        let pair = (u128::from(ext[wi + 1]) << 64) | u128::from(ext[wi]);
        counts[((pair >> (i % 64)) as u64 & mask) as usize] += 1;
    }
    // u32 cells are exact below 2^32 bits; the battery's inputs are bounded well below that
    // per call (see `quality::MAX_BITS`).
    counts.into_iter().map(u64::from).collect()
}

/// Marginal counts of the (m−1)-bit patterns from m-bit counts (drop the last bit).
fn marginal(c: &[u64]) -> Vec<u64> {
    let h = c.len() / 2;
    (0..h).map(|x| c[x] + c[x + h]).collect()
}

/// ψ²_m = (2^m/n)·Σν² − n, exact in integers.
fn psi2(c: &[u64], n: u64) -> f64 {
    if c.len() <= 1 {
        return 0.0;
    }
    let s: u128 = c.iter().map(|&v| u128::from(v) * u128::from(v)).sum();
    let num = (c.len() as u128 * s) as i128 - (u128::from(n) * u128::from(n)) as i128;
    num as f64 / n as f64
}

fn sum_c_ln_c(c: &[u64]) -> f64 {
    c.iter()
        .filter(|&&v| v > 0)
        .map(|&v| v as f64 * (v as f64).ln())
        .sum()
}

/// Serial-test pattern length for n bits (0 when n is too short).
fn serial_m(n: u64) -> u32 {
    if n < 2 {
        return 0;
    }
    let lg = 63 - n.leading_zeros();
    lg.saturating_sub(4).min(16)
}

/// 2.11 Serial (two p-values) and 2.12 approximate entropy, from one pass of pattern counts.
pub(crate) fn serial_and_apen(s: Bits<'_>, alpha: f64) -> [TestResult; 3] {
    let m = serial_m(s.len);
    if m < 3 {
        let why = "needs n ≥ 128";
        return [
            TestResult::skipped("nist_serial_1", why),
            TestResult::skipped("nist_serial_2", why),
            TestResult::skipped("nist_approximate_entropy", why),
        ];
    }
    let n = s.len;
    let cm = pattern_counts(s, m);
    let cm1 = marginal(&cm);
    let cm2 = marginal(&cm1);
    let (p0, p1, p2) = (psi2(&cm, n), psi2(&cm1, n), psi2(&cm2, n));
    let d1 = p0 - p1;
    let d2 = p0 - 2.0 * p1 + p2;
    let dof1 = f64::from(1u32 << (m - 1));
    let dof2 = f64::from(1u32 << (m - 2));
    let serial1 = TestResult::ran(
        "nist_serial_1",
        "del_psi2",
        d1,
        Some(dof1),
        chi2_sf(d1, dof1),
        alpha,
        format!("m = {m}"),
        serde_json::json!({ "m": m }),
    );
    let serial2 = TestResult::ran(
        "nist_serial_2",
        "del2_psi2",
        d2,
        Some(dof2),
        chi2_sf(d2, dof2),
        alpha,
        format!("m = {m}"),
        serde_json::json!({ "m": m }),
    );
    // Approximate entropy with block length ma = m − 2: φ(ma) − φ(ma + 1), ln n cancels.
    let ma = m - 2;
    let apen = (sum_c_ln_c(&cm2) - sum_c_ln_c(&cm1)) / n as f64;
    let chi2 = 2.0 * n as f64 * (std::f64::consts::LN_2 - apen);
    let dof = f64::from(1u32 << ma);
    let ape = TestResult::ran(
        "nist_approximate_entropy",
        "chi2",
        chi2,
        Some(dof),
        chi2_sf(chi2, dof),
        alpha,
        format!("m = {ma}, ApEn = {apen:.8}"),
        serde_json::json!({ "m": ma, "apen": apen }),
    );
    [serial1, serial2, ape]
}

/// Per byte (8 bits, LSB first in time): sum of ±1 steps, and the highest and lowest partial
/// sums after 1..8 steps.
fn byte_walks() -> [(i8, i8, i8); 256] {
    let mut t = [(0i8, 0i8, 0i8); 256];
    for (b, e) in t.iter_mut().enumerate() {
        let (mut s, mut hi, mut lo) = (0i8, i8::MIN, i8::MAX);
        for j in 0..8 {
            s += if b >> j & 1 == 1 { 1 } else { -1 };
            hi = hi.max(s);
            lo = lo.min(s);
        }
        *e = (s, hi, lo);
    }
    t
}

fn cusum_p(n: i64, z: i64) -> f64 {
    let phi = crate::physics::phi;
    let (nf, zf) = (n as f64, z as f64);
    let sq = nf.sqrt();
    let mut sum1 = 0.0;
    let mut k = (-n / z + 1) / 4;
    while k <= (n / z - 1) / 4 {
        let kf = k as f64;
        sum1 += phi((4.0 * kf + 1.0) * zf / sq) - phi((4.0 * kf - 1.0) * zf / sq);
        k += 1;
    }
    let mut sum2 = 0.0;
    let mut k = (-n / z - 3) / 4;
    while k <= (n / z - 1) / 4 {
        let kf = k as f64;
        sum2 += phi((4.0 * kf + 3.0) * zf / sq) - phi((4.0 * kf + 1.0) * zf / sq);
        k += 1;
    }
    (1.0 - sum1 + sum2).clamp(0.0, 1.0)
}

/// 2.13 Cumulative sums, forward and backward.
pub(crate) fn cumulative_sums(s: Bits<'_>, alpha: f64) -> [TestResult; 2] {
    let n = s.len;
    if n < 100 {
        let why = "needs n ≥ 100";
        return [
            TestResult::skipped("nist_cusum_forward", why),
            TestResult::skipped("nist_cusum_backward", why),
        ];
    }
    let table = byte_walks();
    let (mut sum, mut hi, mut lo) = (0i64, 0i64, 0i64);
    let full_bytes = (n / 8) as usize;
    for i in 0..full_bytes {
        let b = (s.words[i / 8] >> (8 * (i % 8))) as u8;
        let (d, h, l) = table[b as usize];
        hi = hi.max(sum + i64::from(h));
        lo = lo.min(sum + i64::from(l));
        sum += i64::from(d);
    }
    for k in (8 * full_bytes as u64)..n {
        sum += if s.get(k) { 1 } else { -1 };
        hi = hi.max(sum);
        lo = lo.min(sum);
    }
    let n_i = n as i64;
    let z_f = hi.max(-lo).max(1);
    // Backward sums are S_n − S_j for j = 0 … n−1 (S_0 = 0 is included in lo/hi).
    let z_b = (sum - lo).max(hi - sum).max(1);
    let mk = |name, z: i64| {
        TestResult::ran(
            name,
            "z",
            z as f64,
            None,
            cusum_p(n_i, z),
            alpha,
            format!("max |partial sum| = {z}"),
            serde_json::json!({ "z": z }),
        )
    };
    [mk("nist_cusum_forward", z_f), mk("nist_cusum_backward", z_b)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first 100 binary digits of e's expansion used by SP 800-22's worked examples
    /// (§2.1.8, 2.3.8, 2.13.8: "1100100100001111110110101010001000100001011010001100001000
    /// 1101001100010011000110011000101000101110001 10" = ε for n = 100).
    const EPS100: &str = "1100100100001111110110101010001000100001011010001100001000110100110001001100011001100010100010111000";

    fn bits_from(s: &str) -> (Vec<u64>, u64) {
        let mut w = vec![0u64; s.len().div_ceil(64) + 1];
        for (i, ch) in s.bytes().enumerate() {
            if ch == b'1' {
                w[i / 64] |= 1 << (i % 64);
            }
        }
        (w, s.len() as u64)
    }

    #[test]
    fn sp800_22_worked_examples() {
        let (w, n) = bits_from(EPS100);
        let s = Bits { words: &w, len: n };
        // §2.1.8: P-value = 0.109599.
        assert!((monobit(s, 0.01).p_value.unwrap() - 0.109_599).abs() < 1e-6);
        // §2.3.8: P-value = 0.500798.
        assert!((runs(s, 0.01).p_value.unwrap() - 0.500_798).abs() < 1e-6);
        // §2.13.8: forward P-value = 0.219194, backward 0.114866.
        let [f, b] = cumulative_sums(s, 0.01);
        assert!((f.p_value.unwrap() - 0.219_194).abs() < 1e-6, "{f:?}");
        assert!((b.p_value.unwrap() - 0.114_866).abs() < 1e-6, "{b:?}");
    }

    #[test]
    fn longest_run_matches_naive() {
        let mut x = 77u64;
        let w: Vec<u64> = (0..40)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                x | (x >> 3) // denser ones: longer runs
            })
            .collect();
        for (start, len) in [(0u64, 64u64), (3, 200), (60, 8), (100, 1000), (7, 1)] {
            let mut best = 0;
            let mut cur = 0;
            for k in start..start + len {
                if w[(k / 64) as usize] >> (k % 64) & 1 == 1 {
                    cur += 1;
                    best = best.max(cur);
                } else {
                    cur = 0;
                }
            }
            assert_eq!(longest_run(&w, start, len), best, "{start}+{len}");
        }
    }

    #[test]
    fn longest_run_probabilities_match_sp800_22_table() {
        // M = 8: π = 0.2148, 0.3672, 0.2305, 0.1875 for ≤1, 2, 3, ≥4.
        let f1 = p_longest_at_most(8, 1);
        let f2 = p_longest_at_most(8, 2);
        let f3 = p_longest_at_most(8, 3);
        for (got, want) in [
            (f1, 0.2148),
            (f2 - f1, 0.3672),
            (f3 - f2, 0.2305),
            (1.0 - f3, 0.1875),
        ] {
            assert!((got - want).abs() < 1e-4, "{got} vs {want}");
        }
        // M = 10^4: P(≤ 10) = 0.0882.
        // M = 128: π = 0.1174, 0.2430, 0.2493, 0.1752, 0.1027, 0.1124 for ≤4, 5, …, ≥9.
        let want = [0.1174, 0.2430, 0.2493, 0.1752, 0.1027, 0.1124];
        let mut prev = 0.0;
        for (c, w) in want.iter().enumerate() {
            let cum = if c == 5 {
                1.0
            } else {
                p_longest_at_most(128, 4 + c)
            };
            assert!((cum - prev - w).abs() < 1e-4, "M=128 cell {c}: {}", cum - prev);
            prev = cum;
        }
        // M = 10^4: the table's 0.0882 for ≤ 10 is known to be off (it came from an
        // asymptotic approximation); the exact value is 0.08663. Pin the exact one.
        let f10 = p_longest_at_most(10_000, 10);
        assert!((f10 - 0.086_632).abs() < 1e-6, "{f10}");
    }

    #[test]
    fn pattern_counts_are_cyclic_and_marginalise() {
        let (w, n) = bits_from("0011011101");
        let c3 = pattern_counts(Bits { words: &w, len: n }, 3);
        assert_eq!(c3.iter().sum::<u64>(), n);
        let c2 = pattern_counts(Bits { words: &w, len: n }, 2);
        assert_eq!(marginal(&c3), c2);
        // SP 800-22 §2.11.8 example (ε = 0011011101, m = 3): ψ²₃ = 2.8, ψ²₂ = 1.2, ψ²₁ = 0.4.
        assert!((psi2(&c3, n) - 2.8).abs() < 1e-12);
        assert!((psi2(&c2, n) - 1.2).abs() < 1e-12);
        assert!((psi2(&marginal(&c2), n) - 0.4).abs() < 1e-12);
    }
}
