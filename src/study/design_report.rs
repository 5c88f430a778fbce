//! The report of a design grid (`decisions.md|csv|json` beside the sweep's report): per
//! family, each comparison's verdict in its user's words with the test that reached it — the
//! look, n per arm, the paired Δ with its 95% interval and p-values, the unpaired numbers
//! beside, the level it was tested at and the power at δ — and, for a family of hardware
//! levels against ideal masks, the dose-response line and the random-effects pool
//! ([`crate::stats::meta`]); over all such families, the pooled "any non-ideality" headline.
//!
//! A comparison decided at a look is reported with that look's numbers (recorded in
//! `decisions.json`), never with seeds run after it. An open comparison shows interim numbers
//! on the finished seeds, marked as such: they are not a verdict.

use super::report::{fixed, pval};
use crate::error::Result;
use crate::physics::{phi, phi_inv};
use crate::report::{csv_line, csv_num};
use crate::stats::meta::{self, DoseFit, Pooled};
use crate::stats::overlap::Difference;
use crate::stats::power::power_two_sided;
use crate::sweep::decide::{self, Layout, Record, Verdict};
use crate::sweep::design::{Comparison, Design, Test};
use crate::sweep::plan::Plan;
use serde::Serialize;

/// Which comparison of a design a row is about: its family, the labels of its two settings
/// and its test. The design report's rows and the pilot's plan (`design_power`) both start so.
#[derive(Debug, Clone, Serialize)]
pub struct Compared {
    pub family: String,
    pub arm: String,
    pub reference: String,
    pub test: Test,
}

impl Compared {
    /// The CSV columns it fills, in order.
    pub const CSV_COLUMNS: [&'static str; 4] = ["family", "arm", "reference", "test"];

    /// Comparison `c` of family `family`, its settings named by `lay`'s labels.
    pub fn of(family: &str, lay: &Layout, c: &Comparison) -> Compared {
        Compared {
            family: family.to_string(),
            arm: lay.labels[c.arm].clone(),
            reference: lay.labels[c.reference].clone(),
            test: c.test,
        }
    }

    /// Its CSV cells, in [`Compared::CSV_COLUMNS`] order.
    pub fn csv_cells(&self) -> Vec<String> {
        vec![
            self.family.clone(),
            self.arm.clone(),
            self.reference.clone(),
            format!("{:?}", self.test).to_lowercase(),
        ]
    }

    /// The test as a Markdown table names it.
    pub fn test_words(&self) -> &'static str {
        match self.test {
            Test::Difference => "difference",
            Test::Margin => "margin −δ",
        }
    }
}

/// One comparison's row.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    #[serde(flatten)]
    pub compared: Compared,
    pub ordering: bool,
    /// `decided`, `inconclusive`, or `interim` (open: no verdict yet).
    pub status: String,
    pub verdict: Option<Verdict>,
    /// The look the numbers come from (None: interim, all finished seeds).
    pub look: Option<usize>,
    pub mean_arm: f64,
    pub mean_reference: f64,
    pub difference: Difference,
    pub ci95: (f64, f64),
    pub unpaired: Difference,
    pub unpaired_ci95: (f64, f64),
    /// Var(paired Δ) / Var(unpaired Δ): what pairing by seed saved.
    pub variance_ratio: f64,
    /// p per hypothesis ([`decide::kinds`] order) and their names.
    pub p: Vec<f64>,
    pub hypotheses: Vec<String>,
    /// The comparison's level at the look (NaN for interim rows).
    pub level: f64,
    /// Power at δ of these seeds at the family's first-step level α/m (a lower bound): to
    /// tell a difference of δ (superiority) and to show equivalence or harmlessness when the
    /// true difference is 0 (normal approximation for TOST).
    pub power_at_delta: Vec<f64>,
}

/// One family.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyReport {
    pub name: String,
    pub question: String,
    pub delta: f64,
    pub comparisons: usize,
    pub rows: Vec<Row>,
    /// Hardware levels of one non-ideality: its dose per level and the line through them.
    pub dose_unit: Option<String>,
    pub doses: Vec<f64>,
    pub dose_response: Option<DoseFit>,
    pub pooled: Option<Pooled>,
}

/// The design report.
#[derive(Debug, Clone, Serialize)]
pub struct DesignReport {
    pub column: String,
    pub metric: String,
    pub alpha: f64,
    pub design: Design,
    pub looks_taken: usize,
    pub looks_max: usize,
    pub families: Vec<FamilyReport>,
    /// Every margin comparison of hardware masks against ideal masks (one control), pooled.
    pub any_nonideality: Option<Pooled>,
    pub decided: usize,
    pub total: usize,
}

/// Names of a test's hypotheses.
fn hypothesis_names(test: Test) -> Vec<String> {
    match test {
        Test::Difference => vec!["d = 0".into(), "|d| ≥ δ".into()],
        Test::Margin => vec!["d = −δ".into()],
    }
}

/// Power of the design's test at δ, at level `a`, given the standard error and df.
fn power(test: Test, d: &Difference, delta: f64, a: f64) -> Vec<f64> {
    if !(d.se.is_finite() && d.se > 0.0) {
        return vec![f64::NAN; kinds_len(test)];
    }
    let ncp = delta / d.se;
    match test {
        Test::Difference => {
            let z = phi_inv(1.0 - a);
            vec![power_two_sided(ncp, d.df, a), (2.0 * phi(ncp - z) - 1.0).max(0.0)]
        }
        Test::Margin => vec![power_two_sided(ncp, d.df, a)],
    }
}

fn kinds_len(test: Test) -> usize {
    hypothesis_names(test).len()
}

/// A ratio or a power for the table: two decimals, `–` where undefined.
fn two(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2}")
    } else {
        "–".into()
    }
}

/// The non-ideality a hardware setting adds, as (unit, dose): AR(1) ρ of its noise at the
/// clock, the common-mode fraction, or the lane offset σ in V; None for ideal masks or a model
/// with none or several.
fn dose_of(plan: &Plan, lay: &Layout, s: usize) -> Option<(&'static str, f64)> {
    let r = &plan.runs[*lay.runs[s].first()?];
    let crate::mask::SourceSpec::Hw(path) = r.config.mask_spec() else {
        return None;
    };
    let m = crate::hw::HwModel::load(&path).ok()?;
    let v = crate::chip::resolved::resolve(&m, Some(r.config.keep.get())).ok()?;
    let p = v.pcmos?;
    let parts = [
        ("AR(1) ρ", if p.temporal_correlation { p.rho } else { 0.0 }),
        ("common-mode fraction", p.common_mode_fraction),
        ("lane offset σ (V)", p.offset_sigma_v),
    ];
    let mut on = parts.iter().filter(|(_, x)| *x > 0.0);
    match (on.next(), on.next()) {
        (Some(&(u, x)), None) => Some((u, x)),
        _ => None,
    }
}

/// The interim numbers of an open comparison on every finished seed.
fn interim(plan: &Plan, lay: &Layout, d: &Design, s: usize) -> Result<Vec<(u64, f64)>> {
    decide::seed_scores(plan, lay, s, d)
        .filter_map(Result::transpose)
        .collect()
}

/// Report a design grid from its record and runs.
pub fn report(plan: &Plan) -> Result<DesignReport> {
    let d = plan.design.clone().ok_or_else(|| {
        crate::error::Error::bad_input(format!("{}: its grid has no `design`", plan.dir.display()))
    })?;
    let lay = decide::layout(plan, &d)?;
    let rec: Record = decide::read(plan)?;
    let st = decide::standing(&lay, &rec);
    let mut families = Vec::new();
    let mut any: Vec<(f64, f64)> = Vec::new();
    let mut any_control: Option<usize> = None;
    let mut any_mixed = false;
    let (mut decided, mut total) = (0, 0);
    for (fi, f) in lay.resolved.families.iter().enumerate() {
        let m = f.comparisons.len();
        let mut rows = Vec::new();
        for (c, s) in f.comparisons.iter().zip(&st[fi]) {
            total += 1;
            let compared = Compared::of(&f.spec.name, &lay, c);
            // The last record of this comparison: its deciding look, or the last it was in.
            let last = rec.looks.iter().rev().find_map(|l| {
                l.families
                    .iter()
                    .find(|x| x.family == f.spec.name)
                    .and_then(|x| {
                        x.tested
                            .iter()
                            .find(|t| t.arm == compared.arm && t.reference == compared.reference)
                    })
                    .map(|t| (l.look, t.clone()))
            });
            let decided_here = s.is_some_and(|(v, _)| v.decided());
            decided += usize::from(decided_here);
            let (status, verdict, look, t) = match (s, last) {
                (Some((v, k)), Some((_, t))) => (
                    if v.decided() { "decided" } else { "inconclusive" },
                    Some(*v),
                    Some(*k),
                    t,
                ),
                _ => {
                    let a = interim(plan, &lay, &d, c.arm)?;
                    let b = interim(plan, &lay, &d, c.reference)?;
                    let t = decide::Tested::of(&lay, c, &a, &b, d.pairing, f.spec.delta);
                    ("interim", None, None, t)
                }
            };
            let hw_vs_ideal = matches!(
                plan.runs[lay.runs[c.arm][0]].config.mask_spec(),
                crate::mask::SourceSpec::Hw(_)
            ) && matches!(
                plan.runs[lay.runs[c.reference][0]].config.mask_spec(),
                crate::mask::SourceSpec::Ideal
            );
            if c.test == Test::Margin && !c.ordering && hw_vs_ideal && t.difference.se.is_finite() {
                match any_control {
                    None => any_control = Some(c.reference),
                    Some(r) if r != c.reference => any_mixed = true,
                    _ => {}
                }
                any.push((t.difference.diff, t.difference.se));
            }
            rows.push(Row {
                compared,
                ordering: c.ordering,
                status: status.into(),
                verdict,
                look,
                mean_arm: t.mean_arm,
                mean_reference: t.mean_reference,
                ci95: t.difference.interval(0.05),
                unpaired_ci95: t.unpaired.interval(0.05),
                variance_ratio: (t.difference.se / t.unpaired.se).powi(2),
                power_at_delta: power(c.test, &t.difference, f.spec.delta, d.alpha.get() / m as f64),
                difference: t.difference,
                unpaired: t.unpaired,
                p: t.p,
                hypotheses: hypothesis_names(c.test),
                level: t.level,
            });
        }
        // Dose-response over the family's hardware arms of one non-ideality kind.
        let arms: Vec<usize> = f
            .comparisons
            .iter()
            .filter(|c| !c.ordering)
            .map(|c| c.arm)
            .collect();
        let doses: Vec<Option<(&str, f64)>> = arms.iter().map(|&a| dose_of(plan, &lay, a)).collect();
        let unit = doses.first().copied().flatten().map(|(u, _)| u);
        let one_kind = arms.len() >= 2 && unit.is_some() && doses.iter().all(|x| x.map(|(u, _)| u) == unit);
        let (dose_unit, dose_values, fit, pooled) = if one_kind && f.spec.test == Test::Margin {
            let xs: Vec<f64> = doses.iter().map(|x| x.unwrap().1).collect();
            let pts: Vec<(f64, f64, f64)> = xs
                .iter()
                .zip(&rows)
                .map(|(x, r)| (*x, r.difference.diff, r.difference.se))
                .collect();
            let pool: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| (r.difference.diff, r.difference.se))
                .collect();
            (
                unit.map(String::from),
                xs,
                meta::dose_response(&pts, f.spec.delta),
                meta::random_effects(&pool, f.spec.delta),
            )
        } else {
            (None, Vec::new(), None, None)
        };
        families.push(FamilyReport {
            name: f.spec.name.clone(),
            question: f.spec.question.clone(),
            delta: f.spec.delta,
            comparisons: m,
            rows,
            dose_unit,
            doses: dose_values,
            dose_response: fit,
            pooled,
        });
    }
    let margin_delta = d
        .families
        .iter()
        .find(|f| f.test == Test::Margin)
        .map(|f| f.delta)
        .unwrap_or(f64::NAN);
    let any_nonideality = if any_mixed {
        None
    } else {
        meta::random_effects(&any, margin_delta)
    };
    Ok(DesignReport {
        column: d.column.clone(),
        metric: d.metric.to_string(),
        alpha: d.alpha.get(),
        looks_taken: rec.looks.len(),
        looks_max: d.seeds.looks(),
        design: d,
        families,
        any_nonideality,
        decided,
        total,
    })
}

fn interval(x: (f64, f64)) -> String {
    format!("[{}, {}]", fixed(x.0, 1), fixed(x.1, 1))
}

impl DesignReport {
    /// The Markdown: the design, then per family its table and summaries.
    pub fn markdown(&self) -> String {
        let d = &self.design;
        let mut s = format!(
            "Primary metric `{}` of `{}`; α = {} family-wise within each family; pairing by seed: {}; \
             allocation: {}; seeds from {}, {} per arm at the first look, {} more per look, {} at most \
             ({} spending); {} of {} looks taken. **{} of {} comparisons decided.**\n\n\
             Δ = arm − reference, paired by seed where both ran it (partially overlapping samples t-test), \
             with its 95% interval; the unpaired (Welch) Δ beside it and the variance ratio paired/unpaired; \
             p per hypothesis; the comparison's level at the look; power at δ at the family's first-step \
             level α/m. Verdict words say which hypothesis was rejected: *better/worse (size not shown)* \
             d = 0 rejected; *…, by less than δ* d = 0 and |d| ≥ δ rejected; *equivalent within ±δ* \
             |d| ≥ δ rejected; *harmless* d ≤ −δ rejected (a loss of δ or more excluded); *harmful* \
             d ≥ −δ rejected (worse by more than δ). Interim rows (an open comparison, every finished \
             seed) are not verdicts.\n\n",
            self.metric,
            self.column,
            self.alpha,
            matches!(d.pairing, crate::sweep::design::Pairing::Seed),
            match d.allocation {
                crate::sweep::design::Allocation::SqrtK => "a control of k arms runs ⌈√k·n⌉ seeds",
                crate::sweep::design::Allocation::Equal => "equal",
            },
            d.seeds.first,
            d.seeds.n0,
            d.seeds.step,
            d.seeds.n_max,
            d.seeds.spending.as_deref().unwrap_or("one look"),
            self.looks_taken,
            self.looks_max,
            self.decided,
            self.total,
        );
        for f in &self.families {
            s += &format!(
                "## {} (δ = {}, {} comparison{})\n\n{}\n\n",
                f.name,
                f.delta,
                f.comparisons,
                if f.comparisons == 1 { "" } else { "s" },
                f.question
            );
            s += "| arm | reference | test | look | n (arm, ref, paired) | means | Δ paired [95%] | Δ unpaired [95%] | var ratio | p | level | power at δ | verdict |\n";
            s += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
            for r in &f.rows {
                s += &format!(
                    "| {} | {}{} | {} | {} | {}, {}, {} | {}, {} | {} {} | {} {} | {} | {} | {} | {} | **{}** |\n",
                    r.compared.arm,
                    r.compared.reference,
                    if r.ordering { " (ordering)" } else { "" },
                    r.compared.test_words(),
                    r.look.map_or("–".into(), |k| k.to_string()),
                    r.difference.n_a,
                    r.difference.n_b,
                    r.difference.n_paired,
                    fixed(r.mean_arm, 1),
                    fixed(r.mean_reference, 1),
                    fixed(r.difference.diff, 1),
                    interval(r.ci95),
                    fixed(r.unpaired.diff, 1),
                    interval(r.unpaired_ci95),
                    two(r.variance_ratio),
                    r.hypotheses
                        .iter()
                        .zip(&r.p)
                        // `|d|` would end the table's cell: Markdown's escaped pipe
                        .map(|(h, p)| format!("{}: {}", h.replace('|', "\\|"), pval(*p)))
                        .collect::<Vec<_>>()
                        .join("; "),
                    if r.level.is_nan() {
                        "–".into()
                    } else {
                        format!("{:.4}", r.level)
                    },
                    r.power_at_delta
                        .iter()
                        .map(|p| two(*p))
                        .collect::<Vec<_>>()
                        .join(", "),
                    match (r.verdict, r.status.as_str()) {
                        (Some(v), _) => v.words().to_string(),
                        (None, _) => "open (interim)".into(),
                    }
                );
            }
            if let (Some(u), Some(fit)) = (&f.dose_unit, &f.dose_response) {
                s += &format!(
                    "\nDose-response ({} levels, dose = {u}: {}): slope {} per unit [±{}]; at the harshest level ({}) \
                     the line gives Δ = {} {} (margin test at −δ: p {}); lack of fit Q = {:.2}, p {}.\n",
                    fit.levels,
                    f.doses
                        .iter()
                        .map(|x| format!("{x:.3}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    fixed(fit.slope, 1),
                    fixed(1.96 * fit.slope_se, 1),
                    f.doses.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                    fixed(fit.effect_at_max, 1),
                    interval(fit.effect_at_max_ci95),
                    pval(fit.p_margin_at_max),
                    fit.lack_of_fit_q,
                    pval(fit.lack_of_fit_p)
                );
            }
            if let Some(p) = &f.pooled {
                s += &pooled_line("Random effects over the levels", p);
            }
            s += "\n";
        }
        if let Some(p) = &self.any_nonideality {
            s += &pooled_line(
                "**Any non-ideality against ideal masks** (every margin comparison pooled)",
                p,
            );
        }
        s
    }

    /// One row per comparison.
    pub fn csv(&self) -> String {
        let mut s = csv_line(
            &[
                &Compared::CSV_COLUMNS[..],
                &[
                    "ordering",
                    "status",
                    "verdict",
                    "look",
                    "n_arm",
                    "n_reference",
                    "n_paired",
                    "mean_arm",
                    "mean_reference",
                    "diff",
                    "diff_ci95_low",
                    "diff_ci95_high",
                    "se",
                    "df",
                    "unpaired_diff",
                    "unpaired_se",
                    "variance_ratio",
                    "p_first",
                    "p_second",
                    "level",
                ],
            ]
            .concat(),
        );
        for f in &self.families {
            for r in &f.rows {
                let mut cells = r.compared.csv_cells();
                cells.extend([
                    r.ordering.to_string(),
                    r.status.clone(),
                    r.verdict.map_or(String::new(), |v| v.words().to_string()),
                    r.look.map_or(String::new(), |k| k.to_string()),
                    r.difference.n_a.to_string(),
                    r.difference.n_b.to_string(),
                    r.difference.n_paired.to_string(),
                    csv_num(Some(r.mean_arm)),
                    csv_num(Some(r.mean_reference)),
                    csv_num(Some(r.difference.diff)),
                    csv_num(Some(r.ci95.0)),
                    csv_num(Some(r.ci95.1)),
                    csv_num(Some(r.difference.se)),
                    csv_num(Some(r.difference.df)),
                    csv_num(Some(r.unpaired.diff)),
                    csv_num(Some(r.unpaired.se)),
                    csv_num(Some(r.variance_ratio)),
                    csv_num(Some(r.p[0])),
                    r.p.get(1).map_or(String::new(), |p| csv_num(Some(*p))),
                    csv_num(Some(r.level)),
                ]);
                s += &csv_line(&cells);
            }
        }
        s
    }
}

fn pooled_line(what: &str, p: &Pooled) -> String {
    format!(
        "{what}: Δ = {} {} (95% prediction interval of a level {}), τ² = {:.1}, I² = {:.2}, Cochran's Q = {:.2} \
         (p {}); margin test at −δ: p {}. The levels share their control, so this treats correlated \
         differences as independent: a summary, not a verdict.\n",
        fixed(p.estimate, 1),
        interval(p.ci95),
        interval(p.prediction95),
        p.tau2,
        p.i2,
        p.q,
        pval(p.q_p),
        pval(p.p_margin)
    )
}

impl super::output::Study for DesignReport {
    fn stem(&self) -> &'static str {
        "decisions"
    }
    fn heading(&self) -> &'static str {
        ": decisions by family"
    }
    fn markdown(&self) -> String {
        DesignReport::markdown(self)
    }
    fn csv(&self) -> String {
        DesignReport::csv(self)
    }
}
