//! `psoc train`: DDPG or TRPO with dropout masks from ideal, hardware or recorded sources.
//!
//! Settings come from the defaults (rllab's, docs/design.md §7), then `--config FILE.json`, then
//! the setting flags, which are built from the library's table `train::flags::SETTING_FLAGS`
//! (every key of `config.json`'s `settings` has one; `--help` shows it in brackets). `--seed 1,2,3` runs one run per seed in `OUT/seed-S/`, `--jobs N` of them at
//! a time; each run is deterministic, so the results do not depend on N.

use clap::{Arg, ArgAction, ArgMatches, Args as ClapArgs, Command, Subcommand, value_parser};
use psoc::error::{Error, Result};
use psoc::study::compare::compare_runs;
use psoc::train::flags::{FlagValue, SETTING_FLAGS, SettingFlag};
use psoc::train::folders::{Launch, launch};
use serde_json::{Value, json};
use std::num::NonZeroUsize;
use std::path::PathBuf;

/// Train an agent; see docs/training.md. `psoc train compare` compares finished runs.
#[derive(Debug, ClapArgs)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: Option<TrainCmd>,
    /// Continue the run(s) in this folder from the last checkpoint (no setting flags, no
    /// --config: the run's own config.json holds its settings).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// Output folder (created). [required unless --resume]
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Settings file (JSON, any subset of config.json's `settings`; a config.json works).
    #[arg(long, value_name = "FILE.json")]
    pub config: Option<PathBuf>,
    /// Parallel runs when several seeds are given. Default 1.
    #[arg(long, default_value_t = NonZeroUsize::MIN)]
    pub jobs: NonZeroUsize,
    /// Print plain lines only, no progress bar.
    #[arg(long)]
    pub plain: bool,
    /// Also write TensorBoard events into RUN_DIR/tb/ (tags of SB3 and psoc's energy, step =
    /// env steps). Not a setting: it changes no result. A resumed run whose folder has tb/
    /// goes on writing them.
    #[arg(long)]
    pub tensorboard: bool,

    /// Every setting's flag (`train::flags::SETTING_FLAGS`).
    #[command(flatten)]
    pub settings: SettingArgs,
}

/// `psoc train compare`.
#[derive(Debug, Subcommand)]
pub enum TrainCmd {
    /// Compare finished runs: the report table of `psoc sweep report` (Welch tests against the
    /// first setting) and, with --svg, the learning curves.
    Compare(CompareArgs),
}

/// The settings compared and how.
#[derive(Debug, ClapArgs)]
pub struct CompareArgs {
    /// LABEL=SRC[,SRC…], one per setting; each SRC a folder holding progress.csv or run
    /// folders (seed-S/), or a grid's finished runs GRID@AXIS=VALUE[@AXIS=VALUE…] (GRID@: all;
    /// packed or not). The first setting is the control of the Welch tests (see --pairs).
    #[arg(value_name = "LABEL=DIR", required = true)]
    pub settings: Vec<String>,
    /// Write the learning curves (mean, 95% band over seeds) to this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// Also write report.md, report.csv, report.json and the curves (against epochs and
    /// environment steps) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Take the settings two at a time: each pair's second is tested against its first (one
    /// test per pair) instead of every setting against the first.
    #[arg(long)]
    pub pairs: bool,
    /// The progress.csv column to compare.
    #[arg(long, default_value = "AverageReturn")]
    pub column: String,
    /// Epochs at the end averaged into the table's final value.
    #[arg(long, default_value_t = NonZeroUsize::new(10).unwrap())]
    pub last: NonZeroUsize,
}

/// The values of the setting flags given, as (settings key, JSON value) overrides, and the
/// seeds of `--seed S,S,…` (one run each).
#[derive(Debug, Clone, Default)]
pub struct SettingArgs {
    pub overrides: Vec<(&'static str, Value)>,
    pub seeds: Option<Vec<u64>>,
    /// The setting flags given, as typed (without `--`).
    pub flags: Vec<&'static str>,
}

/// The clap argument of one row of the table.
fn setting_arg(s: &SettingFlag) -> Arg {
    let a = Arg::new(s.flag)
        .long(s.flag)
        .help(format!("{} [{}]", s.help, s.keys.join(", ")));
    match s.value {
        FlagValue::Text => a.value_name("TEXT").value_parser(value_parser!(String)),
        FlagValue::Path => a.value_name("FILE").value_parser(value_parser!(PathBuf)),
        FlagValue::Count => a.value_name("N").value_parser(value_parser!(u64)),
        FlagValue::Number => a.value_name("X").value_parser(value_parser!(f64)),
        FlagValue::Switch => a.action(ArgAction::SetTrue),
        FlagValue::Bool => a.value_parser(value_parser!(bool)),
        FlagValue::OnOff => a.value_parser(["on", "off"]),
        FlagValue::Widths => a
            .value_name("W,W,…")
            .value_delimiter(',')
            .action(ArgAction::Append)
            .value_parser(value_parser!(u64)),
        FlagValue::Seeds => a
            .value_name("S,S,…")
            .value_delimiter(',')
            .action(ArgAction::Append)
            .value_parser(value_parser!(u64)),
    }
}

impl clap::FromArgMatches for SettingArgs {
    fn from_arg_matches(m: &ArgMatches) -> std::result::Result<Self, clap::Error> {
        let mut out = SettingArgs::default();
        for s in SETTING_FLAGS {
            let id = s.flag;
            let v = match s.value {
                FlagValue::Text => m.get_one::<String>(id).map(|v| json!(v)),
                FlagValue::Path => m.get_one::<PathBuf>(id).map(|v| json!(v)),
                FlagValue::Count => m.get_one::<u64>(id).map(|v| json!(v)),
                FlagValue::Number => m.get_one::<f64>(id).map(|v| json!(v)),
                FlagValue::Switch => m.get_flag(id).then_some(Value::Bool(true)),
                FlagValue::Bool => m.get_one::<bool>(id).map(|v| json!(v)),
                FlagValue::OnOff => m.get_one::<String>(id).map(|v| json!(v == "on")),
                FlagValue::Widths => m
                    .get_many::<u64>(id)
                    .map(|v| json!(v.copied().collect::<Vec<u64>>())),
                FlagValue::Seeds => {
                    out.seeds = m.get_many::<u64>(id).map(|v| v.copied().collect());
                    None
                }
            };
            if v.is_some() || (s.value == FlagValue::Seeds && out.seeds.is_some()) {
                out.flags.push(id);
            }
            if let Some(v) = v {
                out.overrides.extend(s.keys.iter().map(|k| (*k, v.clone())));
            }
        }
        Ok(out)
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> std::result::Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl clap::Args for SettingArgs {
    fn augment_args(cmd: Command) -> Command {
        cmd.args(SETTING_FLAGS.iter().map(setting_arg))
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

pub fn run(a: &Args) -> Result<()> {
    if let Some(TrainCmd::Compare(c)) = &a.cmd {
        let (svg, out, say) = (c.svg.as_deref(), c.out.as_deref(), &mut |t: &str| print!("{t}"));
        return compare_runs(&c.settings, &c.column, c.last.get(), c.pairs, svg, out, say);
    }
    // A resumed run is exactly the run that was started: a setting given now would be
    // ignored, so it is refused rather than silently dropped.
    if let Some(dir) = &a.resume
        && let Some(flag) = a.settings.flags.first().or(a.config.as_ref().map(|_| &"config"))
    {
        return Err(Error::bad_input(format!(
            "--{flag}: not with --resume ({} resumes with its own config.json; start a new run to change a setting)",
            dir.display()
        )));
    }
    launch(&Launch {
        resume: a.resume.clone(),
        out: a.out.clone(),
        config: a.config.clone(),
        overrides: a.settings.overrides.clone(),
        seeds: a.settings.seeds.clone(),
        jobs: a.jobs.get(),
        plain: a.plain,
        outputs: psoc::train::Outputs {
            tensorboard: a.tensorboard,
            exp_name: None,
        },
    })?
    .finish(&mut |line| println!("{line}"), &mut |e| eprintln!("error: {e}"))
}
