//! `psoc hw characterize`: characterise the PCMOS switch with ngspice on the SKY130 models and
//! write the evidence file and the hardware file made from it (`psoc::circuit::job`,
//! `docs/circuit.md`).

use psoc::circuit::characterize::STANDARD_SUPPLIES_V;
use psoc::circuit::job::Settings;
use psoc::circuit::process::DEFAULT_TREE;
use psoc::error::Result;
use std::path::PathBuf;

/// `psoc hw characterize`'s flags (its help is `HwCmd::Characterize`'s).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// SKY130 process corner: tt, ss, ff, sf or fs.
    #[arg(long, default_value = "tt")]
    pub corner: String,
    /// Supplies, V, comma-separated, each in [0.4, 1.95]; at least 4 for the fits and a hardware file.
    #[arg(long, value_delimiter = ',', default_values_t = STANDARD_SUPPLIES_V.to_vec())]
    pub supplies: Vec<f64>,
    /// RMS of the noise at the inverter's input, V.
    #[arg(long, default_value_t = 0.4)]
    pub sigma_v: f64,
    /// Noise samples per supply and input value.
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// Time each noise value is held, s (the noise bandwidth is 1/(2·hold); the sampler reads
    /// once per hold).
    #[arg(long, default_value_t = 100e-9)]
    pub hold_s: f64,
    /// Seed of the noise waveforms.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// ngspice processes run at once.
    #[arg(long, default_value_t = 2)]
    pub processes: usize,
    /// The SKY130 package tree (holding sky130_fd_pr/), as scripts/setup-sky130.py makes it.
    #[arg(long, value_name = "DIR", default_value = DEFAULT_TREE)]
    pub models: PathBuf,
    /// Where the evidence goes; default docs/validation/circuit/sky130-CORNER.json.
    #[arg(long, value_name = "FILE")]
    pub evidence: Option<PathBuf>,
    /// Write a psoc-hw/1 file made from the characterisation here.
    #[arg(long, value_name = "FILE")]
    pub hw_out: Option<PathBuf>,
    /// The file whose host, FIFO, bus, latch and noise-source power the hardware file takes.
    #[arg(
        long,
        value_name = "FILE",
        default_value = "hw-models/pcmos-sa1100-delay.json"
    )]
    pub template: PathBuf,
    /// The hardware file's operating point (its target_p).
    #[arg(long, default_value_t = 0.8)]
    pub target_p: f64,
    /// The hardware file's name; default pcmos-sky130 (tt) or pcmos-sky130-CORNER.
    #[arg(long)]
    pub name: Option<String>,
    /// Keep the bench folders (netlists, noise files, ngspice logs) and print where they are.
    #[arg(long)]
    pub keep_benches: bool,
    /// Write the figure of p against Vdd (SVG) here.
    #[arg(long, value_name = "FILE")]
    pub figure: Option<PathBuf>,
    /// Do not simulate: read this evidence file and make the figure and the hardware file from it.
    #[arg(long, value_name = "EVIDENCE")]
    pub from_evidence: Option<PathBuf>,
}

pub fn run(a: &Args) -> Result<()> {
    let s = Settings {
        corner: a.corner.clone(),
        supplies: a.supplies.clone(),
        sigma_v: a.sigma_v,
        samples: a.samples,
        hold_s: a.hold_s,
        seed: a.seed,
        processes: a.processes,
        models: a.models.clone(),
        evidence: a.evidence.clone(),
        hw_out: a.hw_out.clone(),
        template: a.template.clone(),
        target_p: a.target_p,
        name: a.name.clone(),
        keep_benches: a.keep_benches,
        figure: a.figure.clone(),
        from_evidence: a.from_evidence.clone(),
    };
    let w = s.run(&mut |t| print!("{t}"), &mut |n| eprintln!("{n}"))?;
    let (Some(mut e), Some(out)) = (w.hw_error, &a.hw_out) else {
        return Ok(());
    };
    let (ev, out) = (w.evidence.display(), out.display());
    e.message += &format!(
        "\n(the characterisation is kept in {ev}: make the hardware file from it with \
         `psoc hw characterize --from-evidence {ev} --hw-out {out} --target-p P`)"
    );
    Err(e)
}
