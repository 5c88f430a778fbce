//! The one report of the PSOC papers' applications (`psoc epp rnn | pca | hyperenc`): per
//! architecture and point, Γ by eq. 4 beside eq. 5, the flux, the switches, energy and time,
//! and the application's own result with its check; with `--sweep-flux`, Γ against flux over
//! the application's knob. Text, JSON, CSV and SVG, written atomically, with `config.json` and
//! `resolved/` through [`super::archs`].

use super::apps::{App, AppEpp};
use super::archs::{Architecture, RunRecord, write_record};
use super::points::{GammaOf, Served, cannot_serve_json, gamma_series, measure_points};
use crate::error::{Error, Result};
use crate::report::{self, csv_line, csv_num, eng, gain};
use serde_json::json;
use std::path::Path;

/// An application's results on every architecture, at every point of its knob.
pub struct AppReport<A: App> {
    pub archs: Vec<Architecture>,
    /// The settings as asked (the knob's value is the point's in each result).
    pub params: A::Params,
    /// The knob's values run.
    pub points: Vec<u64>,
    pub sweep: bool,
    pub seed: u64,
    /// Architecture by architecture, point by point.
    pub results: Vec<AppEpp<A::Params, A::Outcome>>,
    /// Architectures that cannot make one of the application's probabilities, with the reason.
    pub cannot_serve: Vec<(String, String)>,
    /// The file each of `cannot_serve` came from, one line each, for the user.
    pub notes: Vec<String>,
}

/// A flag as a CSV column name: `--edge-cycles` → `edge_cycles`.
fn column_of(flag: &str) -> String {
    flag.trim_start_matches('-').replace('-', "_")
}

impl<A: App> AppReport<A> {
    /// Check the settings, then run the application on each architecture at the knob's value,
    /// or at each value of [`App::SWEEP`] with `sweep`. An architecture that cannot serve the
    /// application's probabilities is a finding of the report; none that can is an error.
    pub fn measure(archs: Vec<Architecture>, params: A::Params, sweep: bool, seed: u64) -> Result<Self> {
        A::validate(&params)?;
        let points = if sweep {
            A::SWEEP.to_vec()
        } else {
            vec![A::knob(&params)]
        };
        let Served {
            results,
            cannot_serve,
            notes,
        } = measure_points(&archs, &points, |model, &k| {
            let mut p = params.clone();
            A::set_knob(&mut p, k);
            A::evaluate(model, &p, seed)
        })?;
        if results.is_empty() {
            return Err(Error::unservable(format!(
                "epp {}: no architecture can serve the application's probabilities: {}",
                A::NAME,
                notes.join("; ")
            )));
        }
        Ok(AppReport {
            archs,
            params,
            points,
            sweep,
            seed,
            results,
            cannot_serve,
            notes,
        })
    }

    /// `NAME.json`.
    pub fn json(&self) -> serde_json::Value {
        let cannot = cannot_serve_json(&self.cannot_serve);
        json!({
            "program": "psoc", "version": env!("CARGO_PKG_VERSION"), "workload": A::NAME,
            "seed": self.seed, "params": self.params, "knob": A::KNOB, "points": self.points,
            "results": self.results, "cannot_serve": cannot,
        })
    }

    /// The instance's line and one row per architecture and point.
    pub fn text(&self) -> String {
        let cols = A::columns();
        let mut headers = vec![
            "architecture",
            A::KNOB.trim_start_matches('-'),
            "F",
            "switches",
            "Γ eq.4",
            "Γ eq.5",
            "energy",
            "time",
            "stall frac",
        ];
        headers.extend(cols.iter().map(|c| c.text));
        headers.push("check");
        let rows: Vec<Vec<String>> = self
            .results
            .iter()
            .map(|r| {
                let l = &r.architecture_run.ledger;
                let mut row = vec![
                    r.architecture.clone(),
                    A::knob(&r.params).to_string(),
                    report::eng_sig(r.flux, "", 4),
                    r.switches.to_string(),
                    gain(r.gamma_eq4),
                    gain(r.gamma_eq5),
                    eng(l.energy_j(), "J"),
                    eng(l.time_s(), "s"),
                    eng(l.stall_fraction(), ""),
                ];
                row.extend(A::cells(&r.architecture_run.outcome).into_iter().map(|c| c.0));
                let ok = A::checked(&r.architecture_run.outcome) && A::checked(&r.baseline_run.outcome);
                row.push(if ok { "ok" } else { "FAILED" }.to_string());
                row
            })
            .collect();
        format!(
            "{}: {}; seed {}\n\n{}",
            A::TITLE,
            self.results.first().map(A::describe).unwrap_or_default(),
            self.seed,
            report::render_table(&headers, &rows)
        )
    }

    /// `NAME.csv`: one row per architecture and point; the result's columns for the
    /// architecture's run, then the baseline's (`baseline_…`).
    pub fn csv(&self) -> String {
        let cols = A::columns();
        let mut head: Vec<String> = [
            "architecture",
            "kind",
            column_of(A::KNOB).as_str(),
            "flux_bits_per_cycle",
            "switches",
            "bits",
            "raw_bits",
            "app_cycles",
            "debias_cycles",
            "gamma_eq4",
            "gamma_eq5",
            "energy_j",
            "time_s",
            "epp_js",
            "stall_fraction",
            "baseline_energy_j",
            "baseline_time_s",
            "baseline_epp_js",
            "checked",
            "baseline_checked",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        head.extend(cols.iter().map(|c| c.csv.to_string()));
        head.extend(cols.iter().map(|c| format!("baseline_{}", c.csv)));
        let mut csv = csv_line(&head);
        for r in &self.results {
            let (a, b) = (&r.architecture_run, &r.baseline_run);
            let mut row = vec![
                r.architecture.clone(),
                serde_json::to_value(r.kind)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default(),
                A::knob(&r.params).to_string(),
                csv_num(Some(r.flux)),
                r.switches.to_string(),
                a.bits.to_string(),
                a.raw_bits.to_string(),
                a.app_cycles.to_string(),
                a.debias_cycles.to_string(),
                csv_num(r.gamma_eq4),
                csv_num(r.gamma_eq5),
                csv_num(Some(a.ledger.energy_j())),
                csv_num(Some(a.ledger.time_s())),
                csv_num(Some(a.ledger.epp_js())),
                csv_num(Some(a.ledger.stall_fraction())),
                csv_num(Some(b.ledger.energy_j())),
                csv_num(Some(b.ledger.time_s())),
                csv_num(Some(b.ledger.epp_js())),
                A::checked(&a.outcome).to_string(),
                A::checked(&b.outcome).to_string(),
            ];
            row.extend(A::cells(&a.outcome).into_iter().map(|c| c.1));
            row.extend(A::cells(&b.outcome).into_iter().map(|c| c.1));
            csv += &csv_line(&row);
        }
        csv
    }

    /// Write `NAME.json`, `NAME.csv`, `config.json`, `resolved/` and, for a sweep,
    /// `NAME_gamma_vs_flux.svg` into `out`; returns the names written.
    pub fn write(&self, out: &Path) -> Result<String> {
        let n = A::NAME;
        report::write_json(&out.join(format!("{n}.json")), &self.json())?;
        report::write_atomic(&out.join(format!("{n}.csv")), self.csv().as_bytes())?;
        let mut names = format!("{n}.json, {n}.csv, config.json, resolved/");
        if self.sweep {
            let series = gamma_series(
                &self.archs,
                &self.results,
                &GammaOf {
                    architecture: &|r: &AppEpp<A::Params, A::Outcome>| r.architecture.as_str(),
                    flux: &|r: &AppEpp<A::Params, A::Outcome>| r.flux,
                    eq4: &|r: &AppEpp<A::Params, A::Outcome>| r.gamma_eq4,
                    eq5: &|r: &AppEpp<A::Params, A::Outcome>| r.gamma_eq5,
                },
            );
            let svg = report::gamma_vs_flux_svg(&series, &format!("Γ against flux, {}", A::TITLE))?;
            report::write_atomic(&out.join(format!("{n}_gamma_vs_flux.svg")), svg.as_bytes())?;
            names += &format!(", {n}_gamma_vs_flux.svg");
        }
        let command = if self.sweep {
            format!("epp {n} --sweep-flux")
        } else {
            format!("epp {n}")
        };
        let record = RunRecord {
            command: &command,
            seed: self.seed,
            keep_p: None,
            settings: json!({ "workload": n, "params": self.params, "knob": A::KNOB, "points": self.points }),
        };
        write_record(out, &self.archs, &record)?;
        Ok(format!("{{{names}}}"))
    }
}

impl<A: App> super::output::WorkloadReport for AppReport<A> {
    fn notes(&self) -> &[String] {
        &self.notes
    }
    fn text(&self) -> String {
        AppReport::text(self)
    }
    fn json(&self) -> serde_json::Value {
        AppReport::json(self)
    }
    fn write(&self, out: &Path) -> Result<String> {
        AppReport::write(self, out)
    }
}
