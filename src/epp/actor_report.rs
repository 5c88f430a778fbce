//! The dropout actor's report (`psoc epp actor`): per architecture Γ (eq. 4 beside eq. 5), the
//! energy and time per forward pass and where they go; with a keep sweep, how Γ, the energy per
//! mask bit and the stall fraction move with p. Text, JSON, CSV and two SVG figures.

use super::actor::{self, ActorEpp, ActorWorkload};
use super::archs::{Architecture, RunRecord, write_record};
use crate::error::{ErrorKind, Result};
use crate::hw::KeepP;
use crate::report::{self, csv_line, csv_num, eng, gain};
use serde_json::json;
use std::path::Path;

/// One keep p of the sweep on one architecture; `result` is `None` where the architecture
/// cannot serve that p (PCMOS at ½ or 1): a gap in its curve, not a failure.
pub struct KeepPoint {
    pub architecture: String,
    pub keep_asked: f64,
    pub result: Option<ActorEpp>,
}

/// The actor workload on every architecture, and the optional keep sweep.
pub struct ActorReport {
    pub archs: Vec<Architecture>,
    pub workload: ActorWorkload,
    /// One result per architecture at the workload's keep p.
    pub results: Vec<ActorEpp>,
    /// Architecture by architecture, p by p (empty without a sweep).
    pub keep_sweep: Vec<KeepPoint>,
    /// Why some sweep points are gaps, one line each, for the user.
    pub notes: Vec<String>,
}

/// `actor.csv`'s columns.
const ACTOR_COLUMNS: [&str; 22] = [
    "architecture",
    "kind",
    "keep_p",
    "mask_bits_per_forward",
    "host_cycles_per_forward",
    "flux_bits_per_cycle",
    "gamma_eq4",
    "gamma_eq5",
    "energy_per_forward_j",
    "time_per_forward_s",
    "baseline_energy_per_forward_j",
    "baseline_time_per_forward_s",
    "energy_compute_j",
    "energy_mask_bits_j",
    "energy_bus_j",
    "energy_stalls_j",
    "energy_leakage_j",
    "time_bus_s",
    "time_stalls_s",
    "energy_per_mask_bit_j",
    "stall_fraction",
    "host_saturations",
];

/// J per mask bit, `None` where no mask bit was made (no dropout).
fn per_bit(r: &ActorEpp) -> Option<f64> {
    Some(r.energy_per_mask_bit_j).filter(|v| !v.is_nan())
}

fn actor_row(r: &ActorEpp) -> Vec<String> {
    let s = &r.energy_split_j;
    let t = &r.time_split_s;
    vec![
        r.architecture.clone(),
        format!("{:?}", r.kind).to_lowercase(),
        csv_num(Some(r.keep_p)),
        r.mask_bits_per_forward.to_string(),
        r.host_cycles_per_forward.to_string(),
        csv_num(Some(r.flux)),
        csv_num(r.gamma_eq4),
        csv_num(r.gamma_eq5),
        csv_num(Some(r.energy_per_forward_j)),
        csv_num(Some(r.time_per_forward_s)),
        csv_num(Some(r.baseline_energy_per_forward_j)),
        csv_num(Some(r.baseline_time_per_forward_s)),
        csv_num(Some(s.compute)),
        csv_num(Some(s.mask_bits)),
        csv_num(Some(s.bus)),
        csv_num(Some(s.stalls)),
        csv_num(Some(s.leakage)),
        csv_num(Some(t.bus)),
        csv_num(Some(t.stalls)),
        csv_num(per_bit(r)),
        csv_num(Some(r.stall_fraction)),
        r.saturations.to_string(),
    ]
}

impl ActorReport {
    /// Run `workload` on each architecture, then at each p of `sweep_keep` (if any).
    pub fn measure(archs: Vec<Architecture>, workload: ActorWorkload, sweep_keep: &[KeepP]) -> Result<Self> {
        crate::host::run::validate(&crate::host::run::RunConfig {
            layers: workload.layers.clone(),
            keep: workload.keep,
            dropout_at: workload.dropout_at.clone(),
            forwards: workload.forwards,
            masks: crate::host::run::MaskMode::Ideal,
            seed: workload.seed,
        })?;
        let mut results = Vec::new();
        for arch in &archs {
            results.push(actor::evaluate(&arch.model, &workload).map_err(|e| e.context(&arch.origin))?);
        }
        let mut keep_sweep = Vec::new();
        let mut notes = Vec::new();
        for arch in &archs {
            for &k in sweep_keep {
                let wk = ActorWorkload {
                    keep: k,
                    ..workload.clone()
                };
                let result = match actor::evaluate(&arch.model, &wk) {
                    Ok(r) => Some(r),
                    Err(e) if e.kind == ErrorKind::Unservable => {
                        notes.push(format!(
                            "{}: keep {k}: {}",
                            arch.model.name,
                            e.message.lines().next().unwrap_or("")
                        ));
                        None
                    }
                    Err(e) => return Err(e.context(&arch.origin)),
                };
                keep_sweep.push(KeepPoint {
                    architecture: arch.model.name.clone(),
                    keep_asked: k.get(),
                    result,
                });
            }
        }
        Ok(ActorReport {
            archs,
            workload,
            results,
            keep_sweep,
            notes,
        })
    }

    /// `actor.json`: the workload, the results and the keep sweep.
    pub fn json(&self) -> serde_json::Value {
        let sweep: Vec<serde_json::Value> = self
            .keep_sweep
            .iter()
            .map(|p| match &p.result {
                Some(r) => {
                    json!({ "architecture": p.architecture, "keep_asked": p.keep_asked, "servable": true,
                                   "keep_p": r.keep_p, "gamma_eq4": r.gamma_eq4, "gamma_eq5": r.gamma_eq5,
                                   "energy_per_mask_bit_j": per_bit(r), "stall_fraction": r.stall_fraction })
                }
                None => {
                    json!({ "architecture": p.architecture, "keep_asked": p.keep_asked, "servable": false })
                }
            })
            .collect();
        json!({ "workload": self.workload, "results": self.results, "keep_sweep": sweep })
    }

    /// The workload's line, one row per architecture, and the keep sweep's table.
    pub fn text(&self) -> String {
        let w = &self.workload;
        let pos: Vec<String> = w
            .dropout_at
            .iter()
            .map(|&k| crate::nn::position_name(k))
            .collect();
        let mut out = format!(
            "actor workload: layers {:?}, dropout at {}, keep {}, {} forward passes, seed {}\n\n",
            w.layers,
            if pos.is_empty() {
                "none".into()
            } else {
                pos.join(",")
            },
            w.keep,
            w.forwards,
            w.seed
        );
        let per_bit_text = |r: &ActorEpp| per_bit(r).map_or("n/a".into(), |v| eng(v, "J"));
        let rows: Vec<Vec<String>> = self
            .results
            .iter()
            .map(|r| {
                let s = &r.energy_split_j;
                vec![
                    r.architecture.clone(),
                    format!("{:.4}", r.keep_p),
                    r.mask_bits_per_forward.to_string(),
                    r.host_cycles_per_forward.to_string(),
                    report::eng_sig(r.flux, "", 4),
                    gain(r.gamma_eq4),
                    gain(r.gamma_eq5),
                    eng(r.energy_per_forward_j, "J"),
                    eng(r.time_per_forward_s, "s"),
                    eng(s.compute, "J"),
                    eng(s.mask_bits, "J"),
                    eng(s.bus, "J"),
                    eng(s.stalls, "J"),
                    eng(s.leakage, "J"),
                    per_bit_text(r),
                    eng(r.stall_fraction, ""),
                ]
            })
            .collect();
        out += &report::render_table(
            &[
                "architecture",
                "keep p",
                "bits/fwd",
                "cycles/fwd",
                "F",
                "Γ eq.4",
                "Γ eq.5",
                "energy/fwd",
                "time/fwd",
                "compute",
                "mask bits",
                "bus",
                "stalls",
                "leakage",
                "J per mask bit",
                "stall frac",
            ],
            &rows,
        );
        if !self.keep_sweep.is_empty() {
            let rows: Vec<Vec<String>> = self
                .keep_sweep
                .iter()
                .map(|p| match &p.result {
                    Some(r) => vec![
                        p.architecture.clone(),
                        p.keep_asked.to_string(),
                        format!("{:.4}", r.keep_p),
                        gain(r.gamma_eq4),
                        gain(r.gamma_eq5),
                        per_bit_text(r),
                        eng(r.stall_fraction, ""),
                    ],
                    None => {
                        let mut row = vec![
                            p.architecture.clone(),
                            p.keep_asked.to_string(),
                            "cannot serve".into(),
                        ];
                        row.resize(7, String::new());
                        row
                    }
                })
                .collect();
            out.push('\n');
            out += &report::render_table(
                &[
                    "architecture",
                    "keep asked",
                    "keep p",
                    "Γ eq.4",
                    "Γ eq.5",
                    "J per mask bit",
                    "stall frac",
                ],
                &rows,
            );
        }
        out
    }

    /// `actor.csv`: one row per architecture.
    pub fn csv(&self) -> String {
        let mut csv = csv_line(&ACTOR_COLUMNS);
        for r in &self.results {
            csv += &csv_line(&actor_row(r));
        }
        csv
    }

    /// `keep_sweep.csv`: one row per architecture and p; a gap leaves the measured cells empty.
    pub fn keep_sweep_csv(&self) -> String {
        let mut c = csv_line(&[
            "architecture",
            "keep_asked",
            "keep_p",
            "gamma_eq4",
            "gamma_eq5",
            "energy_per_mask_bit_j",
            "stall_fraction",
        ]);
        for p in &self.keep_sweep {
            let mut row = vec![p.architecture.clone(), csv_num(Some(p.keep_asked))];
            match &p.result {
                Some(r) => row.extend([
                    csv_num(Some(r.keep_p)),
                    csv_num(r.gamma_eq4),
                    csv_num(r.gamma_eq5),
                    csv_num(per_bit(r)),
                    csv_num(Some(r.stall_fraction)),
                ]),
                None => row.resize(7, String::new()),
            }
            c += &csv_line(&row);
        }
        c
    }

    /// One line per architecture of `f` against the keep p asked for, gaps left out.
    fn sweep_lines(&self, f: &dyn Fn(&ActorEpp) -> Option<f64>) -> Vec<report::Line> {
        self.archs
            .iter()
            .map(|x| report::Line {
                name: x.model.name.clone(),
                points: self
                    .keep_sweep
                    .iter()
                    .filter(|p| p.architecture == x.model.name)
                    .filter_map(|p| p.result.as_ref().and_then(|r| f(r).map(|v| (p.keep_asked, v))))
                    .collect(),
            })
            .collect()
    }

    /// Write `actor.json`, `actor.csv`, `config.json`, `resolved/` and, with a keep sweep,
    /// `keep_sweep.csv` and its two figures into `out`; returns the names written.
    pub fn write(&self, out: &Path) -> Result<&'static str> {
        report::write_json(&out.join("actor.json"), &self.json())?;
        report::write_atomic(&out.join("actor.csv"), self.csv().as_bytes())?;
        if !self.keep_sweep.is_empty() {
            report::write_atomic(&out.join("keep_sweep.csv"), self.keep_sweep_csv().as_bytes())?;
            let g = report::lines_svg(
                &self.sweep_lines(&|r| r.gamma_eq4),
                "Γ (eq. 4) of the actor workload against keep p",
                "keep probability p",
                "Γ, eq. 4",
            )?;
            report::write_atomic(&out.join("keep_sweep_gamma.svg"), g.as_bytes())?;
            let e = report::lines_svg(
                &self.sweep_lines(&|r| Some(r.energy_per_mask_bit_j).filter(|v| v.is_finite())),
                "energy per mask bit of the actor workload against keep p",
                "keep probability p",
                "J per mask bit",
            )?;
            report::write_atomic(&out.join("keep_sweep_energy_per_bit.svg"), e.as_bytes())?;
        }
        let record = RunRecord {
            command: "epp actor",
            seed: self.workload.seed,
            keep_p: Some(self.workload.keep),
            settings: json!({ "workload": "actor", "actor": self.workload }),
        };
        write_record(out, &self.archs, &record)?;
        Ok(if self.keep_sweep.is_empty() {
            "{actor.json, actor.csv, config.json, resolved/}"
        } else {
            "{actor.json, actor.csv, config.json, resolved/, keep_sweep.csv, keep_sweep_*.svg}"
        })
    }
}

impl super::output::WorkloadReport for ActorReport {
    fn notes(&self) -> &[String] {
        &self.notes
    }
    fn text(&self) -> String {
        ActorReport::text(self)
    }
    fn json(&self) -> serde_json::Value {
        ActorReport::json(self)
    }
    fn write(&self, out: &Path) -> Result<String> {
        ActorReport::write(self, out).map(str::to_string)
    }
}
