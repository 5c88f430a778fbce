//! `psoc hw validate|show|sweep-keep|characterize`: check hardware parameter files, print their
//! resolved view, sweep the keep probability, and make a file from a circuit characterisation.

use clap::{Args as ClapArgs, Subcommand};
use psoc::error::{Error, Result};
use psoc::hw::HwModel;
use std::path::PathBuf;

/// Check or inspect hardware parameter files (`hw-models/*.json`, format psoc-hw/1).
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: HwCmd,
}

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
    SweepKeep {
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
    },
    /// Characterise the PCMOS switch with ngspice on the SkyWater SKY130 models: p for input
    /// 0 and 1 per supply with 95 % intervals, switching threshold, delay, energy, leakage;
    /// write the evidence and (--hw-out) a psoc-hw/1 file made from it (docs/circuit.md).
    Characterize(crate::cli::characterize::Args),
}

pub fn run(args: &Args) -> Result<()> {
    match &args.cmd {
        HwCmd::Validate { files } => validate(files),
        HwCmd::Show { file, keep, json } => show(file.as_deref(), *keep, *json),
        HwCmd::SweepKeep {
            files,
            min,
            max,
            points,
            out,
        } => sweep_keep(files, *min, *max, *points, out.as_deref()),
        HwCmd::Characterize(a) => crate::cli::characterize::run(a),
    }
}

/// Check every file, print each failure once here, and return one summary error so that the
/// caller's single `error:` line does not repeat any file's message.
fn validate(files: &[PathBuf]) -> Result<()> {
    let mut failed = 0usize;
    for f in files {
        match HwModel::load(f) {
            Ok(m) => println!("{}: ok ({})", f.display(), m.name),
            Err(e) => {
                failed += 1;
                eprintln!("error: {e}");
            }
        }
    }
    if failed == 0 {
        Ok(())
    } else {
        Err(Error::bad_input(format!(
            "{failed} of {} hardware file(s) invalid",
            files.len()
        )))
    }
}

fn show(file: Option<&std::path::Path>, keep: Option<f64>, json: bool) -> Result<()> {
    let (model, _text, origin) = HwModel::load_or_default(file)?;
    let resolved = psoc::chip::resolved::resolve(&model, keep).map_err(|e| e.context(origin.as_str()))?;
    if json {
        let s = serde_json::to_string_pretty(&resolved)
            .map_err(|e| Error::internal(format!("serialising the resolved model: {e}")))?;
        println!("{s}");
    } else {
        print!("{}", psoc::chip::resolved_text::render_text(&resolved));
    }
    Ok(())
}

fn sweep_keep(
    files: &[PathBuf],
    min: f64,
    max: f64,
    points: usize,
    out: Option<&std::path::Path>,
) -> Result<()> {
    use psoc::chip::keep_curve;
    let grid = keep_curve::keep_grid(min, max, points)?;
    let mut pts = Vec::new();
    for f in files {
        let (model, _, origin) = HwModel::load_or_default(Some(f))?;
        pts.extend(keep_curve::keep_curve(&model, &origin, &grid)?);
    }
    print!("{}", keep_curve::render_text(&pts));
    if let Some(out) = out {
        keep_curve::write_files(out, &pts)?;
        println!(
            "written: {}/{{keep_energy.csv, keep_energy.json, keep_energy.svg, keep_switch_energy.svg}}",
            out.display()
        );
    }
    Ok(())
}
