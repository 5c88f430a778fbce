//! `psoc eval RUN_DIR`: replay a finished run's policy for whole episodes (dropout off, or on
//! with `--keep`), print the returns and write the qpos/qvel trajectory.

use clap::Args as ClapArgs;
use psoc::error::Result;
use psoc::train::eval::{EvalSettings, evaluate_run};
use std::path::PathBuf;

/// Evaluate a saved policy deterministically: no exploration noise; dropout off unless
/// `--keep` is given. Writes returns.csv, trajectory.json (qpos, qvel per step) and config.json.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// The run folder (config.json and policy.json, as `psoc train` leaves them).
    #[arg(value_name = "RUN_DIR")]
    pub run: PathBuf,
    /// Whole episodes to run. Range [1, 10000].
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Seed of episode 0's reset (episode i: seed + i) and of the masks.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Dropout on at this keep p (0, 1], at the run's positions, masks from the run's source.
    #[arg(long, value_name = "P")]
    pub keep: Option<psoc::hw::KeepP>,
    /// Output folder. Default RUN_DIR/eval.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON (without the trajectory).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Args) -> Result<()> {
    let settings = EvalSettings {
        episodes: a.episodes,
        seed: a.seed,
        keep: a.keep,
    };
    print!("{}", evaluate_run(&a.run, &settings, a.out.as_deref(), a.json)?);
    Ok(())
}
