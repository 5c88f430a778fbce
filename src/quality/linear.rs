//! Tests that see linear structure over GF(2), which every test of counts and runs misses: an
//! LFSR's bits satisfy a linear recurrence. NIST SP 800-22 rev. 1a §2.5 (binary matrix rank,
//! 32 × 32) and §2.10 (linear complexity, Berlekamp–Massey on blocks of M bits).
//!
//! At p = ½ the nulls are NIST's: the exact rank probabilities of a uniform random binary
//! matrix, and the seven linear-complexity class probabilities of SP 800-22. For p ≠ ½ the
//! entries of a matrix or a block are Bernoulli(p), whose rank and complexity laws have no
//! closed form here; their class probabilities are simulated ([`super::null`]).

use super::bits::Bits;
use super::null::{self, NullKind};
use super::verdict::TestResult;
use crate::stats::tails::{chi2_gof, chi2_gof_pooled};
use serde_json::json;

/// Rows and columns of a rank-test matrix (NIST: M = Q = 32).
pub const RANK_DIM: usize = 32;
/// Bits per matrix.
pub const RANK_MATRIX_BITS: u64 = (RANK_DIM * RANK_DIM) as u64;

/// Block length M of the linear-complexity test (NIST asks 500 ≤ M ≤ 5000; 512 keeps blocks
/// whole words and Berlekamp–Massey at O(M²/64) word operations per block).
pub const LC_BLOCK_BITS: usize = 512;
/// The linear-complexity test reads at most this many bits of a stream: 1024 blocks, five
/// times NIST's minimum of 200 (its O(M) cost per bit would otherwise dominate the
/// battery's rate).
pub const LC_MAX_BITS: u64 = 1 << 19;

/// Rank of a 32 × 32 matrix over GF(2), rows as u32 (Gaussian elimination to row-echelon
/// form; the rows are consumed). The elimination below a pivot is branch-free.
#[inline]
pub fn gf2_rank32(rows: &mut [u32; RANK_DIM]) -> usize {
    let mut rank = 0;
    for col in 0..RANK_DIM {
        let bit = 1u32 << col;
        let Some(p) = (rank..RANK_DIM).find(|&r| rows[r] & bit != 0) else {
            continue;
        };
        rows.swap(rank, p);
        let pivot = rows[rank];
        for r in rows[rank + 1..].iter_mut() {
            *r ^= pivot & 0u32.wrapping_sub((*r >> col) & 1);
        }
        rank += 1;
    }
    rank
}

/// Counts of matrices of rank 32, 31 and ≤ 30 among the whole 1024-bit matrices of `s`
/// (row i of matrix k = bits 1024k + 32i … + 31).
pub fn rank_counts(s: Bits<'_>) -> [u64; 3] {
    let mut c = [0u64; 3];
    let n = (s.len / RANK_MATRIX_BITS) as usize;
    for k in 0..n {
        let mut rows = [0u32; RANK_DIM];
        let w = &s.words[k * 16..k * 16 + 16];
        for (i, r) in rows.iter_mut().enumerate() {
            *r = (w[i / 2] >> (32 * (i % 2))) as u32;
        }
        let rank = gf2_rank32(&mut rows);
        c[match rank {
            32 => 0,
            31 => 1,
            _ => 2,
        }] += 1;
    }
    c
}

/// P(rank = r) of an M × Q uniform random binary matrix (NIST SP 800-22 §3.5).
fn uniform_rank_probability(r: i32, m: i32, q: i32) -> f64 {
    let mut prod = 1.0;
    for i in 0..r {
        prod *= (1.0 - 2f64.powi(i - q)) * (1.0 - 2f64.powi(i - m)) / (1.0 - 2f64.powi(i - r));
    }
    2f64.powi(r * (q + m - r) - m * q) * prod
}

/// Probabilities of rank 32, 31, ≤ 30 at keep probability `p` (exact at ½, else simulated).
pub fn rank_null(p: f64) -> Vec<f64> {
    if p == 0.5 {
        let p32 = uniform_rank_probability(32, 32, 32);
        let p31 = uniform_rank_probability(31, 32, 32);
        vec![p32, p31, 1.0 - p32 - p31]
    } else {
        null::simulated(NullKind::Rank, p, |src| {
            simulate_classes(src, null::SIM_MATRICES, RANK_MATRIX_BITS as usize, |b| {
                rank_counts(b)
            })
        })
    }
}

/// Class probabilities of a statistic over `items` simulated items (matrices, blocks) of
/// `item_bits` bits each from `src`, drawn 1000 at a time and classified by `count`.
fn simulate_classes<const K: usize>(
    src: &mut crate::rng::bernoulli::BernoulliWords,
    items: usize,
    item_bits: usize,
    count: impl Fn(Bits<'_>) -> [u64; K],
) -> Vec<f64> {
    let w = item_bits / 64;
    let mut counts = [0u64; K];
    let mut buf = vec![0u64; w * 1000];
    let mut left = items;
    while left > 0 {
        let k = left.min(1000);
        src.fill(&mut buf[..w * k]);
        let c = count(Bits {
            words: &buf[..w * k],
            len: (k * item_bits) as u64,
        });
        for (a, b) in counts.iter_mut().zip(c) {
            *a += b;
        }
        left -= k;
    }
    counts.iter().map(|&c| c as f64 / items as f64).collect()
}

/// The binary matrix rank test on pooled counts (`name` tells the stream from the lanes).
pub fn rank_test(name: &'static str, counts: [u64; 3], p: f64, alpha: f64) -> TestResult {
    let n: u64 = counts.iter().sum();
    let probs = rank_null(p);
    // NIST requires N ≥ 38 matrices; the χ² also needs ≥ 5 expected in its smallest cell.
    if n < 38 || probs.iter().any(|&q| q * (n as f64) < 5.0) {
        return TestResult::skipped(
            name,
            "too few 32×32 matrices (needs ≥ 38 and ≥ 5 expected per class)",
        );
    }
    match chi2_gof(&counts, &probs) {
        Some(g) if g.cells == 3 => TestResult::of_gof(
            &g,
            name,
            alpha,
            format!(
                "{n} matrices: rank 32/31/≤30 = {}/{}/{} (expected {:.1}/{:.1}/{:.1})",
                counts[0],
                counts[1],
                counts[2],
                probs[0] * n as f64,
                probs[1] * n as f64,
                probs[2] * n as f64
            ),
            json!({ "matrices": n, "counts": counts, "null": probs, "null_source": null_source(p) }),
        ),
        _ => TestResult::skipped(name, "too few matrices for three χ² cells"),
    }
}

fn null_source(p: f64) -> &'static str {
    if p == 0.5 { "exact" } else { "simulated" }
}

/// Linear complexity of the `LC_BLOCK_BITS` bits of `block` (8 words, LSB first) by
/// Berlekamp–Massey over GF(2), bit-parallel: C and B are bit vectors of the connection
/// polynomials (bit i = coefficient of x^i), and the discrepancy at step n is the parity of
/// C AND (s_n, s_{n−1}, …), read as one shifted word per word of C from a bit-reversed copy
/// of the block. Loops run only over the words the polynomials occupy.
pub fn linear_complexity(block: &[u64]) -> usize {
    const M: usize = LC_BLOCK_BITS;
    const W: usize = M / 64;
    debug_assert_eq!(block.len(), W);
    // rev bit j = s_{M−1−j}; two zero words after it for reads past the first bit.
    let mut rev = [0u64; W + 2];
    for (i, &w) in block.iter().enumerate() {
        rev[W - 1 - i] = w.reverse_bits();
    }
    let mut c = [0u64; W + 2];
    let mut b = [0u64; W + 2];
    c[0] = 1;
    b[0] = 1;
    // l: current complexity; m: steps since B was saved; lb: degree bound of B.
    let (mut l, mut m, mut lb) = (0usize, 0usize, 0usize);
    for n in 0..M {
        m += 1;
        let o = M - 1 - n; // position of s_n in rev; s_{n−i} sits at o + i
        let mut acc = 0u64;
        for (k, &ck) in c[..l / 64 + 1].iter().enumerate() {
            let off = o + 64 * k;
            let (wi, sh) = (off / 64, (off % 64) as u32);
            let w = if sh == 0 {
                rev[wi]
            } else {
                (rev[wi] >> sh) | (rev[wi + 1] << (64 - sh))
            };
            acc ^= ck & w;
        }
        if acc.count_ones() & 1 == 1 {
            let t = c;
            // C ← C + x^m·B, over the words x^m·B occupies (its degree ≤ m + lb ≤ M).
            let (ws, bs) = (m / 64, (m % 64) as u32);
            for k in 0..=lb / 64 {
                c[k + ws] ^= b[k] << bs;
                if bs > 0 {
                    c[k + ws + 1] ^= b[k] >> (64 - bs);
                }
            }
            if 2 * l <= n {
                lb = l;
                l = n + 1 - l;
                b = t;
                m = 0;
            }
        }
    }
    l
}

/// NIST's class of a block's complexity: T = (−1)^M (L − μ) + 2/9 binned at ±0.5, ±1.5, ±2.5.
fn lc_class(l: usize) -> usize {
    let m = LC_BLOCK_BITS as f64;
    let sign = if LC_BLOCK_BITS.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    };
    let mu = m / 2.0 + (9.0 - sign) / 36.0 - (m / 3.0 + 2.0 / 9.0) / 2f64.powf(m);
    let t = sign * (l as f64 - mu) + 2.0 / 9.0;
    match t {
        t if t <= -2.5 => 0,
        t if t <= -1.5 => 1,
        t if t <= -0.5 => 2,
        t if t <= 0.5 => 3,
        t if t <= 1.5 => 4,
        t if t <= 2.5 => 5,
        _ => 6,
    }
}

/// Class counts of the whole blocks among the first `max_bits` bits of `s`.
pub fn lc_counts(s: Bits<'_>, max_bits: u64) -> [u64; 7] {
    let mut c = [0u64; 7];
    let n = (s.len.min(max_bits) / LC_BLOCK_BITS as u64) as usize;
    let w = LC_BLOCK_BITS / 64;
    for k in 0..n {
        c[lc_class(linear_complexity(&s.words[k * w..(k + 1) * w]))] += 1;
    }
    c
}

/// Least expected count of a pooled linear-complexity cell (NIST's π₀ ≈ 0.0104 gives ~21
/// expected in 2048 blocks; at p ≠ ½ the end classes can be rarer).
pub const LC_MIN_EXPECTED: f64 = 10.0;

/// NIST SP 800-22's class probabilities π₀ … π₆ (p = ½).
const LC_PI: [f64; 7] = [0.010417, 0.03125, 0.125, 0.5, 0.25, 0.0625, 0.020833];

/// Class probabilities at keep probability `p` (NIST's at ½, else simulated).
pub fn lc_null(p: f64) -> Vec<f64> {
    if p == 0.5 {
        LC_PI.to_vec()
    } else {
        null::simulated(NullKind::LinearComplexity, p, |src| {
            simulate_classes(src, null::SIM_LC_BLOCKS, LC_BLOCK_BITS, |b| {
                lc_counts(b, u64::MAX)
            })
        })
    }
}

/// The linear-complexity test on pooled class counts.
pub fn lc_test(name: &'static str, counts: [u64; 7], p: f64, alpha: f64) -> TestResult {
    let n: u64 = counts.iter().sum();
    if n < 200 {
        return TestResult::skipped(name, "needs ≥ 200 blocks of 512 bits (NIST)");
    }
    let probs = lc_null(p);
    match chi2_gof_pooled(&counts, &probs, LC_MIN_EXPECTED) {
        Some(g) => TestResult::of_gof(
            &g,
            name,
            alpha,
            format!(
                "{n} blocks of {LC_BLOCK_BITS} bits, classes {counts:?}, {} pooled cells",
                g.cells
            ),
            json!({ "blocks": n, "block_bits": LC_BLOCK_BITS, "counts": counts, "null": probs, "null_source": if p == 0.5 { "nist" } else { "simulated" } }),
        ),
        None => TestResult::skipped(name, "too few blocks for two χ² cells"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lc_naive(bits: &[u8]) -> usize {
        // Textbook Berlekamp–Massey on a byte per bit.
        let n = bits.len();
        let (mut c, mut b) = (vec![0u8; n + 1], vec![0u8; n + 1]);
        c[0] = 1;
        b[0] = 1;
        let (mut l, mut m) = (0usize, 1usize);
        for i in 0..n {
            let mut d = bits[i];
            for j in 1..=l {
                d ^= c[j] & bits[i - j];
            }
            if d == 1 {
                let t = c.clone();
                for j in m..=n {
                    c[j] ^= b[j - m];
                }
                if 2 * l <= i {
                    l = i + 1 - l;
                    b = t;
                    m = 1;
                } else {
                    m += 1;
                }
            } else {
                m += 1;
            }
        }
        l
    }

    #[test]
    fn berlekamp_massey_matches_the_textbook_version() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..40 {
            let mut words = [0u64; 8];
            for w in words.iter_mut() {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *w = x;
            }
            if case % 4 == 1 {
                // A 20-bit LFSR's output: complexity ≤ 20.
                let mut st = 0xACE1u32 | 1;
                let mut bits = [0u64; 8];
                for i in 0..LC_BLOCK_BITS {
                    let b = (st ^ (st >> 3)) & 1;
                    st = (st >> 1) | (b << 19);
                    bits[i / 64] |= u64::from(st & 1) << (i % 64);
                }
                words = bits;
            }
            if case % 4 == 2 {
                words[..4].fill(0); // leading zeros
            }
            let bytes: Vec<u8> = (0..LC_BLOCK_BITS)
                .map(|i| ((words[i / 64] >> (i % 64)) & 1) as u8)
                .collect();
            let want = lc_naive(&bytes);
            assert_eq!(linear_complexity(&words), want, "case {case}");
            if case % 4 == 1 {
                assert!(want <= 20, "LFSR complexity {want}");
            }
        }
    }

    #[test]
    fn rank_probabilities_are_nists() {
        let p = rank_null(0.5);
        assert!((p[0] - 0.2888).abs() < 1e-4 && (p[1] - 0.5776).abs() < 1e-4 && (p[2] - 0.1336).abs() < 1e-4);
        let mut id = [0u32; 32];
        for (i, r) in id.iter_mut().enumerate() {
            *r = 1 << i;
        }
        assert_eq!(gf2_rank32(&mut id), 32);
        let mut dup = [0xF0F0_1234u32; 32];
        dup[5] = 7;
        assert_eq!(gf2_rank32(&mut dup), 2);
    }
}
