//! Non-ideality tolerance (`psoc sweep report --study tolerance`, studies 2 and 4).
//!
//! Each setting of the report is placed by the non-ideality its architecture's switches have
//! (AR(1) correlation ρ, common-mode fraction, lane offset σ; `none` when all are zero, `ideal`
//! for the ideal source), and given two verdicts:
//!
//! * the battery's, on bits drawn from the recorded architecture at the runs' keep rate
//!   ([`crate::quality::analyze`], family-wise at α), with the tests that fail and the spread
//!   of the lanes' measured keep rates;
//! * learning's, from the report: *told apart* when the Holm-adjusted Welch p-value against
//!   the control (the ideal masks) is below the report's α, else *not told apart* (with the
//!   smallest difference the seeds could have told, Δ80).
//!
//! Per kind, the finding is the largest level learning does not tell from the control and the
//! smallest it does; then the battery's verdicts against learning's, as a table.

use super::recorded::Recorded;
use super::report::{Report, Setting};
use crate::error::{Error, Result};
use crate::mask::{Hardware, Ideal, MaskSource, StreamId};
use crate::quality::{self, Alpha, Verdict};
use crate::report::plot::{BarPanel, BarPoint, BarSeries, Corner, XScale, error_bars_svg};
use crate::report::{csv_line, csv_num, eng_sig};
use crate::stats::Interval;
use serde::Serialize;

/// Bits the battery draws per setting by default (2²⁰, the size of the committed
/// `results/tolerance-battery/` reports).
pub const DEFAULT_BATTERY_BITS: u64 = 1 << 20;
/// The battery's family-wise significance level by default (`psoc masks analyze`'s).
pub const DEFAULT_BATTERY_ALPHA: Alpha = Alpha::constant(0.01);
/// Streams the battery tests per setting by default.
pub const DEFAULT_BATTERY_STREAMS: usize = 5;

/// Which non-ideality a setting's switches have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// The ideal software source (the control).
    Ideal,
    /// Hardware with every non-ideality at zero: level 0 of every kind.
    None,
    /// AR(1) noise at the clock; level ρ.
    Correlation,
    /// Noise shared by all lanes; level the shared fraction of the variance.
    CommonMode,
    /// Per-lane threshold offsets; level σ, V.
    Offset,
    /// More than one non-ideality on at once (no single level).
    Mixed,
    /// Masks that are not from a PCMOS switch array (an LFSR, a software generator, a trace).
    Other,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Ideal => "ideal source",
            Kind::None => "none",
            Kind::Correlation => "AR(1) correlation ρ",
            Kind::CommonMode => "common-mode fraction",
            Kind::Offset => "lane offset σ (V)",
            Kind::Mixed => "several at once",
            Kind::Other => "not a PCMOS array",
        }
    }
}

/// The battery's view of one setting's masks, over several streams: one stream's verdict fails
/// a perfect source with probability up to ≈ 1.6 % (`docs/quality.md`, calibration), so the
/// verdict is FAIL when a majority of the streams fail (for 5 streams of a perfect source
/// ≈ 4·10⁻⁵), WEAK when some but not a majority fail, PASS when none does.
#[derive(Debug, Clone, Serialize)]
pub struct BatteryView {
    pub verdict: Verdict,
    /// Bits per stream.
    pub bits: u64,
    pub lanes: u32,
    /// The battery's family-wise α per stream.
    pub alpha: f64,
    /// The streams' seeds.
    pub seeds: Vec<u64>,
    /// Streams whose battery failed.
    pub streams_failed: usize,
    /// Per test that failed (family-wise) in at least one stream: its name and the number of
    /// streams it failed in, most first.
    pub test_failures: Vec<(String, usize)>,
    /// Pooled keep rate of the first stream.
    pub pooled_keep_rate: f64,
    /// Smallest and largest measured keep rate over the lanes of the first stream (its pooled
    /// rate for one lane).
    pub lane_keep_min: f64,
    pub lane_keep_max: f64,
}

impl BatteryView {
    /// The tests that failed in a majority of the streams.
    pub fn failed_by_majority(&self) -> Vec<&str> {
        self.test_failures
            .iter()
            .filter(|(_, k)| 2 * k > self.seeds.len())
            .map(|(t, _)| t.as_str())
            .collect()
    }
}

/// Learning's verdict against the control.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Learning {
    Control,
    /// Holm-adjusted p below α: the seeds tell this setting's return from the control's.
    ToldApart,
    NotToldApart,
    /// No test (fewer than two finished runs on a side).
    Untested,
}

/// One setting in the tolerance table.
#[derive(Debug, Clone, Serialize)]
pub struct Level {
    pub label: String,
    pub architecture: String,
    pub kind: Kind,
    /// ρ, the common-mode fraction or σ in V; 0 for `none`, NaN for the others.
    pub level: f64,
    /// The level as an architect reads it (with the noise bandwidth behind ρ).
    pub level_text: String,
    pub battery: BatteryView,
    pub final_return: Interval,
    pub diff_vs_control: Option<f64>,
    /// 95% interval of the difference (Welch): the harm or gain the seeds cannot exclude.
    pub diff_ci95: Option<(f64, f64)>,
    pub p_holm: Option<f64>,
    pub detectable_diff: Option<f64>,
    pub learning: Learning,
    pub acting_energy_per_epoch_j: f64,
    pub mask_energy_per_epoch_j: f64,
}

/// Per kind: where learning starts to tell the masks from ideal ones.
#[derive(Debug, Clone, Serialize)]
pub struct Finding {
    pub kind: Kind,
    /// Levels tested, ascending, with `none` as level 0.
    pub levels: Vec<f64>,
    /// Largest level not told apart from the control; absent if every level was told apart.
    pub largest_not_told_apart: Option<f64>,
    /// Smallest level told apart; absent if none was.
    pub smallest_told_apart: Option<f64>,
    /// Whether every level below the smallest told apart is not told apart (a clean threshold).
    pub monotone: bool,
}

/// The study.
#[derive(Debug, Clone, Serialize)]
pub struct Tolerance {
    pub column: String,
    pub last_epochs: usize,
    /// The learning tests' α (the report's).
    pub alpha: f64,
    pub control: Option<String>,
    pub levels: Vec<Level>,
    pub findings: Vec<Finding>,
    /// Counts of (battery verdict, learning verdict) over the non-control settings:
    /// rows pass / weak / fail, columns told apart / not told apart.
    pub crosstab: [[usize; 2]; 3],
}

/// The kind and level of a recorded setting's masks.
fn classify(rec: &Recorded) -> Result<(Kind, f64, String)> {
    if !rec.hardware_masks() {
        let k = if rec.cfg.masks.is_ideal() {
            Kind::Ideal
        } else {
            Kind::Other
        };
        return Ok((k, f64::NAN, rec.cfg.masks.to_string()));
    }
    let Some(pcmos) = rec.model.mask_generator.pcmos() else {
        return Ok((Kind::Other, f64::NAN, rec.model.name.clone()));
    };
    let r = crate::chip::resolved::resolve(&rec.model, Some(rec.cfg.keep.get()))?;
    let p = r
        .pcmos
        .ok_or_else(|| Error::internal("a PCMOS generator resolved without its PCMOS terms"))?;
    let on = [
        p.temporal_correlation,
        p.common_mode_fraction > 0.0,
        p.offset_sigma_v > 0.0,
    ];
    Ok(match on.iter().filter(|&&b| b).count() {
        0 => (Kind::None, 0.0, "0".into()),
        1 if on[0] => {
            let b = pcmos.noise.bandwidth_hz;
            (
                Kind::Correlation,
                p.rho,
                format!("ρ = {:.3} (B = {})", p.rho, eng_sig(b, "Hz", 3)),
            )
        }
        1 if on[1] => (
            Kind::CommonMode,
            p.common_mode_fraction,
            format!("{}", p.common_mode_fraction),
        ),
        1 => (
            Kind::Offset,
            p.offset_sigma_v,
            format!("σ = {}", eng_sig(p.offset_sigma_v, "V", 3)),
        ),
        _ => (Kind::Mixed, f64::NAN, "several".into()),
    })
}

/// The battery on `bits` bits of the setting's masks, one stream per seed of `seeds`.
fn battery(rec: &Recorded, bits: u64, alpha: Alpha, seeds: &[u64]) -> Result<BatteryView> {
    if let crate::mask::SourceSpec::Trace { path: p, .. } = rec.cfg.mask_spec() {
        // A trace is one fixed stream, not a source to draw seeded streams from.
        return Err(Error::bad_input(format!(
            "masks `trace:{}`: the tolerance study draws seeded streams from an architecture or \
             the ideal source; test a trace with `psoc masks analyze {}`",
            p.display(),
            p.display()
        )));
    }
    let mut reports = Vec::new();
    let mut lanes = 1;
    let mut n_bits = bits;
    for &seed in seeds {
        let mut src: Box<dyn MaskSource> = if rec.hardware_masks() {
            let hw = Hardware::new(&rec.model, Some(rec.cfg.keep), seed)?;
            lanes = hw.lanes();
            Box::new(hw)
        } else {
            Box::new(Ideal::with_stream(
                rec.cfg.keep,
                crate::rng::bernoulli::DEFAULT_PRECISION_BITS,
                seed,
                StreamId::default(),
            )?)
        };
        n_bits = bits - bits % u64::from(lanes);
        let words = quality::bits::draw(src.as_mut(), n_bits)?;
        reports.push(quality::analyze(
            &format!("{} (seed {seed})", rec.model_file),
            &words,
            n_bits,
            lanes,
            src.keep_p(),
            alpha.into(),
        )?);
    }
    let first = reports
        .first()
        .ok_or_else(|| Error::out_of_range("battery_streams", 0, "[1, 100]"))?;
    let mut test_failures: Vec<(String, usize)> = Vec::new();
    for t in reports
        .iter()
        .flat_map(|r| r.tests.iter())
        .filter(|t| t.verdict == Verdict::Fail)
    {
        match test_failures.iter_mut().find(|(n, _)| n == t.name) {
            Some((_, k)) => *k += 1,
            None => test_failures.push((t.name.to_string(), 1)),
        }
    }
    // Stable: ties keep the battery's order of tests.
    test_failures.sort_by_key(|t| std::cmp::Reverse(t.1));
    let streams_failed = reports.iter().filter(|r| !r.all_passed()).count();
    let lane_rates: Vec<f64> = first
        .test("per_lane_bias")
        .and_then(|t| t.detail.get("lane_keep_rate"))
        .and_then(|v| v.as_array())
        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
        .unwrap_or_default();
    let (lo, hi) = if lane_rates.is_empty() {
        (first.keep_rate, first.keep_rate)
    } else {
        lane_rates
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    Ok(BatteryView {
        verdict: if 2 * streams_failed > seeds.len() {
            Verdict::Fail
        } else if streams_failed > 0 {
            Verdict::Weak
        } else {
            Verdict::Pass
        },
        bits: n_bits,
        lanes,
        alpha: alpha.get(),
        seeds: seeds.to_vec(),
        streams_failed,
        test_failures,
        pooled_keep_rate: first.keep_rate,
        lane_keep_min: lo,
        lane_keep_max: hi,
    })
}

/// Per kind, the levels learning tells from the control and those it does not.
pub fn findings(levels: &[Level]) -> Vec<Finding> {
    let zero: Vec<&Level> = levels.iter().filter(|l| l.kind == Kind::None).collect();
    [Kind::Correlation, Kind::CommonMode, Kind::Offset]
        .into_iter()
        .filter_map(|kind| {
            let mut at: Vec<(f64, Learning)> = levels
                .iter()
                .filter(|l| l.kind == kind)
                .chain(zero.iter().copied())
                .filter(|l| matches!(l.learning, Learning::ToldApart | Learning::NotToldApart))
                .map(|l| (l.level, l.learning))
                .collect();
            if at.iter().all(|(lv, _)| *lv == 0.0) {
                return None;
            }
            at.sort_by(|a, b| a.0.total_cmp(&b.0));
            let told = |w: Learning| at.iter().filter(move |(_, l)| *l == w).map(|(v, _)| *v);
            let smallest = told(Learning::ToldApart).reduce(f64::min);
            Some(Finding {
                kind,
                levels: at.iter().map(|(v, _)| *v).collect(),
                largest_not_told_apart: told(Learning::NotToldApart).reduce(f64::max),
                smallest_told_apart: smallest,
                monotone: match smallest {
                    None => true,
                    Some(s) => at.iter().all(|(v, l)| (*v < s) == (*l == Learning::NotToldApart)),
                },
            })
        })
        .collect()
}

/// Check the study's own arguments (before any report is written): bits per stream and the
/// number of streams (the battery's α is an [`Alpha`], checked where it was made).
pub fn check_args(bits: u64, streams: usize) -> Result<()> {
    if !(1..=100).contains(&streams) {
        return Err(Error::out_of_range("battery_streams", streams, "[1, 100]"));
    }
    if !(1024..=quality::MAX_BITS).contains(&bits) {
        return Err(Error::out_of_range(
            "battery_bits",
            bits,
            &format!("[1024, {}]", quality::MAX_BITS),
        ));
    }
    Ok(())
}

/// Build the study from a report and its settings (same order).
pub fn study(
    report: &Report,
    settings: &[Setting],
    bits: u64,
    alpha: Alpha,
    seeds: &[u64],
) -> Result<Tolerance> {
    check_args(bits, seeds.len())?;
    let mut levels = Vec::new();
    for (row, s) in report.rows.iter().zip(settings) {
        let Some(rec) = Recorded::of(s)? else {
            continue;
        };
        let (kind, level, level_text) = classify(&rec).map_err(|e| e.context(&s.label))?;
        let battery = battery(&rec, bits, alpha, seeds).map_err(|e| e.context(&s.label))?;
        let is_control = report.control.as_deref() == Some(row.label.as_str());
        let learning = match (is_control, row.p_holm) {
            (true, _) => Learning::Control,
            (false, Some(p)) if p.is_finite() => {
                if p < report.alpha {
                    Learning::ToldApart
                } else {
                    Learning::NotToldApart
                }
            }
            _ => Learning::Untested,
        };
        levels.push(Level {
            label: row.label.clone(),
            architecture: rec.model.name.clone(),
            kind,
            level,
            level_text,
            battery,
            final_return: row.final_value,
            diff_vs_control: row.vs_control.map(|w| w.diff),
            diff_ci95: row.vs_control.map(|w| w.diff_interval(report.alpha)),
            p_holm: row.p_holm,
            detectable_diff: row.detectable_diff,
            learning,
            acting_energy_per_epoch_j: row.acting_energy_per_epoch_j,
            mask_energy_per_epoch_j: row.mask_energy_per_epoch_j(),
        });
    }
    if levels.is_empty() {
        return Err(Error::in_field(
            "study",
            "tolerance: no setting has a finished run",
        ));
    }
    let mut crosstab = [[0usize; 2]; 3];
    for l in &levels {
        let r = match l.battery.verdict {
            Verdict::Fail => 2,
            Verdict::Weak => 1,
            _ => 0,
        };
        match l.learning {
            Learning::ToldApart => crosstab[r][0] += 1,
            Learning::NotToldApart => crosstab[r][1] += 1,
            _ => {}
        }
    }
    Ok(Tolerance {
        column: report.column.clone(),
        last_epochs: report.last_epochs,
        alpha: report.alpha,
        control: report.control.clone(),
        findings: findings(&levels),
        levels,
        crosstab,
    })
}

fn verdict_text(v: Verdict) -> &'static str {
    match v {
        Verdict::Pass => "PASS",
        Verdict::Weak => "WEAK",
        Verdict::Fail => "FAIL",
        Verdict::Skipped => "skipped",
    }
}

fn learning_text(l: Learning) -> &'static str {
    match l {
        Learning::Control => "control",
        Learning::ToldApart => "told apart",
        Learning::NotToldApart => "not told apart",
        Learning::Untested => "untested",
    }
}

fn level_value(kind: Kind, v: f64) -> String {
    match kind {
        Kind::Offset if v > 0.0 => eng_sig(v, "V", 3),
        _ => format!("{v:.3}"),
    }
}

impl Tolerance {
    /// The Markdown tables: per level, per kind, and battery against learning.
    pub fn markdown(&self) -> String {
        let b0 = self.levels.first().map(|l| &l.battery);
        let mut s = format!(
            "Final {} (mean of the last {} epochs per run; mean over seeds, 95% Student-t interval); \
             learning verdict: Welch against the control{}, Holm-corrected, told apart when p < {}. \
             Battery: {} streams of {} bits per setting (seeds {}), each family-wise at α = {} (Holm); \
             FAIL when a majority of the streams fail, WEAK when some do; the tests listed failed in \
             a majority of the streams (their count in brackets).\n\n",
            self.column,
            self.last_epochs,
            self.control
                .as_ref()
                .map(|c| format!(" `{c}`"))
                .unwrap_or_else(|| " (none given)".into()),
            self.alpha,
            b0.map_or(0, |b| b.seeds.len()),
            b0.map_or(0, |b| b.bits),
            b0.map_or(String::new(), |b| b
                .seeds
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")),
            b0.map_or(f64::NAN, |b| b.alpha),
        );
        s += "| setting | non-ideality | level | battery (streams failed) | tests that fail | lane keep rates (min – max) | final (95% CI) | Δ vs control (95% CI) | p (Holm) | Δ80 | learning | mask energy / epoch |\n";
        s += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for l in &self.levels {
            let f = &l.final_return;
            let b = &l.battery;
            let o = |x: Option<f64>, d: usize| match x {
                Some(v) if v.is_finite() => format!("{v:.d$}"),
                _ => "–".into(),
            };
            s += &format!(
                "| {} | {} | {} | {} ({}/{}) | {} | {:.4} – {:.4} | {:.1} [{:.1}, {:.1}] | {} | {} | {} | {} | {} |\n",
                l.label,
                l.kind.name(),
                l.level_text,
                verdict_text(b.verdict),
                b.streams_failed,
                b.seeds.len(),
                {
                    let m: Vec<String> = b
                        .test_failures
                        .iter()
                        .filter(|(_, k)| 2 * k > b.seeds.len())
                        .map(|(t, k)| format!("`{t}` ({k})"))
                        .collect();
                    if m.is_empty() { "—".into() } else { m.join(", ") }
                },
                b.lane_keep_min,
                b.lane_keep_max,
                f.mean,
                f.lo(),
                f.hi(),
                match (l.diff_vs_control, l.diff_ci95) {
                    (Some(d), Some((a, b))) if d.is_finite() => format!("{d:.1} [{a:.1}, {b:.1}]"),
                    _ => "–".into(),
                },
                o(l.p_holm, 4),
                o(l.detectable_diff, 1),
                learning_text(l.learning),
                if l.mask_energy_per_epoch_j.is_finite() {
                    eng_sig(l.mask_energy_per_epoch_j, "J", 4)
                } else {
                    "–".into()
                },
            );
        }
        s += "\n| non-ideality | levels tested (none = 0) | largest level not told apart | smallest level told apart | clean threshold |\n|---|---|---|---|---|\n";
        for f in &self.findings {
            let opt = |x: Option<f64>, none: &str| x.map_or(none.to_string(), |v| level_value(f.kind, v));
            s += &format!(
                "| {} | {} | {} | {} | {} |\n",
                f.kind.name(),
                f.levels
                    .iter()
                    .map(|&v| level_value(f.kind, v))
                    .collect::<Vec<_>>()
                    .join(", "),
                opt(f.largest_not_told_apart, "— (every level told apart)"),
                opt(f.smallest_told_apart, "— (none told apart)"),
                if f.monotone {
                    "yes"
                } else {
                    "no: levels interleave"
                },
            );
        }
        let c = &self.crosstab;
        s += &format!(
            "\n| battery verdict | learning: told apart | learning: not told apart |\n|---|---|---|\n\
             | PASS | {} | {} |\n| WEAK | {} | {} |\n| FAIL | {} | {} |\n",
            c[0][0], c[0][1], c[1][0], c[1][1], c[2][0], c[2][1]
        );
        s
    }

    /// The CSV twin of the per-level table.
    pub fn csv(&self) -> String {
        let mut s = csv_line(&[
            "setting",
            "architecture",
            "kind",
            "level",
            "battery_verdict",
            "battery_streams",
            "battery_streams_failed",
            "battery_failed_tests_majority",
            "battery_bits_per_stream",
            "pooled_keep_rate",
            "lane_keep_rate_min",
            "lane_keep_rate_max",
            "n",
            "final_mean",
            "final_ci95_low",
            "final_ci95_high",
            "diff_vs_control",
            "diff_ci95_low",
            "diff_ci95_high",
            "p_holm",
            "detectable_diff_power80",
            "learning",
            "acting_energy_per_epoch_j",
            "mask_energy_per_epoch_j",
        ]);
        for l in &self.levels {
            let o = |x: Option<f64>| csv_num(x.filter(|v| v.is_finite()));
            let f = &l.final_return;
            let b = &l.battery;
            s += &csv_line(&[
                l.label.clone(),
                l.architecture.clone(),
                serde_json::to_value(l.kind)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default(),
                o(Some(l.level)),
                verdict_text(b.verdict).to_lowercase(),
                b.seeds.len().to_string(),
                b.streams_failed.to_string(),
                b.failed_by_majority().join(" "),
                b.bits.to_string(),
                o(Some(b.pooled_keep_rate)),
                o(Some(b.lane_keep_min)),
                o(Some(b.lane_keep_max)),
                f.n.to_string(),
                o(Some(f.mean)),
                o(Some(f.lo())),
                o(Some(f.hi())),
                o(l.diff_vs_control),
                o(l.diff_ci95.map(|c| c.0)),
                o(l.diff_ci95.map(|c| c.1)),
                o(l.p_holm),
                o(l.detectable_diff),
                learning_text(l.learning).replace(' ', "_"),
                o(Some(l.acting_energy_per_epoch_j)),
                o(Some(l.mask_energy_per_epoch_j)),
            ]);
        }
        s
    }

    /// One panel per kind with levels beyond zero: the final return (mean, 95% bar) against
    /// the level, `none` at level 0, the control's interval as a grey band; a ring marks a
    /// level the battery fails ([`error_bars_svg`]).
    pub fn svg(&self, title: &str) -> Result<String> {
        let finished = self.levels.iter().any(|l| l.final_return.mean.is_finite());
        if self.findings.is_empty() || !finished {
            return Err(Error::internal(
                "tolerance plot: no non-ideality with a level beyond zero and a finished run",
            ));
        }
        let reference = self
            .levels
            .iter()
            .find(|l| l.learning == Learning::Control)
            .map(|c| {
                let f = &c.final_return;
                let h = if f.half_width.is_finite() {
                    f.half_width
                } else {
                    0.0
                };
                ("ideal masks (95% CI)".to_string(), f.mean - h, f.mean + h)
            });
        let panels: Vec<BarPanel> = self
            .findings
            .iter()
            .map(|f| {
                // Offsets are levels in V, shown in mV.
                let (scale, x_desc) = match f.kind {
                    Kind::Offset => (1e3, "lane offset σ (mV)"),
                    k => (1.0, k.name()),
                };
                let points = self
                    .levels
                    .iter()
                    .filter(|l| l.kind == f.kind || l.kind == Kind::None)
                    .map(|l| BarPoint {
                        x: l.level * scale,
                        y: l.final_return.mean,
                        half_width: l.final_return.half_width,
                        emphasized: false,
                        ringed: l.battery.verdict == Verdict::Fail,
                        text: None,
                    })
                    .collect();
                BarPanel {
                    x_desc: x_desc.to_string(),
                    y_desc: format!("final {} (mean, 95% CI)", self.column),
                    x_scale: XScale::Linear,
                    reference: reference.clone(),
                    line: None,
                    series: vec![BarSeries {
                        name: "hardware masks".into(),
                        points,
                    }],
                    rings: Some("battery FAIL".into()),
                    legend_at: Corner::UpperRight,
                }
            })
            .collect();
        let width = (480 * panels.len() as u32).max(640);
        error_bars_svg(&panels, title, (width, 560)).map_err(|e| e.context("tolerance plot"))
    }
}

impl super::output::Study for Tolerance {
    fn stem(&self) -> &'static str {
        "tolerance"
    }

    fn heading(&self) -> &'static str {
        ": non-ideality tolerance"
    }

    fn markdown(&self) -> String {
        Tolerance::markdown(self)
    }

    fn csv(&self) -> String {
        Tolerance::csv(self)
    }

    fn figures(&self, title: &str) -> Result<Vec<(String, String)>> {
        Ok(vec![("tolerance.svg".into(), Tolerance::svg(self, title)?)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lv(kind: Kind, level: f64, learning: Learning) -> Level {
        Level {
            label: format!("{kind:?} {level}"),
            architecture: "a".into(),
            kind,
            level,
            level_text: String::new(),
            battery: BatteryView {
                verdict: Verdict::Pass,
                bits: 0,
                lanes: 1,
                alpha: 0.01,
                seeds: vec![1],
                streams_failed: 0,
                test_failures: vec![],
                pooled_keep_rate: 0.8,
                lane_keep_min: 0.8,
                lane_keep_max: 0.8,
            },
            final_return: crate::stats::t_interval(&[1.0, 2.0], 0.05),
            diff_vs_control: None,
            diff_ci95: None,
            p_holm: None,
            detectable_diff: None,
            learning,
            acting_energy_per_epoch_j: 0.0,
            mask_energy_per_epoch_j: 0.0,
        }
    }

    #[test]
    fn findings_name_the_threshold_and_see_interleaving() {
        use Learning::*;
        let levels = vec![
            lv(Kind::Ideal, f64::NAN, Control),
            lv(Kind::None, 0.0, NotToldApart),
            lv(Kind::Correlation, 0.3, NotToldApart),
            lv(Kind::Correlation, 0.5, ToldApart),
            lv(Kind::Correlation, 0.8, ToldApart),
            lv(Kind::Offset, 0.05, ToldApart),
            lv(Kind::Offset, 0.1, NotToldApart),
        ];
        let f = findings(&levels);
        assert_eq!(f.len(), 2, "common mode has no level beyond zero: {f:?}");
        assert_eq!(f[0].kind, Kind::Correlation);
        assert_eq!(f[0].levels, vec![0.0, 0.3, 0.5, 0.8]);
        assert_eq!(f[0].largest_not_told_apart, Some(0.3));
        assert_eq!(f[0].smallest_told_apart, Some(0.5));
        assert!(f[0].monotone);
        assert_eq!(f[1].kind, Kind::Offset);
        assert_eq!(f[1].largest_not_told_apart, Some(0.1));
        assert_eq!(f[1].smallest_told_apart, Some(0.05));
        assert!(!f[1].monotone, "0.1 not told apart above 0.05 told apart");
    }
}
