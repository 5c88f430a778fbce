//! The statistical quality battery for mask bitstreams (`psoc masks analyze`, `docs/quality.md`).
//!
//! A mask source should emit i.i.d. Bernoulli(p) bits, lane by lane and across lanes. The
//! battery tests that null hypothesis with tests that fit a Bernoulli(p) source at any p
//! ([`sequence`]: exact binomial, blocked χ², pairs, run lengths, autocorrelation), tests of
//! multi-lane structure ([`lanes`]: cross-lane correlation, per-lane bias), tests of linear
//! and periodic structure at any p ([`linear`]: binary rank, linear complexity;
//! [`spectral`]: the DFT test), on the stream and pooled over the lanes, and, where p = ½,
//! the NIST SP 800-22 tests that assume a fair source ([`nist`]).
//!
//! Each test gives one p-value with false-failure probability α under the null hypothesis:
//! tests with several sub-statistics combine them into one (Box–Pierce over the 16 lags,
//! a χ² sum over lane pairs) rather than failing on the worst of many. The battery's verdict
//! is family-wise: Holm's step-down adjustment over every test that ran, FAIL when an
//! adjusted p-value is below α (so a perfect stream fails with probability ≤ α, however many
//! tests run), WEAK when the smallest is below the weak threshold, else PASS.

use super::alpha::Level;
use super::bits::Bits;
use super::verdict::{TestResult, Verdict};
use super::{lanes, linear, nist, sequence, spectral};
use crate::error::{Error, Result};
use crate::hw::KeepP;
use crate::mask::trace::{TraceReader, read_trace};
use crate::stats::holm;
use crate::stats::tails as stats;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Largest stream the battery accepts in one call, bits (2³¹: pattern counters are u32 and
/// memory stays bounded).
pub const MAX_BITS: u64 = 1 << 31;

/// The battery's report on one stream.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// What was analysed (file name or source description).
    pub source: String,
    pub bits: u64,
    pub lanes: u32,
    pub cycles: u64,
    /// The keep probability tested against.
    pub keep_p: f64,
    /// Family-wise significance level.
    pub alpha: f64,
    /// Adjusted p-values in [α, weak) make a test (and the run) WEAK.
    pub weak: f64,
    /// Measured keep rate and its exact (Clopper–Pearson) interval at confidence 1 − α.
    pub keep_rate: f64,
    pub keep_rate_ci_low: f64,
    pub keep_rate_ci_high: f64,
    pub tests: Vec<TestResult>,
    /// Tests run; failed and weak on their Holm-adjusted p-values.
    pub tests_run: usize,
    pub tests_failed: usize,
    pub tests_weak: usize,
    /// Tests whose own (unadjusted) p-value is below α, for comparison.
    pub tests_below_alpha_unadjusted: usize,
    /// `fail` when a test fails family-wise, else `weak` when one is weak, else `pass`.
    pub verdict: Verdict,
}

impl Report {
    /// True unless the battery failed (a WEAK run is not a failure).
    pub fn all_passed(&self) -> bool {
        self.verdict != Verdict::Fail
    }

    /// A test's result by name.
    pub fn test(&self, name: &str) -> Option<&TestResult> {
        self.tests.iter().find(|t| t.name == name)
    }

    /// The human-readable table.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "source: {}", self.source);
        let _ = writeln!(
            s,
            "bits: {}  lanes: {}  cycles: {}  keep_p: {}  alpha: {} (family-wise, Holm)  weak below: {}",
            self.bits, self.lanes, self.cycles, self.keep_p, self.alpha, self.weak
        );
        let _ = writeln!(
            s,
            "keep rate: {:.6}  ({:.0}% CI [{:.6}, {:.6}])",
            self.keep_rate,
            100.0 * (1.0 - self.alpha),
            self.keep_rate_ci_low,
            self.keep_rate_ci_high
        );
        let _ = writeln!(
            s,
            "{:<26} {:>10} {:>16} {:>8} {:>12} {:>12}  {:<7} note",
            "test", "statistic", "value", "dof", "p_value", "p_holm", "verdict"
        );
        for t in &self.tests {
            let verdict = match t.verdict {
                Verdict::Pass => "pass",
                Verdict::Weak => "WEAK",
                Verdict::Fail => "FAIL",
                Verdict::Skipped => "skipped",
            };
            let dof = t.dof.map(|d| format!("{d}")).unwrap_or_else(|| "-".into());
            let (stat, p, pa) = match (t.p_value, t.p_adjusted) {
                (Some(p), Some(a)) => (format!("{:.6}", t.statistic), fmt_p(p), fmt_p(a)),
                _ => ("-".into(), "-".into(), "-".into()),
            };
            let _ = writeln!(
                s,
                "{:<26} {:>10} {:>16} {:>8} {:>12} {:>12}  {:<7} {}",
                t.name, t.statistic_name, stat, dof, p, pa, verdict, t.note
            );
        }
        let _ = writeln!(
            s,
            "summary: {} ({} of {} tests failed, {} weak, family-wise at alpha = {}; {} below alpha unadjusted)",
            match self.verdict {
                Verdict::Fail => "FAIL",
                Verdict::Weak => "WEAK",
                _ => "PASS",
            },
            self.tests_failed,
            self.tests_run,
            self.tests_weak,
            self.alpha,
            self.tests_below_alpha_unadjusted
        );
        s
    }
}

/// p-values to 6 decimals, and small ones in scientific notation (never rounded to 0).
fn fmt_p(p: f64) -> String {
    if p == 0.0 {
        // Below the smallest positive f64: say so rather than print a zero.
        "<2.3e-308".into()
    } else if p >= 1e-4 {
        format!("{p:.6}")
    } else {
        format!("{p:.3e}")
    }
}

/// The weak threshold when none is given: 5α (with α = 0.01, adjusted p in [0.01, 0.05)).
pub fn default_weak(alpha: f64) -> f64 {
    (5.0 * alpha).min(1.0)
}

/// Run the whole battery on `n_bits` cycle-major bits of `words` from `lanes` lanes
/// (bit t·L + i = lane i at cycle t), against keep probability `keep_p`, family-wise at
/// level `alpha` with the default weak threshold.
pub fn analyze(
    source: &str,
    words: &[u64],
    n_bits: u64,
    lanes: u32,
    keep_p: f64,
    alpha: Level,
) -> Result<Report> {
    analyze_with(
        source,
        words,
        n_bits,
        lanes,
        keep_p,
        alpha,
        default_weak(alpha.get()),
    )
}

/// [`analyze`] with an explicit weak threshold `weak` in [α, 1].
pub fn analyze_with(
    source: &str,
    words: &[u64],
    n_bits: u64,
    lanes: u32,
    keep_p: f64,
    alpha: Level,
    weak: f64,
) -> Result<Report> {
    let alpha = alpha.get();
    if !(weak >= alpha && weak <= 1.0) {
        return Err(Error::out_of_range(
            "weak",
            weak,
            &format!("[alpha = {alpha}, 1]"),
        ));
    }
    if !(keep_p > 0.0 && keep_p <= 1.0) {
        return Err(Error::out_of_range("keep", keep_p, "(0, 1]"));
    }
    if lanes == 0 || lanes > crate::hw::MAX_LANES {
        return Err(Error::out_of_range(
            "lanes",
            lanes,
            &format!("[1, {}]", crate::hw::MAX_LANES),
        ));
    }
    if n_bits == 0 {
        return Err(Error::bad_input(format!(
            "{source}: no bits to analyse (the battery needs at least one)"
        )));
    }
    if n_bits > MAX_BITS {
        return Err(Error::out_of_range(
            "bits",
            n_bits,
            &format!("[0, 2^31 = {MAX_BITS}] per analysis"),
        ));
    }
    if n_bits > words.len() as u64 * 64 {
        return Err(Error::internal(format!(
            "analyze: {n_bits} bits asked of {} words",
            words.len()
        )));
    }
    if !n_bits.is_multiple_of(u64::from(lanes)) {
        return Err(Error::bad_input(format!(
            "bits: {n_bits} is not a multiple of lanes = {lanes}"
        )));
    }
    // A zero-padded copy of the stream, so every test may read whole words.
    let nw = n_bits.div_ceil(64) as usize;
    let mut stream = words[..nw].to_vec();
    if !n_bits.is_multiple_of(64) {
        stream[nw - 1] &= (1u64 << (n_bits % 64)) - 1;
    }
    let whole = Bits {
        words: &stream,
        len: n_bits,
    };
    let l = lanes as usize;
    let cycles = n_bits / u64::from(lanes);
    let split = if l > 1 {
        lanes::split_lanes(&stream, n_bits, l)
    } else {
        Vec::new()
    };
    let mut counts = sequence::SeqCounts::default();
    if l == 1 {
        counts.add(whole);
    } else {
        for lane in &split {
            counts.add(Bits {
                words: lane,
                len: cycles,
            });
        }
    }
    let mut tests = vec![
        sequence::binomial(&counts, keep_p, alpha),
        sequence::blocked_chi2(&counts, keep_p, alpha),
        sequence::pairs(&counts, keep_p, alpha),
        sequence::run_lengths(&counts, keep_p, true, alpha),
        sequence::run_lengths(&counts, keep_p, false, alpha),
        sequence::autocorrelation(&counts, alpha),
    ];
    if l > 1 {
        tests.push(lanes::cross_lane(&split, cycles, alpha));
        tests.push(lanes::per_lane_bias(&lanes::lane_ones(&split), cycles, alpha));
    } else {
        tests.push(TestResult::skipped("cross_lane_correlation", "single lane"));
        tests.push(TestResult::skipped("per_lane_bias", "single lane"));
    }
    // Linear and spectral structure, on the stream and pooled over the lanes. Their nulls
    // at p ≠ ½ are simulated at 32-bit precision of p, which needs p away from 0 and 1.
    let structure_p = keep_p > 1.0 / 1048576.0 && keep_p < 1.0 - 1.0 / 1048576.0;
    if structure_p {
        tests.push(linear::rank_test(
            "binary_rank",
            linear::rank_counts(whole),
            keep_p,
            alpha,
        ));
        tests.push(linear::lc_test(
            "linear_complexity",
            linear::lc_counts(whole, linear::LC_MAX_BITS),
            keep_p,
            alpha,
        ));
        let (n1, blocks) = spectral::dft_counts(whole, keep_p, spectral::DFT_MAX_BITS);
        tests.push(spectral::dft_test("spectral_dft", n1, blocks, keep_p, alpha));
    } else {
        for name in &STRUCTURE_TESTS[..3] {
            tests.push(TestResult::skipped(name, "p within 2^-20 of 0 or 1"));
        }
    }
    if structure_p && l > 1 {
        let mut rank = [0u64; 3];
        let mut lc = [0u64; 7];
        let (mut n1, mut blocks) = (0u64, 0u64);
        // The capped tests read an equal share of their budget from every lane.
        let lc_share = linear::LC_MAX_BITS / lanes as u64;
        let dft_share = spectral::DFT_MAX_BITS / lanes as u64;
        for lane in &split {
            let b = Bits {
                words: lane,
                len: cycles,
            };
            for (a, c) in rank.iter_mut().zip(linear::rank_counts(b)) {
                *a += c;
            }
            for (a, c) in lc.iter_mut().zip(linear::lc_counts(b, lc_share)) {
                *a += c;
            }
            let (x, y) = spectral::dft_counts(b, keep_p, dft_share);
            n1 += x;
            blocks += y;
        }
        tests.push(linear::rank_test("binary_rank_lanes", rank, keep_p, alpha));
        tests.push(linear::lc_test("linear_complexity_lanes", lc, keep_p, alpha));
        tests.push(spectral::dft_test(
            "spectral_dft_lanes",
            n1,
            blocks,
            keep_p,
            alpha,
        ));
    } else {
        let why = if structure_p {
            "single lane: the stream is the lane"
        } else {
            "p within 2^-20 of 0 or 1"
        };
        for name in &STRUCTURE_TESTS[3..] {
            tests.push(TestResult::skipped(name, why));
        }
    }
    if keep_p == 0.5 {
        tests.push(nist::monobit(whole, alpha));
        tests.push(nist::block_frequency(whole, alpha));
        tests.push(nist::runs(whole, alpha));
        tests.push(nist::longest_run_of_ones(whole, alpha));
        tests.extend(nist::serial_and_apen(whole, alpha));
        tests.extend(nist::cumulative_sums(whole, alpha));
    } else {
        for name in NIST_TESTS {
            tests.push(TestResult::skipped(name, "NIST SP 800-22 assumes p = 1/2"));
        }
    }
    let (lo, hi) = stats::clopper_pearson(counts.bits, counts.ones, alpha);
    let ran: Vec<usize> = (0..tests.len())
        .filter(|&i| tests[i].verdict != Verdict::Skipped)
        .collect();
    // A test that ran but gave no p-value (or NaN) failed to compute: it must not pass, so it
    // enters Holm's family as 0.
    let raw: Vec<f64> = ran
        .iter()
        .map(|&i| tests[i].p_value.filter(|p| !p.is_nan()).unwrap_or(0.0))
        .collect();
    let tests_below_alpha_unadjusted = raw.iter().filter(|&&p| !(p >= alpha)).count();
    for (&i, a) in ran.iter().zip(holm(&raw)) {
        tests[i].judge(a, alpha, weak);
    }
    let tests_run = ran.len();
    let tests_failed = tests.iter().filter(|t| t.verdict == Verdict::Fail).count();
    let tests_weak = tests.iter().filter(|t| t.verdict == Verdict::Weak).count();
    Ok(Report {
        source: source.to_string(),
        bits: n_bits,
        lanes,
        cycles,
        keep_p,
        alpha,
        weak,
        keep_rate: if counts.bits == 0 {
            f64::NAN
        } else {
            counts.ones as f64 / counts.bits as f64
        },
        keep_rate_ci_low: lo,
        keep_rate_ci_high: hi,
        tests,
        tests_run,
        tests_failed,
        tests_weak,
        tests_below_alpha_unadjusted,
        verdict: if tests_failed > 0 {
            Verdict::Fail
        } else if tests_weak > 0 {
            Verdict::Weak
        } else {
            Verdict::Pass
        },
    })
}

/// The battery on the trace at `path` (`psoc masks analyze FILE`): its bits, lanes and keep
/// probability from its header, or against `keep` instead when given. The trace's size is
/// checked against [`MAX_BITS`] from its header before its bits are read.
pub fn analyze_trace(path: &Path, keep: Option<KeepP>, alpha: Level, weak: f64) -> Result<Report> {
    let h = TraceReader::open(path)?.header().clone();
    if h.bit_count > MAX_BITS {
        return Err(Error::bad_input(format!(
            "{}: {} bits is more than the battery takes at once ({MAX_BITS}); record a shorter trace",
            path.display(),
            h.bit_count,
        )));
    }
    let (h, words) = read_trace(path)?;
    let p = keep.map_or(h.keep_p, KeepP::get);
    let src = format!("{} ({}, seed {})", path.display(), h.arch_name, h.seed);
    analyze_with(&src, &words, h.bit_count, h.lanes, p, alpha, weak)
}

/// Names of the NIST tests, in report order.
pub const NIST_TESTS: [&str; 9] = [
    "nist_monobit",
    "nist_block_frequency",
    "nist_runs",
    "nist_longest_run",
    "nist_serial_1",
    "nist_serial_2",
    "nist_approximate_entropy",
    "nist_cusum_forward",
    "nist_cusum_backward",
];

/// Names of the linear and spectral tests, in report order: on the stream, then pooled over
/// the lanes.
pub const STRUCTURE_TESTS: [&str; 6] = [
    "binary_rank",
    "linear_complexity",
    "spectral_dft",
    "binary_rank_lanes",
    "linear_complexity_lanes",
    "spectral_dft_lanes",
];

/// Names of the tests that apply at any p, in report order.
pub const BERNOULLI_TESTS: [&str; 8] = [
    "binomial",
    "blocked_chi2",
    "pairs",
    "runs_ones",
    "runs_zeros",
    "autocorrelation",
    "cross_lane_correlation",
    "per_lane_bias",
];
