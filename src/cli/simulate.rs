//! `psoc simulate`: run the coprocessor against a synthetic host demand and print the ledger.

use clap::Args as ClapArgs;
use psoc::epp::demand::{DEFAULT_DEMAND, Demand, simulate_file};
use psoc::error::Result;
use std::path::PathBuf;

/// Run an architecture's coprocessor for N host cycles of a host that needs
/// `--demand` mask bits per cycle, and print its energy/time ledger.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Hardware parameter file (psoc-hw/1); default: the embedded pcmos-sa1100 model.
    #[arg(long, value_name = "FILE")]
    pub hw: Option<PathBuf>,
    /// Host compute cycles to run (stall and bus-wait cycles come on top). Range [1, 2^50].
    #[arg(long, value_name = "N")]
    pub cycles: u64,
    /// Mask bits the host needs per compute cycle; it takes them a bus word at a time, as
    /// soon as a word's worth is due. Range [0, 1e4].
    #[arg(long, value_name = "BITS_PER_HOST_CYCLE", default_value_t = DEFAULT_DEMAND)]
    pub demand: f64,
    /// Write a VCD waveform (IEEE 1364, GTKWave) of the run to this file, streamed as the run
    /// goes (memory stays flat; the file appears complete or not at all).
    #[arg(long, value_name = "FILE")]
    pub vcd: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Seed of the lanes' random bits.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Keep probability (overrides the file's PCMOS operating point; sets the LFSR's
    /// threshold). Range (0.5, 1).
    #[arg(long, value_name = "P")]
    pub keep: Option<psoc::hw::KeepP>,
}

pub fn run(a: &Args) -> Result<()> {
    let d = Demand {
        cycles: a.cycles,
        demand: a.demand,
        seed: a.seed,
        keep: a.keep,
        vcd: a.vcd.clone(),
    };
    print!("{}", simulate_file(a.hw.as_deref(), &d, a.json)?);
    Ok(())
}
