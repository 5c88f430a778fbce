//! What a characterisation leaves: the evidence file (`psoc-circuit/1`: the plan, the tools and
//! their versions, every measured point, the fits) and the `psoc-hw/1` file made from it.
//!
//! The hardware file takes from the circuit every number of the switch: σ and the noise
//! bandwidth it was characterised under, the switching-threshold law (V_M per supply), the
//! switched capacitance C fitted to the switching energies, the delay law fitted to the
//! delays, the leakage of one switch at the file's operating supply times the lanes, and the
//! sampler clock. The host, the FIFO, the bus, the latch and the noise source's power are not
//! properties of an inverter: they come from a template file, and the description says so.

use super::characterize::{Measured, Plan, SupplyPoint};
use super::fit::{DelayFit, EnergyFit, fit_delay, fit_energy};
use super::ngspice::Ngspice;
use crate::error::{Error, Result};
use crate::hw::{DelayModel, HwModel, LawModel, LawPoint, OperatingPointSpec, SwitchDelayParams, SwitchLaw};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Format tag of an evidence file.
pub const FORMAT: &str = "psoc-circuit/1";

/// The tools a characterisation ran on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tools {
    /// `ngspice-39`.
    pub ngspice_version: String,
    /// `sky130` (PyPI).
    pub model_package: String,
    pub model_package_version: String,
    /// SHA-256 of `sky130.lib.spice` as read.
    pub library_sha256: String,
    /// How ngspice ran: batch processes, how many at once.
    pub processes: usize,
}

/// Supplies a characterisation needs for the delay and energy fits, and so for a hardware file
/// (2 to fit, 2 to test).
pub const MIN_FIT_SUPPLIES: usize = 4;

/// The evidence file of one corner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Characterization {
    pub format: String,
    pub plan: Plan,
    pub tools: Tools,
    pub measured: Measured,
    /// The fits, for a characterisation of at least 4 supplies (2 to fit, 2 to test).
    pub delay_fit: Option<DelayFit>,
    pub energy_fit: Option<EnergyFit>,
    /// The switching-threshold law the hardware file carries (at least 2 supplies).
    pub law: Option<SwitchLaw>,
    /// Wall time of the whole characterisation, s (the only number that depends on the machine).
    pub wall_s: f64,
}

impl Characterization {
    /// Run `plan` with `processes` ngspice processes at once on the SKY130 tree `models`,
    /// benches in `work`; fit the delay and energy models.
    pub fn run(plan: &Plan, models: &Path, work: &Path, processes: usize) -> Result<Characterization> {
        let start = std::time::Instant::now();
        let library = super::process::library_in(models)?;
        let ng = Ngspice::locate()?;
        let version = ng.version()?;
        let lib_bytes = std::fs::read(&library).map_err(|e| Error::io_read(&library, e))?;
        let measured = plan.run(&ng, &library, work, processes)?;
        let temperature_k = plan.temperature_c + 273.15;
        let n = measured.points.len();
        let delay_fit = if n >= MIN_FIT_SUPPLIES {
            Some(fit_delay(&measured.points, temperature_k)?)
        } else {
            None
        };
        let energy_fit = if n >= MIN_FIT_SUPPLIES {
            Some(fit_energy(&measured.points)?)
        } else {
            None
        };
        let law = if n >= 2 {
            Some(law_of(&measured.points, plan)?)
        } else {
            None
        };
        Ok(Characterization {
            format: FORMAT.to_string(),
            plan: plan.clone(),
            tools: Tools {
                ngspice_version: version,
                model_package: "sky130".to_string(),
                model_package_version: super::process::PACKAGE_VERSION.to_string(),
                library_sha256: crate::report::sha256_hex(&lib_bytes),
                processes,
            },
            measured,
            delay_fit,
            energy_fit,
            law,
            wall_s: start.elapsed().as_secs_f64(),
        })
    }

    /// Read an evidence file.
    pub fn load(path: &Path) -> Result<Characterization> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io_read(path, e))?;
        let c: Characterization = serde_json::from_str(&text)
            .map_err(|e| Error::bad_input(format!("{}: not a {FORMAT} file: {e}", path.display())))?;
        if c.format != FORMAT {
            return Err(Error::bad_input(format!(
                "{}: field `format`: value {:?}; valid: {FORMAT:?}",
                path.display(),
                c.format
            )));
        }
        Ok(c)
    }

    /// The measured point at supply `vdd_v`.
    pub fn point(&self, vdd_v: f64) -> Option<&SupplyPoint> {
        self.measured.points.iter().find(|p| p.vdd_v == vdd_v)
    }

    /// The `psoc-hw/1` model of a PCMOS coprocessor built from this switch: `template`'s host,
    /// FIFO, bus, latch, noise-source power, lanes and activity; this characterisation's σ,
    /// noise bandwidth, law, C, delay law, leakage and clock; `target_p` its operating point.
    pub fn hw_model(
        &self,
        template: &HwModel,
        template_name: &str,
        name: &str,
        target_p: f64,
    ) -> Result<HwModel> {
        let mut m = template.clone();
        let lanes = f64::from(
            m.mask_generator
                .coproc()
                .ok_or_else(|| Error::bad_input(format!("{template_name}: not a PCMOS architecture")))?
                .lanes,
        );
        let clock_hz = 1.0 / self.plan.timing.hold_s;
        let (Some(d), Some(efit), Some(law)) = (&self.delay_fit, &self.energy_fit, &self.law) else {
            return Err(Error::in_field(
                "hw_out",
                format!(
                    "a hardware file needs the fits of at least {MIN_FIT_SUPPLIES} supplies; the characterisation has {}",
                    self.measured.points.len()
                ),
            ));
        };
        let vmax = law.vdd_range_v().1;
        {
            let p = m
                .mask_generator
                .pcmos_mut()
                .ok_or_else(|| Error::bad_input(format!("{template_name}: not a PCMOS architecture")))?;
            p.capacitance_f = efit.capacitance_f;
            p.noise = crate::hw::NoiseParams {
                source: crate::hw::NoiseSource::Rms {
                    rms_v: self.plan.sigma_v,
                },
                bandwidth_hz: 0.5 / self.plan.timing.hold_s,
            };
            p.operating_point = OperatingPointSpec::TargetP(target_p);
            p.vdd_max_v = vmax;
            p.law = Some(Box::new(law.clone()));
            p.delay = Some(SwitchDelayParams {
                model: DelayModel::AlphaPower,
                nominal_delay_s: d.nominal_delay_s,
                nominal_vdd_v: d.nominal_vdd_v,
                threshold_v: d.threshold_v,
                alpha: d.alpha,
                subthreshold_slope_factor: d.subthreshold_slope_factor,
                temperature_k: d.temperature_k,
                logic_depth: 2.0,
            });
        }
        let vdd = m
            .mask_generator
            .pcmos()
            .map(|p| p.vdd_for_keep(target_p))
            .unwrap_or(f64::NAN);
        if !vdd.is_finite() {
            return Err(Error::in_field(
                "target_p",
                format!(
                    "value {target_p} needs a supply outside the characterised range; valid: {:.4} to {:.4}",
                    m.mask_generator
                        .pcmos()
                        .map_or(f64::NAN, |p| p.p_at_vdd(law.vdd_range_v().0)),
                    m.mask_generator.pcmos().map_or(f64::NAN, |p| p.p_at_vdd(vmax)),
                ),
            ));
        }
        let leak = self.leakage_at(vdd);
        if let Some(c) = m.mask_generator.coproc_mut() {
            c.clock_hz = clock_hz;
            c.leakage_power_w = lanes * leak;
        }
        m.name = name.to_string();
        m.description = format!(
            "{name}: PCMOS switches characterised on SkyWater SKY130 ({corner} corner, {temp} °C) with {ng} and the PyPI \
             models sky130 {ver} by `psoc hw characterize` (seed {seed}; evidence and netlist in docs/validation/circuit/). \
             From the circuit: the switch (inverter nfet {nw}/{l} um, pfet {pw}/{l} um, load {load:.1e} F), noise RMS {sigma} V \
             at its input with bandwidth {bw:.3e} Hz sampled at the {clk:.3e} Hz clock, the switching-threshold law (V_M at \
             {n} supplies, {lo}-{hi} V), C = {c:.4e} F fitted to the switching energies, the delay law fitted to the delays \
             (logic depth 2), leakage {leak:.3e} W per switch at the operating supply {vdd:.3} V times {lanes} lanes. From the \
             template {template_name} (not a property of the inverter, 0.25 um ESTIMATES where that file says so): the host, \
             FIFO, bus, latch energy and noise-source power. See docs/circuit.md and docs/hw-models.md (\"pcmos-sky130\").",
            corner = self.plan.corner.lib_section(),
            temp = self.plan.temperature_c,
            ng = self.tools.ngspice_version,
            ver = self.tools.model_package_version,
            seed = self.plan.seed,
            nw = self.plan.inverter.nfet_width_um,
            pw = self.plan.inverter.pfet_width_um,
            l = self.plan.inverter.length_um,
            load = self.plan.inverter.load_f,
            sigma = self.plan.sigma_v,
            bw = 0.5 / self.plan.timing.hold_s,
            clk = clock_hz,
            n = law.points.len(),
            lo = law.vdd_range_v().0,
            hi = vmax,
            c = efit.capacitance_f,
        );
        m.validate()
            .map_err(|e| e.context("the hardware file made from the characterisation"))?;
        Ok(m)
    }

    /// One switch's leakage power at supply `vdd_v`, W: the measured mean static power,
    /// interpolated linearly in ln P between the characterised supplies (clamped to them).
    pub fn leakage_at(&self, vdd_v: f64) -> f64 {
        let pts = &self.measured.points;
        let i = pts.partition_point(|p| p.vdd_v < vdd_v).clamp(1, pts.len() - 1);
        let (a, b) = (&pts[i - 1], &pts[i]);
        let t = ((vdd_v - a.vdd_v) / (b.vdd_v - a.vdd_v)).clamp(0.0, 1.0);
        (a.leakage_power_w.ln() + t * (b.leakage_power_w.ln() - a.leakage_power_w.ln())).exp()
    }
}

/// The switching-threshold law of the measured points: V_M at each supply, rounded to 0.1 mV.
fn law_of(points: &[SupplyPoint], plan: &Plan) -> Result<SwitchLaw> {
    let law = SwitchLaw {
        model: LawModel::SwitchingThreshold,
        points: points
            .iter()
            .map(|p| LawPoint {
                vdd_v: p.vdd_v,
                switching_threshold_v: (p.switching_threshold_v * 1e4).round() / 1e4,
            })
            .collect(),
        source: format!(
            "DC transfer curves of the SKY130 inv_1-sized inverter ({} corner, {} °C), psoc hw characterize",
            plan.corner.lib_section(),
            plan.temperature_c
        ),
    };
    law.check("law")
        .map_err(|e| e.context("the measured switching thresholds"))?;
    Ok(law)
}

/// Write the evidence and the hardware file, each to a temporary name and renamed into place,
/// only once both are made (no partial hardware file on any error).
pub fn write_outputs(c: &Characterization, evidence: &Path, hw: Option<(&Path, &HwModel)>) -> Result<()> {
    let ev = crate::report::pretty_json(c)?;
    let hw_text = match hw {
        Some((_, m)) => Some(crate::report::pretty_json(m)?),
        None => None,
    };
    for p in [Some(evidence), hw.map(|h| h.0)].into_iter().flatten() {
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io_write(dir, e))?;
        }
    }
    crate::report::write_atomic(evidence, format!("{ev}\n").as_bytes())?;
    if let (Some((path, _)), Some(text)) = (hw, hw_text) {
        crate::report::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    Ok(())
}

/// The default evidence path of a corner.
pub fn default_evidence_path(corner: super::process::Corner) -> PathBuf {
    PathBuf::from(format!(
        "docs/validation/circuit/sky130-{}.json",
        corner.lib_section()
    ))
}

/// The figure of p against Vdd (`docs/VALIDATION.md`): one panel per input value, the circuit's
/// points with their 95 % intervals, today's law Φ(Vdd/2σ) at the same supplies (no bars), and
/// the switching-threshold law as a line through the characterised supplies (V_M interpolated
/// linearly between them, as the hardware file does).
pub fn p_figure_svg(c: &Characterization) -> Result<String> {
    use crate::report::plot::{BarPanel, BarPoint, BarSeries, Corner, XScale, error_bars_svg};
    let sigma = c.plan.sigma_v;
    let panel = |b: usize| -> BarPanel {
        let pts = &c.measured.points;
        let circuit: Vec<BarPoint> = pts
            .iter()
            .map(|p| {
                let r = &p.inputs[b];
                BarPoint {
                    x: p.vdd_v,
                    y: r.p,
                    half_width: 0.5 * (r.p_upper - r.p_lower),
                    emphasized: false,
                    ringed: false,
                    text: None,
                }
            })
            .collect();
        let (lo, hi) = (pts[0].vdd_v, pts[pts.len() - 1].vdd_v);
        let grid: Vec<f64> = (0..=130).map(|k| lo + (hi - lo) * f64::from(k) / 130.0).collect();
        let law: Vec<BarPoint> = grid
            .iter()
            .map(|&v| BarPoint {
                x: v,
                y: crate::physics::p_for_vdd(v, sigma),
                half_width: f64::NAN,
                emphasized: false,
                ringed: false,
                text: None,
            })
            .collect();
        let line: Vec<(f64, f64)> = match &c.law {
            Some(l) => grid
                .iter()
                .filter_map(|&v| l.margin_v(v, b == 0).map(|m| (v, crate::physics::phi(m / sigma))))
                .collect(),
            None => Vec::new(),
        };
        BarPanel {
            x_desc: format!("Vdd (V); input {b} (correct output {})", 1 - b),
            y_desc: "p of correctness".to_string(),
            x_scale: XScale::Linear,
            reference: None,
            line: Some((
                format!(
                    "switching-threshold law Φ({}/σ)",
                    if b == 0 { "V_M" } else { "(Vdd − V_M)" }
                ),
                line,
            )),
            series: vec![
                BarSeries {
                    name: format!("circuit, 95 % interval ({} samples)", c.plan.samples),
                    points: circuit,
                },
                BarSeries {
                    name: "today's law Φ(Vdd/2σ)".to_string(),
                    points: law,
                },
            ],
            rings: None,
            legend_at: Corner::LowerRight,
        }
    };
    error_bars_svg(
        &[panel(0), panel(1)],
        &format!(
            "PCMOS switch on SKY130 ({} corner), σ = {} V at the input: p against Vdd",
            c.plan.corner.lib_section(),
            sigma
        ),
        (1100, 460),
    )
}
