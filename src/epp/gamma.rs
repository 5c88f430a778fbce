//! The two gains of an architecture j over its software baseline β (docs/design.md §5):
//!
//! Γ_j = (E_β·T_β) / (E_j·T_j)                                            (eq. 4, measured)
//!
//! from the two ledgers of a workload run on both, and, with flux F = mask bits per
//! deterministic host cycle, E_flux,β = cycles_per_bit × software_rng.energy_per_cycle_j,
//! T_flux,β = cycles_per_bit / f_host, E_cycle,host = host.energy_per_cycle_j and
//! T_cycle,host = 1 / f_host:
//!
//! Γ_j = (1 + F·E_flux,β / E_cycle,host) · (1 + F·T_flux,β / T_cycle,host)   (eq. 5, predicted)
//!
//! Eq. 5 is exact when the coprocessor costs no energy and never delays the host.

use crate::chip::ledger::Ledger;
use crate::hw::HostParams;
use serde::Serialize;

/// The terms of eq. 5, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eq5Terms {
    /// F, mask bits per deterministic host cycle.
    pub flux: f64,
    /// E_flux,β: baseline energy per mask bit, J.
    pub energy_flux_baseline_j: f64,
    /// T_flux,β: baseline time per mask bit, s.
    pub time_flux_baseline_s: f64,
    /// E_cycle,host: host energy per cycle, J.
    pub energy_cycle_host_j: f64,
    /// T_cycle,host: host clock period, s.
    pub time_cycle_host_s: f64,
}

/// Γ predicted by eq. 5 for `host` at flux `flux`, with its terms. `None` when
/// E_cycle,host = 0 (eq. 5 divides by it).
pub fn predicted_gamma(host: &HostParams, flux: f64) -> (Option<f64>, Eq5Terms) {
    let t = Eq5Terms {
        flux,
        energy_flux_baseline_j: host.software_rng.cycles_per_bit * host.software_rng.energy_per_cycle_j,
        time_flux_baseline_s: host.software_rng.cycles_per_bit / host.clock_hz,
        energy_cycle_host_j: host.energy_per_cycle_j,
        time_cycle_host_s: 1.0 / host.clock_hz,
    };
    let g = if t.energy_cycle_host_j > 0.0 {
        Some(
            (1.0 + flux * t.energy_flux_baseline_j / t.energy_cycle_host_j)
                * (1.0 + flux * t.time_flux_baseline_s / t.time_cycle_host_s),
        )
    } else {
        None
    };
    (g, t)
}

/// Γ measured by eq. 4 from the baseline's and the architecture's ledgers (`None` when the
/// architecture's EPP is 0, e.g. a zero-energy host).
pub fn measured_gamma(baseline: &Ledger, arch: &Ledger) -> Option<f64> {
    let d = arch.epp_js();
    if d > 0.0 {
        Some(baseline.epp_js() / d)
    } else {
        None
    }
}
