//! The statistical quality battery for mask bitstreams (`psoc masks analyze`, `docs/quality.md`).
//!
//! A mask source should emit i.i.d. Bernoulli(p) bits, lane by lane and across lanes. The
//! battery tests that null hypothesis with tests that fit a Bernoulli(p) source at any p
//! ([`sequence`]: exact binomial, blocked χ², pairs, run lengths, autocorrelation), tests of
//! multi-lane structure ([`lanes`]: cross-lane correlation, per-lane bias), and, where
//! p = ½, the NIST SP 800-22 tests that assume a fair source ([`nist`]). Every test reports
//! its statistic, its p-value and a pass/fail verdict at the significance level α; the run
//! passes when every test that ran passes.
//!
//! Each test is one verdict with false-failure probability α under the null hypothesis:
//! tests with several sub-statistics combine them into one (Box–Pierce over the 16 lags,
//! a χ² sum over lane pairs) rather than failing on the worst of many.

use super::bits::Bits;
use super::verdict::{TestResult, Verdict};
use super::{lanes, nist, sequence, stats};
use crate::error::{Error, Result};
use serde::Serialize;
use std::fmt::Write as _;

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
    /// Significance level of every test.
    pub alpha: f64,
    /// Measured keep rate and its exact (Clopper–Pearson) interval at confidence 1 − α.
    pub keep_rate: f64,
    pub keep_rate_ci_low: f64,
    pub keep_rate_ci_high: f64,
    pub tests: Vec<TestResult>,
    /// Tests run, failed.
    pub tests_run: usize,
    pub tests_failed: usize,
    /// `pass` when every test that ran passed, else `fail`.
    pub verdict: Verdict,
}

impl Report {
    /// True when every test that ran passed.
    pub fn all_passed(&self) -> bool {
        self.verdict == Verdict::Pass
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
            "bits: {}  lanes: {}  cycles: {}  keep_p: {}  alpha: {}",
            self.bits, self.lanes, self.cycles, self.keep_p, self.alpha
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
            "{:<26} {:>10} {:>16} {:>8} {:>12}  {:<7} note",
            "test", "statistic", "value", "dof", "p_value", "verdict"
        );
        for t in &self.tests {
            let verdict = match t.verdict {
                Verdict::Pass => "pass",
                Verdict::Fail => "FAIL",
                Verdict::Skipped => "skipped",
            };
            let dof = t.dof.map(|d| format!("{d}")).unwrap_or_else(|| "-".into());
            let (stat, p) = match t.p_value {
                Some(p) => (format!("{:.6}", t.statistic), format!("{p:.6}")),
                None => ("-".into(), "-".into()),
            };
            let _ = writeln!(
                s,
                "{:<26} {:>10} {:>16} {:>8} {:>12}  {:<7} {}",
                t.name, t.statistic_name, stat, dof, p, verdict, t.note
            );
        }
        let _ = writeln!(
            s,
            "summary: {} ({} of {} tests failed at alpha = {})",
            if self.all_passed() { "PASS" } else { "FAIL" },
            self.tests_failed,
            self.tests_run,
            self.alpha
        );
        s
    }
}

/// Run the whole battery on `n_bits` cycle-major bits of `words` from `lanes` lanes
/// (bit t·L + i = lane i at cycle t), against keep probability `keep_p`, at level `alpha`.
pub fn analyze(
    source: &str,
    words: &[u64],
    n_bits: u64,
    lanes: u32,
    keep_p: f64,
    alpha: f64,
) -> Result<Report> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(Error::out_of_range("alpha", alpha, "(0, 1)"));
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
    let tests_run = tests.iter().filter(|t| t.verdict != Verdict::Skipped).count();
    let tests_failed = tests.iter().filter(|t| t.verdict == Verdict::Fail).count();
    Ok(Report {
        source: source.to_string(),
        bits: n_bits,
        lanes,
        cycles,
        keep_p,
        alpha,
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
        verdict: if tests_failed == 0 {
            Verdict::Pass
        } else {
            Verdict::Fail
        },
    })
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
