//! `psoc hw validate|show|sweep-keep|characterize`: check hardware parameter files, print their
//! resolved view, sweep the keep probability, and make a file from a circuit characterisation.

use clap::{Args as ClapArgs, Subcommand};
use psoc::chip::keep_curve::sweep_files;
use psoc::chip::resolved_text::show;
use psoc::error::Result;
use psoc::hw::HwModel;
use std::path::PathBuf;

#[derive(Debug, Subcommand)]
pub enum HwCmd {
    /// Validate one or more files; exit 0 if all are valid, 2 if any is not.
    ///
    /// Every file is checked; each problem is printed once on stderr, naming the file, the
    /// field (JSON path), the value and the valid range.
    Validate {
        /// Files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print a model's parameters with the derived values: σ, Vdd or p, ρ, energy per mask
    /// bit by ledger entry, bits/s, the lanes' p_i spread; with a PCMOS delay model the switch
    /// delay t_d(Vdd), f_max and the clock the coprocessor runs at, min(clock_hz, f_max).
    Show {
        /// The file to show; the embedded default architecture when omitted.
        file: Option<PathBuf>,
        /// Keep probability to resolve the model at (overrides a PCMOS file's vdd_v /
        /// target_p; sets an LFSR comparator's quantised p). Range (0.5, 1).
        #[arg(long)]
        keep: Option<f64>,
        /// Machine-readable JSON (SI units, the unit in every key) instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Energy per mask bit against the keep probability p, for each architecture: PCMOS
    /// C·Vdd² with Vdd = 2σΦ⁻¹(p) plus latch, noise source and leakage per bit at full
    /// throughput; LFSR and software flat; the p an architecture cannot serve marked. Also the
    /// time side: the switch delay (PCMOS delay model), the coprocessor clock, the time per
    /// delivered bit 1/(clock × lanes) (software: T_flux,β) and the energy–delay product per bit.
    SweepKeep(SweepKeepArgs),
    /// Characterise the PCMOS switch with ngspice on the SkyWater SKY130 models: p for input
    /// 0 and 1 per supply with 95 % intervals, switching threshold, delay, energy, leakage;
    /// write the evidence and (--hw-out) a psoc-hw/1 file made from it (docs/circuit.md). Bad
    /// input exits 2 and writes nothing.
    Characterize(crate::cli::characterize::Args),
}

#[derive(Debug, ClapArgs)]
pub struct SweepKeepArgs {
    /// Hardware parameter files.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Lowest p of the grid. Default 0.5.
    #[arg(long, default_value_t = 0.5)]
    min: f64,
    /// Highest p of the grid. Default 1.
    #[arg(long, default_value_t = 1.0)]
    max: f64,
    /// Points of the grid (both ends included). Default 51.
    #[arg(long, default_value_t = 51)]
    points: usize,
    /// Write keep_energy.csv, keep_energy.json and keep_energy.svg here.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

pub fn run(cmd: &HwCmd) -> Result<()> {
    match cmd {
        HwCmd::Validate { files } => {
            HwModel::validate_files(files, &mut |l| println!("{l}"), &mut |e| eprintln!("error: {e}"))?
        }
        HwCmd::Show { file, keep, json } => print!("{}", show(file.as_deref(), *keep, *json)?),
        HwCmd::SweepKeep(k) => {
            let out = k.out.as_deref();
            print!("{}", sweep_files(&k.files, k.min, k.max, k.points, out)?)
        }
        HwCmd::Characterize(a) => crate::cli::characterize::run(a)?,
    }
    Ok(())
}
