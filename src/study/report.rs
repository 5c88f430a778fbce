//! The report of a set of runs (`psoc sweep report`, and `psoc train --compare` over it). A
//! *setting* is the set of runs that differ only in seed. For each setting:
//!
//! * learning curves: the mean of a column with its 95% band (Student t over seeds) per epoch,
//!   against epochs and against environment steps (SVG);
//! * the final value: per run the mean of the last K epochs, then the mean over seeds with its
//!   95% interval;
//! * Welch's t-test of its final values against the control setting's, Holm-corrected across
//!   the settings compared, and the smallest difference the seeds could detect (α 0.05, power
//!   0.8, docs/design.md §11);
//! * the acting path's energy and time per epoch, and the share of the mask bits in them.
//!
//! It writes Markdown, CSV and JSON twins, and the figures.

use crate::error::{Error, Result};
use crate::report::plot::{Band, bands_svg};
use crate::report::{csv_line, csv_num, eng_sig};
use crate::stats::{self, Interval, Welch};
use crate::sweep::grid::{json_eq, value_text};
use crate::sweep::plan::{Plan, setting_label};
use crate::sweep::state::{State, state};
use crate::train::column;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Significance level of the intervals and tests.
pub const ALPHA: f64 = 0.05;
/// Power of the detectable-difference column.
pub const POWER: f64 = 0.8;

/// The runs of one setting.
#[derive(Debug, Clone)]
pub struct Setting {
    pub label: String,
    /// Run folders with a progress.csv (finished runs).
    pub runs: Vec<PathBuf>,
    /// Runs of the setting that are not finished (left out of the statistics).
    pub unfinished: usize,
}

/// A column's mean and 95% band per epoch across a setting's runs.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    pub label: String,
    pub n: usize,
    pub mean: Vec<f64>,
    /// Half-width of the 95% interval per epoch (NaN for one run).
    pub half_width: Vec<f64>,
    /// Mean environment steps at each epoch's end.
    pub env_steps: Vec<f64>,
}

/// One setting's row.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub label: String,
    pub n: usize,
    pub unfinished: usize,
    /// Per run, the mean of the column over the last K epochs.
    pub finals: Vec<f64>,
    pub final_value: Interval,
    /// Against the control (absent for the control itself or without one).
    pub vs_control: Option<Welch>,
    pub p_holm: Option<f64>,
    /// Smallest difference from the control detectable at α = 0.05, power 0.8, with this
    /// setting's and the control's pooled spread and the smaller n.
    pub detectable_diff: Option<f64>,
    pub acting_energy_per_epoch_j: f64,
    pub acting_time_per_epoch_s: f64,
    pub mask_energy_share: f64,
    pub mask_time_share: f64,
}

impl Row {
    /// The mask bits' energy per epoch, J (0 when the acting path spent none).
    pub fn mask_energy_per_epoch_j(&self) -> f64 {
        if self.acting_energy_per_epoch_j == 0.0 {
            0.0
        } else {
            self.acting_energy_per_epoch_j * self.mask_energy_share
        }
    }
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub column: String,
    pub last_epochs: usize,
    pub alpha: f64,
    pub control: Option<String>,
    pub rows: Vec<Row>,
    #[serde(skip)]
    pub curves: Vec<Curve>,
    /// The rows are pairs, each second tested against its first (`train compare --pairs`), one
    /// test per pair, so Holm's p equals Welch's.
    #[serde(skip)]
    pub pairs: bool,
}

struct RunData {
    col: Vec<f64>,
    steps: Vec<f64>,
    energy: Vec<f64>,
    time: Vec<f64>,
    mask_energy: Vec<f64>,
    mask_time: Vec<f64>,
}

fn read_run(dir: &Path, column: &str) -> Result<RunData> {
    let t = crate::sweep::state::RunTable::read(dir)?;
    let get = |name: &str| t.column(name);
    let col = t.require(column)?;
    let nan = || vec![f64::NAN; t.rows.len()];
    Ok(RunData {
        col,
        steps: get(column::ENV_STEPS).unwrap_or_else(nan),
        energy: get(column::ACTING_ENERGY_J).unwrap_or_else(nan),
        time: get(column::ACTING_TIME_S).unwrap_or_else(nan),
        mask_energy: get(column::ACTING_MASK_ENERGY_J).unwrap_or_else(nan),
        mask_time: get(column::ACTING_MASK_TIME_S).unwrap_or_else(nan),
    })
}

/// A run's final value: the mean of its column over the last `last` epochs (all of them when it
/// has fewer).
pub fn final_of(col: &[f64], last: usize) -> f64 {
    mean(&col[col.len().saturating_sub(last)..])
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Analyse `settings`; `control` is the index of the control setting, if any.
pub fn analyze(settings: &[Setting], control: Option<usize>, column: &str, last: usize) -> Result<Report> {
    if last == 0 {
        return Err(Error::out_of_range("last", 0, ">= 1"));
    }
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    let mut finals_of = Vec::new();
    for s in settings {
        let data: Vec<RunData> = s
            .runs
            .iter()
            .map(|r| read_run(r, column))
            .collect::<Result<_>>()?;
        let n_ep = data.iter().map(|d| d.col.len()).min().unwrap_or(0);
        let finals: Vec<f64> = data.iter().map(|d| final_of(&d.col, last)).collect();
        let mut cm = Vec::new();
        let mut ch = Vec::new();
        let mut cs = Vec::new();
        for e in 0..n_ep {
            let at: Vec<f64> = data.iter().map(|d| d.col[e]).collect();
            let i = stats::t_interval(&at, ALPHA);
            cm.push(i.mean);
            ch.push(i.half_width);
            cs.push(mean(&data.iter().map(|d| d.steps[e]).collect::<Vec<_>>()));
        }
        curves.push(Curve {
            label: s.label.clone(),
            n: data.len(),
            mean: cm,
            half_width: ch,
            env_steps: cs,
        });
        let per_epoch =
            |f: fn(&RunData) -> &Vec<f64>| mean(&data.iter().map(|d| mean(f(d))).collect::<Vec<_>>());
        let (e, t) = (per_epoch(|d| &d.energy), per_epoch(|d| &d.time));
        let (me, mt) = (per_epoch(|d| &d.mask_energy), per_epoch(|d| &d.mask_time));
        rows.push(Row {
            label: s.label.clone(),
            n: data.len(),
            unfinished: s.unfinished,
            final_value: stats::t_interval(&finals, ALPHA),
            finals: finals.clone(),
            vs_control: None,
            p_holm: None,
            detectable_diff: None,
            acting_energy_per_epoch_j: e,
            acting_time_per_epoch_s: t,
            mask_energy_share: if e > 0.0 { me / e } else { f64::NAN },
            mask_time_share: if t > 0.0 { mt / t } else { f64::NAN },
        });
        finals_of.push(finals);
    }
    if let Some(c) = control {
        let mut ps = Vec::new();
        let mut who = Vec::new();
        for i in 0..rows.len() {
            if i == c {
                continue;
            }
            let w = stats::welch(&finals_of[i], &finals_of[c]);
            let (_, sa, na) = stats::mean_sd(&finals_of[i]);
            let (_, sb, nb) = stats::mean_sd(&finals_of[c]);
            let pooled = ((sa * sa + sb * sb) / 2.0).sqrt();
            rows[i].detectable_diff = Some(stats::detectable_difference(pooled, na.min(nb), ALPHA, POWER));
            rows[i].vs_control = Some(w);
            ps.push(w.p);
            who.push(i);
        }
        for (k, p) in stats::holm(&ps).into_iter().enumerate() {
            rows[who[k]].p_holm = Some(p);
        }
    }
    Ok(Report {
        column: column.to_string(),
        last_epochs: last,
        alpha: ALPHA,
        control: control.map(|c| settings[c].label.clone()),
        rows,
        curves,
        pairs: false,
    })
}

/// The axes a setting is named by (every axis but `seed`), comma-separated.
fn named_axes(plan: &Plan) -> String {
    plan.axes
        .iter()
        .filter(|a| *a != "seed")
        .cloned()
        .collect::<Vec<_>>()
        .join(", ")
}

/// The settings of a plan: its runs grouped by every axis value but the seed, in plan order,
/// finished runs only; and the index of the control setting, the one whose axis values match
/// every `AXIS=VALUE` of `control`.
pub fn plan_settings(plan: &Plan, control: &[(String, String)]) -> Result<(Vec<Setting>, Option<usize>)> {
    for (k, _) in control {
        if !plan.axes.contains(k) || k == "seed" {
            return Err(Error::in_field(
                "control",
                format!("`{k}` is not an axis of this sweep; valid: {}", named_axes(plan)),
            ));
        }
    }
    let mut keys: Vec<Vec<(String, serde_json::Value)>> = Vec::new();
    let mut settings: Vec<Setting> = Vec::new();
    for r in &plan.runs {
        let key: Vec<(String, serde_json::Value)> = r
            .assignment
            .iter()
            .filter(|(k, _)| k != "seed")
            .cloned()
            .collect();
        let i = match keys
            .iter()
            .position(|k| k.iter().zip(&key).all(|((_, a), (_, b))| json_eq(a, b)))
        {
            Some(i) => i,
            None => {
                let label = if key.is_empty() {
                    plan.name.clone()
                } else {
                    setting_label(&r.assignment)
                };
                keys.push(key);
                settings.push(Setting {
                    label,
                    runs: Vec::new(),
                    unfinished: 0,
                });
                keys.len() - 1
            }
        };
        let dir = plan.run_dir(r);
        if state(&dir) == State::Done {
            settings[i].runs.push(dir);
        } else {
            settings[i].unfinished += 1;
        }
    }
    let control = if control.is_empty() {
        None
    } else {
        let hits: Vec<usize> = keys
            .iter()
            .enumerate()
            .filter(|(_, k)| {
                control.iter().all(|(ck, cv)| {
                    let want =
                        serde_json::from_str(cv).unwrap_or_else(|_| serde_json::Value::String(cv.clone()));
                    k.iter()
                        .any(|(a, v)| a == ck && (json_eq(v, &want) || value_text(v) == *cv))
                })
            })
            .map(|(i, _)| i)
            .collect();
        let spec: Vec<String> = control.iter().map(|(k, v)| format!("{k}={v}")).collect();
        match hits.as_slice() {
            [i] => Some(*i),
            [] => {
                return Err(Error::in_field(
                    "control",
                    format!("{}: matches no setting", spec.join(",")),
                ));
            }
            many => {
                return Err(Error::in_field(
                    "control",
                    format!(
                        "{}: matches {} settings ({}); name more axes",
                        spec.join(","),
                        many.len(),
                        many.iter()
                            .map(|&i| settings[i].label.clone())
                            .collect::<Vec<_>>()
                            .join("; ")
                    ),
                ));
            }
        }
    };
    settings.retain(|s| !s.runs.is_empty() || s.unfinished > 0);
    Ok((settings, control))
}

/// The facets of a plan: the whole plan (named ""), or with `by`, one sub-plan per value of
/// that axis (named `AXIS=VALUE`), in the order the values first appear.
pub fn facets(plan: &Plan, by: Option<&str>) -> Result<Vec<(String, Plan)>> {
    let Some(axis) = by else {
        return Ok(vec![(String::new(), plan.clone())]);
    };
    if !plan.axes.iter().any(|a| a == axis) || axis == "seed" {
        return Err(Error::in_field(
            "by",
            format!(
                "`{axis}` is not an axis of this sweep; valid: {}",
                named_axes(plan)
            ),
        ));
    }
    let text = |r: &crate::sweep::plan::Run| {
        r.assignment
            .iter()
            .find(|(k, _)| k == axis)
            .map(|(_, v)| value_text(v))
            .unwrap_or_default()
    };
    let mut values: Vec<String> = Vec::new();
    for r in &plan.runs {
        if !values.contains(&text(r)) {
            values.push(text(r));
        }
    }
    Ok(values
        .into_iter()
        .map(|v| {
            let mut sub = plan.clone();
            sub.runs.retain(|r| text(r) == v);
            (format!("{axis}={v}"), sub)
        })
        .collect())
}

/// A number with `digits` decimals, `–` for NaN (the reports' tables).
pub fn fixed(v: f64, digits: usize) -> String {
    if v.is_nan() {
        "–".into()
    } else {
        format!("{v:.digits$}")
    }
}

/// A p-value: 4 decimals, scientific below 10⁻⁴, `–` for NaN.
pub fn pval(p: f64) -> String {
    if p.is_nan() {
        "–".into()
    } else if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

impl Report {
    /// The Markdown table.
    pub fn markdown(&self) -> String {
        let test = if self.pairs {
            "Welch's t-test of the second setting of each pair against the first (one test per pair, so Holm's p is Welch's)".to_string()
        } else {
            format!(
                "Welch's t-test against the control{}, Holm-corrected",
                self.control
                    .as_ref()
                    .map(|c| format!(" `{c}`"))
                    .unwrap_or_else(|| " (none given)".into())
            )
        };
        let mut s = format!(
            "{} (mean of the last {} epochs per run), mean over seeds with its 95% interval (Student t); \
             {test}; Δ80: the smallest difference 80% power detects at α = 0.05 with these seeds' spread.\n\n",
            self.column, self.last_epochs,
        );
        s += "| setting | n | final (95% CI) | per seed | Δ vs control | p (Welch) | p (Holm) | Δ80 | acting energy / epoch | acting time / epoch | mask share of energy | mask share of time |\n";
        s += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for r in &self.rows {
            let f = &r.final_value;
            let per: Vec<String> = r.finals.iter().map(|v| fixed(*v, 1)).collect();
            let n = if r.unfinished > 0 {
                format!("{} (+{} unfinished)", r.n, r.unfinished)
            } else {
                r.n.to_string()
            };
            let (d, p) = match &r.vs_control {
                Some(w) => (fixed(w.diff, 1), pval(w.p)),
                None => ("control".into(), "–".into()),
            };
            let share = |x: f64| {
                if x.is_nan() {
                    "–".into()
                } else {
                    eng_sig(x * 100.0, "%", 3).replace(" %", "%")
                }
            };
            s += &format!(
                "| {} | {n} | {} ± {} [{}, {}] | {} | {d} | {p} | {} | {} | {} | {} | {} | {} |\n",
                r.label,
                fixed(f.mean, 1),
                fixed(f.half_width, 1),
                fixed(f.lo(), 1),
                fixed(f.hi(), 1),
                per.join(", "),
                r.p_holm.map_or("–".into(), pval),
                r.detectable_diff.map_or("–".into(), |x| fixed(x, 1)),
                if r.acting_energy_per_epoch_j.is_nan() {
                    "–".into()
                } else {
                    eng_sig(r.acting_energy_per_epoch_j, "J", 4)
                },
                if r.acting_time_per_epoch_s.is_nan() {
                    "–".into()
                } else {
                    eng_sig(r.acting_time_per_epoch_s, "s", 4)
                },
                share(r.mask_energy_share),
                share(r.mask_time_share),
            );
        }
        s
    }

    /// The CSV twin (full precision, units in the column names).
    pub fn csv(&self) -> String {
        let mut s = csv_line(&[
            "setting",
            "n",
            "unfinished",
            "final_mean",
            "final_ci95_low",
            "final_ci95_high",
            "final_sd",
            "diff_vs_control",
            "welch_t",
            "welch_df",
            "p_welch",
            "p_holm",
            "detectable_diff_power80",
            "acting_energy_per_epoch_j",
            "acting_time_per_epoch_s",
            "mask_energy_share",
            "mask_time_share",
        ]);
        for r in &self.rows {
            let f = &r.final_value;
            let w = r.vs_control;
            let o = |x: Option<f64>| csv_num(x.filter(|v| !v.is_nan()));
            s += &csv_line(&[
                r.label.clone(),
                r.n.to_string(),
                r.unfinished.to_string(),
                o(Some(f.mean)),
                o(Some(f.lo())),
                o(Some(f.hi())),
                o(Some(f.sd)),
                o(w.map(|w| w.diff)),
                o(w.map(|w| w.t)),
                o(w.map(|w| w.df)),
                o(w.map(|w| w.p)),
                o(r.p_holm),
                o(r.detectable_diff),
                o(Some(r.acting_energy_per_epoch_j)),
                o(Some(r.acting_time_per_epoch_s)),
                o(Some(r.mask_energy_share)),
                o(Some(r.mask_time_share)),
            ]);
        }
        s
    }
}

/// Mean lines with translucent 95% bands, against epochs or environment steps
/// ([`crate::report::plot::bands_svg`]).
pub fn curves_svg(curves: &[Curve], title: &str, y_desc: &str, by_steps: bool) -> Result<String> {
    let bands: Vec<Band> = curves
        .iter()
        .map(|c| Band {
            name: format!("{} (n = {})", c.label, c.n),
            points: (0..c.mean.len())
                .map(|e| {
                    let x = if by_steps { c.env_steps[e] } else { (e + 1) as f64 };
                    (x, c.mean[e], c.half_width[e])
                })
                .collect(),
        })
        .collect();
    let (x_desc, x_from) = if by_steps {
        ("environment steps", 0.0)
    } else {
        ("epoch", 1.0)
    };
    bands_svg(&bands, title, x_desc, y_desc, x_from).map_err(|e| e.context("learning-curve plot"))
}

impl super::output::Study for Report {
    fn stem(&self) -> &'static str {
        "report"
    }

    fn markdown(&self) -> String {
        Report::markdown(self)
    }

    fn csv(&self) -> String {
        Report::csv(self)
    }

    fn figures(&self, title: &str) -> Result<Vec<(String, String)>> {
        let y = format!("{} (mean, 95% band over seeds)", self.column);
        Ok(vec![
            (
                "curves_epoch.svg".into(),
                curves_svg(&self.curves, title, &y, false)?,
            ),
            (
                "curves_env_steps.svg".into(),
                curves_svg(&self.curves, title, &y, true)?,
            ),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(dir: &Path, returns: &[f64]) {
        std::fs::create_dir_all(dir).unwrap();
        let mut s = "Epoch,AverageReturn,EnvSteps,acting_energy_j,acting_time_s,acting_mask_energy_j,acting_mask_time_s\n".to_string();
        for (e, r) in returns.iter().enumerate() {
            s += &format!("{e},{r},{},2.0,1.0,0.5,0.25\n", (e + 1) * 1000);
        }
        std::fs::write(dir.join("progress.csv"), s).unwrap();
    }

    #[test]
    fn finals_intervals_and_tests_come_from_the_runs() {
        let d = tempfile::tempdir().unwrap();
        let mk = |name: &str, finals: &[f64]| {
            let runs: Vec<PathBuf> = finals
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let p = d.path().join(format!("{name}{i}"));
                    run(&p, &[0.0, 0.0, *f, *f]);
                    p
                })
                .collect();
            Setting {
                label: name.into(),
                runs,
                unfinished: 0,
            }
        };
        let s = vec![
            mk("a", &[1.0, 2.0, 3.0, 4.0, 5.0]),
            mk("b", &[3.0, 4.0, 5.0, 6.0, 8.0]),
        ];
        let r = analyze(&s, Some(0), "AverageReturn", 2).unwrap();
        assert_eq!(r.rows[1].finals, vec![3.0, 4.0, 5.0, 6.0, 8.0]);
        assert_eq!(r.rows[0].final_value.mean, 3.0);
        let w = r.rows[1].vs_control.unwrap();
        assert!((w.p - 0.084_956_066_297_243_37).abs() < 1e-9, "{w:?}"); // scipy, see stats.rs
        assert_eq!(r.rows[1].p_holm, Some(w.p));
        assert!((r.rows[0].mask_energy_share - 0.25).abs() < 1e-12);
        assert!(r.markdown().contains("| b | 5 |"));
        assert!(r.csv().lines().count() == 3);
        assert!(curves_svg(&r.curves, "t", "y", true).unwrap().contains("<svg"));
        let e = analyze(&s, None, "NoSuchColumn", 2).err().unwrap();
        assert!(
            e.message.contains("NoSuchColumn") && e.message.contains("progress.csv"),
            "{e}"
        );
    }
}
