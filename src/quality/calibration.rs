//! Calibration of the battery: its false-failure rates over many streams of a perfect source,
//! test by test and family-wise, against the bound each must stay within (α plus three
//! binomial standard deviations), and its detection power against a flawed source: the
//! bits it needs before it says FAIL.

use super::battery::Report;
use super::verdict::Verdict;
use crate::error::{Error, Result};
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// One test's false-failure rate over the calibration runs.
#[derive(Debug, Clone, Serialize)]
pub struct TestRate {
    pub name: &'static str,
    /// Streams on which the test ran.
    pub runs: u64,
    /// Streams on which its own p-value was below α.
    pub below_alpha: u64,
    pub rate: f64,
    /// Streams with the p-value below α/10 (the deep tail that Holm's first steps use).
    pub below_alpha_tenth: u64,
    /// α + 3·√(α(1 − α)/runs).
    pub bound: f64,
    pub within_bound: bool,
}

/// The table of a calibration.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationTable {
    pub source: String,
    pub keep_p: f64,
    pub lanes: u32,
    pub bits_per_stream: u64,
    pub streams: u64,
    pub first_seed: u64,
    pub alpha: f64,
    pub weak: f64,
    pub tests: Vec<TestRate>,
    /// Streams the battery failed (family-wise, Holm) and called weak.
    pub battery_fail: u64,
    pub battery_weak: u64,
    pub battery_fail_rate: f64,
    pub battery_weak_rate: f64,
    /// The family-wise bound: α + 3 binomial standard deviations.
    pub battery_bound: f64,
    pub battery_within_bound: bool,
    /// Streams with at least one test below α unadjusted (what a per-test verdict would say).
    pub any_unadjusted: u64,
    pub any_unadjusted_rate: f64,
}

/// The battery on streams `first` … `first + streams − 1`, `jobs` at a time; `report(seed)`
/// makes one stream and analyses it. The reports come back in seed order, so the table does
/// not depend on `jobs`; the first error (in seed order) is returned.
pub fn run_streams(
    first: u64,
    streams: u64,
    jobs: usize,
    report: impl Fn(u64) -> Result<Report> + Sync,
) -> Result<Vec<Report>> {
    let slots: Vec<Mutex<Option<Result<Report>>>> = (0..streams).map(|_| Mutex::new(None)).collect();
    let next = AtomicU64::new(0);
    std::thread::scope(|sc| {
        for _ in 0..jobs.max(1) {
            sc.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= streams {
                        break;
                    }
                    let r = report(first + i);
                    *slots[i as usize].lock().expect("slot") = Some(r);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|s| {
            s.into_inner()
                .expect("slot")
                .unwrap_or_else(|| Err(Error::internal("a calibration stream did not run")))
        })
        .collect()
}

/// α + 3 standard deviations of a binomial rate over `n` trials.
pub fn rate_bound(alpha: f64, n: u64) -> f64 {
    alpha + 3.0 * (alpha * (1.0 - alpha) / n.max(1) as f64).sqrt()
}

/// Tabulate `reports` (one per stream, all of the same source settings).
pub fn tabulate(source: &str, first_seed: u64, reports: &[Report]) -> CalibrationTable {
    let first = &reports[0];
    let alpha = first.alpha;
    let mut tests: Vec<TestRate> = first
        .tests
        .iter()
        .map(|t| TestRate {
            name: t.name,
            runs: 0,
            below_alpha: 0,
            rate: 0.0,
            below_alpha_tenth: 0,
            bound: 0.0,
            within_bound: true,
        })
        .collect();
    let (mut fail, mut weak, mut any) = (0u64, 0u64, 0u64);
    for r in reports {
        for (acc, t) in tests.iter_mut().zip(&r.tests) {
            if let Some(p) = t.p_value {
                acc.runs += 1;
                acc.below_alpha += u64::from(!(p >= alpha));
                acc.below_alpha_tenth += u64::from(!(p >= alpha / 10.0));
            }
        }
        fail += u64::from(r.verdict == Verdict::Fail);
        weak += u64::from(r.verdict == Verdict::Weak);
        any += u64::from(r.tests_below_alpha_unadjusted > 0);
    }
    for t in &mut tests {
        t.rate = t.below_alpha as f64 / t.runs.max(1) as f64;
        t.bound = rate_bound(alpha, t.runs);
        t.within_bound = t.rate <= t.bound;
    }
    tests.retain(|t| t.runs > 0);
    let n = reports.len() as u64;
    let bound = rate_bound(alpha, n);
    CalibrationTable {
        source: source.to_string(),
        keep_p: first.keep_p,
        lanes: first.lanes,
        bits_per_stream: first.bits,
        streams: n,
        first_seed,
        alpha,
        weak: first.weak,
        tests,
        battery_fail: fail,
        battery_weak: weak,
        battery_fail_rate: fail as f64 / n as f64,
        battery_weak_rate: weak as f64 / n as f64,
        battery_bound: bound,
        battery_within_bound: (fail as f64 / n as f64) <= bound,
        any_unadjusted: any,
        any_unadjusted_rate: any as f64 / n as f64,
    }
}

/// Every test's p-value and Holm-adjusted p-value per stream, as CSV (`seed,test,p_value,p_holm`;
/// stream i has seed `first_seed + i`), what `psoc masks calibrate --pvalues` writes.
pub fn pvalues_csv(first_seed: u64, reports: &[Report]) -> String {
    let mut csv = String::from("seed,test,p_value,p_holm\n");
    for (i, r) in reports.iter().enumerate() {
        for t in &r.tests {
            if let (Some(pv), Some(pa)) = (t.p_value, t.p_adjusted) {
                csv += &format!("{},{},{pv:e},{pa:e}\n", first_seed + i as u64, t.name);
            }
        }
    }
    csv
}

impl CalibrationTable {
    /// Passed when the battery and every test stay within their false-failure bounds; else a
    /// failed test (exit 3) naming what went over.
    pub fn verdict(&self) -> Result<()> {
        let over: Vec<&str> = self
            .tests
            .iter()
            .filter(|t| !t.within_bound)
            .map(|t| t.name)
            .collect();
        if self.battery_within_bound && over.is_empty() {
            return Ok(());
        }
        Err(Error {
            field: None,
            kind: crate::error::ErrorKind::TestFailed,
            message: format!(
                "false-failure rates above their bounds: {}{}",
                if self.battery_within_bound {
                    ""
                } else {
                    "the battery; "
                },
                over.join(", ")
            ),
        })
    }

    /// The human table.
    pub fn render_text(&self) -> String {
        let mut s = format!(
            "calibration: {} at keep p {}, {} lanes, {} streams of {} bits (seeds {}…{}), alpha {}, weak below {}\n",
            self.source,
            self.keep_p,
            self.lanes,
            self.streams,
            self.bits_per_stream,
            self.first_seed,
            self.first_seed + self.streams - 1,
            self.alpha,
            self.weak
        );
        s += &format!(
            "{:<26} {:>6} {:>8} {:>9} {:>9}  ok  {:>10}\n",
            "test", "runs", "p<alpha", "rate", "bound", "p<alpha/10"
        );
        for t in &self.tests {
            s += &format!(
                "{:<26} {:>6} {:>8} {:>9.4} {:>9.4}  {:<3} {:>10}\n",
                t.name,
                t.runs,
                t.below_alpha,
                t.rate,
                t.bound,
                if t.within_bound { "yes" } else { "NO" },
                t.below_alpha_tenth
            );
        }
        s += &format!(
            "battery FAIL (Holm): {} of {} = {:.4} (bound {:.4}: {}); WEAK {} = {:.4}; any test below alpha unadjusted: {} = {:.4}\n",
            self.battery_fail,
            self.streams,
            self.battery_fail_rate,
            self.battery_bound,
            if self.battery_within_bound {
                "within"
            } else {
                "EXCEEDED"
            },
            self.battery_weak,
            self.battery_weak_rate,
            self.any_unadjusted,
            self.any_unadjusted_rate
        );
        s
    }
}

/// The outcome of a detection search: at doubling bit counts, the battery on `seeds` streams
/// of the source, until the share of streams it fails reaches the power asked for.
#[derive(Debug, Clone, Serialize)]
pub struct Detection {
    pub source: String,
    pub keep_p: f64,
    pub first_seed: u64,
    pub seeds: u64,
    pub alpha: f64,
    /// Share of streams that must fail for detection.
    pub power: f64,
    pub steps: Vec<DetectionStep>,
    /// The first size at which that share failed, if any.
    pub detected_at_bits: Option<u64>,
}

/// The battery on every stream at one size.
#[derive(Debug, Clone, Serialize)]
pub struct DetectionStep {
    pub bits: u64,
    /// Streams the battery failed (family-wise), of `seeds`.
    pub failed_streams: u64,
    pub share: f64,
    /// Tests that failed, with the number of streams each failed on, most first.
    pub failing_tests: Vec<(&'static str, u64)>,
}

impl DetectionStep {
    /// Summarise the reports of one size.
    pub fn of(bits: u64, reports: &[Report]) -> DetectionStep {
        let mut counts: Vec<(&'static str, u64)> = Vec::new();
        for r in reports {
            for t in r.tests.iter().filter(|t| t.verdict == Verdict::Fail) {
                match counts.iter_mut().find(|(n, _)| *n == t.name) {
                    Some((_, c)) => *c += 1,
                    None => counts.push((t.name, 1)),
                }
            }
        }
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
        let failed = reports.iter().filter(|r| r.verdict == Verdict::Fail).count() as u64;
        DetectionStep {
            bits,
            failed_streams: failed,
            share: failed as f64 / reports.len().max(1) as f64,
            failing_tests: counts,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_does_not_depend_on_the_number_of_threads() {
        // 12 streams of 2^14 bits of Bernoulli(0.8), seeds 1..=12, with 1 and with 3 threads.
        let make = |seed: u64| {
            let mut src = crate::rng::bernoulli::BernoulliWords::new(0.8, 16, seed)?;
            let mut w = vec![0u64; 256];
            src.fill(&mut w);
            crate::quality::analyze(
                "t",
                &w,
                1 << 14,
                1,
                src.quantized_p(),
                crate::quality::alpha::Alpha::constant(0.01).into(),
            )
        };
        let one = tabulate("t", 1, &run_streams(1, 12, 1, make).unwrap());
        let three = tabulate("t", 1, &run_streams(1, 12, 3, make).unwrap());
        assert_eq!(
            serde_json::to_string(&one).unwrap(),
            serde_json::to_string(&three).unwrap()
        );
        assert_eq!(one.streams, 12);
    }

    #[test]
    fn the_bound_is_alpha_plus_three_sigma() {
        // α = 0.01, n = 1000: 0.01 + 3·√(0.0099/1000) = 0.019439.
        assert!((rate_bound(0.01, 1000) - 0.019439).abs() < 1e-6);
    }
}

/// What a detection search asks: `seeds` streams from `first_seed` tested at 2^k multiples of
/// the lane count from `from_bits` to `max_bits`, until at least a share `power` of them fail.
#[derive(Debug, Clone, Copy)]
pub struct DetectionPlan {
    pub first_seed: u64,
    pub seeds: u64,
    pub power: f64,
    pub from_bits: u64,
    pub max_bits: u64,
    pub alpha: super::alpha::Alpha,
}

impl DetectionPlan {
    /// Seeds in [1, 1000], power in (0, 1], 1 ≤ from ≤ max ≤ 2^31.
    pub fn check(&self) -> Result<()> {
        if !(1..=1000).contains(&self.seeds) {
            return Err(Error::out_of_range("seeds", self.seeds, "[1, 1000]"));
        }
        if !(self.power > 0.0 && self.power <= 1.0) {
            return Err(Error::out_of_range("power", self.power, "(0, 1]"));
        }
        let (from, max) = (self.from_bits, self.max_bits);
        if !(1..=super::battery::MAX_BITS).contains(&max) || from == 0 || from > max {
            return Err(Error::out_of_range(
                "from_bits",
                format!("{from} (max_bits {max})"),
                &format!("1 ≤ from_bits ≤ max_bits ≤ 2^31 = {}", super::battery::MAX_BITS),
            ));
        }
        Ok(())
    }
}

/// The bits a source needs before the battery catches it: the battery `battery(seed, bits)` on
/// each stream at doubling lengths (whole cycles of `lanes`), each step handed to `on_step` as
/// it is done, until a share `plan.power` of the streams fail or `plan.max_bits` is passed.
pub fn detect(
    source: &str,
    keep_p: f64,
    lanes: u32,
    plan: &DetectionPlan,
    battery: impl Fn(u64, u64) -> Result<Report>,
    on_step: &mut dyn FnMut(&DetectionStep),
) -> Result<Detection> {
    plan.check()?;
    let lanes = u64::from(lanes);
    let mut steps = Vec::new();
    let mut detected = None;
    let mut n = plan.from_bits.div_ceil(lanes) * lanes;
    while n <= plan.max_bits {
        let reports = (0..plan.seeds)
            .map(|i| battery(plan.first_seed + i, n))
            .collect::<Result<Vec<_>>>()?;
        let step = DetectionStep::of(n, &reports);
        on_step(&step);
        let hit = step.share >= plan.power;
        steps.push(step);
        if hit {
            detected = Some(n);
            break;
        }
        n *= 2;
    }
    Ok(Detection {
        source: source.to_string(),
        keep_p,
        first_seed: plan.first_seed,
        seeds: plan.seeds,
        alpha: plan.alpha.get(),
        power: plan.power,
        steps,
        detected_at_bits: detected,
    })
}
