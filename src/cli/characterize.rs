//! `psoc hw characterize`: characterise the PCMOS switch with ngspice on the SKY130 models and
//! write the evidence file and the hardware file made from it (`docs/circuit.md`).

use psoc::circuit::characterize::{Plan, STANDARD_SUPPLIES_V};
use psoc::circuit::process::{Corner, DEFAULT_TREE};
use psoc::circuit::record::{Characterization, default_evidence_path, write_outputs};
use psoc::error::{Error, Result};
use psoc::hw::HwModel;
use std::path::PathBuf;

/// Characterise the switch at one corner: p for input 0 and 1 by Monte Carlo transients under
/// psoc's own seeded noise (played through XSPICE filesource), the switching threshold, delays,
/// switching energy and leakage at each supply; fit the delay and energy models; write the
/// evidence (JSON) and, with --hw-out, a psoc-hw/1 file made from it. Bad input exits 2 and
/// writes nothing.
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
    if let Some(ev) = &a.from_evidence {
        return from_evidence(a, ev);
    }
    let corner = Corner::parse(&a.corner)?;
    psoc::circuit::process::check_supplies(&a.supplies)?;
    if a.supplies.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::bad_input("--supplies: valid: strictly increasing values"));
    }
    if !(1..=16).contains(&a.processes) {
        return Err(Error::out_of_range("--processes", a.processes, "[1, 16]"));
    }
    psoc::hw::check_keep_p("--target-p", a.target_p)?;
    // Everything a hardware file needs that can be known before simulating is checked here,
    // so that minutes of ngspice are not spent on a run whose file would be refused.
    let template = match &a.hw_out {
        Some(_) => {
            if a.supplies.len() < psoc::circuit::record::MIN_FIT_SUPPLIES {
                return Err(Error::bad_input(format!(
                    "--supplies: {} given; a hardware file (--hw-out) needs the fits of at least {} supplies",
                    a.supplies.len(),
                    psoc::circuit::record::MIN_FIT_SUPPLIES
                )));
            }
            let t = HwModel::load(&a.template)?;
            if t.mask_generator.pcmos().is_none() {
                return Err(Error::bad_input(format!(
                    "--template: {}: not a PCMOS architecture",
                    a.template.display()
                )));
            }
            Some(t)
        }
        None => None,
    };
    let mut plan = Plan::standard(corner, a.seed);
    plan.supplies_v = a.supplies.clone();
    plan.sigma_v = a.sigma_v;
    plan.samples = a.samples;
    if !(a.hold_s.is_finite() && (1e-10..=1e-5).contains(&a.hold_s)) {
        return Err(Error::out_of_range("--hold-s", a.hold_s, "[1e-10, 1e-5] s"));
    }
    plan.timing.hold_s = a.hold_s;
    plan.timing.max_step_s = a.hold_s / 5.0;
    let work = psoc::circuit::characterize::work_dir(corner.lib_section());
    let result = Characterization::run(&plan, &a.models, &work, a.processes);
    let c = match result {
        Ok(c) => c,
        Err(e) => {
            // The folder of a failed bench is kept: its netlist and log are named in `e`.
            return Err(e);
        }
    };
    if a.keep_benches {
        eprintln!("benches kept in {}", work.display());
    } else {
        let _ = std::fs::remove_dir_all(&work);
    }
    let name = a.name.clone().unwrap_or_else(|| match corner {
        Corner::Tt => "pcmos-sky130".to_string(),
        c => format!("pcmos-sky130-{}", c.lib_section()),
    });
    let evidence = a
        .evidence
        .clone()
        .unwrap_or_else(|| default_evidence_path(corner));
    // The evidence is written before the hardware file is made: a target p the circuit cannot
    // reach is known only now, and the measurements must not be lost with it.
    write_outputs(&c, &evidence, None)?;
    print!("{}", c.text());
    println!("written: {}", evidence.display());
    if let (Some(p), Some(t)) = (&a.hw_out, &template) {
        let m = c
            .hw_model(t, &a.template.display().to_string(), &name, a.target_p)
            .map_err(|mut e| {
                e.message = format!(
                    "{}\n(the characterisation is kept in {ev}: make the hardware file from it with \
                     `psoc hw characterize --from-evidence {ev} --hw-out {out} --target-p P`)",
                    e.message,
                    ev = evidence.display(),
                    out = p.display()
                );
                e
            })?;
        write_outputs(&c, &evidence, Some((p.as_path(), &m)))?;
        println!("written: {}", p.display());
    }
    write_figure(a, &c)
}

fn write_figure(a: &Args, c: &Characterization) -> Result<()> {
    if let Some(f) = &a.figure {
        let svg = psoc::circuit::record::p_figure_svg(c)?;
        psoc::report::write_atomic(f, svg.as_bytes())?;
        println!("written: {}", f.display());
    }
    Ok(())
}

/// `--from-evidence`: the table, the figure and the hardware file from a recorded characterisation.
fn from_evidence(a: &Args, ev: &std::path::Path) -> Result<()> {
    let c = Characterization::load(ev)?;
    print!("{}", c.text());
    if let Some(out) = &a.hw_out {
        let t = HwModel::load(&a.template)?;
        let name = a.name.clone().unwrap_or_else(|| match c.plan.corner {
            Corner::Tt => "pcmos-sky130".to_string(),
            k => format!("pcmos-sky130-{}", k.lib_section()),
        });
        let m = c.hw_model(&t, &a.template.display().to_string(), &name, a.target_p)?;
        let text = psoc::report::pretty_json(&m)?;
        psoc::report::write_atomic(out, format!("{text}\n").as_bytes())?;
        println!("written: {}", out.display());
    }
    write_figure(a, &c)
}
