//! Seeds planned by power (`psoc sweep power`): from a finished grid, for each comparison with
//! the control under a metric, the power of the seeds it has and the seeds per arm it would
//! need for 80% power to tell a difference of δ (better / worse) and to show equivalence within
//! ±δ when the true difference is 0 — at the level α and at α/h (h = the family's hypotheses,
//! Holm's first step, what a decision grid of this shape has to plan for).
//!
//! The spread is the pooled standard deviation of the setting's and the control's scores
//! (equal n, common σ: the assumption of the noncentral-t power of [`crate::stats::power`]).

use super::report::Setting;
use crate::error::{Error, Result};
use crate::quality::PlanAlpha;
use crate::report::{csv_line, csv_num};
use crate::stats::{self, mean_sd};
use crate::sweep::looks::run_score;
use crate::sweep::metric::Metric;
use serde::Serialize;
use std::path::PathBuf;

/// The most seeds per arm `sweep power` looks for.
pub const N_CAP: usize = 100_000;

/// One comparison's row.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub setting: String,
    pub n: usize,
    pub n_control: usize,
    pub diff: f64,
    pub pooled_sd: f64,
    /// Power of the seeds at hand (the smaller n) at level α.
    pub power_superiority_now: f64,
    pub power_equivalence_now: f64,
    /// Seeds per arm for the target power at level α, and at α/h.
    pub n_superiority: Option<usize>,
    pub n_equivalence: Option<usize>,
    pub n_superiority_family: Option<usize>,
    pub n_equivalence_family: Option<usize>,
}

/// The table.
#[derive(Debug, Clone, Serialize)]
pub struct Power {
    pub column: String,
    pub metric: String,
    pub delta: f64,
    pub alpha: f64,
    pub power: f64,
    /// Hypotheses in the family (two per comparison).
    pub hypotheses: usize,
    pub rows: Vec<Row>,
}

/// The seeds table of the grid `p` (its folder `dir`, for messages): the metric, δ, control
/// and column given, each defaulting to the grid's `decision` (the column, without one, to
/// `AverageReturn`); an error naming the field when neither gives it.
#[allow(clippy::too_many_arguments)]
pub fn plan_seeds_of_grid(
    p: &crate::sweep::plan::Plan,
    dir: &std::path::Path,
    metric: Option<Metric>,
    delta: Option<f64>,
    control: &[(String, String)],
    column: Option<&str>,
    alpha: PlanAlpha,
    power: f64,
) -> Result<Power> {
    let d = p.decision.as_ref();
    let missing = |what: &str| {
        Error::in_field(
            what,
            format!(
                "required, since {} has no `decision` to take it from",
                dir.display()
            ),
        )
    };
    let metric = metric.or(d.map(|d| d.metric)).ok_or_else(|| missing("metric"))?;
    let delta = delta.or(d.map(|d| d.delta)).ok_or_else(|| missing("delta"))?;
    let control = match (control.is_empty(), d) {
        (false, _) => control.to_vec(),
        (true, Some(d)) => d.control_text(),
        (true, None) => return Err(missing("control")),
    };
    let column = column
        .map(str::to_string)
        .or(d.map(|d| d.column.clone()))
        .unwrap_or_else(|| crate::train::column::AVERAGE_RETURN.into());
    let (settings, ctrl) = super::report::plan_settings(p, &control)?;
    let ctrl = ctrl.ok_or_else(|| missing("control"))?;
    plan_seeds(&settings, ctrl, &column, metric, delta, alpha, power)
}

/// What `psoc sweep power` is asked.
#[derive(Debug, Clone)]
pub struct PowerSettings {
    /// The grid's folder.
    pub dir: PathBuf,
    /// The metric, δ, control and column, each defaulting to the grid's decision
    /// ([`plan_seeds_of_grid`]).
    pub metric: Option<Metric>,
    pub delta: Option<f64>,
    pub control: Vec<(String, String)>,
    pub column: Option<String>,
    /// Significance level and target power.
    pub alpha: PlanAlpha,
    pub power: f64,
    /// A design grid's pilot grids, whose runs plan its seeds
    /// ([`super::design_power::plan_design`]).
    pub pilots: Vec<PathBuf>,
    /// Where power.md, power.csv and power.json go, relative to the current folder.
    pub out: Option<PathBuf>,
}

impl PowerSettings {
    /// Plan the seeds, hand the Markdown to `say`, then write the files.
    pub fn run(&self, say: &mut dyn FnMut(&str)) -> Result<()> {
        use super::output::Study as _;
        use crate::sweep::plan;
        let here = std::env::current_dir().map_err(|e| Error::internal(format!("current folder: {e}")))?;
        let out = self.out.as_ref().map(|o| here.join(o));
        if !self.pilots.is_empty() {
            let mut loaded = Vec::new();
            for p in &self.pilots {
                loaded.push(plan::open(&here.join(p))?);
            }
            std::env::set_current_dir(&here).map_err(|e| Error::io_read(&here, e))?;
            let t = super::design_power::plan_design(&plan::open(&self.dir)?, &loaded)?;
            say(&t.markdown());
            if let Some(o) = out {
                t.write(&o, "Power of the design")?;
            }
            return Ok(());
        }
        let p = plan::open(&self.dir)?;
        let (metric, delta, column) = (self.metric, self.delta, self.column.as_deref());
        let t = plan_seeds_of_grid(
            &p,
            &self.dir,
            metric,
            delta,
            &self.control,
            column,
            self.alpha,
            self.power,
        )?;
        say(&t.markdown());
        if let Some(o) = out {
            t.write(&o, "Power")?;
        }
        Ok(())
    }
}

/// Plan the seeds of every comparison of `settings` with `control`.
#[allow(clippy::too_many_arguments)]
pub fn plan_seeds(
    settings: &[Setting],
    control: usize,
    column: &str,
    metric: Metric,
    delta: f64,
    alpha: PlanAlpha,
    power: f64,
) -> Result<Power> {
    if !(delta.is_finite() && delta > 0.0) {
        return Err(Error::out_of_range("delta", delta, "> 0, finite"));
    }
    let alpha = alpha.get();
    if !(power > 0.0 && power < 1.0) {
        return Err(Error::out_of_range("power", power, "(0, 1)"));
    }
    let scores: Vec<Vec<f64>> = settings
        .iter()
        .map(|s| {
            s.runs
                .iter()
                .map(|d| run_score(d, column, metric))
                .collect::<Result<Vec<f64>>>()
        })
        .collect::<Result<_>>()?;
    let comparisons: Vec<usize> = (0..settings.len()).filter(|&i| i != control).collect();
    let h = 2 * comparisons.len();
    let fam = alpha / h.max(1) as f64;
    let rows = comparisons
        .iter()
        .map(|&i| {
            let (ma, sa, na) = mean_sd(&scores[i]);
            let (mb, sb, nb) = mean_sd(&scores[control]);
            let sd = ((sa * sa + sb * sb) / 2.0).sqrt();
            let n = na.min(nb);
            Row {
                setting: settings[i].label.clone(),
                n: na,
                n_control: nb,
                diff: ma - mb,
                pooled_sd: sd,
                power_superiority_now: stats::power_superiority(sd, n, delta, alpha),
                power_equivalence_now: stats::power_equivalence(sd, n, delta, 0.0, alpha),
                n_superiority: stats::n_for_superiority(sd, delta, alpha, power, N_CAP),
                n_equivalence: stats::n_for_equivalence(sd, delta, alpha, power, N_CAP),
                n_superiority_family: stats::n_for_superiority(sd, delta, fam, power, N_CAP),
                n_equivalence_family: stats::n_for_equivalence(sd, delta, fam, power, N_CAP),
            }
        })
        .collect();
    Ok(Power {
        column: column.to_string(),
        metric: metric.to_string(),
        delta,
        alpha,
        power,
        hypotheses: h,
        rows,
    })
}

impl Power {
    /// The Markdown table.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Seeds per arm for {:.0}% power at δ = {} in `{}` of `{}`: to tell a difference of δ (two-sided) and \
             to show equivalence within ±δ (TOST, true difference 0), at α = {} and at α/{} (the family of {} \
             hypotheses, Holm's first step); and the power of the seeds at hand at α.\n\n",
            self.power * 100.0,
            self.delta,
            self.metric,
            self.column,
            self.alpha,
            self.hypotheses,
            self.hypotheses
        );
        s += "| setting | n (control) | Δ | pooled sd | power now (better/worse, equivalent) | n better/worse (α, family) | n equivalent (α, family) |\n";
        s += "|---|---|---|---|---|---|---|\n";
        let n = |x: Option<usize>| x.map_or(format!("> {N_CAP}"), |v| v.to_string());
        for r in &self.rows {
            s += &format!(
                "| {} | {} ({}) | {:.1} | {:.1} | {:.2}, {:.2} | {}, {} | {}, {} |\n",
                r.setting,
                r.n,
                r.n_control,
                r.diff,
                r.pooled_sd,
                r.power_superiority_now,
                r.power_equivalence_now,
                n(r.n_superiority),
                n(r.n_superiority_family),
                n(r.n_equivalence),
                n(r.n_equivalence_family)
            );
        }
        s
    }

    /// The CSV twin.
    pub fn csv(&self) -> String {
        let mut s = csv_line(&[
            "setting",
            "n",
            "n_control",
            "diff_vs_control",
            "pooled_sd",
            "power_superiority_now",
            "power_equivalence_now",
            "n_superiority",
            "n_equivalence",
            "n_superiority_family",
            "n_equivalence_family",
        ]);
        let o = |x: f64| csv_num(Some(x).filter(|v| !v.is_nan()));
        let n = |x: Option<usize>| x.map_or(String::new(), |v| v.to_string());
        for r in &self.rows {
            s += &csv_line(&[
                r.setting.clone(),
                r.n.to_string(),
                r.n_control.to_string(),
                o(r.diff),
                o(r.pooled_sd),
                o(r.power_superiority_now),
                o(r.power_equivalence_now),
                n(r.n_superiority),
                n(r.n_equivalence),
                n(r.n_superiority_family),
                n(r.n_equivalence_family),
            ]);
        }
        s
    }
}

/// The seeds table as `sweep power --out` writes it: `power.md`, `power.csv`, `power.json`, no figure.
impl super::output::Study for Power {
    fn stem(&self) -> &'static str {
        "power"
    }
    fn markdown(&self) -> String {
        Power::markdown(self)
    }
    fn csv(&self) -> String {
        Power::csv(self)
    }
}
