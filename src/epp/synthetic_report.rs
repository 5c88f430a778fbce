//! The synthetic workload's report (`psoc epp synthetic`): per architecture the energy, time
//! and EPP against its software baseline, Γ measured (eq. 4) beside Γ predicted (eq. 5), and
//! each ledger entry; and the flux sweep's Γ-vs-flux curves (Figure 5's analogue). Each report
//! renders as text (tables), JSON and CSV, and writes its files atomically.

use super::archs::{Architecture, RunRecord, write_record};
use super::synthetic::{self, EppResult, SweepPoint, Workload};
use crate::chip::ledger::Entry;
use crate::error::Result;
use crate::hw::KeepP;
use crate::report::{self, csv_line, csv_num, eng, gain};
use serde_json::json;
use std::path::Path;

/// One synthetic workload on every architecture.
pub struct SyntheticReport {
    pub archs: Vec<Architecture>,
    pub workload: Workload,
    /// Keep p asked for (`None`: each file's own operating point).
    pub keep_p: Option<KeepP>,
    pub seed: u64,
    /// One result per architecture, in the order of `archs`.
    pub results: Vec<EppResult>,
}

impl SyntheticReport {
    /// Run `workload` on each architecture and on its software baseline.
    pub fn measure(
        archs: Vec<Architecture>,
        workload: Workload,
        keep_p: Option<KeepP>,
        seed: u64,
    ) -> Result<Self> {
        workload.validate()?;
        let mut results = Vec::new();
        for arch in &archs {
            let r = synthetic::evaluate(&arch.model, &workload, keep_p, seed)
                .map_err(|e| e.context(&arch.origin))?;
            results.push(r);
        }
        Ok(SyntheticReport {
            archs,
            workload,
            keep_p,
            seed,
            results,
        })
    }

    /// The summary table, then per architecture its quantities against the baseline and its
    /// ledger entries with their share of the energy.
    pub fn text(&self) -> String {
        let w = &self.workload;
        let mut s = format!(
            "EPP workload: R = {} requests × (H = {} host cycles, then B = {} mask bits); flux F = B/H = {}\n\n",
            w.requests,
            w.host_cycles_per_request,
            w.bits_per_request,
            eng(w.flux(), "")
        );
        let summary: Vec<Vec<String>> = self
            .results
            .iter()
            .map(|r| {
                vec![
                    r.architecture.clone(),
                    eng(r.ledger.energy_j(), "J"),
                    eng(r.ledger.time_s(), "s"),
                    eng(r.ledger.epp_js(), "J·s"),
                    gain(r.gamma_eq4),
                    gain(r.gamma_eq5),
                    eng(r.flux(), ""),
                    eng(r.ledger.stall_fraction(), ""),
                ]
            })
            .collect();
        s += &report::render_table(
            &[
                "architecture",
                "energy_j",
                "time_s",
                "epp_js",
                "gamma_eq4",
                "gamma_eq5",
                "flux",
                "stall_fraction",
            ],
            &summary,
        );
        for (arch, r) in self.archs.iter().zip(&self.results) {
            s += &format!(
                "\n== {} ({}), kind {:?}, keep p {:.6} ==\n",
                r.architecture, arch.origin, r.kind, r.keep_p
            );
            let rows: Vec<Vec<String>> = [
                ("energy_j", r.baseline_ledger.energy_j(), r.ledger.energy_j(), "J"),
                ("time_s", r.baseline_ledger.time_s(), r.ledger.time_s(), "s"),
                ("epp_js", r.baseline_ledger.epp_js(), r.ledger.epp_js(), "J·s"),
                (
                    "stall_fraction",
                    r.baseline_ledger.stall_fraction(),
                    r.ledger.stall_fraction(),
                    "",
                ),
            ]
            .iter()
            .map(|(k, b, x, u)| vec![k.to_string(), eng(*b, u), eng(*x, u)])
            .chain([
                vec!["gamma_eq4".into(), String::new(), gain(r.gamma_eq4)],
                vec!["gamma_eq5".into(), String::new(), gain(r.gamma_eq5)],
            ])
            .collect();
            s += &report::render_table(&["quantity", "baseline", "architecture"], &rows);
            s.push('\n');
            let total = r.ledger.energy_j();
            let rows: Vec<Vec<String>> = Entry::ALL
                .iter()
                .filter(|&&e| {
                    let (a, b) = (r.ledger.get(e), r.baseline_ledger.get(e));
                    a.count != 0 || a.energy_j != 0.0 || b.count != 0 || b.energy_j != 0.0
                })
                .map(|&e| {
                    let t = r.ledger.get(e);
                    vec![
                        e.name().to_string(),
                        eng(r.baseline_ledger.get(e).energy_j, "J"),
                        eng(t.energy_j, "J"),
                        t.count.to_string(),
                        e.count_unit().to_string(),
                        if total > 0.0 {
                            eng(100.0 * t.energy_j / total, "")
                        } else {
                            "-".into()
                        },
                    ]
                })
                .collect();
            s += &report::render_table(
                &[
                    "entry",
                    "baseline_energy_j",
                    "energy_j",
                    "count",
                    "count_unit",
                    "share_percent",
                ],
                &rows,
            );
        }
        s
    }

    /// `epp.json`: the workload and per architecture its totals, both ledgers and eq. 5's terms.
    pub fn json(&self) -> serde_json::Value {
        let rows: Vec<_> = self
            .archs
            .iter()
            .zip(&self.results)
            .map(|(arch, r)| {
                json!({
                    "architecture": r.architecture,
                    "hw_file": arch.origin,
                    "sha256": arch.sha256(),
                    "kind": r.kind,
                    "keep_p": r.keep_p,
                    "flux": r.flux(),
                    "energy_j": r.ledger.energy_j(),
                    "time_s": r.ledger.time_s(),
                    "epp_js": r.ledger.epp_js(),
                    "stall_fraction": r.ledger.stall_fraction(),
                    "baseline_energy_j": r.baseline_ledger.energy_j(),
                    "baseline_time_s": r.baseline_ledger.time_s(),
                    "baseline_epp_js": r.baseline_ledger.epp_js(),
                    "gamma_eq4": r.gamma_eq4,
                    "gamma_eq5": r.gamma_eq5,
                    "eq5_terms": r.eq5_terms,
                    "ledger": r.ledger,
                    "baseline_ledger": r.baseline_ledger,
                    "stats": r.stats,
                })
            })
            .collect();
        json!({
            "program": "psoc",
            "version": env!("CARGO_PKG_VERSION"),
            "seed": self.seed,
            "workload": self.workload,
            "flux": self.workload.flux(),
            "architectures": rows,
        })
    }

    /// `epp.csv`: one row per architecture; per ledger entry its count and energy, for the
    /// architecture and the baseline.
    pub fn csv(&self) -> String {
        let mut head: Vec<String> = [
            "architecture",
            "hw_file",
            "kind",
            "keep_p",
            "requests",
            "bits_per_request",
            "host_cycles_per_request",
            "flux",
            "energy_j",
            "time_s",
            "epp_js",
            "baseline_energy_j",
            "baseline_time_s",
            "baseline_epp_js",
            "gamma_eq4",
            "gamma_eq5",
            "stall_fraction",
            "host_cycles",
            "baseline_host_cycles",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for e in Entry::ALL {
            head.push(format!("{}_count", e.name()));
            head.push(format!("{}_energy_j", e.name()));
            head.push(format!("baseline_{}_count", e.name()));
            head.push(format!("baseline_{}_energy_j", e.name()));
        }
        let mut s = csv_line(&head);
        for (arch, r) in self.archs.iter().zip(&self.results) {
            let kind = serde_json::to_value(r.kind)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default();
            let mut row = vec![
                r.architecture.clone(),
                arch.origin.clone(),
                kind,
                csv_num(Some(r.keep_p)),
                r.workload.requests.to_string(),
                r.workload.bits_per_request.to_string(),
                r.workload.host_cycles_per_request.to_string(),
                csv_num(Some(r.flux())),
                csv_num(Some(r.ledger.energy_j())),
                csv_num(Some(r.ledger.time_s())),
                csv_num(Some(r.ledger.epp_js())),
                csv_num(Some(r.baseline_ledger.energy_j())),
                csv_num(Some(r.baseline_ledger.time_s())),
                csv_num(Some(r.baseline_ledger.epp_js())),
                csv_num(r.gamma_eq4),
                csv_num(r.gamma_eq5),
                csv_num(Some(r.ledger.stall_fraction())),
                r.ledger.host_cycles.to_string(),
                r.baseline_ledger.host_cycles.to_string(),
            ];
            for e in Entry::ALL {
                let (t, b) = (r.ledger.get(e), r.baseline_ledger.get(e));
                row.push(t.count.to_string());
                row.push(csv_num(Some(t.energy_j)));
                row.push(b.count.to_string());
                row.push(csv_num(Some(b.energy_j)));
            }
            s += &csv_line(&row);
        }
        s
    }

    /// Write `epp.json`, `epp.csv`, `config.json` and `resolved/` into `out`; returns the
    /// names written, for the user.
    pub fn write(&self, out: &Path) -> Result<&'static str> {
        report::write_json(&out.join("epp.json"), &self.json())?;
        report::write_atomic(&out.join("epp.csv"), self.csv().as_bytes())?;
        let record = RunRecord {
            command: "epp synthetic",
            seed: self.seed,
            keep_p: self.keep_p,
            settings: json!({ "workload": self.workload, "flux": self.workload.flux() }),
        };
        write_record(out, &self.archs, &record)?;
        Ok("{epp.json, epp.csv, config.json, resolved/}")
    }
}

/// The flux sweep's settings: R requests of B bits at each flux F = B/H, F on a log grid.
#[derive(Debug, Clone, Copy)]
pub struct FluxSweepSettings {
    pub requests: u64,
    pub bits_per_request: u64,
    /// Lowest flux, bits per host cycle.
    pub flux_min: f64,
    /// Highest flux, bits per host cycle.
    pub flux_max: f64,
    pub per_decade: u32,
}

/// Γ against flux for every architecture (measured points and the predicted line).
pub struct FluxSweepReport {
    pub archs: Vec<Architecture>,
    pub settings: FluxSweepSettings,
    pub keep_p: Option<KeepP>,
    pub seed: u64,
    /// The fluxes measured, bits per host cycle.
    pub fluxes: Vec<f64>,
    /// Every architecture's points, architecture by architecture.
    pub points: Vec<SweepPoint>,
    /// Per architecture, eq. 4 at the points and eq. 5 on a finer grid (the figure's lines).
    pub series: Vec<report::GammaSeries>,
}

impl FluxSweepReport {
    /// Measure every architecture at every flux of the grid.
    pub fn measure(
        archs: Vec<Architecture>,
        settings: FluxSweepSettings,
        keep_p: Option<KeepP>,
        seed: u64,
    ) -> Result<Self> {
        let fluxes = synthetic::flux_grid(settings.flux_min, settings.flux_max, settings.per_decade)?;
        Workload {
            requests: settings.requests,
            bits_per_request: settings.bits_per_request,
            host_cycles_per_request: 1,
        }
        .validate()?;
        let mut points: Vec<SweepPoint> = Vec::new();
        let mut series = Vec::new();
        for arch in &archs {
            let pts = synthetic::sweep(
                &arch.model,
                &fluxes,
                settings.requests,
                settings.bits_per_request,
                keep_p,
                seed,
            )
            .map_err(|e| e.context(&arch.origin))?;
            // The predicted line on a finer grid than the measured points.
            let fine = synthetic::flux_grid(settings.flux_min, settings.flux_max, 20)?;
            series.push(synthetic::gamma_series(&arch.model, &pts, &fine));
            points.extend(pts);
        }
        Ok(FluxSweepReport {
            archs,
            settings,
            keep_p,
            seed,
            fluxes,
            points,
            series,
        })
    }

    /// The points as JSON (`gamma_vs_flux.json`).
    pub fn json(&self) -> serde_json::Value {
        json!({ "points": self.points })
    }

    /// One table row per architecture and flux.
    pub fn text(&self) -> String {
        let rows: Vec<Vec<String>> = self
            .points
            .iter()
            .map(|p| {
                vec![
                    p.architecture.clone(),
                    eng(p.flux, ""),
                    p.host_cycles_per_request.to_string(),
                    gain(p.gamma_eq4),
                    gain(p.gamma_eq5),
                    eng(p.stall_fraction, ""),
                ]
            })
            .collect();
        format!(
            "Γ vs flux: R = {} requests of B = {} bits, H = B/F host cycles each\n\n{}",
            self.settings.requests,
            self.settings.bits_per_request,
            report::render_table(
                &[
                    "architecture",
                    "flux",
                    "host_cycles_per_request",
                    "gamma_eq4",
                    "gamma_eq5",
                    "stall_fraction",
                ],
                &rows,
            )
        )
    }

    /// `gamma_vs_flux.csv`.
    pub fn csv(&self) -> String {
        let mut csv = csv_line(&[
            "architecture",
            "flux",
            "bits_per_request",
            "host_cycles_per_request",
            "requests",
            "gamma_eq4",
            "gamma_eq5",
            "stall_fraction",
            "energy_j",
            "time_s",
            "baseline_energy_j",
            "baseline_time_s",
        ]);
        for p in &self.points {
            csv += &csv_line(&[
                p.architecture.clone(),
                csv_num(Some(p.flux)),
                p.bits_per_request.to_string(),
                p.host_cycles_per_request.to_string(),
                p.requests.to_string(),
                csv_num(p.gamma_eq4),
                csv_num(p.gamma_eq5),
                csv_num(Some(p.stall_fraction)),
                csv_num(Some(p.energy_j)),
                csv_num(Some(p.time_s)),
                csv_num(Some(p.baseline_energy_j)),
                csv_num(Some(p.baseline_time_s)),
            ]);
        }
        csv
    }

    /// Write `gamma_vs_flux.{csv,json,svg}`, `config.json` and `resolved/` into `out`; returns
    /// the names written.
    pub fn write(&self, out: &Path) -> Result<&'static str> {
        let s = &self.settings;
        report::write_atomic(&out.join("gamma_vs_flux.csv"), self.csv().as_bytes())?;
        report::write_json(&out.join("gamma_vs_flux.json"), &self.json())?;
        let svg = report::gamma_vs_flux_svg(
            &self.series,
            &format!(
                "EPP gain vs flux (B = {} bits per request, R = {})",
                s.bits_per_request, s.requests
            ),
        )?;
        report::write_atomic(&out.join("gamma_vs_flux.svg"), svg.as_bytes())?;
        let record = RunRecord {
            command: "epp synthetic --sweep-flux",
            seed: self.seed,
            keep_p: self.keep_p,
            settings: json!({
                "requests": s.requests,
                "bits_per_request": s.bits_per_request,
                "fluxes": self.fluxes,
                "flux_min": s.flux_min,
                "flux_max": s.flux_max,
                "flux_per_decade": s.per_decade,
            }),
        };
        write_record(out, &self.archs, &record)?;
        Ok("{gamma_vs_flux.csv, gamma_vs_flux.json, gamma_vs_flux.svg, config.json, resolved/}")
    }
}

impl super::output::WorkloadReport for SyntheticReport {
    fn text(&self) -> String {
        SyntheticReport::text(self)
    }
    fn json(&self) -> serde_json::Value {
        SyntheticReport::json(self)
    }
    fn write(&self, out: &Path) -> Result<String> {
        SyntheticReport::write(self, out).map(str::to_string)
    }
}

impl super::output::WorkloadReport for FluxSweepReport {
    fn text(&self) -> String {
        FluxSweepReport::text(self)
    }
    fn json(&self) -> serde_json::Value {
        FluxSweepReport::json(self)
    }
    fn write(&self, out: &Path) -> Result<String> {
        FluxSweepReport::write(self, out).map(str::to_string)
    }
}
