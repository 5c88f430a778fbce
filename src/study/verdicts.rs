//! The decision report (`decision.md|csv|json` beside a sweep's report): every setting's
//! scores under every metric, and each comparison with the control under the primary metric
//! ending *better*, *worse*, *equivalent within ±δ* or *inconclusive*.
//!
//! Per setting and metric (`final:10`, `auc`, `auc-half`; the primary first): the mean with
//! its 95% Student-t interval and the interquartile mean with its 95% stratified-bootstrap
//! interval (rliable's IQM; one task, so the strata are the setting's runs). Per comparison,
//! under the primary metric: d = mean − control mean with its 95% and 90% Welch intervals
//! (the 90% one is TOST's: inside ±δ means equivalent at α = 0.05), Welch's two-sided p, TOST's
//! p, the probability of improvement over the control P(X > Y) (rliable; the Mann–Whitney U
//! over n·m) with its 95% bootstrap interval, the power of the seeds at hand at δ, and the
//! verdict:
//! * a grid with a `decision` takes it from its looks ([`crate::sweep::looks`]): the family of all
//!   comparisons' hypotheses, Holm's procedure with Lan–DeMets boundaries;
//! * without one (`--metric`, `--delta` on any grid), from one look at all the seeds: the
//!   same procedure with a single look, which is Holm's correction over the family.

use super::report::{ALPHA, Setting, fixed, pval};
use crate::error::{Error, Result};
use crate::report::{csv_line, csv_num};
use crate::stats::sequential::{Family, Kind};
use crate::stats::spending::Spending;
use crate::stats::{self, mean_sd};
use crate::sweep::grid::Decision;
use crate::sweep::looks::{self, Looks, Verdict};
use crate::sweep::metric::Metric;
use crate::sweep::plan::Plan;
use serde::Serialize;

/// Bootstrap replications of the intervals by default (rliable's default for intervals).
pub const DEFAULT_BOOTSTRAP_REPS: usize = 50_000;

/// The metrics every decision report shows (the primary is put first).
pub const METRICS: [Metric; 3] = [Metric::Final(10), Metric::Auc, Metric::AucHalf];

/// One setting under one metric.
#[derive(Debug, Clone, Serialize)]
pub struct Scores {
    pub metric: String,
    pub n: usize,
    pub mean: f64,
    pub ci95_low: f64,
    pub ci95_high: f64,
    pub iqm: f64,
    pub iqm_ci95_low: f64,
    pub iqm_ci95_high: f64,
}

/// A comparison with the control under the primary metric.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub diff: f64,
    pub diff_ci95: (f64, f64),
    pub diff_ci90: (f64, f64),
    pub p_superiority: f64,
    pub p_equivalence: f64,
    /// P(a run of the setting scores above a run of the control) + ½ P(tie).
    pub prob_improvement: f64,
    pub prob_improvement_ci95: (f64, f64),
    /// Power of these seeds (the smaller n, the pooled sd) to tell a difference of δ, and to
    /// show equivalence within ±δ when the true difference is 0, at level α/h (h hypotheses
    /// in the family: Holm's first and strictest step, so a lower bound).
    pub power_superiority_at_delta: f64,
    pub power_equivalence: f64,
    pub verdict: Verdict,
    /// The look the verdict came at (None: inconclusive before the last look).
    pub look: Option<usize>,
    /// Seeds per arm in the test that decided (or in the last test).
    pub n_decided: usize,
}

/// One setting's row.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub setting: String,
    pub control: bool,
    pub scores: Vec<Scores>,
    pub vs_control: Option<Comparison>,
}

/// The decision report.
#[derive(Debug, Clone, Serialize)]
pub struct Decided {
    pub column: String,
    pub metric: String,
    pub delta: f64,
    pub alpha: f64,
    /// Hypotheses in the family (two per comparison).
    pub hypotheses: usize,
    /// `sequential (looks.json)` or `one look`.
    pub procedure: String,
    pub looks_taken: usize,
    pub bootstrap_reps: usize,
    pub bootstrap_seed: u64,
    pub rows: Vec<Row>,
}

/// Decide a grid's comparisons. `settings` and `control` as [`super::report::plan_settings`]
/// gives them; `design` is the grid's decision, or one made from `--metric`/`--delta`.
pub fn decide(
    plan: &Plan,
    settings: &[Setting],
    control: usize,
    design: &Decision,
    reps: usize,
    seed: u64,
) -> Result<Decided> {
    let scores_of = |s: &Setting, m: Metric| -> Result<Vec<f64>> {
        s.runs
            .iter()
            .map(|dir| looks::run_score(dir, &design.column, m))
            .collect()
    };
    let mut metrics = vec![design.metric];
    metrics.extend(METRICS.iter().copied().filter(|m| *m != design.metric));
    // Every metric's scores, setting by setting; a metric that scores every run exactly as an
    // earlier one does is the same metric on this grid (final:10 of a grid evaluated every 5th
    // epoch averages epochs 55–100, which is auc-half), shown once under both names.
    let mut all: Vec<Vec<Vec<f64>>> = Vec::new();
    let mut names: Vec<String> = Vec::new();
    for &m in &metrics {
        let v: Vec<Vec<f64>> = settings.iter().map(|s| scores_of(s, m)).collect::<Result<_>>()?;
        match all.iter().position(|w| *w == v) {
            Some(j) => names[j] = format!("{} (= {m} here)", names[j]),
            None => {
                all.push(v);
                names.push(m.to_string());
            }
        }
    }
    let primary: Vec<Vec<f64>> = all[0].clone();
    let comparisons: Vec<usize> = (0..settings.len()).filter(|&i| i != control).collect();
    let h = 2 * comparisons.len();
    // The verdicts: from the looks of a decision grid, else from one look now.
    let sequential = plan.decision.as_ref() == Some(design);
    let (verdicts, looks_taken) = if sequential {
        let l = looks::read(plan)?;
        (from_looks(&l, settings, &comparisons), l.looks.len())
    } else {
        (one_look(design, &primary, control, &comparisons)?, 1)
    };
    let mut rows = Vec::new();
    for (i, s) in settings.iter().enumerate() {
        let mut sc = Vec::new();
        for (k, name) in names.iter().enumerate() {
            let v = all[k][i].clone();
            let t = stats::t_interval(&v, ALPHA);
            let (lo, hi) = stats::bootstrap_iqm_interval(&[&v], reps, ALPHA, seed);
            sc.push(Scores {
                metric: name.clone(),
                n: v.len(),
                mean: t.mean,
                ci95_low: t.lo(),
                ci95_high: t.hi(),
                iqm: stats::iqm(&v),
                iqm_ci95_low: lo,
                iqm_ci95_high: hi,
            });
        }
        let vs_control = match comparisons.iter().position(|&c| c == i) {
            None => None,
            Some(j) => {
                let (verdict, look, n_decided) = verdicts[j];
                // A comparison decided at a look is reported with that look's test: its
                // first n seeds of both arms, not the control's later seeds.
                let (a, b) = match look {
                    Some(_) if sequential => (
                        &primary[i][..n_decided.min(primary[i].len())],
                        &primary[control][..n_decided.min(primary[control].len())],
                    ),
                    _ => (&primary[i][..], &primary[control][..]),
                };
                let w = stats::welch(a, b);
                let t = stats::tost(a, b, design.delta);
                let (_, sa, na) = mean_sd(a);
                let (_, sb, nb) = mean_sd(b);
                let pooled = ((sa * sa + sb * sb) / 2.0).sqrt();
                let n = na.min(nb);
                let level = design.alpha.get() / h.max(1) as f64;
                Some(Comparison {
                    diff: w.diff,
                    diff_ci95: w.diff_interval(0.05),
                    diff_ci90: w.diff_interval(0.10),
                    p_superiority: w.p,
                    p_equivalence: t.p,
                    prob_improvement: stats::prob_improvement(a, b),
                    prob_improvement_ci95: stats::bootstrap_poi_interval(&[a], &[b], reps, ALPHA, seed),
                    power_superiority_at_delta: stats::power_superiority(pooled, n, design.delta, level),
                    power_equivalence: stats::power_equivalence(pooled, n, design.delta, 0.0, level),
                    verdict,
                    look,
                    n_decided,
                })
            }
        };
        rows.push(Row {
            setting: s.label.clone(),
            control: i == control,
            scores: sc,
            vs_control,
        });
    }
    Ok(Decided {
        column: design.column.clone(),
        metric: design.metric.to_string(),
        delta: design.delta,
        alpha: design.alpha.get(),
        hypotheses: h,
        procedure: if sequential {
            format!(
                "sequential: {} looks at most, Lan–DeMets {} spending, Holm across the family (looks.json)",
                design.seeds.looks(),
                design.seeds.spending.as_deref().unwrap_or("(one look)")
            )
        } else {
            "one look at all finished seeds, Holm across the family".into()
        },
        looks_taken,
        bootstrap_reps: reps,
        bootstrap_seed: seed,
        rows,
    })
}

/// Per comparison (verdict, look, n) from the record of the looks.
fn from_looks(
    l: &Looks,
    settings: &[Setting],
    comparisons: &[usize],
) -> Vec<(Verdict, Option<usize>, usize)> {
    comparisons
        .iter()
        .map(|&i| {
            let mut out = (Verdict::Inconclusive, None, 0);
            for look in &l.looks {
                if let Some(t) = look.tested.iter().find(|t| t.setting == settings[i].label) {
                    out.2 = t.n.min(t.n_control);
                    if let Some(v) = t.decided {
                        out = (v, Some(look.look), out.2);
                        break;
                    }
                }
            }
            out
        })
        .collect()
}

/// One look at every finished seed: Holm over the family (the sequential procedure with a
/// single look at information fraction 1).
fn one_look(
    d: &Decision,
    primary: &[Vec<f64>],
    control: usize,
    comparisons: &[usize],
) -> Result<Vec<(Verdict, Option<usize>, usize)>> {
    let kinds: Vec<Kind> = comparisons
        .iter()
        .flat_map(|_| [Kind::TwoSided, Kind::OneSided])
        .collect();
    let mut f = Family::new(d.alpha.get(), Spending::OBrienFleming, kinds)?;
    let mut p = Vec::new();
    for &i in comparisons {
        p.push(stats::welch(&primary[i], &primary[control]).p);
        p.push(stats::tost(&primary[i], &primary[control], d.delta).p);
    }
    f.look(&vec![1.0; p.len()], &p)?;
    Ok(comparisons
        .iter()
        .enumerate()
        .map(|(j, &i)| {
            let diff = mean_sd(&primary[i]).0 - mean_sd(&primary[control]).0;
            let n = primary[i].len().min(primary[control].len());
            let v = if f.rejected_at(2 * j).is_some() {
                if diff > 0.0 {
                    Verdict::Better
                } else {
                    Verdict::Worse
                }
            } else if f.rejected_at(2 * j + 1).is_some() {
                Verdict::Equivalent
            } else {
                Verdict::Inconclusive
            };
            (v, Some(0), n)
        })
        .collect())
}

impl Decided {
    /// The Markdown tables: the verdicts, then every metric.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Primary metric `{}` of `{}`; δ = {}; α = {} family-wise over {} hypotheses ({}). \
             Δ: setting − control with its 95% and 90% Welch intervals (equivalent at α = 0.05 when the 90% \
             one lies inside ±δ, before the family's correction); P(>): the probability of improvement over the \
             control with its 95% bootstrap interval; power at δ at level α/{} (a lower bound).\n\n",
            self.metric,
            self.column,
            self.delta,
            self.alpha,
            self.hypotheses,
            self.procedure,
            self.hypotheses
        );
        s += "| setting | n | mean (95% CI) | Δ vs control [95%] [90%] | p (better/worse) | p (TOST ±δ) | P(>) [95%] | power at δ (better/worse, equivalent) | verdict |\n";
        s += "|---|---|---|---|---|---|---|---|---|\n";
        for r in &self.rows {
            let p = &r.scores[0];
            let head = format!(
                "| {} | {} | {} [{}, {}] |",
                r.setting,
                p.n,
                fixed(p.mean, 1),
                fixed(p.ci95_low, 1),
                fixed(p.ci95_high, 1)
            );
            s += &match &r.vs_control {
                None => format!("{head} control | – | – | – | – | – |\n"),
                Some(c) => format!(
                    "{head} {} [{}, {}] [{}, {}] | {} | {} | {:.2} [{:.2}, {:.2}] | {:.2}, {:.2} | **{}**{} |\n",
                    fixed(c.diff, 1),
                    fixed(c.diff_ci95.0, 1),
                    fixed(c.diff_ci95.1, 1),
                    fixed(c.diff_ci90.0, 1),
                    fixed(c.diff_ci90.1, 1),
                    pval(c.p_superiority),
                    pval(c.p_equivalence),
                    c.prob_improvement,
                    c.prob_improvement_ci95.0,
                    c.prob_improvement_ci95.1,
                    c.power_superiority_at_delta,
                    c.power_equivalence,
                    c.verdict.name(),
                    match c.look {
                        Some(k) => format!(" (look {k}, n = {})", c.n_decided),
                        None => String::new(),
                    }
                ),
            };
        }
        s += "\nEvery metric (mean with its 95% t interval; IQM with its 95% stratified-bootstrap interval):\n\n";
        let names: Vec<&str> = self.rows[0].scores.iter().map(|x| x.metric.as_str()).collect();
        s += &format!(
            "| setting | n | {} |\n",
            names
                .iter()
                .map(|m| format!("{m} mean | {m} IQM"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        s += &format!("|---|---|{}\n", "---|---|".repeat(names.len()));
        for r in &self.rows {
            s += &format!("| {} | {} |", r.setting, r.scores[0].n);
            for x in &r.scores {
                s += &format!(
                    " {} [{}, {}] | {} [{}, {}] |",
                    fixed(x.mean, 1),
                    fixed(x.ci95_low, 1),
                    fixed(x.ci95_high, 1),
                    fixed(x.iqm, 1),
                    fixed(x.iqm_ci95_low, 1),
                    fixed(x.iqm_ci95_high, 1)
                );
            }
            s += "\n";
        }
        s
    }

    /// The CSV twin: one row per setting and metric.
    pub fn csv(&self) -> String {
        let mut s = csv_line(&[
            "setting",
            "control",
            "metric",
            "primary",
            "n",
            "mean",
            "ci95_low",
            "ci95_high",
            "iqm",
            "iqm_ci95_low",
            "iqm_ci95_high",
            "diff_vs_control",
            "diff_ci95_low",
            "diff_ci95_high",
            "diff_ci90_low",
            "diff_ci90_high",
            "p_superiority",
            "p_equivalence",
            "delta",
            "prob_improvement",
            "prob_improvement_ci95_low",
            "prob_improvement_ci95_high",
            "power_superiority_at_delta",
            "power_equivalence",
            "verdict",
            "look",
            "n_decided",
        ]);
        let o = |x: f64| csv_num(Some(x).filter(|v| !v.is_nan()));
        for r in &self.rows {
            for (k, x) in r.scores.iter().enumerate() {
                let mut f = vec![
                    r.setting.clone(),
                    r.control.to_string(),
                    x.metric.clone(),
                    (k == 0).to_string(),
                    x.n.to_string(),
                    o(x.mean),
                    o(x.ci95_low),
                    o(x.ci95_high),
                    o(x.iqm),
                    o(x.iqm_ci95_low),
                    o(x.iqm_ci95_high),
                ];
                match (&r.vs_control, k) {
                    (Some(c), 0) => f.extend([
                        o(c.diff),
                        o(c.diff_ci95.0),
                        o(c.diff_ci95.1),
                        o(c.diff_ci90.0),
                        o(c.diff_ci90.1),
                        o(c.p_superiority),
                        o(c.p_equivalence),
                        o(self.delta),
                        o(c.prob_improvement),
                        o(c.prob_improvement_ci95.0),
                        o(c.prob_improvement_ci95.1),
                        o(c.power_superiority_at_delta),
                        o(c.power_equivalence),
                        c.verdict.name().to_string(),
                        c.look.map_or(String::new(), |l| l.to_string()),
                        c.n_decided.to_string(),
                    ]),
                    _ => f.extend(std::iter::repeat_n(String::new(), 16)),
                }
                s += &csv_line(&f);
            }
        }
        s
    }
}

/// The design of a one-look decision on any grid, from `--metric`, `--delta` and the
/// report's control: every setting compared with the control at α = 0.05.
pub fn adhoc_design(column: &str, metric: Metric, delta: f64) -> Result<Decision> {
    if !(delta.is_finite() && delta > 0.0) {
        return Err(Error::out_of_range("delta", delta, "> 0, finite"));
    }
    Ok(Decision {
        column: column.to_string(),
        metric,
        control: serde_json::Map::new(),
        delta,
        alpha: crate::quality::PlanAlpha::constant(ALPHA),
        power: 0.8,
        seeds: crate::sweep::grid::Seeds {
            first: 0,
            n0: 2,
            step: 1,
            n_max: 2,
            spending: None,
        },
    })
}

impl super::output::Study for Decided {
    fn stem(&self) -> &'static str {
        "decision"
    }

    fn heading(&self) -> &'static str {
        ": decisions"
    }

    fn markdown(&self) -> String {
        Decided::markdown(self)
    }

    fn csv(&self) -> String {
        Decided::csv(self)
    }
}
