//! `psoc sweep report`'s whole job on a grid: the report per facet, the decisions under the
//! grid's own `decision` (or an ad-hoc metric and δ), the studies asked for (pareto,
//! tolerance), a design grid's report by family, and rliable's `scores.json` — the files
//! written and the Markdown said, in the order a reader wants them.

use super::output::Study as _;
use super::report;
use crate::error::{Error, Result};
use crate::sweep::metric::Metric;
use crate::sweep::plan;
use std::path::PathBuf;

/// What `psoc sweep report` was asked.
#[derive(Debug, Clone)]
pub struct GridReport {
    /// The grid's folder.
    pub dir: PathBuf,
    /// Where the files go (default DIR/report), relative to the current folder.
    pub out: Option<PathBuf>,
    /// The control setting as axis values (default: the decision's control).
    pub control: Vec<(String, String)>,
    /// The progress.csv column.
    pub column: String,
    /// Epochs at the end averaged into a run's final value.
    pub last: usize,
    /// One report per value of this axis.
    pub by: Option<String>,
    /// The studies beside the report.
    pub pareto: bool,
    pub tolerance: bool,
    /// Actor-workload forward passes behind each point's Γ (pareto).
    pub forwards: u64,
    /// Relative energy difference counted as a tie on the fronts (pareto).
    pub front_tolerance: f64,
    /// Bits, α and streams of the battery per setting (tolerance).
    pub battery_bits: u64,
    pub battery_alpha: crate::quality::Alpha,
    pub battery_streams: usize,
    /// Seed of the studies' own draws and of the bootstrap intervals.
    pub study_seed: u64,
    /// An ad-hoc decision (no `decision` in the grid): its metric and δ.
    pub metric: Option<Metric>,
    pub delta: Option<f64>,
    /// Bootstrap resamples of the decisions' intervals.
    pub bootstrap_reps: usize,
}

impl GridReport {
    /// Write every file and hand the Markdown to `say` as it is made.
    pub fn run(&self, say: &mut dyn FnMut(&str)) -> Result<()> {
        let o = self;
        // The studies' arguments are checked before any file is written.
        crate::study::pareto::check_args(o.forwards, o.front_tolerance)?;
        crate::study::tolerance::check_args(o.battery_bits, o.battery_streams)?;
        let seeds: Vec<u64> = (0..o.battery_streams as u64)
            .map(|k| o.study_seed.wrapping_add(k))
            .collect();
        let here = std::env::current_dir().map_err(|e| Error::internal(format!("current folder: {e}")))?;
        let out = o.out.as_ref().map(|x| here.join(x));
        let abs = plan::enter(&o.dir)?;
        let p = plan::load(&abs)?;
        let mut control = o.control.clone();
        let design = match (&p.decision, o.metric, o.delta) {
            (Some(_), Some(_), _) => {
                return Err(Error::in_field(
                    "metric",
                    "this grid names its primary metric and δ in its `decision`; drop metric and delta",
                ));
            }
            (Some(d), None, _) => {
                if control.is_empty() {
                    control = d.control_text();
                }
                Some(d.clone())
            }
            (None, Some(m), Some(dl)) => Some(crate::study::verdicts::adhoc_design(&o.column, m, dl)?),
            _ => None,
        };
        if design.is_some() && control.is_empty() {
            return Err(Error::in_field(
                "metric",
                "deciding needs a control; give control AXIS=VALUE",
            ));
        }
        let out = out.unwrap_or_else(|| abs.join("report"));
        // rliable's score_dict over the whole grid (the environments are its tasks), under the
        // primary metric when there is one, else the report's final value.
        let how = match &design {
            Some(d) => crate::study::scores::Score::Metric {
                column: d.column.clone(),
                metric: d.metric,
            },
            None => crate::study::scores::Score::Final {
                column: o.column.clone(),
                last: o.last,
            },
        };
        let scores = crate::study::scores::scores(&p, &how)?;
        let facets = report::facets(&p, o.by.as_deref())?;
        for (name, sub) in &facets {
            let (settings, ctrl) = report::plan_settings(sub, &control)
                .map_err(|e| if name.is_empty() { e } else { e.context(name) })?;
            if settings.iter().all(|s| s.runs.is_empty()) {
                return Err(Error::bad_input(format!(
                    "{}: no run is finished yet; nothing to report",
                    o.dir.display()
                )));
            }
            let r = report::analyze(&settings, ctrl, &o.column, o.last)?;
            let decided = match (&design, ctrl) {
                (Some(d), Some(c)) => Some(crate::study::verdicts::decide(
                    sub,
                    &settings,
                    c,
                    d,
                    o.bootstrap_reps,
                    o.study_seed,
                )?),
                _ => None,
            };
            let (dest, title) = if name.is_empty() {
                (out.clone(), format!("sweep {}", p.name))
            } else {
                (out.join(name), format!("sweep {}, {name}", p.name))
            };
            let mut files = r.write(&dest, &title)?;
            if !name.is_empty() {
                say(&format!("## {name}\n\n"));
            }
            say(&r.markdown());
            if let Some(d) = &decided {
                files.extend(d.write(&dest, &title)?);
                say(&format!("\n{}", d.markdown()));
            }
            if o.pareto {
                let f =
                    crate::study::pareto::study(&r, &settings, o.forwards, o.study_seed, o.front_tolerance)?;
                files.extend(f.write(&dest, &title)?);
                say(&format!("\n{}", f.markdown()));
            }
            if o.tolerance {
                let t =
                    crate::study::tolerance::study(&r, &settings, o.battery_bits, o.battery_alpha, &seeds)?;
                files.extend(t.write(&dest, &title)?);
                say(&format!("\n{}", t.markdown()));
            }
            let files = files.join(", ");
            say(&format!("\nwritten to {} ({files})\n\n", dest.display()));
        }
        if p.design.is_some() {
            let dr = crate::study::design_report::report(&p)?;
            let files = dr.write(&out, &format!("sweep {}", p.name))?.join(", ");
            say(&format!("\n{}", dr.markdown()));
            say(&format!("\nwritten to {} ({files})\n\n", out.display()));
        }
        let files = scores.write(&out)?.join(", ");
        say(&format!(
            "rliable's scores ({}; tasks {}) written to {} ({files})\n",
            scores.score,
            scores.tasks.join(", "),
            out.display()
        ));
        Ok(())
    }
}
