//! The text report of a characterisation: the plan and tools on one line, then per supply the
//! switching threshold, p per input with its exact interval beside the two laws, the delay,
//! switching energy and leakage, and the fits with their test errors.

use super::record::Characterization;
use crate::report::eng;

impl Characterization {
    /// The characterisation as a table, one supply per line (what `psoc hw characterize`
    /// prints).
    pub fn text(&self) -> String {
        text(self)
    }
}

fn text(c: &Characterization) -> String {
    let mut s = format!(
        "SKY130 {} corner, {} °C, σ = {} V at the input, noise bandwidth {}, {} samples per supply and input, seed {}; {}, sky130 {}\n",
        c.plan.corner.lib_section(),
        c.plan.temperature_c,
        c.plan.sigma_v,
        eng(0.5 / c.plan.timing.hold_s, "Hz"),
        c.plan.samples,
        c.plan.seed,
        c.tools.ngspice_version,
        c.tools.model_package_version
    );
    s.push_str(
        "  Vdd     V_M      input 0: p [95% CI]  law   V_M-law | input 1: p [95% CI]  law   V_M-law | t_d       E_sw       P_leak\n",
    );
    for p in &c.measured.points {
        let f = |i: usize| {
            let r = &p.inputs[i];
            format!(
                "{:.4} [{:.4}, {:.4}] {:.4} {:.4}",
                r.p, r.p_lower, r.p_upper, r.p_law, r.p_threshold_law
            )
        };
        s.push_str(&format!(
            "  {:<6}  {:.4}  {} | {} | {:<9} {:<10} {}\n",
            p.vdd_v,
            p.switching_threshold_v,
            f(0),
            f(1),
            eng(p.delay_s, "s"),
            eng(p.switching_energy_j, "J"),
            eng(p.leakage_power_w, "W")
        ));
    }
    if let Some(d) = &c.delay_fit {
        s.push_str(&format!(
            "delay fit (supplies {:?}): t_nom {} at {} V, V_t {} V, α {}, n {}; test supplies within {:.1} %\n",
            d.checks.iter().filter(|k| k.fitted).map(|k| k.vdd_v).collect::<Vec<_>>(),
            eng(d.nominal_delay_s, "s"),
            d.nominal_vdd_v,
            d.threshold_v,
            d.alpha,
            d.subthreshold_slope_factor,
            100.0 * d.max_test_error
        ));
    }
    if let Some(e) = &c.energy_fit {
        s.push_str(&format!(
            "energy fit: C = {}; test supplies within {:.1} %\n",
            eng(e.capacitance_f, "F"),
            100.0 * e.max_test_error
        ));
    }
    let walls: Vec<String> = c
        .measured
        .benches
        .iter()
        .map(|b| format!("{:.1} s", b.wall_s))
        .collect();
    s.push_str(&format!(
        "wall {:.1} s ({} ngspice processes: {})\n",
        c.wall_s,
        c.measured.benches.len(),
        walls.join(", ")
    ));
    s
}
