//! `psoc demo`: the whole story on the shipped architectures, as one report (what `make run` runs).

use clap::Args as ClapArgs;
use psoc::demo::{self, DemoConfig};
use psoc::error::Result;
use std::path::PathBuf;

/// The EPP of the dropout actor, the Γ-versus-flux curve and a short DDPG run with hardware
/// against ideal masks, written to OUT/report.md with its figures.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Architecture files (repeatable; by default the four shipped ones).
    #[arg(long = "hw", value_name = "FILE", default_values = demo::SHIPPED_HW)]
    pub hw: Vec<PathBuf>,
    /// Environment of the training demonstration. Default Hopper-v5.
    #[arg(long, default_value = "Hopper-v5")]
    pub env: String,
    /// Epochs of each training run. Default 12.
    #[arg(long, default_value_t = 12)]
    pub epochs: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

pub fn run(a: &Args) -> Result<()> {
    let cfg = DemoConfig {
        hw: a.hw.clone(),
        env: a.env.clone(),
        epochs: a.epochs,
        seed: a.seed,
    };
    let path = demo::run(&cfg, &a.out)?;
    println!(
        "The whole story is in {} (with its figures beside it).",
        path.display()
    );
    Ok(())
}
