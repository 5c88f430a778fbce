//! `psoc sweep`: plan a grid of training runs, run it here or as a Slurm job array, follow it,
//! and report it with confidence intervals (`docs/sweeps.md`).

use clap::{Args as ClapArgs, Subcommand};
use psoc::error::{Error, Result};
use psoc::study::grid_report::GridReport;
use psoc::study::pilot::{PilotSettings, Protocol};
use psoc::study::power::PowerSettings;
use psoc::sweep::exec::{self, RunOptions};
use psoc::sweep::grid::axis_value;
use psoc::sweep::metric::Metric;
use psoc::sweep::plan;
use psoc::sweep::slurm::{self, SlurmOptions};
use psoc::sweep::store::PACK_FILE;
use std::path::PathBuf;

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
    Run(RunArgs),
    /// The state of every run (pending, running, done, failed) and the epochs done.
    Status {
        dir: PathBuf,
        /// JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Write DIR/slurm/array.sbatch, one array task per run not done; --submit runs sbatch.
    Slurm(SlurmArgs),
    /// Report the finished runs: curves with 95% bands, final values with 95% CIs, Welch
    /// against a control with Holm's correction, acting energy and its mask share.
    Report(Box<ReportArgs>),
    /// The pilot analysis: candidate evaluation protocols and metrics replayed on finished
    /// grids evaluated every epoch, with each one's spread across seeds, seeds needed at δ and
    /// cost in environment steps (docs/POWER.md).
    Pilot(PilotArgs),
    /// Seeds per arm for 80% power at δ, from a finished grid: to tell better/worse and to
    /// show equivalence, per comparison with the control, and the power of the seeds there.
    Power(PowerArgs),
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
    #[command(group(clap::ArgGroup::new("docs").args(["update_doc", "check_doc"]).required(true).multiple(true)))]
    Doc {
        /// Rewrite this document's generated blocks in place (repeatable).
        #[arg(long, value_name = "FILE")]
        update_doc: Vec<PathBuf>,
        /// Fail when a generated block of this document differs from its grid's report (repeatable).
        #[arg(long, value_name = "FILE")]
        check_doc: Vec<PathBuf>,
    },
}

#[derive(Debug, ClapArgs)]
pub struct RunArgs {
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
}

#[derive(Debug, ClapArgs)]
pub struct SlurmArgs {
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
}

#[derive(Debug, ClapArgs)]
pub struct ReportArgs {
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
    battery_alpha: psoc::quality::Alpha,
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
}

#[derive(Debug, ClapArgs)]
pub struct PilotArgs {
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
}

#[derive(Debug, ClapArgs)]
pub struct PowerArgs {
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
    #[arg(long, default_value_t = psoc::quality::PlanAlpha::constant(0.05))]
    alpha: psoc::quality::PlanAlpha,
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
}

/// A study `sweep report` can add.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Study {
    Pareto,
    Tolerance,
}

pub fn run(cmd: &Cmd) -> Result<()> {
    let say = &mut |t: &str| print!("{t}");
    let exe = || std::env::current_exe().map_err(|e| Error::internal(format!("path of psoc: {e}")));
    match cmd {
        Cmd::Plan { grid, out } => println!("{}", plan::plan(grid, out)?.line(out)),
        Cmd::Run(r) => {
            let opt = RunOptions {
                jobs: r.jobs,
                only: r.only.clone(),
                retry_failed: r.retry_failed,
                plain: r.plain,
            };
            let (line, res) = exec::run(&plan::open(&r.dir)?, &opt)?.summary(&r.dir);
            println!("{line}");
            return res;
        }
        Cmd::Status { dir, json } => print!("{}", exec::status_text(&plan::open(dir)?, *json)?),
        Cmd::Slurm(s) => {
            let opt = SlurmOptions {
                partition: s.partition.clone(),
                time: s.time.clone(),
                cpus_per_task: s.cpus_per_task,
                max_parallel: s.max_parallel,
                sbatch_args: s.sbatch_arg.clone(),
            };
            print!(
                "{}",
                slurm::prepare(&s.dir, &plan::open(&s.dir)?, &opt, &exe()?, s.submit)?
            );
        }
        Cmd::Report(r) => {
            let o = GridReport {
                dir: r.dir.clone(),
                out: r.out.clone(),
                control: r.control.clone(),
                column: r.column.clone(),
                last: r.last,
                by: r.by.clone(),
                pareto: r.study.contains(&Study::Pareto),
                tolerance: r.study.contains(&Study::Tolerance),
                forwards: r.forwards,
                front_tolerance: r.front_tolerance,
                battery_bits: r.battery_bits,
                battery_alpha: r.battery_alpha,
                battery_streams: r.battery_streams,
                study_seed: r.study_seed,
                metric: r.metric,
                delta: r.delta,
                bootstrap_reps: r.bootstrap_reps,
            };
            o.run(say)?;
        }
        Cmd::Power(p) => PowerSettings {
            dir: p.dir.clone(),
            metric: p.metric,
            delta: p.delta,
            control: p.control.clone(),
            column: p.column.clone(),
            alpha: p.alpha,
            power: p.power,
            pilots: p.pilot.clone(),
            out: p.out.clone(),
        }
        .run(say)?,
        Cmd::Pilot(p) => PilotSettings {
            grids: p.grids.clone(),
            protocols: p.protocol.clone(),
            metrics: p.metric.clone(),
            column: p.column.clone(),
            delta_fraction: p.delta_fraction,
            max_episode_steps: p.max_episode_steps,
            out: p.out.clone(),
        }
        .run(say)?,
        Cmd::Pack {
            dir,
            policies,
            keep_folders,
        } => {
            let o = psoc::sweep::pack::pack(&plan::open(dir)?, *policies, *keep_folders)?;
            println!("{}", o.summary(dir, *keep_folders));
        }
        Cmd::Doc {
            update_doc,
            check_doc,
        } => {
            let root =
                std::env::current_dir().map_err(|e| Error::internal(format!("the current folder: {e}")))?;
            let docs: Vec<(PathBuf, bool)> = update_doc
                .iter()
                .map(|d| (d.clone(), true))
                .chain(check_doc.iter().map(|d| (d.clone(), false)))
                .collect();
            for line in psoc::study::docblocks::refresh_all(&docs, &exe()?, &root)? {
                eprintln!("{line}");
            }
        }
        Cmd::Unpack { dir } => {
            let n = psoc::sweep::store::unpack(dir)?;
            println!("{}: unpacked {n} files; {PACK_FILE} removed", dir.display());
        }
    }
    Ok(())
}
