//! The text report of a host run (`psoc host run` without `--json`): the configuration, the
//! formats per layer, the cost of one forward pass, the run's totals and saturations, and the
//! ledger, as tables in engineering notation.

use super::run::{MaskMode, RunConfig, RunReport};
use crate::chip::ledger::ledger_table;
use crate::hw::FormatMode;
use crate::report::{eng, render_table};

/// `psoc host run`: `cfg` checked (its errors name its fields, not the file), run on the
/// architecture in `hw` (default: the embedded pcmos-sa1100 model), reported as JSON or text.
pub fn run_file(hw: Option<&std::path::Path>, cfg: &RunConfig, json: bool) -> crate::error::Result<String> {
    let (model, _, origin) = crate::hw::HwModel::load_or_default(hw)?;
    super::run::validate(cfg)?;
    let rep = super::run::run(&model, cfg).map_err(|e| e.context(&origin))?;
    Ok(match json {
        true => crate::report::pretty_json(&rep)? + "\n",
        false => rep.text(&origin),
    })
}

impl RunReport {
    /// The human report of `psoc host run`: configuration, per-forward cost, totals,
    /// saturations, ledger; `origin` names where the architecture came from.
    pub fn text(&self, origin: &str) -> String {
        text(self, origin)
    }
}

fn text(r: &RunReport, origin: &str) -> String {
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
