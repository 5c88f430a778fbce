//! `psoc simulate`: run the coprocessor against a synthetic host demand and print the ledger.

use crate::chip::soc::Soc;
use crate::chip::vcd::VcdRecorder;
use crate::error::{Error, Result};
use crate::hw::HwModel;
use crate::report;
use clap::Args as ClapArgs;
use serde_json::json;
use std::path::PathBuf;

/// Default demand, mask bits per host compute cycle.
pub const DEFAULT_DEMAND: f64 = 0.1;
/// Largest `--cycles` accepted (host compute cycles).
pub const MAX_CYCLES: u64 = 1 << 50;
/// Largest `--demand` accepted, bits per host cycle.
pub const MAX_DEMAND: f64 = 1e4;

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
    pub keep: Option<f64>,
}

pub fn run(a: &Args) -> Result<()> {
    if !(1..=MAX_CYCLES).contains(&a.cycles) {
        return Err(Error::out_of_range("--cycles", a.cycles, "[1, 2^50]"));
    }
    if !(a.demand.is_finite() && (0.0..=MAX_DEMAND).contains(&a.demand)) {
        return Err(Error::out_of_range(
            "--demand",
            a.demand,
            "[0, 1e4] bits per host cycle",
        ));
    }
    let (model, _text, origin) = HwModel::load_or_default(a.hw.as_deref())?;
    let mut soc = Soc::new(&model, a.keep, a.seed).map_err(|e| e.context(&origin))?;
    let chunk = soc.coprocessor().map_or(64, |c| c.word_bits());
    let mut vcd_file = None;
    if let Some(path) = &a.vcd {
        let c = soc.coprocessor().ok_or_else(|| {
            Error::bad_input(format!(
                "--vcd: {origin} is kind `software`; there is no coprocessor to trace"
            ))
        })?;
        let title = format!(
            "psoc simulate: {} ({origin}), {} host compute cycles, demand {} bits/cycle, seed {}",
            model.name, a.cycles, a.demand, a.seed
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
    crate::epp::synthetic::drive_demand(&mut soc, a.cycles, a.demand, chunk)?;
    if let Some(file) = vcd_file {
        let rec = soc
            .take_trace()
            .ok_or_else(|| Error::internal("VCD recorder lost"))?;
        rec.finish(soc.host_cycles())
            .map_err(|e| Error::io_write(file.path(), e))?;
        file.commit()?;
    }
    let led = soc.ledger();
    if a.json {
        let v = json!({
            "architecture": model.name,
            "hw_file": origin,
            "kind": model.mask_generator.kind(),
            "keep_p": soc.keep_p(),
            "seed": a.seed,
            "host_compute_cycles": a.cycles,
            "demand_bits_per_host_cycle": a.demand,
            "request_bits": chunk,
            "ledger": led,
            "stats": soc.stats(),
            "vcd": a.vcd.as_ref().map(|p| p.display().to_string()),
        });
        let s = serde_json::to_string_pretty(&v)
            .map_err(|e| Error::internal(format!("cannot serialise JSON: {e}")))?;
        println!("{s}");
    } else {
        let st = soc.stats();
        println!(
            "{} ({origin}): {} host compute cycles, demand {} bits/cycle, keep p {:.6}, seed {}\n",
            model.name,
            a.cycles,
            a.demand,
            soc.keep_p(),
            a.seed
        );
        print!("{}", crate::chip::ledger::ledger_table(led));
        println!();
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
        print!("{}", report::render_table(&["counter", "value"], &rows));
        if let Some(p) = &a.vcd {
            println!("\nVCD written to {}", p.display());
        }
    }
    Ok(())
}
