//! `psoc simulate`'s run: an architecture's coprocessor serving a host that needs a steady
//! demand of mask bits for N compute cycles (the synthetic workload's host, without requests),
//! optionally streaming a VCD waveform; and its report (ledger and supply counters, as text or
//! JSON).

use super::synthetic::drive_demand;
use crate::chip::soc::Soc;
use crate::chip::vcd::VcdRecorder;
use crate::error::{Error, Result};
use crate::hw::{HwModel, KeepP};
use crate::report;
use serde_json::{Value, json};
use std::path::PathBuf;

/// Default demand, mask bits per host compute cycle.
pub const DEFAULT_DEMAND: f64 = 0.1;
/// Largest number of host compute cycles of a run.
pub const MAX_CYCLES: u64 = 1 << 50;
/// Largest demand, bits per host cycle.
pub const MAX_DEMAND: f64 = 1e4;

/// What to run: host compute cycles, the demand (mask bits per compute cycle, taken a bus word
/// at a time as soon as a word's worth is due), the seed of the lanes' bits, a keep p that
/// overrides the file's operating point, and a VCD file to stream the waveform to.
#[derive(Debug, Clone)]
pub struct Demand {
    pub cycles: u64,
    pub demand: f64,
    pub seed: u64,
    pub keep: Option<KeepP>,
    pub vcd: Option<PathBuf>,
}

/// A finished run: the SoC (its ledger and counters) and what was asked of it.
pub struct Simulation {
    model: HwModel,
    origin: String,
    demand: Demand,
    soc: Soc,
    request_bits: u64,
}

impl Demand {
    /// Cycles in [1, 2^50], demand in [0, 1e4] bits per host cycle.
    pub fn check(&self) -> Result<()> {
        if !(1..=MAX_CYCLES).contains(&self.cycles) {
            return Err(Error::out_of_range("cycles", self.cycles, "[1, 2^50]"));
        }
        if !(self.demand.is_finite() && (0.0..=MAX_DEMAND).contains(&self.demand)) {
            return Err(Error::out_of_range(
                "demand",
                self.demand,
                "[0, 1e4] bits per host cycle",
            ));
        }
        Ok(())
    }
}

/// `psoc simulate`: `d` checked, then run on the architecture in `hw` (default: the embedded
/// pcmos-sa1100 model), reported as JSON or text.
pub fn simulate_file(hw: Option<&std::path::Path>, d: &Demand, json: bool) -> Result<String> {
    d.check()?;
    let (model, _text, origin) = HwModel::load_or_default(hw)?;
    let sim = simulate(&model, &origin, d)?;
    Ok(match json {
        true => crate::report::pretty_json(&sim.to_json())? + "\n",
        false => sim.text(),
    })
}

/// Run `model` (loaded from `origin`, a name for messages) under `d`.
pub fn simulate(model: &HwModel, origin: &str, d: &Demand) -> Result<Simulation> {
    d.check()?;
    let mut soc = Soc::new(model, d.keep, d.seed).map_err(|e| e.context(origin))?;
    let chunk = soc.coprocessor().map_or(64, |c| c.word_bits());
    let mut vcd_file = None;
    if let Some(path) = &d.vcd {
        let c = soc.coprocessor().ok_or_else(|| {
            Error::in_field(
                "vcd",
                format!("{origin} is kind `software`; there is no coprocessor to trace"),
            )
        })?;
        let title = format!(
            "psoc simulate: {} ({origin}), {} host compute cycles, demand {} bits/cycle, seed {}",
            model.name, d.cycles, d.demand, d.seed
        );
        let file = report::AtomicFile::create(path)?;
        let rec = VcdRecorder::new(
            c.lanes(),
            c.depth_words(),
            c.clock_ratio(),
            model.host.clock_hz,
            &title,
            Box::new(file.writer()?),
        );
        vcd_file = Some(file);
        soc.start_trace(rec)?;
    }
    drive_demand(&mut soc, d.cycles, d.demand, chunk)?;
    if let Some(file) = vcd_file {
        let rec = soc
            .take_trace()
            .ok_or_else(|| Error::internal("VCD recorder lost"))?;
        rec.finish(soc.host_cycles())
            .map_err(|e| Error::io_write(file.path(), e))?;
        file.commit()?;
    }
    Ok(Simulation {
        model: model.clone(),
        origin: origin.to_string(),
        demand: d.clone(),
        soc,
        request_bits: chunk,
    })
}

impl Simulation {
    /// The report as JSON: architecture, settings, ledger and counters.
    pub fn to_json(&self) -> Value {
        let d = &self.demand;
        json!({
            "architecture": self.model.name,
            "hw_file": self.origin,
            "kind": self.model.mask_generator.kind(),
            "keep_p": self.soc.keep_p(),
            "seed": d.seed,
            "host_compute_cycles": d.cycles,
            "demand_bits_per_host_cycle": d.demand,
            "request_bits": self.request_bits,
            "ledger": self.soc.ledger(),
            "stats": self.soc.stats(),
            "vcd": d.vcd.as_ref().map(|p| p.display().to_string()),
        })
    }

    /// The report as text: a header line, the ledger and the supply counters.
    pub fn text(&self) -> String {
        let (d, st) = (&self.demand, self.soc.stats());
        let mut s = format!(
            "{} ({}): {} host compute cycles, demand {} bits/cycle, keep p {:.6}, seed {}\n\n",
            self.model.name,
            self.origin,
            d.cycles,
            d.demand,
            self.soc.keep_p(),
            d.seed
        );
        s += &crate::chip::ledger::ledger_table(self.soc.ledger());
        s.push('\n');
        let rows = vec![
            vec!["bits_consumed".into(), st.bits_consumed.to_string()],
            vec!["bits_produced".into(), st.bits_produced.to_string()],
            vec!["bits_discarded".into(), st.bits_discarded.to_string()],
            vec!["bits_in_fifo".into(), st.bits_in_fifo.to_string()],
            vec!["bits_held_by_host".into(), st.bits_held_by_host.to_string()],
            vec!["coproc_cycles_active".into(), st.coproc_cycles_active.to_string()],
            vec!["coproc_cycles_gated".into(), st.coproc_cycles_gated.to_string()],
            vec![
                "coproc_cycles_discarded".into(),
                st.coproc_cycles_discarded.to_string(),
            ],
            vec!["fifo_max_words".into(), st.fifo_max_words.to_string()],
            vec!["stall_events".into(), st.stall_events.to_string()],
        ];
        s += &report::render_table(&["counter", "value"], &rows);
        if let Some(p) = &d.vcd {
            s += &format!("\nVCD written to {}\n", p.display());
        }
        s
    }
}
