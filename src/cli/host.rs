//! `psoc host run`: N forward passes of a quantized actor on the host's fixed-point engine,
//! with ideal or hardware masks; prints cycles, time, energy by ledger entry, stall fraction
//! and saturations.

use crate::chip::ledger::ledger_table;
use crate::error::{Error, Result};
use crate::host::run::{MAX_FORWARDS, MaskMode, RunConfig, RunReport, run as run_host};
use crate::hw::{FormatMode, HwModel};
use crate::nn::parse_positions;
use crate::report::{eng, render_table};
use clap::{Args as ClapArgs, Subcommand, ValueEnum};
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
        #[arg(long, value_name = "P", default_value_t = 0.8)]
        keep: f64,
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
            crate::host::run::validate(&cfg)?;
            let rep = run_host(&model, &cfg).map_err(|e| e.context(&origin))?;
            if *json {
                let text = serde_json::to_string_pretty(&rep)
                    .map_err(|e| Error::internal(format!("host run: JSON: {e}")))?;
                println!("{text}");
            } else {
                print!("{}", human(&rep, &origin));
            }
            Ok(())
        }
    }
}

/// The human report: configuration, per-forward cost, totals, saturations, ledger.
pub fn human(r: &RunReport, origin: &str) -> String {
    let c = &r.per_forward;
    let positions = if r.dropout_at.is_empty() {
        "none".to_string()
    } else {
        r.dropout_at.join(",")
    };
    let mut s = format!(
        "host run: {} ({origin}), layers {}, keep {}, dropout at {positions}, masks {}, {} forwards, seed {}\n",
        r.hw,
        r.layers
            .iter()
            .map(|w| w.to_string())
            .collect::<Vec<_>>()
            .join(","),
        r.keep,
        match r.masks {
            MaskMode::Ideal => "ideal",
            MaskMode::Hw => "hw",
            MaskMode::Software => "software",
        },
        r.forwards,
        r.seed
    );
    let f = &r.formats;
    s += &format!(
        "format: {}-bit words, {}-bit accumulator, mode {}{}; tanh unit max error {}\n",
        r.word_bits,
        r.acc_bits,
        match f.mode {
            FormatMode::Fixed => "fixed",
            FormatMode::Auto => "auto",
        },
        match f.mode {
            FormatMode::Fixed => format!(" ({} fraction bits everywhere)", r.frac_bits),
            FormatMode::Auto => format!(", calibrated on {} inputs", f.calibration_samples),
        },
        eng(r.tanh_max_error, "")
    );
    let rows: Vec<Vec<String>> = f
        .layers
        .iter()
        .zip(&f.ranges)
        .enumerate()
        .map(|(k, (l, g))| {
            let num = |v: f64| {
                if f.mode == FormatMode::Auto {
                    eng(v, "")
                } else {
                    "-".into()
                }
            };
            vec![
                (k + 1).to_string(),
                l.in_frac.to_string(),
                l.w_frac.to_string(),
                l.z_frac.to_string(),
                l.y_frac.to_string(),
                num(g.input_max),
                num(g.weight_max),
                num(g.preactivation_max),
            ]
        })
        .collect();
    s += &render_table(
        &[
            "layer",
            "in_frac",
            "w_frac",
            "z_frac",
            "y_frac",
            "input_max",
            "weight_max",
            "preact_max",
        ],
        &rows,
    );
    s.push('\n');
    s += &render_table(
        &["per_forward", "value"],
        &[
            vec!["macs".into(), c.macs.to_string()],
            vec!["mac_cycles".into(), c.mac_cycles.to_string()],
            vec!["memory_reads".into(), c.memory_reads.to_string()],
            vec!["memory_cycles".into(), c.memory_cycles.to_string()],
            vec!["activation_cycles".into(), c.activation_cycles.to_string()],
            vec!["mask_cycles".into(), c.mask_cycles.to_string()],
            vec!["mask_bits".into(), c.mask_bits.to_string()],
            vec!["compute_cycles".into(), c.cycles.to_string()],
            vec!["time_per_forward_s".into(), eng(r.time_per_forward_s, "s")],
            vec!["energy_per_forward_j".into(), eng(r.energy_per_forward_j, "J")],
        ],
    );
    s.push('\n');
    let sat = &r.saturations;
    s += &render_table(
        &["run", "value"],
        &[
            vec!["host_cycles".into(), r.host_cycles.to_string()],
            vec!["time_s".into(), eng(r.time_s, "s")],
            vec!["energy_j".into(), eng(r.energy_j, "J")],
            vec!["stall_fraction".into(), format!("{:.6}", r.stall_fraction)],
            vec!["mask_bits_consumed".into(), r.mask_bits_consumed.to_string()],
            vec!["saturations_input".into(), sat.input.to_string()],
            vec!["saturations_accumulator".into(), sat.accumulator.to_string()],
            vec!["saturations_output".into(), sat.output.to_string()],
            vec!["saturations_weight".into(), sat.weight.to_string()],
        ],
    );
    s.push('\n');
    s += &ledger_table(&r.ledger);
    s
}
