//! `psoc host run`: N forward passes of a quantized actor on the host's fixed-point engine,
//! with ideal or hardware masks; prints cycles, time, energy by ledger entry, stall fraction
//! and saturations.

use clap::{Args as ClapArgs, Subcommand, ValueEnum};
use psoc::error::{Error, Result};
use psoc::host::run::{MAX_FORWARDS, MaskMode, RunConfig, run as run_host};
use psoc::hw::HwModel;
use psoc::nn::parse_positions;
use std::path::PathBuf;

/// Run the host's fixed-point MLP engine.
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: HostCmd,
}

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
    Run {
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
        dropout_at: String,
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
    },
}

pub fn run(a: &Args) -> Result<()> {
    match &a.cmd {
        HostCmd::Run {
            hw,
            layers,
            keep,
            dropout_at,
            forwards,
            masks,
            seed,
            json,
        } => {
            let (model, _, origin) = HwModel::load_or_default(hw.as_deref())?;
            let layers = layers.clone();
            if !(1..=MAX_FORWARDS).contains(forwards) {
                return Err(Error::out_of_range(
                    "--forwards",
                    forwards,
                    &format!("[1, {MAX_FORWARDS}]"),
                ));
            }
            let n_hidden = layers.len().saturating_sub(2);
            let cfg = RunConfig {
                dropout_at: parse_positions(dropout_at, n_hidden)?,
                layers,
                keep: *keep,
                forwards: *forwards,
                masks: match masks {
                    MasksArg::Ideal => MaskMode::Ideal,
                    MasksArg::Hw => MaskMode::Hw,
                },
                seed: *seed,
            };
            // Option errors name the option, not the hardware file.
            psoc::host::run::validate(&cfg)?;
            let rep = run_host(&model, &cfg).map_err(|e| e.context(&origin))?;
            if *json {
                let text = serde_json::to_string_pretty(&rep)
                    .map_err(|e| Error::internal(format!("host run: JSON: {e}")))?;
                println!("{text}");
            } else {
                print!("{}", rep.text(&origin));
            }
            Ok(())
        }
    }
}
