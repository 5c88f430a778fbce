//! Seeds for a design, planned on a pilot (`psoc sweep power DIR --pilot P…`): per comparison
//! of a planned design grid, the spread of the pilot's runs of the same two settings, paired
//! by seed, under the design's allocation; the seeds per arm (and for the control) its test
//! needs for the design's power at δ at the family's first-step level α/m and at α (Holm's
//! last step), against the last look's group-sequential boundary; the power of the design's
//! n_max; and the cost in runs and core-hours here and as a Slurm array. With it, Holm's
//! step-down and Dunnett's many-to-one single-step test on the pilot's own scores at one look,
//! so the choice between them is made on runs already seen.
//!
//! A pilot run stands for a design setting when their resolved settings agree but for the seed,
//! with the host resolved (`float` for ideal masks when none is named) and no-dropout written
//! one way (dropout at `none` and keep 1 are one setting: no mask is drawn in either).

use super::design_report::Compared;
use super::report::fixed;
use crate::error::{Error, Result};
use crate::physics::phi;
use crate::report::{csv_line, csv_num};
use crate::stats::boundaries::nominal_levels;
use crate::stats::multiplicity::dunnett_critical;
use crate::stats::sequential::ComparisonFamily;
use crate::stats::spending::Spending;
use crate::stats::{mean_sd, t_quantile};
use crate::sweep::decide::{self, kinds};
use crate::sweep::design::{Design, Test};
use crate::sweep::looks::run_score;
use crate::sweep::plan::Plan;
use crate::sweep::state::{State, state};
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;

/// The resolved settings of a run as the pilot matches them: seed removed, host resolved,
/// no dropout in one form.
fn match_key(cfg: &crate::train::TrainConfig) -> Result<String> {
    let mut v = serde_json::to_value(cfg).map_err(|e| Error::internal(e.to_string()))?;
    let o = v
        .as_object_mut()
        .ok_or_else(|| Error::internal("settings are not an object"))?;
    o.remove("seed");
    o.insert(
        "host".into(),
        serde_json::to_value(cfg.host_kind()).map_err(|e| Error::internal(e.to_string()))?,
    );
    if cfg.dropout_at.is_none() || cfg.keep.get() >= 1.0 {
        o.insert("dropout_at".into(), Value::from("none"));
        o.insert("keep".into(), Value::from(1.0));
    }
    Ok(v.to_string())
}

/// One comparison planned.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    #[serde(flatten)]
    pub compared: Compared,
    /// Pilot seeds of the arm, of the reference, and shared.
    pub pilot_n_arm: usize,
    pub pilot_n_reference: usize,
    pub pilot_n_paired: usize,
    pub pilot_diff: f64,
    pub sd_arm: f64,
    pub sd_reference: f64,
    /// Correlation of the paired pilot scores.
    pub rho: f64,
    /// Seed multiples of the arm and the reference under the allocation.
    pub factor_arm: f64,
    pub factor_reference: f64,
    /// √(n·Var(Δ)) at the allocation, paired and unpaired.
    pub sd_eff_paired: f64,
    pub sd_eff_unpaired: f64,
    /// Seeds per arm for the power at δ at α/m and at α (paired analysis), None beyond the cap.
    pub n_first_step: Option<usize>,
    pub n_last_step: Option<usize>,
    /// The same at α/m, unpaired.
    pub n_first_step_unpaired: Option<usize>,
    /// Power of the design's n_max at α/m (paired).
    pub power_at_n_max: f64,
}

/// Holm against Dunnett on the pilot's own scores, one family.
#[derive(Debug, Clone, Serialize)]
pub struct Procedures {
    pub family: String,
    /// Comparisons with the family's control (Dunnett's k).
    pub k: usize,
    /// Correlation of two comparisons' statistics through the shared control (equal-n,
    /// allocation as designed).
    pub correlation: f64,
    pub holm_decided: usize,
    pub dunnett_decided: usize,
}

/// The plan.
#[derive(Debug, Clone, Serialize)]
pub struct DesignPower {
    pub column: String,
    pub metric: String,
    pub alpha: f64,
    pub power: f64,
    pub rows: Vec<Row>,
    pub procedures: Vec<Procedures>,
    /// Runs the design plans at n_max, and the pilot's median seconds per run (wall, as the
    /// runs recorded it under their load).
    pub planned_runs: usize,
    pub seconds_per_run: f64,
    pub core_hours_at_n_max: f64,
}

/// The most seeds per arm searched.
const N_CAP: usize = 10_000;

/// Smallest n with power ≥ target for a z-test whose critical value is `crit(n)` and whose
/// standardised effect is effect·√n (t-corrected through the df n − 1 of `crit`).
fn smallest_n(effect: f64, target: f64, crit: impl Fn(usize) -> f64) -> Option<usize> {
    if !(effect > 0.0) {
        return None;
    }
    (2..=N_CAP).find(|&n| {
        let c = crit(n);
        phi(effect * (n as f64).sqrt() - c) >= target
    })
}

/// Read the pilot's scores per design setting: seed → score.
fn pilot_scores(
    plan: &Plan,
    d: &Design,
    pilots: &[Plan],
    lay: &decide::Layout,
) -> Result<Vec<BTreeMap<u64, f64>>> {
    let keys: Vec<String> = lay
        .runs
        .iter()
        .map(|r| match_key(&plan.runs[r[0]].config))
        .collect::<Result<_>>()?;
    let mut out = vec![BTreeMap::new(); keys.len()];
    for p in pilots {
        for r in &p.runs {
            let dir = p.run_dir(r);
            if state(&dir) != State::Done {
                continue;
            }
            let k = match_key(&r.config)?;
            for (i, key) in keys.iter().enumerate() {
                if *key == k {
                    out[i]
                        .entry(r.config.seed)
                        .or_insert(run_score(&dir, &d.column, d.metric)?);
                }
            }
        }
    }
    Ok(out)
}

/// Median wall seconds of the pilot's finished runs (their last `WallSeconds`).
fn seconds_per_run(pilots: &[Plan]) -> f64 {
    let mut v: Vec<f64> = pilots
        .iter()
        .flat_map(|p| p.runs.iter().map(move |r| p.run_dir(r)))
        .filter(|d| state(d) == State::Done)
        .filter_map(|d| {
            crate::sweep::looks::run_column(&d, "WallSeconds")
                .ok()?
                .last()
                .copied()
        })
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Plan `plan`'s design on the `pilots`.
pub fn plan_design(plan: &Plan, pilots: &[Plan]) -> Result<DesignPower> {
    let d = plan
        .design
        .clone()
        .ok_or_else(|| Error::bad_input(format!("{}: its grid has no `design`", plan.dir.display())))?;
    let lay = decide::layout(plan, &d)?;
    let scores = pilot_scores(plan, &d, pilots, &lay)?;
    let spending = match &d.seeds.spending {
        Some(s) => Spending::parse(s)?,
        None => Spending::OBrienFleming,
    };
    let looks = d.seeds.looks();
    let fractions: Vec<f64> = (0..looks)
        .map(|k| d.seeds.n_at(k) as f64 / d.seeds.n_max as f64)
        .collect();
    let mut rows = Vec::new();
    let mut procedures = Vec::new();
    for f in &lay.resolved.families {
        let m = f.comparisons.len();
        let mut pilot_p: Vec<Vec<f64>> = Vec::new();
        for c in &f.comparisons {
            let (a, b) = (&scores[c.arm], &scores[c.reference]);
            if a.len() < 2 || b.len() < 2 {
                return Err(Error::in_field(
                    "pilot",
                    format!(
                        "family {}: {} or {} has fewer than two pilot runs; name a pilot grid that ran them",
                        f.spec.name, lay.labels[c.arm], lay.labels[c.reference]
                    ),
                ));
            }
            let va: Vec<f64> = a.values().copied().collect();
            let vb: Vec<f64> = b.values().copied().collect();
            let (ma, sa, _) = mean_sd(&va);
            let (mb, sb, _) = mean_sd(&vb);
            let pairs: Vec<(f64, f64)> = a.iter().filter_map(|(s, x)| b.get(s).map(|y| (*x, *y))).collect();
            let rho = if pairs.len() >= 3 {
                crate::stats::overlap::correlation(&pairs)
            } else {
                0.0
            };
            let (fa, fr) = (lay.resolved.factor[c.arm], lay.resolved.factor[c.reference]);
            let unpaired = sa * sa / fa + sb * sb / fr;
            let paired = match d.pairing {
                crate::sweep::design::Pairing::Seed => {
                    unpaired - 2.0 * rho * sa * sb * fa.min(fr) / (fa * fr)
                }
                crate::sweep::design::Pairing::None => unpaired,
            };
            let (sd_p, sd_u) = (paired.max(0.0).sqrt(), unpaired.sqrt());
            // The last look's nominal level at the comparison's level a, two-sided or one-sided.
            let last_level = |a: f64, two_sided: bool| {
                *nominal_levels(spending, a, &fractions, two_sided)
                    .last()
                    .unwrap_or(&a)
            };
            let n_for = |sd: f64, a: f64| -> Option<usize> {
                let effect = f.spec.delta / sd;
                match c.test {
                    // Superiority at true d = δ (two-sided) binds: it needs more than TOST at 0.
                    Test::Difference | Test::Margin => {
                        let lv = last_level(a, true);
                        smallest_n(effect, d.power, |n| t_quantile(1.0 - lv / 2.0, n as f64 - 1.0))
                    }
                }
            };
            let a1 = d.alpha.get() / m as f64;
            let n_max = d.seeds.n_max as f64;
            let lv = last_level(a1, true);
            let power_at_n_max =
                phi(f.spec.delta / sd_p * n_max.sqrt() - t_quantile(1.0 - lv / 2.0, n_max - 1.0));
            rows.push(Row {
                compared: Compared::of(&f.spec.name, &lay, c),
                pilot_n_arm: va.len(),
                pilot_n_reference: vb.len(),
                pilot_n_paired: pairs.len(),
                pilot_diff: ma - mb,
                sd_arm: sa,
                sd_reference: sb,
                rho,
                factor_arm: fa,
                factor_reference: fr,
                sd_eff_paired: sd_p,
                sd_eff_unpaired: sd_u,
                n_first_step: n_for(sd_p, a1),
                n_last_step: n_for(sd_p, d.alpha.get()),
                n_first_step_unpaired: n_for(sd_u, a1),
                power_at_n_max,
            });
            // The pilot's own one-look test of this comparison (paired on its seeds).
            let sa_: Vec<(u64, f64)> = a.iter().map(|(s, x)| (*s, *x)).collect();
            let sb_: Vec<(u64, f64)> = b.iter().map(|(s, x)| (*s, *x)).collect();
            let (_, _, p) = decide::test_scores(&sa_, &sb_, d.pairing, c.test, f.spec.delta);
            pilot_p.push(p);
        }
        // Holm (one look) against Dunnett's single step on the same pilot p-values.
        let mut fam = ComparisonFamily::new(
            d.alpha.get(),
            spending,
            f.comparisons.iter().map(|c| kinds(c.test)).collect(),
        )?;
        fam.look(&vec![1.0; m], &pilot_p)?;
        let holm = fam
            .comparisons()
            .iter()
            .filter(|c| c.decided_at.is_some())
            .count();
        let k = f.comparisons.iter().filter(|c| !c.ordering).count();
        // The pilot's own allocation sets the correlation of its statistics (equal n: ½).
        let c0 = &f.comparisons[0];
        let fr = scores[c0.reference].len() as f64 / scores[c0.arm].len().max(1) as f64;
        let correlation = 1.0 / (1.0 + fr);
        // A comparison's nulls exclude each other, so each hypothesis is tested at the family's
        // Dunnett level: two-sided for d = 0 and d = −δ, one-sided for TOST's two halves.
        let p_two = 2.0 * phi(-dunnett_critical(m, correlation, d.alpha.get(), true));
        let p_one = phi(-dunnett_critical(m, correlation, d.alpha.get(), false));
        let dunnett = pilot_p
            .iter()
            .filter(|p| p[0] <= p_two || p.get(1).is_some_and(|q| *q <= p_one))
            .count();
        procedures.push(Procedures {
            family: f.spec.name.clone(),
            k,
            correlation,
            holm_decided: holm,
            dunnett_decided: dunnett,
        });
    }
    let secs = seconds_per_run(pilots);
    Ok(DesignPower {
        column: d.column.clone(),
        metric: d.metric.to_string(),
        alpha: d.alpha.get(),
        power: d.power,
        rows,
        procedures,
        planned_runs: plan.runs.len(),
        seconds_per_run: secs,
        core_hours_at_n_max: plan.runs.len() as f64 * secs / 3600.0,
    })
}

fn opt(n: Option<usize>) -> String {
    n.map_or(format!("> {N_CAP}"), |n| n.to_string())
}

impl DesignPower {
    /// The Markdown tables.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Seeds per arm for {:.0}% power at δ under the design (`{}` of `{}`), from the pilot's runs of the same \
             settings paired by seed; the control runs its allocation's multiple. n at the family's first-step level \
             α/m and at α (Holm's last step), each against the last look's group-sequential boundary; the unpaired n \
             beside. sd_eff = √(n·Var Δ) at the allocation.\n\n",
            100.0 * self.power,
            self.metric,
            self.column
        );
        s += "| family | arm | reference | test | pilot n (arm, ref, paired) | pilot Δ | sd arm, ref | ρ | sd_eff paired (unpaired) | n at α/m (unpaired) | n at α | power at n_max |\n";
        s += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for r in &self.rows {
            s += &format!(
                "| {} | {} | {} | {} | {}, {}, {} | {} | {}, {} | {:.2} | {} ({}) | {} ({}) | {} | {:.2} |\n",
                r.compared.family,
                r.compared.arm,
                r.compared.reference,
                r.compared.test_words(),
                r.pilot_n_arm,
                r.pilot_n_reference,
                r.pilot_n_paired,
                fixed(r.pilot_diff, 1),
                fixed(r.sd_arm, 1),
                fixed(r.sd_reference, 1),
                r.rho,
                fixed(r.sd_eff_paired, 1),
                fixed(r.sd_eff_unpaired, 1),
                opt(r.n_first_step),
                opt(r.n_first_step_unpaired),
                opt(r.n_last_step),
                r.power_at_n_max
            );
        }
        s += "\nHolm (step-down, one level per comparison) against Dunnett's many-to-one single step, both at α on \
              the pilot's scores at one look (Dunnett's critical value for the family's comparisons, equicorrelated \
              through the shared control, ρ = 1/(1 + f) for a pilot control of f times the arm's seeds):\n\n";
        s += "| family | k | ρ | decided by Holm | decided by Dunnett |\n|---|---|---|---|---|\n";
        for p in &self.procedures {
            s += &format!(
                "| {} | {} | {:.3} | {} | {} |\n",
                p.family, p.k, p.correlation, p.holm_decided, p.dunnett_decided
            );
        }
        s += &format!(
            "\nCost: {} runs at n_max; the pilot's median {} s per run (wall, under its load) gives {} core-hours, \
             about {} h on this machine's two cores, or {} h as a Slurm array of 64 tasks.\n",
            self.planned_runs,
            fixed(self.seconds_per_run, 1),
            fixed(self.core_hours_at_n_max, 1),
            fixed(self.core_hours_at_n_max / 2.0, 1),
            fixed(
                self.core_hours_at_n_max / 64.0_f64.min(self.planned_runs as f64).max(1.0),
                2
            )
        );
        s
    }

    /// One row per comparison.
    pub fn csv(&self) -> String {
        let mut s = csv_line(
            &[
                &Compared::CSV_COLUMNS[..],
                &[
                    "pilot_n_arm",
                    "pilot_n_reference",
                    "pilot_n_paired",
                    "pilot_diff",
                    "sd_arm",
                    "sd_reference",
                    "rho",
                    "factor_arm",
                    "factor_reference",
                    "sd_eff_paired",
                    "sd_eff_unpaired",
                    "n_first_step",
                    "n_last_step",
                    "n_first_step_unpaired",
                    "power_at_n_max",
                ],
            ]
            .concat(),
        );
        let n = |x: Option<usize>| x.map_or(String::new(), |v| v.to_string());
        for r in &self.rows {
            let mut cells = r.compared.csv_cells();
            cells.extend([
                r.pilot_n_arm.to_string(),
                r.pilot_n_reference.to_string(),
                r.pilot_n_paired.to_string(),
                csv_num(Some(r.pilot_diff)),
                csv_num(Some(r.sd_arm)),
                csv_num(Some(r.sd_reference)),
                csv_num(Some(r.rho)),
                csv_num(Some(r.factor_arm)),
                csv_num(Some(r.factor_reference)),
                csv_num(Some(r.sd_eff_paired)),
                csv_num(Some(r.sd_eff_unpaired)),
                n(r.n_first_step),
                n(r.n_last_step),
                n(r.n_first_step_unpaired),
                csv_num(Some(r.power_at_n_max)),
            ]);
            s += &csv_line(&cells);
        }
        s
    }
}

/// A design's seeds as `sweep power --pilot --out` writes them: `power.md`, `power.csv`, `power.json`, no figure.
impl super::output::Study for DesignPower {
    fn stem(&self) -> &'static str {
        "power"
    }
    fn markdown(&self) -> String {
        DesignPower::markdown(self)
    }
    fn csv(&self) -> String {
        DesignPower::csv(self)
    }
}
