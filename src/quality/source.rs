//! The battery on a mask source opened from its [`OpenSpec`]: one stream or a trace (`psoc
//! masks analyze`), many seeds of it (`psoc masks calibrate`), doubling lengths until it is
//! caught (`psoc masks power`).

use super::alpha::Alpha;
use super::battery::{MAX_BITS, Report, analyze, analyze_trace, analyze_with, default_weak};
use super::calibration::{self, CalibrationTable, Detection, DetectionPlan, DetectionStep};
use crate::error::{Error, ErrorKind, Result};
use crate::hw::KeepP;
use crate::mask::open::{OpenSpec, check_bits, open_source};
use crate::report::{pretty_json, write_atomic};
use std::path::{Path, PathBuf};

/// Default number of bits `analyze` draws from a source (2^20).
pub const DEFAULT_ANALYZE_BITS: u64 = 1 << 20;

/// What `psoc masks analyze` judges: a recorded trace (at its own keep p unless one is given),
/// or bits drawn from a source.
#[derive(Debug, Clone)]
pub enum Input<'a> {
    Trace(&'a Path, Option<KeepP>),
    Source(OpenSpec),
}

/// The battery on `input` at level `alpha`; `bits` (default 2^20) are drawn from a source,
/// `weak` (default 5·α, in [α, 1]) is the threshold of a WEAK verdict.
pub fn analyze_input(input: Input, bits: Option<u64>, alpha: Alpha, weak: Option<f64>) -> Result<Report> {
    let (level, alpha) = (alpha.into(), alpha.get());
    let weak = weak.unwrap_or_else(|| default_weak(alpha));
    if !(weak >= alpha && weak <= 1.0) {
        return Err(Error::out_of_range(
            "weak",
            weak,
            &format!("[alpha = {alpha}, 1]"),
        ));
    }
    match input {
        Input::Trace(path, keep) => analyze_trace(path, keep, level, weak),
        Input::Source(spec) => {
            let mut s = open_source(&spec)?;
            let n = bits.unwrap_or(DEFAULT_ANALYZE_BITS);
            check_bits(n, s.lanes, MAX_BITS, "analyze")?;
            let words = super::bits::draw(s.source.as_mut(), n)?;
            let src = format!("{} (seed {})", s.header.arch_name, spec.seed);
            analyze_with(&src, &words, n, s.lanes, s.source.keep_p(), level, weak)
        }
    }
}

/// A report's outcome: an error of kind TestFailed when a test failed family-wise.
pub fn verdict(report: &Report) -> Result<()> {
    if report.all_passed() {
        return Ok(());
    }
    Err(Error {
        field: None,
        kind: ErrorKind::TestFailed,
        message: format!(
            "{} of {} tests failed family-wise (Holm) at alpha = {}",
            report.tests_failed, report.tests_run, report.alpha
        ),
    })
}

/// The battery on `bits` bits of the stream `seed` of `spec`'s source.
pub fn battery_at(spec: &OpenSpec, seed: u64, bits: u64, alpha: Alpha) -> Result<Report> {
    let mut s = open_source(&OpenSpec { seed, ..spec.clone() })?;
    check_bits(bits, s.lanes, MAX_BITS, "battery")?;
    let words = super::bits::draw(s.source.as_mut(), bits)?;
    let src = format!("{} (seed {seed})", s.header.arch_name);
    analyze(&src, &words, bits, s.lanes, s.source.keep_p(), alpha.into())
}

/// What `psoc masks calibrate` asks: `streams` streams of `bits` bits from the spec's seed on,
/// at level `alpha`, on `jobs` threads; the table as JSON into `out`, every stream's p-values as
/// CSV into `pvalues`.
#[derive(Debug, Clone)]
pub struct CalibrateSettings {
    pub bits: u64,
    pub streams: u64,
    pub alpha: Alpha,
    pub jobs: usize,
    pub out: Option<PathBuf>,
    pub pvalues: Option<PathBuf>,
}

/// The battery's false-failure rates on `spec`'s source, its files written; returns the table
/// and its JSON text.
pub fn calibrate(spec: &OpenSpec, s: &CalibrateSettings) -> Result<(CalibrationTable, String)> {
    // Fail on a bad source before starting threads.
    let name = open_source(spec)?.header.arch_name;
    let first = spec.seed;
    let reports = calibration::run_streams(first, s.streams, s.jobs, |seed| {
        battery_at(spec, seed, s.bits, s.alpha)
    })?;
    let table = calibration::tabulate(&name, first, &reports);
    if let Some(p) = &s.pvalues {
        write_atomic(p, calibration::pvalues_csv(first, &reports).as_bytes())?;
    }
    let text = pretty_json(&table)?;
    if let Some(p) = &s.out {
        write_atomic(p, text.as_bytes())?;
    }
    Ok((table, text))
}

/// The bits the battery needs to catch `spec`'s source (`plan.first_seed` is its seed); each
/// step is handed to `on_step` as it is done.
pub fn detect_source(
    spec: &OpenSpec,
    plan: &DetectionPlan,
    on_step: &mut dyn FnMut(&DetectionStep),
) -> Result<Detection> {
    plan.check()?;
    let s = open_source(spec)?;
    let battery = |seed, n| battery_at(spec, seed, n, plan.alpha);
    let (name, keep_p) = (&s.header.arch_name, s.source.keep_p());
    calibration::detect(name, keep_p, s.lanes, plan, battery, on_step)
}

impl DetectionStep {
    /// The step as a line of `psoc masks power`'s table, of `seeds` streams.
    pub fn line(&self, seeds: u64) -> String {
        let tests: Vec<String> = self
            .failing_tests
            .iter()
            .map(|(t, c)| format!("{t} ({c})"))
            .collect();
        format!(
            "{:>12} bits: {} of {} streams fail  {}",
            self.bits,
            self.failed_streams,
            seeds,
            tests.join(", ")
        )
    }
}

impl Detection {
    /// The search's last line: where the source was caught, or how far it was not.
    pub fn conclusion(&self, max_bits: u64) -> String {
        match self.detected_at_bits {
            Some(b) => format!(
                "detected at {b} bits (≥ {} of {} streams fail)",
                self.power, self.seeds
            ),
            None => format!("not detected up to {max_bits} bits"),
        }
    }
}
