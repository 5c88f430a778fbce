//! `psoc hw characterize`'s whole job: its settings checked before minutes of ngspice, the
//! characterisation run at one corner (or read from its evidence), and the files made from it:
//! the evidence, a `psoc-hw/1` file and the figure of p against Vdd.

use super::characterize::{Plan, work_dir};
use super::process::{Corner, check_supplies};
use super::record::{Characterization, MIN_FIT_SUPPLIES, default_evidence_path, p_figure_svg, write_outputs};
use crate::error::{Error, Result};
use crate::hw::{HwModel, check_keep_p};
use crate::report::{pretty_json, write_atomic};
use std::path::PathBuf;

/// What a characterisation is asked (`docs/circuit.md`).
#[derive(Debug, Clone)]
pub struct Settings {
    /// SKY130 process corner: tt, ss, ff, sf or fs.
    pub corner: String,
    /// Supplies, V, strictly increasing, each in the devices' range.
    pub supplies: Vec<f64>,
    /// RMS of the noise at the inverter's input, V.
    pub sigma_v: f64,
    /// Noise samples per supply and input value.
    pub samples: usize,
    /// Time each noise value is held, s, in [1e-10, 1e-5].
    pub hold_s: f64,
    /// Seed of the noise waveforms.
    pub seed: u64,
    /// ngspice processes at once, [1, 16].
    pub processes: usize,
    /// The SKY130 package tree.
    pub models: PathBuf,
    /// The evidence file; default [`default_evidence_path`].
    pub evidence: Option<PathBuf>,
    /// The hardware file to make, with its template (host, FIFO, bus, latch, noise source),
    /// operating point and name (default pcmos-sky130, or pcmos-sky130-CORNER off tt).
    pub hw_out: Option<PathBuf>,
    pub template: PathBuf,
    pub target_p: f64,
    pub name: Option<String>,
    /// Keep the bench folders.
    pub keep_benches: bool,
    /// The figure of p against Vdd (SVG).
    pub figure: Option<PathBuf>,
    /// Read this evidence instead of simulating.
    pub from_evidence: Option<PathBuf>,
}

/// What a characterisation wrote.
#[derive(Debug)]
pub struct Written {
    /// The evidence file (written, or read with `from_evidence`).
    pub evidence: PathBuf,
    /// Why the hardware file could not be made from a new characterisation (a target p the
    /// circuit cannot reach is known only after simulating); its evidence is written.
    pub hw_error: Option<Error>,
}

impl Settings {
    /// Run the job: the report and a line per file written go to `say`, the place of kept
    /// benches to `note`. Bad settings are refused before anything runs or is written.
    pub fn run(&self, say: &mut dyn FnMut(&str), note: &mut dyn FnMut(&str)) -> Result<Written> {
        if let Some(ev) = &self.from_evidence {
            return self.remake(ev, say);
        }
        let corner = Corner::parse(&self.corner)?;
        check_supplies(&self.supplies)?;
        if self.supplies.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::in_field("supplies", "valid: strictly increasing values"));
        }
        if !(1..=16).contains(&self.processes) {
            return Err(Error::out_of_range("processes", self.processes, "[1, 16]"));
        }
        check_keep_p("target_p", self.target_p)?;
        // Everything a hardware file needs that can be known before simulating is checked
        // here, so that minutes of ngspice are not spent on a run whose file would be refused.
        let template = match &self.hw_out {
            Some(_) => Some(self.template()?),
            None => None,
        };
        let mut plan = Plan::standard(corner, self.seed);
        plan.supplies_v = self.supplies.clone();
        plan.sigma_v = self.sigma_v;
        plan.samples = self.samples;
        if !(self.hold_s.is_finite() && (1e-10..=1e-5).contains(&self.hold_s)) {
            return Err(Error::out_of_range("hold_s", self.hold_s, "[1e-10, 1e-5] s"));
        }
        plan.timing.hold_s = self.hold_s;
        plan.timing.max_step_s = self.hold_s / 5.0;
        let work = work_dir(corner.lib_section());
        // The folder of a failed bench is kept: its netlist and log are named in the error.
        let c = Characterization::run(&plan, &self.models, &work, self.processes)?;
        if self.keep_benches {
            note(&format!("benches kept in {}", work.display()));
        } else {
            let _ = std::fs::remove_dir_all(&work);
        }
        let evidence = self
            .evidence
            .clone()
            .unwrap_or_else(|| default_evidence_path(corner));
        // The evidence is written before the hardware file is made: a target p the circuit
        // cannot reach is known only now, and the measurements must not be lost with it.
        write_outputs(&c, &evidence, None)?;
        say(&c.text());
        say(&format!("written: {}\n", evidence.display()));
        if let (Some(p), Some(t)) = (&self.hw_out, &template) {
            let m = match c.hw_model(
                t,
                &self.template.display().to_string(),
                &self.name(corner),
                self.target_p,
            ) {
                Ok(m) => m,
                Err(e) => {
                    return Ok(Written {
                        evidence,
                        hw_error: Some(e),
                    });
                }
            };
            write_outputs(&c, &evidence, Some((p.as_path(), &m)))?;
            say(&format!("written: {}\n", p.display()));
        }
        self.write_figure(&c, say)?;
        Ok(Written {
            evidence,
            hw_error: None,
        })
    }

    /// The template, which must hold PCMOS switches, and enough supplies for the fits.
    fn template(&self) -> Result<HwModel> {
        if self.supplies.len() < MIN_FIT_SUPPLIES {
            return Err(Error::in_field(
                "supplies",
                format!(
                    "{} given; a hardware file needs the fits of at least {MIN_FIT_SUPPLIES} supplies",
                    self.supplies.len()
                ),
            ));
        }
        let t = HwModel::load(&self.template)?;
        if t.mask_generator.pcmos().is_none() {
            let what = format!("{}: not a PCMOS architecture", self.template.display());
            return Err(Error::in_field("template", what));
        }
        Ok(t)
    }

    /// The hardware file's name at `corner`.
    fn name(&self, corner: Corner) -> String {
        self.name.clone().unwrap_or_else(|| match corner {
            Corner::Tt => "pcmos-sky130".to_string(),
            c => format!("pcmos-sky130-{}", c.lib_section()),
        })
    }

    fn write_figure(&self, c: &Characterization, say: &mut dyn FnMut(&str)) -> Result<()> {
        if let Some(f) = &self.figure {
            write_atomic(f, p_figure_svg(c)?.as_bytes())?;
            say(&format!("written: {}\n", f.display()));
        }
        Ok(())
    }

    /// The table, the figure and the hardware file from a recorded characterisation.
    fn remake(&self, ev: &std::path::Path, say: &mut dyn FnMut(&str)) -> Result<Written> {
        let c = Characterization::load(ev)?;
        say(&c.text());
        if let Some(out) = &self.hw_out {
            let t = HwModel::load(&self.template)?;
            let name = self.name(c.plan.corner);
            let m = c.hw_model(&t, &self.template.display().to_string(), &name, self.target_p)?;
            write_atomic(out, format!("{}\n", pretty_json(&m)?).as_bytes())?;
            say(&format!("written: {}\n", out.display()));
        }
        self.write_figure(&c, say)?;
        Ok(Written {
            evidence: ev.to_path_buf(),
            hw_error: None,
        })
    }
}
