//! The synthetic EPP workload (`docs/epp.md`): R requests, each H deterministic host cycles
//! followed by a request for B mask bits, run on the baseline β (the host alone, making its
//! bits in software) and on architecture j (the host plus j's coprocessor); and the sweep of
//! its flux F = B/H, the analogue of the paper's Figure 5.

use super::gamma::{Eq5Terms, measured_gamma, predicted_gamma};
use crate::chip::coprocessor::SupplyStats;
use crate::chip::ledger::Ledger;
use crate::chip::soc::Soc;
use crate::error::{Error, Result};
use crate::hw::{GenKind, HwModel, KeepP};
use serde::Serialize;

/// Default number of requests R.
pub const DEFAULT_REQUESTS: u64 = 1000;
/// Default mask bits per request B: the DDPG actor's input mask of 17 units (HalfCheetah's
/// observation) rounded up to whole 32-bit words.
pub const DEFAULT_BITS: u64 = 32;
/// Default deterministic host cycles per request H (flux 32 / 2000 = 0.016 bit per cycle).
pub const DEFAULT_HOST_CYCLES: u64 = 2000;
/// Largest B accepted (bits per request); the request buffer is sized from it.
pub const MAX_BITS: u64 = 1 << 24;
/// Largest R accepted.
pub const MAX_REQUESTS: u64 = 1 << 32;
/// Largest H accepted, host cycles.
pub const MAX_HOST_CYCLES: u64 = 1 << 40;

/// The synthetic workload: `requests` × (`host_cycles_per_request` deterministic host cycles,
/// then a request for `bits_per_request` mask bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Workload {
    /// R, requests.
    pub requests: u64,
    /// B, mask bits per request.
    pub bits_per_request: u64,
    /// H, deterministic host cycles per request.
    pub host_cycles_per_request: u64,
}

impl Default for Workload {
    fn default() -> Self {
        Workload {
            requests: DEFAULT_REQUESTS,
            bits_per_request: DEFAULT_BITS,
            host_cycles_per_request: DEFAULT_HOST_CYCLES,
        }
    }
}

impl Workload {
    /// Check the ranges (`--requests` [1, 2^32], `--bits` [1, 2^24], `--host-cycles` [1, 2^40]).
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_REQUESTS).contains(&self.requests) {
            return Err(Error::out_of_range("requests", self.requests, "[1, 2^32]"));
        }
        if !(1..=MAX_BITS).contains(&self.bits_per_request) {
            return Err(Error::out_of_range("bits", self.bits_per_request, "[1, 2^24]"));
        }
        if !(1..=MAX_HOST_CYCLES).contains(&self.host_cycles_per_request) {
            return Err(Error::out_of_range(
                "host_cycles",
                self.host_cycles_per_request,
                "[1, 2^40]",
            ));
        }
        Ok(())
    }

    /// Flux F = N_prob / N_det = B / H, mask bits per deterministic host cycle.
    pub fn flux(&self) -> f64 {
        self.bits_per_request as f64 / self.host_cycles_per_request as f64
    }
}

/// Run `w` on `soc`: R × (H host cycles, then B bits).
pub fn run_workload(soc: &mut Soc, w: &Workload) -> Result<()> {
    w.validate()?;
    let mut buf = vec![0u64; w.bits_per_request.div_ceil(64) as usize];
    for _ in 0..w.requests {
        soc.host_compute(w.host_cycles_per_request)?;
        soc.take_bits(w.bits_per_request as usize, &mut buf)?;
    }
    Ok(())
}

/// One architecture's EPP result.
#[derive(Debug, Clone, Serialize)]
pub struct EppResult {
    /// Architecture name (from its file).
    pub architecture: String,
    /// Mask generator kind.
    pub kind: GenKind,
    /// Keep probability the bits were made at.
    pub keep_p: f64,
    /// The workload run.
    pub workload: Workload,
    /// Γ by eq. 4 (measured).
    pub gamma_eq4: Option<f64>,
    /// Γ by eq. 5 (predicted).
    pub gamma_eq5: Option<f64>,
    /// The terms of eq. 5.
    pub eq5_terms: Eq5Terms,
    /// The architecture's ledger (energy_j, time_s, epp_js, entries).
    pub ledger: Ledger,
    /// The baseline's ledger.
    pub baseline_ledger: Ledger,
    /// The architecture's supply counters (bits, FIFO, stalls).
    pub stats: SupplyStats,
}

impl EppResult {
    /// F = B/H.
    pub fn flux(&self) -> f64 {
        self.workload.flux()
    }
}

/// Run `w` on `model`'s baseline and on `model`, with bits from `seed` (same seed for both).
/// `keep_p` overrides the keep probability (see [`crate::chip::coprocessor::resolve_keep_p`]).
pub fn evaluate(model: &HwModel, w: &Workload, keep_p: Option<KeepP>, seed: u64) -> Result<EppResult> {
    w.validate()?;
    let mut arch = Soc::new(model, keep_p, seed)?;
    let p = arch.keep_p();
    let mut base = Soc::software(model, p, seed)?;
    run_workload(&mut base, w)?;
    run_workload(&mut arch, w)?;
    let (mut gamma_eq5, eq5_terms) = predicted_gamma(&model.host, w.flux());
    if model.mask_generator.kind() == GenKind::Software {
        // The architecture is its own baseline: nothing is offloaded, Γ = 1 by definition.
        gamma_eq5 = Some(1.0);
    }
    Ok(EppResult {
        architecture: model.name.clone(),
        kind: model.mask_generator.kind(),
        keep_p: p,
        workload: *w,
        gamma_eq4: measured_gamma(base.ledger(), arch.ledger()),
        gamma_eq5,
        eq5_terms,
        ledger: arch.ledger().clone(),
        baseline_ledger: base.ledger().clone(),
        stats: arch.stats(),
    })
}

/// Log-spaced flux values from `min` to `max` with `per_decade` points per decade (both ends
/// included).
pub fn flux_grid(min: f64, max: f64, per_decade: u32) -> Result<Vec<f64>> {
    if !(min.is_finite() && min > 0.0) {
        return Err(Error::out_of_range("flux_min", min, "(0, flux_max)"));
    }
    if !(max.is_finite() && max > min && max <= 1e6) {
        return Err(Error::out_of_range("flux_max", max, "(flux_min, 1e6]"));
    }
    if !(1..=100).contains(&per_decade) {
        return Err(Error::out_of_range("flux_per_decade", per_decade, "[1, 100]"));
    }
    let decades = (max / min).log10();
    let n = (decades * per_decade as f64).round().max(1.0) as usize;
    Ok((0..=n)
        .map(|i| min * 10f64.powf(decades * i as f64 / n as f64))
        .collect())
}

/// One point of a flux sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Architecture name.
    pub architecture: String,
    /// F = B/H actually run (H is rounded to whole cycles), bits per host cycle.
    pub flux: f64,
    /// B, bits per request.
    pub bits_per_request: u64,
    /// H, host cycles per request.
    pub host_cycles_per_request: u64,
    /// R, requests.
    pub requests: u64,
    /// Γ by eq. 4.
    pub gamma_eq4: Option<f64>,
    /// Γ by eq. 5.
    pub gamma_eq5: Option<f64>,
    /// Fraction of the architecture's host cycles spent stalled.
    pub stall_fraction: f64,
    /// Architecture energy, J.
    pub energy_j: f64,
    /// Architecture time, s.
    pub time_s: f64,
    /// Baseline energy, J.
    pub baseline_energy_j: f64,
    /// Baseline time, s.
    pub baseline_time_s: f64,
}

/// Γ against flux for `model`: for each F in `fluxes`, B = `bits`, H = max(1, round(B/F)),
/// R = `requests`.
pub fn sweep(
    model: &HwModel,
    fluxes: &[f64],
    requests: u64,
    bits: u64,
    keep_p: Option<KeepP>,
    seed: u64,
) -> Result<Vec<SweepPoint>> {
    let mut out = Vec::with_capacity(fluxes.len());
    for &f in fluxes {
        let hf = (bits as f64 / f).round();
        if !(hf <= MAX_HOST_CYCLES as f64) {
            return Err(Error::in_field(
                "flux_min",
                format!(
                    "flux {f:e} with B = {bits} bits needs H = {hf:e} host cycles per request; valid: H ≤ 2^40, i.e. flux ≥ {:e}",
                    bits as f64 / MAX_HOST_CYCLES as f64
                ),
            ));
        }
        let h = (hf as u64).max(1);
        let w = Workload {
            requests,
            bits_per_request: bits,
            host_cycles_per_request: h,
        };
        let r = evaluate(model, &w, keep_p, seed)?;
        out.push(SweepPoint {
            architecture: r.architecture.clone(),
            flux: w.flux(),
            bits_per_request: bits,
            host_cycles_per_request: h,
            requests,
            gamma_eq4: r.gamma_eq4,
            gamma_eq5: r.gamma_eq5,
            stall_fraction: r.ledger.stall_fraction(),
            energy_j: r.ledger.energy_j(),
            time_s: r.ledger.time_s(),
            baseline_energy_j: r.baseline_ledger.energy_j(),
            baseline_time_s: r.baseline_ledger.time_s(),
        });
    }
    Ok(out)
}

/// The Γ-vs-flux curve pair of `model` for a plot: its measured points `pts` (eq. 4) and the
/// eq. 5 line on the finer flux grid `fine` (Γ = 1 for the software baseline, its own β).
pub fn gamma_series(model: &HwModel, pts: &[SweepPoint], fine: &[f64]) -> crate::report::GammaSeries {
    crate::report::GammaSeries {
        name: model.name.clone(),
        measured: pts
            .iter()
            .filter_map(|p| p.gamma_eq4.map(|g| (p.flux, g)))
            .collect(),
        predicted: fine
            .iter()
            .filter_map(|&f| {
                if model.mask_generator.kind() == GenKind::Software {
                    Some((f, 1.0))
                } else {
                    predicted_gamma(&model.host, f).0.map(|g| (f, g))
                }
            })
            .collect(),
    }
}

/// The demand-driven synthetic host (`psoc simulate`): `cycles` compute cycles needing `demand` bits per cycle, taken
/// `chunk` bits at a time as soon as a chunk is due (request j after compute cycle
/// ⌈j·chunk/demand⌉), and the remainder ⌊cycles·demand⌋ − taken at the end.
pub fn drive_demand(soc: &mut Soc, cycles: u64, demand: f64, chunk: u64) -> Result<()> {
    let mut buf = vec![0u64; chunk.div_ceil(64) as usize];
    let total_bits = (cycles as f64 * demand).floor() as u64;
    let mut done = 0u64;
    let mut taken = 0u64;
    while taken + chunk <= total_bits {
        let j = taken / chunk + 1;
        let due = ((j * chunk) as f64 / demand).ceil() as u64;
        let due = due.clamp(done, cycles);
        soc.host_compute(due - done)?;
        done = due;
        soc.take_bits(chunk as usize, &mut buf)?;
        taken += chunk;
    }
    soc.host_compute(cycles - done)?;
    if total_bits > taken {
        soc.take_bits((total_bits - taken) as usize, &mut buf)?;
    }
    Ok(())
}
