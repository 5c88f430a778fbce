//! `psoc sweep`: plan a grid of training runs, run it here or as a Slurm job array, follow it,
//! and report it with confidence intervals (`docs/sweeps.md`).

use clap::{Args as ClapArgs, Subcommand};
use psoc::error::{Error, Result};
use psoc::study::grid_report::GridReport;
use psoc::study::output::Study as _;
use psoc::study::pilot::Protocol;
use psoc::study::report;
use psoc::sweep::exec::{self, RunOptions};
use psoc::sweep::metric::Metric;
use psoc::sweep::plan::{self, Planned};
use psoc::sweep::slurm::{self, SlurmOptions};
use std::path::{Path, PathBuf};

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
        #[arg(long, value_name = "I,J,…", value_delimiter = ',')]
        only: Option<Vec<usize>>,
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
        #[arg(long, value_name = "AXIS=VALUE,…", value_delimiter = ',', value_parser = axis_value)]
        control: Vec<(String, String)>,
        /// The progress.csv column. Default AverageReturn.
        #[arg(long, default_value = psoc::train::column::AVERAGE_RETURN)]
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
        #[arg(long, default_value_t = psoc::study::pareto::DEFAULT_FORWARDS)]
        forwards: u64,
        /// Relative energy difference counted as a tie on the fronts (pareto). Default 0.01.
        #[arg(long, default_value_t = psoc::study::pareto::DEFAULT_COST_TOLERANCE)]
        front_tolerance: f64,
        /// Bits the battery draws per setting (tolerance). Default 2^20.
        #[arg(long, default_value_t = psoc::study::tolerance::DEFAULT_BATTERY_BITS)]
        battery_bits: u64,
        /// The battery's family-wise α (tolerance). Default 0.01.
        #[arg(long, default_value_t = psoc::study::tolerance::DEFAULT_BATTERY_ALPHA)]
        battery_alpha: f64,
        /// Streams the battery tests per setting (tolerance), seeds study-seed, study-seed + 1, …
        /// Default 5.
        #[arg(long, default_value_t = psoc::study::tolerance::DEFAULT_BATTERY_STREAMS)]
        battery_streams: usize,
        /// Seed of the studies' own draws: the actor workload and the battery's first stream,
        /// and of the bootstrap intervals. Default 1.
        #[arg(long, default_value_t = 1)]
        study_seed: u64,
        /// Decide the comparisons under this metric (final:K, auc, auc-half) with one look
        /// at all finished seeds; a grid with a `decision` uses its own. Needs --delta.
        #[arg(long, requires = "delta")]
        metric: Option<Metric>,
        /// The equivalence margin ±δ in the metric's units (with --metric).
        #[arg(long, requires = "metric")]
        delta: Option<f64>,
        /// Bootstrap replications of the IQM and probability-of-improvement intervals.
        #[arg(long, default_value_t = psoc::study::verdicts::DEFAULT_BOOTSTRAP_REPS)]
        bootstrap_reps: usize,
    },
    /// The pilot analysis: candidate evaluation protocols and metrics replayed on finished
    /// grids evaluated every epoch, with each one's spread across seeds, seeds needed at δ and
    /// cost in environment steps (docs/POWER.md).
    Pilot {
        /// A finished grid as DIR@AXIS=VALUE[,…][@BY]: its folder, its control, and optionally
        /// the axis it is faceted by (e.g. runs/fig8@dropout_at=none@env). Repeatable.
        #[arg(required = true, value_name = "DIR@CONTROL[@BY]")]
        grids: Vec<String>,
        /// A candidate protocol: every=K,last=M,episodes=E (repeatable). Default: rllab's
        /// (every=1) and a set of cheaper ones.
        #[arg(long)]
        protocol: Vec<Protocol>,
        /// A candidate metric: final:K, auc, auc-half (repeatable). Default all three, K = 10.
        #[arg(long)]
        metric: Vec<Metric>,
        /// The progress.csv column scored. Default AverageReturn.
        #[arg(long, default_value = psoc::train::column::AVERAGE_RETURN)]
        column: String,
        /// δ as a fraction of the control's mean. Default 0.15.
        #[arg(long, default_value_t = 0.15)]
        delta_fraction: f64,
        /// Longest episode, for cost bounds where episode lengths were not recorded. Default 1000.
        #[arg(long, default_value_t = 1000.0)]
        max_episode_steps: f64,
        /// Write pilot.md, pilot.csv, pilot.json here.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Seeds per arm for 80% power at δ, from a finished grid: to tell better/worse and to
    /// show equivalence, per comparison with the control, and the power of the seeds there.
    Power {
        dir: PathBuf,
        /// The metric: final:K, auc, auc-half (default: the grid's decision metric).
        #[arg(long)]
        metric: Option<Metric>,
        /// The margin δ in the metric's units (default: the grid's decision δ).
        #[arg(long)]
        delta: Option<f64>,
        /// The control setting AXIS=VALUE,… (default: the grid's decision control).
        #[arg(long, value_name = "AXIS=VALUE,…", value_delimiter = ',', value_parser = axis_value)]
        control: Vec<(String, String)>,
        /// The progress.csv column (default: the grid's decision column, else AverageReturn).
        #[arg(long)]
        column: Option<String>,
        /// Significance level. Default 0.05.
        #[arg(long, default_value_t = 0.05)]
        alpha: f64,
        /// Target power. Default 0.8.
        #[arg(long, default_value_t = 0.8)]
        power: f64,
        /// A design grid only: the pilot grids whose runs of the same settings plan its seeds
        /// (repeatable).
        #[arg(long, value_name = "DIR")]
        pilot: Vec<PathBuf>,
        /// Write power.md, power.csv, power.json here.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Pack a grid into DIR/pack.zst (psoc-pack/1): sweep.json, runs.csv, looks and every run's
    /// config.json, progress.csv, done.json, variant.json, policy.json; report, power and pilot
    /// read it as they read folders. The packed files are removed unless --keep-folders.
    Pack {
        dir: PathBuf,
        /// Which policy.json files to keep: all (every one in the folders) or first (per setting
        /// the finished run with the smallest seed, the store's rule).
        #[arg(long, default_value = "all")]
        policies: psoc::sweep::pack::Policies,
        /// Leave the packed files in their folders.
        #[arg(long)]
        keep_folders: bool,
    },
    /// Give a packed grid's folders back byte for byte from DIR/pack.zst, and remove the pack.
    Unpack { dir: PathBuf },
    /// Remake the generated blocks of a results document (docs/RESULTS.md, POWER.md,
    /// CODESIGN.md) from the reports of the committed grids, or check them (exit 3 on a drift).
    Doc {
        /// Rewrite this document's generated blocks in place (repeatable).
        #[arg(long, value_name = "FILE")]
        update_doc: Vec<PathBuf>,
        /// Fail when a generated block of this document differs from its grid's report (repeatable).
        #[arg(long, value_name = "FILE")]
        check_doc: Vec<PathBuf>,
    },
}

/// The candidate protocols of `sweep pilot` when none is given.
const DEFAULT_PROTOCOLS: [&str; 10] = [
    "every=1",
    "every=1,steps=1000",
    "every=2,steps=1000",
    "every=5",
    "every=5,steps=1000",
    "every=5,episodes=2",
    "every=10",
    "every=10,steps=1000",
    "every=10,last=10",
    "every=10,last=10,steps=1000",
];

/// A study `sweep report` can add.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Study {
    Pareto,
    Tolerance,
}

/// One `AXIS=VALUE` of a control setting.
fn axis_value(kv: &str) -> std::result::Result<(String, String), String> {
    kv.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| format!("`{kv}` is not AXIS=VALUE"))
}

/// `AXIS=VALUE,…` as pairs (a pilot's `DIR@CONTROL@BY` holds one).
fn parse_control(s: &str) -> Result<Vec<(String, String)>> {
    s.split(',')
        .map(|kv| axis_value(kv).map_err(|e| Error::bad_input(format!("--control: {e}"))))
        .collect()
}

/// `sweep power DESIGN --pilot P…`: the design's seeds planned on the pilot's runs.
fn power_of_design(dir: &Path, pilots: &[PathBuf], out: Option<&Path>) -> Result<()> {
    let here = std::env::current_dir().map_err(|e| Error::internal(format!("current folder: {e}")))?;
    let mut loaded = Vec::new();
    for p in pilots {
        let abs = plan::enter(&here.join(p))?;
        loaded.push(plan::load(&abs)?);
    }
    std::env::set_current_dir(&here).map_err(|e| Error::io_read(&here, e))?;
    let abs = plan::enter(dir)?;
    let p = plan::load(&abs)?;
    let t = psoc::study::design_power::plan_design(&p, &loaded)?;
    print!("{}", t.markdown());
    if let Some(o) = out {
        t.write(&here.join(o), "Power of the design")?;
    }
    Ok(())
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
                only: only.clone(),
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
            let st = exec::status(&p)?;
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
                        exec::State::Pending if s.wanted == Some(false) => {
                            "not wanted yet (a later look) or not needed (its setting is decided)".into()
                        }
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
                    psoc::report::render_table(&["index", "folder", "state", "epochs", "note"], &rows)
                );
                println!(
                    "{} runs: {} done, {} running, {} pending, {} failed; {ed} of {et} epochs done",
                    st.len(),
                    count("done"),
                    count("running"),
                    count("pending"),
                    count("failed")
                );
                if p.decision.is_some() {
                    print!("{}", psoc::sweep::looks::summary(&p)?);
                }
                if p.design.is_some() {
                    print!("{}", psoc::sweep::decide::status_text(&p)?);
                }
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
            metric,
            delta,
            bootstrap_reps,
        } => {
            let o = GridReport {
                dir: dir.clone(),
                out: out.clone(),
                control: control.clone(),
                column: column.clone(),
                last: *last,
                by: by.clone(),
                pareto: study.contains(&Study::Pareto),
                tolerance: study.contains(&Study::Tolerance),
                forwards: *forwards,
                front_tolerance: *front_tolerance,
                battery_bits: *battery_bits,
                battery_alpha: *battery_alpha,
                battery_streams: *battery_streams,
                study_seed: *study_seed,
                metric: *metric,
                delta: *delta,
                bootstrap_reps: *bootstrap_reps,
            };
            o.run(&mut |t| print!("{t}"))
        }
        Cmd::Power {
            dir,
            metric,
            delta,
            control,
            column,
            alpha,
            power,
            pilot,
            out,
        } => {
            if !pilot.is_empty() {
                return power_of_design(dir, pilot, out.as_deref());
            }
            let here =
                std::env::current_dir().map_err(|e| Error::internal(format!("current folder: {e}")))?;
            let out = out.as_ref().map(|o| here.join(o));
            let abs = plan::enter(dir)?;
            let p = plan::load(&abs)?;
            let t = psoc::study::power::plan_seeds_of_grid(
                &p,
                dir,
                *metric,
                *delta,
                control,
                column.as_deref(),
                *alpha,
                *power,
            )?;
            print!("{}", t.markdown());
            if let Some(o) = out {
                t.write(&o, "Power")?;
            }
            Ok(())
        }
        Cmd::Pilot {
            grids,
            protocol,
            metric,
            column,
            delta_fraction,
            max_episode_steps,
            out,
        } => {
            use psoc::study::pilot::{self, Source};
            let protocols: Vec<Protocol> = if protocol.is_empty() {
                DEFAULT_PROTOCOLS
                    .iter()
                    .map(|p| Protocol::parse(p))
                    .collect::<Result<_>>()?
            } else {
                protocol.clone()
            };
            let metrics: Vec<Metric> = if metric.is_empty() {
                vec![Metric::Final(10), Metric::Auc, Metric::AucHalf]
            } else {
                metric.clone()
            };
            let mut sources = Vec::new();
            for g in grids {
                let mut parts = g.split('@');
                let dir = PathBuf::from(parts.next().unwrap_or_default());
                let control = parts.next().ok_or_else(|| {
                    Error::bad_input(format!("`{g}`: give the control as DIR@AXIS=VALUE[@BY]"))
                })?;
                let by = parts.next().map(str::to_string);
                let plan = plan::load(&dir)?;
                sources.push(Source {
                    dir,
                    plan,
                    control: parse_control(control)?,
                    by,
                });
            }
            let r = pilot::analyze(
                &sources,
                &protocols,
                &metrics,
                column,
                *delta_fraction,
                report::ALPHA,
                report::POWER,
                *max_episode_steps,
            )?;
            print!("{}", r.markdown());
            if let Some(o) = out {
                r.write(o, "Pilot")?;
            }
            Ok(())
        }
        Cmd::Pack {
            dir,
            policies,
            keep_folders,
        } => {
            let abs = plan::enter(dir)?;
            let p = plan::load(&abs)?;
            let o = psoc::sweep::pack::pack(&p, *policies, *keep_folders)?;
            let left: Vec<String> = o.left.iter().map(|(k, n)| format!("{k} ×{n}")).collect();
            println!(
                "{}: packed {} files of {} runs ({} bytes) into {} ({} bytes){}{}",
                dir.display(),
                o.files,
                o.runs,
                o.bytes_in,
                psoc::sweep::store::PACK_FILE,
                o.bytes_out,
                if *keep_folders {
                    "; the folders are kept"
                } else {
                    "; the packed files are removed"
                },
                if left.is_empty() {
                    String::new()
                } else {
                    format!("; left in the run folders: {}", left.join(", "))
                }
            );
            Ok(())
        }
        Cmd::Doc {
            update_doc,
            check_doc,
        } => {
            use psoc::study::docblocks;
            let exe =
                std::env::current_exe().map_err(|e| Error::internal(format!("the psoc binary: {e}")))?;
            let root =
                std::env::current_dir().map_err(|e| Error::internal(format!("the current folder: {e}")))?;
            if update_doc.is_empty() && check_doc.is_empty() {
                return Err(Error::bad_input("give --update-doc FILE or --check-doc FILE"));
            }
            let docs: Vec<(&PathBuf, bool)> = update_doc
                .iter()
                .map(|d| (d, true))
                .chain(check_doc.iter().map(|d| (d, false)))
                .collect();
            let texts: Vec<(String, String)> = docs
                .iter()
                .map(|(d, _)| {
                    let t = std::fs::read_to_string(d).map_err(|e| Error::io_read(d, e))?;
                    Ok((t, d.display().to_string()))
                })
                .collect::<Result<_>>()?;
            let made = docblocks::splice_all(&texts, &exe, &root)?;
            for (((doc, update), (old, origin)), new) in docs.iter().zip(&texts).zip(&made) {
                if *update {
                    if new.text != *old {
                        psoc::report::write_atomic(doc, new.text.as_bytes())?;
                    }
                    let mut rewritten = 0;
                    for f in new.files.iter().filter(|f| f.differs) {
                        psoc::report::write_atomic(&root.join(&f.path), f.text.as_bytes())?;
                        rewritten += 1;
                    }
                    eprintln!(
                        "{origin}: generated blocks {}; {} tied report files, {rewritten} rewritten",
                        if new.text == *old {
                            "unchanged"
                        } else {
                            "rewritten"
                        },
                        new.files.len()
                    );
                } else {
                    docblocks::check(old, new, origin)?;
                    eprintln!("{origin}: generated blocks up to date");
                }
            }
            Ok(())
        }
        Cmd::Unpack { dir } => {
            let n = psoc::sweep::store::unpack(dir)?;
            println!(
                "{}: unpacked {n} files; {} removed",
                dir.display(),
                psoc::sweep::store::PACK_FILE
            );
            Ok(())
        }
    }
}
