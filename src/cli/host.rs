//! `psoc host run`: N forward passes of a quantized actor on the host's fixed-point engine,
//! with ideal or hardware masks; prints cycles, time, energy by ledger entry, stall fraction
//! and saturations.

use clap::{Args as ClapArgs, Subcommand, ValueEnum};
use psoc::error::Result;
use psoc::host::run::{MaskMode, RunConfig};
use psoc::nn::DropoutAt;
use std::path::PathBuf;

/// Where the run's mask bits come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MasksArg {
    /// Ideal Bernoulli(p) bits (xoshiro256++), free of cost.
    Ideal,
    /// The architecture's mask generator (coprocessor, or software RNG for kind `software`).
    Hw,
}

#[derive(Debug, Subcommand)]
pub enum HostCmd {
    /// N forward passes of a seeded (DDPG-actor-shaped) network on random observations.
    Run(RunArgs),
}

#[derive(Debug, ClapArgs)]
pub struct RunArgs {
    /// Hardware parameter file (psoc-hw/1); default: the embedded pcmos-sa1100 model.
    #[arg(long, value_name = "FILE")]
    hw: Option<PathBuf>,
    /// Layer widths: input, hidden…, output (ReLU hidden, tanh output). Default 17,32,32,6.
    #[arg(
        long,
        value_name = "W,W,…",
        value_delimiter = ',',
        default_value = "17,32,32,6"
    )]
    layers: Vec<usize>,
    /// Keep probability p of the dropout masks, (0, 1]; hardware masks need what the
    /// generator can make (PCMOS: (0.5, 1)). Default 0.8.
    #[arg(long, value_name = "P", default_value_t = psoc::hw::KeepP::constant(0.8))]
    keep: psoc::hw::KeepP,
    /// Dropout positions: `input`, `hidden1`, … comma-separated, or `none`. Default input.
    #[arg(long, value_name = "POSITIONS", default_value = "input")]
    dropout_at: DropoutAt,
    /// Forward passes to run, [1, 10^9]. Default 1000.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    forwards: u64,
    /// Mask source. Default ideal.
    #[arg(long, value_enum, default_value_t = MasksArg::Ideal)]
    masks: MasksArg,
    /// Seed of the network, the observations and the mask bits. Default 1.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

pub fn run(cmd: &HostCmd) -> Result<()> {
    let HostCmd::Run(r) = cmd;
    let cfg = RunConfig {
        dropout_at: r.dropout_at.positions(r.layers.len().saturating_sub(2))?,
        layers: r.layers.clone(),
        keep: r.keep,
        forwards: r.forwards,
        masks: match r.masks {
            MasksArg::Ideal => MaskMode::Ideal,
            MasksArg::Hw => MaskMode::Hw,
        },
        seed: r.seed,
    };
    print!(
        "{}",
        psoc::host::run_text::run_file(r.hw.as_deref(), &cfg, r.json)?
    );
    Ok(())
}
