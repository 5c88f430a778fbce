//! The text view of a resolved model: the table `psoc hw show` prints, every parameter and
//! derived value in engineering notation with its unit.

use super::resolved::{OperatingFrom, Resolved};
use crate::hw::{Activity, EvalMode, GenKind, NoiseSource};
use crate::report::eng;

/// A probability or other dimensionless value: six significant digits, scientific notation
/// when tiny so that it never prints as 0 unless it is 0.
fn plain_number(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else if x.abs() < 1e-4 {
        format!("{x:.3e}")
    } else {
        let s = format!("{x:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Render a resolved model as a human-readable table (engineering notation, units).
pub fn render_text(r: &Resolved) -> String {
    let mut rows: Vec<(String, String)> = Vec::new();
    let mut out = String::new();
    let section = |out: &mut String, title: &str, rows: &mut Vec<(String, String)>| {
        if !rows.is_empty() {
            out.push_str(title);
            out.push('\n');
            for (k, v) in rows.drain(..) {
                out.push_str(&format!("  {k:<30} {v}\n"));
            }
        }
    };
    let kind = match r.kind {
        GenKind::Software => "software",
        GenKind::Lfsr => "lfsr",
        GenKind::Pcmos => "pcmos",
    };
    out.push_str(&format!(
        "{} ({}, mask generator kind {kind})\n",
        r.name,
        crate::hw::FORMAT
    ));
    if !r.parameters.description.is_empty() {
        out.push_str(&wrap(&r.parameters.description, 96, "  "));
    }
    out.push('\n');

    let h = &r.host;
    let mut row = |k: &str, v: String| rows.push((k.to_string(), v));
    row(
        "clock",
        format!("{} (cycle {})", eng(h.clock_hz, "Hz"), eng(h.cycle_time_s, "s")),
    );
    row("energy per cycle", eng(h.energy_per_cycle_j, "J"));
    row(
        "stall energy per cycle",
        eng(r.parameters.host.stall_energy_per_cycle_j, "J"),
    );
    row(
        "software mask bit",
        format!(
            "{} cycles = {}, {} (E_flux,β, T_flux,β)",
            plain_number(h.software_rng_cycles_per_bit),
            eng(h.software_rng_energy_per_bit_j, "J"),
            eng(h.software_rng_time_per_bit_s, "s")
        ),
    );
    row("software bit rate", eng(h.software_rng_bits_per_s, "bit/s"));
    row(
        "eq. 5 factors",
        format!(
            "E_flux/E_cycle = {}, T_flux/T_cycle = {}",
            h.eq5_energy_ratio
                .map_or("undefined (E_cycle = 0)".to_string(), plain_number),
            plain_number(h.eq5_time_ratio)
        ),
    );
    row("number format", h.number_format.clone());
    section(&mut out, "host", &mut rows);

    if let (Some(g), Some(b)) = (&r.generator, &r.bus) {
        // With a delay model, say which of the design clock and f_max(Vdd) set the clock.
        let limit = match r.pcmos.as_ref().and_then(|p| p.delay.as_ref()) {
            Some(d) if d.clock_limited_by_delay => format!(
                " (f_max at this Vdd; design clock {})",
                eng(d.design_clock_hz, "Hz")
            ),
            Some(d) => format!(" (design clock; f_max {})", eng(d.f_max_hz, "Hz")),
            None => String::new(),
        };
        rows.push((
            "lanes × clock".into(),
            format!(
                "{} × {}{limit} = {}",
                g.lanes,
                eng(g.clock_hz, "Hz"),
                eng(g.bits_per_s, "bit/s")
            ),
        ));
        rows.push((
            "FIFO".into(),
            format!(
                "{} bit, clock gating {}",
                g.fifo_capacity_bits,
                if g.clock_gating { "on" } else { "off" }
            ),
        ));
        rows.push((
            "bus".into(),
            format!(
                "{} bit, latency {} cycles ({}), {} per transfer, max {}",
                b.width_bits,
                b.latency_cycles,
                eng(b.latency_s, "s"),
                eng(b.energy_per_transfer_j, "J"),
                b.max_bits_per_s
                    .map_or("unlimited".to_string(), |x| eng(x, "bit/s"))
            ),
        ));
        section(&mut out, "coprocessor", &mut rows);
    }

    if let Some(p) = &r.pcmos {
        let source = r.parameters.mask_generator.pcmos().map(|x| &x.noise.source);
        let noise = match (source, p.thermal_input_rms_v) {
            (
                Some(NoiseSource::Thermal {
                    gain, temperature_k, ..
                }),
                Some(t),
            ) => format!(
                "{} (thermal: G = {} × √(4kTRΔf) = {} at {})",
                eng(p.sigma_v, "V"),
                plain_number(*gain),
                eng(t, "V"),
                eng(*temperature_k, "K")
            ),
            _ => format!("{} (given)", eng(p.sigma_v, "V")),
        };
        rows.push(("noise σ".into(), noise));
        let op = match p.operating_point_from {
            OperatingFrom::TargetP => format!("target p {} → Vdd {}", plain_number(p.p), eng(p.vdd_v, "V")),
            OperatingFrom::VddV => format!("Vdd {} → p {}", eng(p.vdd_v, "V"), plain_number(p.p)),
            OperatingFrom::KeepP => {
                format!("--keep {} → Vdd {}", plain_number(p.p), eng(p.vdd_v, "V"))
            }
        };
        rows.push(("operating point".into(), op));
        rows.push((
            "vdd_max".into(),
            format!("{} (p ≤ {})", eng(p.vdd_max_v, "V"), plain_number(p.p_at_vdd_max)),
        ));
        rows.push((
            "output".into(),
            format!(
                "correct value {}, P(bit = 1) = {}",
                p.correct_value,
                plain_number(p.p_one)
            ),
        ));
        rows.push((
            "switching energy C·Vdd²".into(),
            format!(
                "{} × {} charges per evaluation ({} activity)",
                eng(p.switching_energy_j, "J"),
                plain_number(p.charges_per_eval),
                match p.activity {
                    Activity::Dynamic => "dynamic",
                    Activity::Static => "static",
                }
            ),
        ));
        if let (Some(d), Some(m)) = (
            &p.delay,
            r.parameters.mask_generator.pcmos().and_then(|x| x.delay.as_ref()),
        ) {
            rows.push((
                "switch delay t_d(Vdd)".into(),
                format!(
                    "{} (alpha-power law: t_nom {} at {}, V_t {}, α {}, n {}, φ_t {})",
                    eng(d.switch_delay_s, "s"),
                    eng(m.nominal_delay_s, "s"),
                    eng(m.nominal_vdd_v, "V"),
                    eng(m.threshold_v, "V"),
                    plain_number(m.alpha),
                    plain_number(m.subthreshold_slope_factor),
                    eng(d.thermal_voltage_v, "V")
                ),
            ));
            rows.push((
                "clock the delay allows".into(),
                format!(
                    "f_max = 1/({} × t_d) = {}; runs at min(design {}, f_max) = {}{}",
                    plain_number(d.logic_depth),
                    eng(d.f_max_hz, "Hz"),
                    eng(d.design_clock_hz, "Hz"),
                    eng(d.effective_clock_hz, "Hz"),
                    if d.clock_limited_by_delay {
                        " (limited by the switch delay)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        rows.push((
            "noise AR(1) ρ".into(),
            format!(
                "exp(−2πΔf/f_clk) = {}; temporal correlation {} → simulated ρ = {}",
                plain_number(p.rho_noise),
                if p.temporal_correlation { "on" } else { "off" },
                plain_number(p.rho)
            ),
        ));
        rows.push((
            "common mode / offsets".into(),
            format!(
                "{} of the variance / {} RMS, chip seed {}",
                plain_number(p.common_mode_fraction),
                eng(p.offset_sigma_v, "V"),
                p.chip_seed
            ),
        ));
        rows.push((
            "lanes' p_i".into(),
            format!(
                "min {} mean {} max {} std {} (over {} lanes)",
                plain_number(p.lane_p.min),
                plain_number(p.lane_p.mean),
                plain_number(p.lane_p.max),
                plain_number(p.lane_p.std),
                r.generator.as_ref().map_or(0, |g| g.lanes)
            ),
        ));
        let mode = match p.eval_mode {
            EvalMode::Auto => "auto",
            EvalMode::Exact => "exact",
            EvalMode::Fast => "fast",
        };
        rows.push((
            "evaluation mode".into(),
            match p.p_one_fast_quantized {
                Some(q) => format!(
                    "{mode} (bit-sliced, P(bit = 1) quantised to 2^-16: {})",
                    plain_number(q)
                ),
                None => mode.to_string(),
            },
        ));
        section(&mut out, "pcmos switch", &mut rows);
    }
    if let Some(l) = &r.lfsr {
        rows.push((
            "LFSR".into(),
            format!(
                "{} bit register, {} bits compared per mask bit (p resolution {})",
                l.width_bits,
                l.compare_bits,
                plain_number(l.p_resolution)
            ),
        ));
        rows.push((
            "comparator p".into(),
            l.p_quantized
                .map_or("set at run time (--keep)".to_string(), plain_number),
        ));
        section(&mut out, "lfsr lanes", &mut rows);
    }
    if let Some(g) = &r.generator {
        let e = &g.energy_per_bit;
        for (k, v) in [
            ("switch_eval", e.switch_eval_j),
            ("latch", e.latch_j),
            ("noise_source", e.noise_source_j),
            ("lfsr_step", e.lfsr_step_j),
            ("comparator", e.comparator_j),
            ("coproc_leakage", Some(e.coproc_leakage_j)),
        ] {
            if let Some(v) = v {
                rows.push((k.into(), eng(v, "J")));
            }
        }
        rows.push(("lanes total".into(), eng(e.lane_total_j, "J")));
        rows.push(("fifo_write".into(), eng(e.fifo_write_j, "J")));
        rows.push(("fifo_read".into(), eng(e.fifo_read_j, "J")));
        rows.push(("bus_transfer".into(), eng(e.bus_transfer_j, "J")));
        rows.push(("delivered total".into(), eng(e.delivered_total_j, "J")));
        rows.push(("power at full rate".into(), eng(g.power_full_rate_w, "W")));
        section(&mut out, "energy per mask bit (full rate)", &mut rows);
    }
    out
}

/// Wrap `text` at `width` columns, each line prefixed by `indent`.
fn wrap(text: &str, width: usize, indent: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            out.push_str(indent);
            out.push_str(&line);
            out.push('\n');
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        out.push_str(indent);
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// `psoc hw show`: the file's (or the embedded default's) resolved view at `keep`, as text or
/// JSON.
pub fn show(file: Option<&std::path::Path>, keep: Option<f64>, json: bool) -> crate::error::Result<String> {
    let (model, _text, origin) = crate::hw::HwModel::load_or_default(file)?;
    let resolved = super::resolved::resolve(&model, keep).map_err(|e| e.context(origin.as_str()))?;
    Ok(match json {
        true => crate::report::pretty_json(&resolved)? + "\n",
        false => render_text(&resolved),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_numbers_never_print_as_zero() {
        assert_eq!(plain_number(0.0), "0");
        assert_eq!(plain_number(5e-28), "5.000e-28");
        assert_eq!(plain_number(0.8), "0.8");
        assert_eq!(plain_number(0.28461), "0.28461");
    }
}
