//! `psoc sweep`: plan a grid of training runs, run it here or as a Slurm job array, follow it,
//! and report it with confidence intervals (`docs/sweeps.md`).

use crate::error::{Error, Result};
use crate::sweep::exec::{self, RunOptions};
use crate::sweep::grid::value_text;
use crate::sweep::plan::{self, Planned};
use crate::sweep::report;
use crate::sweep::slurm::{self, SlurmOptions};
use clap::{Args as ClapArgs, Subcommand};
use std::path::PathBuf;

/// Grids of training runs; see docs/sweeps.md.
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: Cmd,
}

#[derive(Debug, Subcommand)]
pub enum Cmd {
    /// Expand a psoc-sweep/1 grid into DIR: sweep.json, runs.csv, one folder per run.
    Plan {
        /// The grid file.
        grid: PathBuf,
        /// The sweep folder (created; the same grid again changes nothing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Run every unfinished run of DIR, N at a time; a partly done run resumes.
    Run {
        dir: PathBuf,
        /// Runs at a time. Default 1.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Only these run indices, comma-separated (as runs.csv numbers them).
        #[arg(long, value_name = "I,J,…")]
        only: Option<String>,
        /// Run failed runs again (by default they are skipped).
        #[arg(long)]
        retry_failed: bool,
        /// Plain lines, no progress bars.
        #[arg(long)]
        plain: bool,
    },
    /// The state of every run (pending, running, done, failed) and the epochs done.
    Status {
        dir: PathBuf,
        /// JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Write DIR/slurm/array.sbatch, one array task per run not done; --submit runs sbatch.
    Slurm {
        dir: PathBuf,
        /// Submit with sbatch and print the job id.
        #[arg(long)]
        submit: bool,
        #[arg(long, value_name = "P")]
        partition: Option<String>,
        /// Time limit per task, HH:MM:SS.
        #[arg(long, value_name = "HH:MM:SS")]
        time: Option<String>,
        /// CPUs per task. Default 1 (a run uses one core).
        #[arg(long, value_name = "C")]
        cpus_per_task: Option<u32>,
        /// At most K tasks at once.
        #[arg(long, value_name = "K")]
        max_parallel: Option<u32>,
        /// An extra sbatch option for the script (repeatable), e.g. --sbatch-arg=--mem=4G.
        #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
        sbatch_arg: Vec<String>,
    },
    /// Report the finished runs: curves with 95% bands, final values with 95% CIs, Welch
    /// against a control with Holm's correction, acting energy and its mask share.
    Report {
        dir: PathBuf,
        /// Write report.md, report.csv, report.json and SVG curves here (default DIR/report).
        #[arg(long, value_name = "DIR2")]
        out: Option<PathBuf>,
        /// The control setting, by axis values: AXIS=VALUE,… (e.g. keep=1).
        #[arg(long, value_name = "AXIS=VALUE,…")]
        control: Option<String>,
        /// The progress.csv column. Default AverageReturn.
        #[arg(long, default_value = "AverageReturn")]
        column: String,
        /// Epochs at the end averaged into a run's final value. Default 10.
        #[arg(long, default_value_t = 10)]
        last: usize,
        /// One report per value of this axis (e.g. `env`), each with its own control, in
        /// DIR2/AXIS=VALUE/.
        #[arg(long, value_name = "AXIS")]
        by: Option<String>,
        /// Add a study beside the report: `pareto` (the reward–energy front, with Γ of acting
        /// from the actor workload) or `tolerance` (battery and learning verdict per
        /// non-ideality level). Repeatable.
        #[arg(long, value_enum)]
        study: Vec<Study>,
        /// Actor-workload forward passes behind each point's Γ (pareto). Default 100000.
        #[arg(long, default_value_t = crate::sweep::pareto::DEFAULT_FORWARDS)]
        forwards: u64,
        /// Relative energy difference counted as a tie on the fronts (pareto). Default 0.01.
        #[arg(long, default_value_t = crate::sweep::pareto::DEFAULT_COST_TOLERANCE)]
        front_tolerance: f64,
        /// Bits the battery draws per setting (tolerance). Default 2^20.
        #[arg(long, default_value_t = crate::sweep::tolerance::DEFAULT_BATTERY_BITS)]
        battery_bits: u64,
        /// The battery's family-wise α (tolerance). Default 0.01.
        #[arg(long, default_value_t = crate::sweep::tolerance::DEFAULT_BATTERY_ALPHA)]
        battery_alpha: f64,
        /// Streams the battery tests per setting (tolerance), seeds study-seed, study-seed + 1, …
        /// Default 5.
        #[arg(long, default_value_t = crate::sweep::tolerance::DEFAULT_BATTERY_STREAMS)]
        battery_streams: usize,
        /// Seed of the studies' own draws: the actor workload and the battery's first stream.
        /// Default 1.
        #[arg(long, default_value_t = 1)]
        study_seed: u64,
    },
}

/// A study `sweep report` can add.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Study {
    Pareto,
    Tolerance,
}

fn indices(s: &str) -> Result<Vec<usize>> {
    s.split(',')
        .map(|t| {
            t.trim().parse::<usize>().map_err(|_| {
                Error::bad_input(format!(
                    "--only: `{t}` is not a run index; valid: I,J,… (non-negative integers)"
                ))
            })
        })
        .collect()
}

/// `AXIS=VALUE,…` as pairs.
pub fn parse_control(s: &str) -> Result<Vec<(String, String)>> {
    s.split(',')
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .filter(|(k, _)| !k.is_empty())
                .ok_or_else(|| Error::bad_input(format!("--control: `{kv}` is not AXIS=VALUE")))
        })
        .collect()
}

pub fn run(a: &Args) -> Result<()> {
    match &a.cmd {
        Cmd::Plan { grid, out } => {
            match plan::plan(grid, out)? {
                Planned::New(n) => println!("{}: planned {n} runs (runs.csv lists them)", out.display()),
                Planned::Unchanged(n) => println!(
                    "{}: already holds this grid's plan of {n} runs; nothing changed",
                    out.display()
                ),
            }
            Ok(())
        }
        Cmd::Run {
            dir,
            jobs,
            only,
            retry_failed,
            plain,
        } => {
            if *jobs == 0 {
                return Err(Error::out_of_range("--jobs", 0, ">= 1"));
            }
            let abs = plan::enter(dir)?;
            let p = plan::load(&abs)?;
            let opt = RunOptions {
                jobs: *jobs,
                only: only.as_deref().map(indices).transpose()?,
                retry_failed: *retry_failed,
                plain: *plain,
            };
            let o = exec::run(&p, &opt)?;
            println!(
                "{}: {} finished, {} failed, {} skipped (done, failed before, or running elsewhere)",
                dir.display(),
                o.finished.len(),
                o.failed.len(),
                o.skipped.len()
            );
            if o.failed.is_empty() {
                Ok(())
            } else {
                Err(Error::internal(format!(
                    "runs {:?} failed; their errors are in their failed.json (`psoc sweep status {}`)",
                    o.failed,
                    dir.display()
                )))
            }
        }
        Cmd::Status { dir, json } => {
            let abs = plan::enter(dir)?;
            let p = plan::load(&abs)?;
            let st = exec::status(&p);
            let count = |name: &str| st.iter().filter(|s| s.state.name() == name).count();
            let (ed, et): (usize, usize) = (
                st.iter().map(|s| s.epochs_done).sum(),
                st.iter().map(|s| s.epochs).sum(),
            );
            if *json {
                let v = serde_json::json!({
                    "sweep": p.name,
                    "runs": st,
                    "totals": { "runs": st.len(), "pending": count("pending"), "running": count("running"),
                                "done": count("done"), "failed": count("failed"), "epochs_done": ed, "epochs": et },
                });
                println!(
                    "{}",
                    serde_json::to_string_pretty(&v).map_err(|e| Error::internal(e.to_string()))?
                );
            } else {
                let mut rows = Vec::new();
                for s in &st {
                    let note = match &s.state {
                        exec::State::Failed { error } => error.lines().next().unwrap_or("").to_string(),
                        exec::State::Running { host, pid } => format!("{host}, pid {pid}"),
                        _ => String::new(),
                    };
                    rows.push(vec![
                        s.index.to_string(),
                        s.folder.clone(),
                        s.state.name().to_string(),
                        format!("{}/{}", s.epochs_done, s.epochs),
                        note,
                    ]);
                }
                print!(
                    "{}",
                    crate::report::render_table(&["index", "folder", "state", "epochs", "note"], &rows)
                );
                println!(
                    "{} runs: {} done, {} running, {} pending, {} failed; {ed} of {et} epochs done",
                    st.len(),
                    count("done"),
                    count("running"),
                    count("pending"),
                    count("failed")
                );
            }
            Ok(())
        }
        Cmd::Slurm {
            dir,
            submit,
            partition,
            time,
            cpus_per_task,
            max_parallel,
            sbatch_arg,
        } => {
            let abs = plan::enter(dir)?;
            let p = plan::load(&abs)?;
            let opt = SlurmOptions {
                partition: partition.clone(),
                time: time.clone(),
                cpus_per_task: *cpus_per_task,
                max_parallel: *max_parallel,
                sbatch_args: sbatch_arg.clone(),
            };
            let exe = std::env::current_exe().map_err(|e| Error::internal(format!("path of psoc: {e}")))?;
            match slurm::write_script(&p, &opt, &exe)? {
                None => println!("{}: every run is done; no job to submit", dir.display()),
                Some((script, todo)) => {
                    println!("{}: {} tasks", script.display(), todo.len());
                    if *submit {
                        println!("{}", slurm::submit(&script)?);
                    }
                }
            }
            Ok(())
        }
        Cmd::Report {
            dir,
            out,
            control,
            column,
            last,
            by,
            study,
            forwards,
            front_tolerance,
            battery_bits,
            battery_alpha,
            battery_streams,
            study_seed,
        } => {
            // The studies' arguments are checked before any file is written.
            crate::sweep::pareto::check_args(*forwards, *front_tolerance)?;
            crate::sweep::tolerance::check_args(*battery_bits, *battery_alpha, *battery_streams)?;
            let seeds: Vec<u64> = (0..*battery_streams as u64)
                .map(|k| study_seed.wrapping_add(k))
                .collect();
            let here =
                std::env::current_dir().map_err(|e| Error::internal(format!("current folder: {e}")))?;
            let out = out.as_ref().map(|o| here.join(o));
            let abs = plan::enter(dir)?;
            let p = plan::load(&abs)?;
            let control = control
                .as_deref()
                .map(parse_control)
                .transpose()?
                .unwrap_or_default();
            let out = out.unwrap_or_else(|| abs.join("report"));
            // The facets: the whole plan, or one sub-plan per value of `--by`.
            let facets: Vec<(String, plan::Plan)> = match by {
                None => vec![(String::new(), p.clone())],
                Some(axis) => {
                    if !p.axes.contains(axis) || axis == "seed" {
                        return Err(Error::bad_input(format!(
                            "--by: `{axis}` is not an axis of this sweep; valid: {}",
                            p.axes
                                .iter()
                                .filter(|a| *a != "seed")
                                .cloned()
                                .collect::<Vec<_>>()
                                .join(", ")
                        )));
                    }
                    let text = |r: &plan::Run| {
                        r.assignment
                            .iter()
                            .find(|(k, _)| k == axis)
                            .map(|(_, v)| value_text(v))
                            .unwrap_or_default()
                    };
                    let mut values: Vec<String> = Vec::new();
                    for r in &p.runs {
                        if !values.contains(&text(r)) {
                            values.push(text(r));
                        }
                    }
                    values
                        .into_iter()
                        .map(|v| {
                            let mut sub = p.clone();
                            sub.runs.retain(|r| text(r) == v);
                            (format!("{axis}={v}"), sub)
                        })
                        .collect()
                }
            };
            for (name, sub) in &facets {
                let (settings, ctrl) = report::plan_settings(sub, &control)
                    .map_err(|e| if name.is_empty() { e } else { e.context(name) })?;
                if settings.iter().all(|s| s.runs.is_empty()) {
                    return Err(Error::bad_input(format!(
                        "{}: no run is finished yet; nothing to report",
                        dir.display()
                    )));
                }
                let r = report::analyze(&settings, ctrl, column, *last)?;
                let (dest, title) = if name.is_empty() {
                    (out.clone(), format!("sweep {}", p.name))
                } else {
                    (out.join(name), format!("sweep {}, {name}", p.name))
                };
                r.write(&dest, &title)?;
                if !name.is_empty() {
                    println!("## {name}\n");
                }
                print!("{}", r.markdown());
                let mut files =
                    "report.md, report.csv, report.json, curves_epoch.svg, curves_env_steps.svg".to_string();
                if study.contains(&Study::Pareto) {
                    let f =
                        crate::sweep::pareto::study(&r, &settings, *forwards, *study_seed, *front_tolerance)?;
                    f.write(&dest, &title)?;
                    print!("\n{}", f.markdown());
                    files += ", pareto.md, pareto.csv, pareto.json, pareto.svg";
                }
                if study.contains(&Study::Tolerance) {
                    let t =
                        crate::sweep::tolerance::study(&r, &settings, *battery_bits, *battery_alpha, &seeds)?;
                    t.write(&dest, &title)?;
                    print!("\n{}", t.markdown());
                    files += ", tolerance.md, tolerance.csv, tolerance.json, tolerance.svg";
                }
                println!("\nwritten to {} ({files})\n", dest.display());
            }
            Ok(())
        }
    }
}
