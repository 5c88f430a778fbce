//! One architecture against its competitor (`psoc epp versus`), the comparison the PSOC papers
//! make, at two levels side by side, workload by workload:
//!
//! * **whole system**: the EPP of everything each run's ledger holds (host, coprocessor, bus),
//!   the competitor's over the architecture's: Γ by eq. 4 with the competitor as β;
//! * **coprocessor**: the energy of the coprocessor side alone (lanes, noise source, FIFO, bus,
//!   leakage) times the time its lanes were clocked (active, not gated), the same ratio.
//!
//! The two readings bracket what "a gain over a competing CMOS realisation" can mean: the
//! system gain tends to the coprocessor gain only where the bits' cost swamps the host's
//! (`docs/VALIDATION.md`).

use super::apps::App;
use super::archs::{Architecture, RunRecord, write_record};
use super::hyperenc::Hyperenc;
use super::pca::Pca;
use super::rnn::Rnn;
use super::synthetic::{self, Workload};
use crate::chip::ledger::Ledger;
use crate::chip::resolved;
use crate::error::{Error, ErrorKind, Result};
use crate::hw::GenKind;
use crate::report::{self, csv_line, csv_num, eng, gain};
use serde::Serialize;
use std::path::Path;

/// Mask bits per request of the synthetic points.
pub const BITS_PER_REQUEST: u64 = 32;
/// Requests per synthetic point.
pub const REQUESTS: u64 = 10_000;
/// The default fluxes (bits per host cycle): the actor's order (10⁻²) up to one bit a cycle.
pub const DEFAULT_FLUXES: [f64; 4] = [0.001, 0.016, 0.1, 1.0];

/// Energy, time and their product at one level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Level {
    pub energy_j: f64,
    pub time_s: f64,
    pub epp_js: f64,
}

/// One run's cost at both levels.
#[derive(Debug, Clone, Serialize)]
pub struct SideCost {
    pub architecture: String,
    pub system: Level,
    pub coprocessor: Level,
    /// The coprocessor's clock the run used, Hz.
    pub coprocessor_clock_hz: f64,
}

/// One workload on both architectures.
#[derive(Debug, Clone, Serialize)]
pub struct VersusRow {
    pub workload: String,
    /// Random bits per deterministic host cycle, on the architecture's run.
    pub flux: f64,
    pub architecture: SideCost,
    pub competitor: SideCost,
    /// Competitor's system EPP over the architecture's (`None` when the latter is 0).
    pub gain_system: Option<f64>,
    /// Competitor's coprocessor EPP over the architecture's.
    pub gain_coprocessor: Option<f64>,
}

/// The coprocessor level of `ledger` at a coprocessor period of `period_s`: its energy, and
/// the time its lanes were clocked (all cycles less the gated ones).
pub fn coprocessor_level(ledger: &Ledger, period_s: f64) -> Level {
    let energy_j = ledger.coprocessor_energy_j();
    let time_s = ledger.coprocessor_active_cycles() as f64 * period_s;
    Level {
        energy_j,
        time_s,
        epp_js: energy_j * time_s,
    }
}

/// The whole-system level of `ledger`.
pub fn system_level(ledger: &Ledger) -> Level {
    Level {
        energy_j: ledger.energy_j(),
        time_s: ledger.time_s(),
        epp_js: ledger.epp_js(),
    }
}

/// `b / a`, or `None` when `a` is not positive.
fn ratio(b: f64, a: f64) -> Option<f64> {
    (a > 0.0).then(|| b / a)
}

/// The comparison on every workload.
pub struct VersusReport {
    /// The architecture, then its competitor.
    pub archs: [Architecture; 2],
    pub fluxes: Vec<f64>,
    pub seed: u64,
    pub rows: Vec<VersusRow>,
    /// Workloads left out because an architecture cannot serve their probabilities, and why.
    pub notes: Vec<String>,
}

impl VersusReport {
    /// [`VersusReport::measure`] of the architecture in `hw` (default: the embedded
    /// pcmos-sa1100 model) against the one in `against`.
    pub fn measure_files(hw: Option<&Path>, against: &Path, fluxes: &[f64], seed: u64) -> Result<Self> {
        let load = |f: Option<&Path>| -> Result<Architecture> {
            let (model, text, origin) = crate::hw::HwModel::load_or_default(f)?;
            Ok(Architecture { model, text, origin })
        };
        Self::measure(load(hw)?, load(Some(against))?, fluxes, seed)
    }

    /// Run the synthetic workload at each of `fluxes`, then the PSOC papers' applications
    /// (`rnn`, `pca`, `hyperenc` at their defaults), on both architectures (each at its own
    /// file's operating point), from `seed`. Both must have a coprocessor; an application one
    /// of them cannot serve is left out with a note.
    pub fn measure(
        architecture: Architecture,
        competitor: Architecture,
        fluxes: &[f64],
        seed: u64,
    ) -> Result<Self> {
        for a in [&architecture, &competitor] {
            if a.model.mask_generator.kind() == GenKind::Software {
                return Err(Error::bad_input(format!(
                    "{}: kind `software` has no coprocessor to compare; valid: a `pcmos` or `lfsr` mask generator",
                    a.origin
                )));
            }
        }
        if fluxes.is_empty() || fluxes.len() > 64 {
            return Err(Error::out_of_range("flux", fluxes.len(), "1 to 64 values"));
        }
        let mut rows = Vec::with_capacity(fluxes.len());
        for &f in fluxes {
            if !(f.is_finite() && (1e-6..=BITS_PER_REQUEST as f64).contains(&f)) {
                return Err(Error::out_of_range("flux", f, "[1e-6, 32] bits per host cycle"));
            }
            let w = Workload {
                requests: REQUESTS,
                bits_per_request: BITS_PER_REQUEST,
                host_cycles_per_request: ((BITS_PER_REQUEST as f64 / f).round() as u64).max(1),
            };
            let run = |a: &Architecture| -> Result<SideCost> {
                let r = synthetic::evaluate(&a.model, &w, None, seed)?;
                side(a, &r.ledger)
            };
            let (hw, comp) = (run(&architecture)?, run(&competitor)?);
            rows.push(VersusRow {
                workload: format!("synthetic H = {}", w.host_cycles_per_request),
                flux: w.flux(),
                gain_system: ratio(comp.system.epp_js, hw.system.epp_js),
                gain_coprocessor: ratio(comp.coprocessor.epp_js, hw.coprocessor.epp_js),
                architecture: hw,
                competitor: comp,
            });
        }
        let archs = [architecture, competitor];
        let mut notes = Vec::new();
        app_row::<Rnn>(&archs, seed, &mut rows, &mut notes)?;
        app_row::<Pca>(&archs, seed, &mut rows, &mut notes)?;
        app_row::<Hyperenc>(&archs, seed, &mut rows, &mut notes)?;
        Ok(VersusReport {
            archs,
            fluxes: fluxes.to_vec(),
            seed,
            rows,
            notes,
        })
    }

    /// The report as JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "architecture": self.archs[0].model.name,
            "competitor": self.archs[1].model.name,
            "seed": self.seed,
            "rows": self.rows,
            "notes": self.notes,
        })
    }

    /// One line per workload: flux, both EPPs at both levels, both gains.
    pub fn text(&self) -> String {
        let (a, c) = (&self.archs[0].model.name, &self.archs[1].model.name);
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                vec![
                    r.workload.clone(),
                    format!("{:.4}", r.flux),
                    eng(r.architecture.system.epp_js, "J·s"),
                    eng(r.competitor.system.epp_js, "J·s"),
                    gain(r.gain_system),
                    eng(r.architecture.coprocessor.epp_js, "J·s"),
                    eng(r.competitor.coprocessor.epp_js, "J·s"),
                    gain(r.gain_coprocessor),
                ]
            })
            .collect();
        let mut s = format!(
            "{c} against {a}: EPP of the whole system and of the coprocessor alone (gain = {c} / {a}), seed {}\n\n",
            self.seed
        );
        s.push_str(&report::render_table(
            &[
                "workload",
                "flux",
                "system EPP (arch)",
                "system EPP (competitor)",
                "system gain",
                "coproc EPP (arch)",
                "coproc EPP (competitor)",
                "coproc gain",
            ],
            &rows,
        ));
        s
    }

    /// One CSV row per workload, SI units in the column names.
    pub fn csv(&self) -> String {
        let mut s = csv_line(&[
            "workload",
            "flux_bits_per_cycle",
            "architecture",
            "competitor",
            "arch_system_energy_j",
            "arch_system_time_s",
            "arch_system_epp_js",
            "comp_system_energy_j",
            "comp_system_time_s",
            "comp_system_epp_js",
            "gain_system",
            "arch_coproc_energy_j",
            "arch_coproc_time_s",
            "arch_coproc_epp_js",
            "comp_coproc_energy_j",
            "comp_coproc_time_s",
            "comp_coproc_epp_js",
            "gain_coprocessor",
        ]);
        for r in &self.rows {
            let (a, c) = (&r.architecture, &r.competitor);
            let n = |v: f64| csv_num(Some(v));
            s.push_str(&csv_line(&[
                r.workload.clone(),
                n(r.flux),
                a.architecture.clone(),
                c.architecture.clone(),
                n(a.system.energy_j),
                n(a.system.time_s),
                n(a.system.epp_js),
                n(c.system.energy_j),
                n(c.system.time_s),
                n(c.system.epp_js),
                csv_num(r.gain_system),
                n(a.coprocessor.energy_j),
                n(a.coprocessor.time_s),
                n(a.coprocessor.epp_js),
                n(c.coprocessor.energy_j),
                n(c.coprocessor.time_s),
                n(c.coprocessor.epp_js),
                csv_num(r.gain_coprocessor),
            ]));
        }
        s
    }

    /// `versus.txt`, `versus.json`, `versus.csv`, `config.json` and `resolved/` in `out`, each
    /// written atomically.
    pub fn write(&self, out: &Path) -> Result<()> {
        std::fs::create_dir_all(out).map_err(|e| Error::io_write(out, e))?;
        report::write_atomic(&out.join("versus.txt"), self.text().as_bytes())?;
        report::write_json(&out.join("versus.json"), &self.json())?;
        report::write_atomic(&out.join("versus.csv"), self.csv().as_bytes())?;
        write_record(
            out,
            &self.archs,
            &RunRecord {
                command: "epp versus",
                seed: self.seed,
                keep_p: None,
                settings: serde_json::json!({
                    "fluxes": self.fluxes,
                    "requests": REQUESTS,
                    "bits_per_request": BITS_PER_REQUEST,
                }),
            },
        )
    }
}

/// Application `A` at its defaults on both architectures, as one more row; left out with a
/// note when either cannot serve its probabilities.
fn app_row<A: App>(
    archs: &[Architecture; 2],
    seed: u64,
    rows: &mut Vec<VersusRow>,
    notes: &mut Vec<String>,
) -> Result<()> {
    let p = A::Params::default();
    let mut runs = Vec::with_capacity(2);
    for a in archs {
        match A::evaluate(&a.model, &p, seed) {
            Ok(r) => runs.push((side(a, &r.architecture_run.ledger)?, r.flux)),
            Err(e) if e.kind == ErrorKind::Unservable => {
                notes.push(format!("{} left out: {}: {}", A::NAME, a.origin, e.message));
                return Ok(());
            }
            Err(e) => return Err(e),
        }
    }
    let (comp, _) = runs.pop().expect("two runs");
    let (hw, flux) = runs.pop().expect("two runs");
    rows.push(VersusRow {
        workload: format!("{} (defaults)", A::NAME),
        flux,
        gain_system: ratio(comp.system.epp_js, hw.system.epp_js),
        gain_coprocessor: ratio(comp.coprocessor.epp_js, hw.coprocessor.epp_js),
        architecture: hw,
        competitor: comp,
    });
    Ok(())
}

/// One run's cost at both levels, with the coprocessor clock of `a`'s resolved view.
fn side(a: &Architecture, ledger: &Ledger) -> Result<SideCost> {
    let r = resolved::resolve(&a.model, None)?;
    let clock =
        r.generator.as_ref().map(|g| g.clock_hz).ok_or_else(|| {
            Error::internal(format!("{}: a coprocessor without a resolved clock", a.origin))
        })?;
    Ok(SideCost {
        architecture: a.model.name.clone(),
        system: system_level(ledger),
        coprocessor: coprocessor_level(ledger, 1.0 / clock),
        coprocessor_clock_hz: clock,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hw::HwModel;

    fn shipped(file: &str) -> Architecture {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("hw-models").join(file);
        let (model, text, origin) = HwModel::load_or_default(Some(&p)).unwrap();
        Architecture { model, text, origin }
    }

    /// PCMOS against the cited CMOS generator. Same lanes, clock and FIFO, so the same active
    /// time: the coprocessor gain is the ratio of their energies, which is the ratio per
    /// delivered bit where the bits dominate (one bit a host cycle) and falls towards the ratio
    /// of their leakage powers (2 µW against 1 µW) where the coprocessor mostly idles. The
    /// system gain is ≈ 1 where the host dominates and grows with the flux, never past the
    /// coprocessor gain.
    #[test]
    fn coprocessor_gain_is_the_bits_and_system_gain_the_host() {
        let (a, c) = (shipped("pcmos-sa1100.json"), shipped("cmos-prng.json"));
        let per_bit = |x: &Architecture| {
            resolved::resolve(&x.model, None)
                .unwrap()
                .generator
                .unwrap()
                .energy_per_bit
                .delivered_total_j
        };
        let want = per_bit(&c) / per_bit(&a);
        let r = VersusReport::measure(a, c, &[0.001, 0.1, 1.0], 1).unwrap();
        // The three synthetic points come first, then the applications.
        let g: Vec<f64> = r.rows.iter().map(|x| x.gain_coprocessor.unwrap()).collect();
        assert!(
            (g[2] / want - 1.0).abs() < 0.05,
            "coprocessor gains {g:?}, per-bit ratio {want}"
        );
        assert!(2.0 < g[0] && g[0] < g[1] && g[1] < g[2], "{g:?}");
        // rnn and pca run one-lane banks, each paying one lane's noise source and leakage
        // (`HwModel::one_lane`), so they compare as the generators do per bit (charged the
        // file's 32 amplifiers, a PCMOS lane put them at 0.36 and 0.31).
        assert_eq!(r.rows[3].workload, "rnn (defaults)");
        assert_eq!(r.rows[4].workload, "pca (defaults)");
        for k in [3, 4] {
            assert!(
                (g[k] / want - 1.0).abs() < 0.1,
                "{}: coprocessor gain {}, per-bit ratio {want}",
                r.rows[k].workload,
                g[k]
            );
        }
        for row in &r.rows[..3] {
            assert_eq!(
                row.architecture.coprocessor.time_s,
                row.competitor.coprocessor.time_s
            );
        }
        let s: Vec<f64> = r.rows.iter().map(|x| x.gain_system.unwrap()).collect();
        assert!(s[0] > 1.0 && s[0] < 1.001, "{s:?}");
        assert!(s[0] < s[1] && s[1] < s[2] && s[2] < want, "{s:?}");
        // A software architecture has no coprocessor to compare.
        let e = VersusReport::measure(
            shipped("software-baseline.json"),
            shipped("cmos-prng.json"),
            &[0.1],
            1,
        );
        assert!(e.err().unwrap().message.contains("no coprocessor"));
    }
}
