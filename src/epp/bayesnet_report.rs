//! The Bayesian network's report (`psoc epp bayesnet`): the posterior each architecture's
//! sampler reaches beside the exact one, Γ (eq. 4 beside eq. 5) and the energy and time per
//! sample; with a sweep of the host's cycles per node, Γ against flux. Text, JSON, CSV, SVG.

use super::archs::{Architecture, RunRecord, write_record};
use super::bayesnet::{self, BayesEpp, Net, SamplerCost};
use super::points::{GammaOf, Served, cannot_serve_json, gamma_series, measure_points};
use crate::error::{Error, Result};
use crate::report::{self, csv_line, csv_num, eng, gain};
use serde_json::json;
use std::path::{Path, PathBuf};

/// The host cycles per node of the flux sweep (from one cycle to 10⁴: Γ from its floor to 1).
pub const NODE_CYCLE_SWEEP: [u64; 13] = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000];

/// What a Bayesian-network report runs.
#[derive(Debug, Clone)]
pub struct BayesnetSettings {
    /// The network file (`psoc-bayesnet/1`).
    pub net_path: PathBuf,
    /// Samples per architecture and per point.
    pub samples: u64,
    /// Deterministic host cycles per sample.
    pub sample_cycles: u64,
    /// Deterministic host cycles per node drawn, one point each.
    pub node_cycles: Vec<u64>,
    pub seed: u64,
}

/// The network on every architecture, at every point of `node_cycles`.
pub struct BayesnetReport {
    pub archs: Vec<Architecture>,
    pub settings: BayesnetSettings,
    pub net: Net,
    pub exact_posterior: f64,
    /// Architecture by architecture, point by point.
    pub results: Vec<BayesEpp>,
    /// Architectures that cannot make one of the network's probabilities, with the reason.
    pub cannot_serve: Vec<(String, String)>,
    /// The file each of `cannot_serve` came from, one line each, for the user.
    pub notes: Vec<String>,
}

impl BayesnetReport {
    /// Load the network, compute its exact posterior, and sample it on each architecture at
    /// each point. An architecture that cannot serve the network's probabilities is a finding
    /// of the report; none that can is an error.
    pub fn measure(archs: Vec<Architecture>, settings: BayesnetSettings) -> Result<Self> {
        let net = Net::load(&settings.net_path)?;
        let exact_posterior = net.exact_posterior()?;
        let Served {
            results,
            cannot_serve,
            notes,
        } = measure_points(&archs, &settings.node_cycles, |model, &h| {
            let cost = SamplerCost {
                node_cycles: h,
                sample_cycles: settings.sample_cycles,
            };
            bayesnet::evaluate(model, &net, cost, settings.samples, settings.seed)
        })?;
        if results.is_empty() {
            return Err(Error::bad_input(format!(
                "{}: no architecture can serve this network's probabilities",
                settings.net_path.display()
            )));
        }
        Ok(BayesnetReport {
            archs,
            settings,
            net,
            exact_posterior,
            results,
            cannot_serve,
            notes,
        })
    }

    /// Whether the report sweeps the host's cycles per node (and so draws Γ against flux).
    pub fn is_sweep(&self) -> bool {
        self.settings.node_cycles.len() > 1
    }

    /// `bayesnet.json`.
    pub fn json(&self) -> serde_json::Value {
        let cannot = cannot_serve_json(&self.cannot_serve);
        json!({
            "network": self.net.file, "network_file": self.settings.net_path.display().to_string(),
            "exact_posterior": self.exact_posterior, "samples": self.settings.samples,
            "results": self.results, "cannot_serve": cannot,
        })
    }

    /// The network's line and one row per architecture and point.
    pub fn text(&self) -> String {
        let samples = self.settings.samples;
        let rows: Vec<Vec<String>> = self
            .results
            .iter()
            .map(|r| {
                vec![
                    r.architecture.clone(),
                    r.cost.node_cycles.to_string(),
                    report::eng_sig(r.flux, "", 4),
                    format!("{:.5}", r.architecture_run.posterior),
                    format!("{:.5}", r.baseline_run.posterior),
                    gain(r.gamma_eq4),
                    gain(r.gamma_eq5),
                    eng(r.architecture_run.ledger.energy_j() / samples as f64, "J"),
                    eng(r.architecture_run.ledger.time_s() / samples as f64, "s"),
                    eng(r.architecture_run.ledger.stall_fraction(), ""),
                ]
            })
            .collect();
        format!(
            "network `{}` ({}), query P({} = 1 | evidence) = {:.6} exact; {samples} samples per run; {} switches (one per distinct CPT probability)\n\n{}",
            self.net.file.name,
            self.settings.net_path.display(),
            self.net.file.query.node,
            self.exact_posterior,
            self.results.first().map_or(0, |r| r.switches),
            report::render_table(
                &[
                    "architecture",
                    "node cycles",
                    "F",
                    "posterior",
                    "baseline posterior",
                    "Γ eq.4",
                    "Γ eq.5",
                    "energy/sample",
                    "time/sample",
                    "stall frac"
                ],
                &rows
            )
        )
    }

    /// `bayesnet.csv`: one row per architecture and point, energies and times per sample.
    pub fn csv(&self) -> String {
        let samples = self.settings.samples as f64;
        let mut csv = csv_line(&[
            "architecture",
            "node_cycles",
            "sample_cycles",
            "flux_bits_per_cycle",
            "switches",
            "posterior",
            "baseline_posterior",
            "exact_posterior",
            "gamma_eq4",
            "gamma_eq5",
            "energy_per_sample_j",
            "time_per_sample_s",
            "baseline_energy_per_sample_j",
            "baseline_time_per_sample_s",
            "stall_fraction",
        ]);
        for r in &self.results {
            let (al, bl) = (&r.architecture_run.ledger, &r.baseline_run.ledger);
            csv += &csv_line(&[
                r.architecture.clone(),
                r.cost.node_cycles.to_string(),
                r.cost.sample_cycles.to_string(),
                csv_num(Some(r.flux)),
                r.switches.to_string(),
                csv_num(Some(r.architecture_run.posterior)),
                csv_num(Some(r.baseline_run.posterior)),
                csv_num(Some(self.exact_posterior)),
                csv_num(r.gamma_eq4),
                csv_num(r.gamma_eq5),
                csv_num(Some(al.energy_j() / samples)),
                csv_num(Some(al.time_s() / samples)),
                csv_num(Some(bl.energy_j() / samples)),
                csv_num(Some(bl.time_s() / samples)),
                csv_num(Some(al.stall_fraction())),
            ]);
        }
        csv
    }

    /// Per architecture that served the network, Γ against flux in ascending flux (the plot
    /// interpolates eq. 5 between its points).
    fn series(&self) -> Vec<report::GammaSeries> {
        gamma_series(
            &self.archs,
            &self.results,
            &GammaOf {
                architecture: &|r: &BayesEpp| r.architecture.as_str(),
                flux: &|r: &BayesEpp| r.flux,
                eq4: &|r: &BayesEpp| r.gamma_eq4,
                eq5: &|r: &BayesEpp| r.gamma_eq5,
            },
        )
    }

    /// Write `bayesnet.json`, `bayesnet.csv`, `config.json`, `resolved/` and, for a sweep,
    /// `bayesnet_gamma_vs_flux.svg` into `out`; returns the names written.
    pub fn write(&self, out: &Path) -> Result<&'static str> {
        report::write_json(&out.join("bayesnet.json"), &self.json())?;
        report::write_atomic(&out.join("bayesnet.csv"), self.csv().as_bytes())?;
        if self.is_sweep() {
            let svg = report::gamma_vs_flux_svg(
                &self.series(),
                &format!("Γ against flux, Bayesian network `{}`", self.net.file.name),
            )?;
            report::write_atomic(&out.join("bayesnet_gamma_vs_flux.svg"), svg.as_bytes())?;
        }
        let s = &self.settings;
        let record = RunRecord {
            command: if self.is_sweep() {
                "epp bayesnet --sweep-flux"
            } else {
                "epp bayesnet"
            },
            seed: s.seed,
            keep_p: None,
            settings: json!({ "workload": "bayesnet", "network_file": s.net_path.display().to_string(),
                "samples": s.samples, "sample_cycles": s.sample_cycles, "node_cycles": s.node_cycles }),
        };
        write_record(out, &self.archs, &record)?;
        Ok(if self.is_sweep() {
            "{bayesnet.json, bayesnet.csv, config.json, resolved/, bayesnet_gamma_vs_flux.svg}"
        } else {
            "{bayesnet.json, bayesnet.csv, config.json, resolved/}"
        })
    }
}

impl super::output::WorkloadReport for BayesnetReport {
    fn notes(&self) -> &[String] {
        &self.notes
    }
    fn text(&self) -> String {
        BayesnetReport::text(self)
    }
    fn json(&self) -> serde_json::Value {
        BayesnetReport::json(self)
    }
    fn write(&self, out: &Path) -> Result<String> {
        BayesnetReport::write(self, out).map(str::to_string)
    }
}
