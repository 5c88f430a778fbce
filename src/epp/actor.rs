//! The EPP of the real workload: the dropout actor's forward passes on the fixed-point host
//! (`psoc epp actor`, `docs/epp.md`).
//!
//! The same N forward passes of a quantized actor (rllab's DDPG actor shape, weights and
//! observations from the seed) run twice: on the architecture, its masks from its mask
//! generator through the bus (stalling on an empty FIFO), and on its baseline β, the same host
//! making every mask bit in software. Γ by eq. 4 comes from the two ledgers; Γ by eq. 5 from
//! the flux F = mask bits per forward / host compute cycles per forward.

use super::gamma::{Eq5Terms, measured_gamma, predicted_gamma};
use crate::chip::ledger::{Entry, Ledger};
use crate::error::{Error, Result};
use crate::host::run::{MaskMode, RunConfig, RunReport, run};
use crate::hw::{GenKind, HwModel, KeepP};
use crate::mask::{Hardware, MaskSource};
use crate::nn::DropoutAt;
use serde::Serialize;

/// Default layers: Hopper-v5's DDPG actor, 11 → 32 → 32 → 3.
pub const DEFAULT_LAYERS: [usize; 4] = [11, 32, 32, 3];
/// Default keep probability.
pub const DEFAULT_KEEP: KeepP = KeepP::constant(0.8);
/// Default forward passes per architecture.
pub const DEFAULT_FORWARDS: u64 = 100_000;

/// The actor workload.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActorWorkload {
    /// Widths input, hidden…, output.
    pub layers: Vec<usize>,
    /// Dropout positions (0 = input, k = hiddenk).
    pub dropout_at: Vec<usize>,
    /// Keep probability asked for.
    pub keep: KeepP,
    pub forwards: u64,
    pub seed: u64,
}

impl ActorWorkload {
    /// The workload of the network `layers` dropping at `dropout_at` (an error naming the field
    /// `dropout_at` for a position the network does not have).
    pub fn new(
        layers: Vec<usize>,
        dropout_at: &DropoutAt,
        keep: KeepP,
        forwards: u64,
        seed: u64,
    ) -> Result<Self> {
        Ok(ActorWorkload {
            dropout_at: dropout_at.positions(layers.len().saturating_sub(2))?,
            layers,
            keep,
            forwards,
            seed,
        })
    }
}

/// Where the energy and time of one forward pass go.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Split {
    /// The host's own work: compute cycles, MACs, memory reads.
    pub compute: f64,
    /// Making mask bits: the software RNG, or the lanes, latches, noise source, LFSR,
    /// comparators and FIFO.
    pub mask_bits: f64,
    /// Bus transfers and the host cycles they occupy.
    pub bus: f64,
    /// Host cycles stalled on an empty FIFO.
    pub stalls: f64,
    /// Coprocessor leakage.
    pub leakage: f64,
}

impl Split {
    fn energy(l: &Ledger, per: f64) -> Split {
        let e = |es: &[Entry]| es.iter().map(|&x| l.get(x).energy_j).sum::<f64>() / per;
        Split {
            compute: e(&[Entry::HostCompute, Entry::HostMac, Entry::HostMemory]),
            mask_bits: e(&[
                Entry::HostSoftwareRng,
                Entry::SwitchEval,
                Entry::Latch,
                Entry::NoiseSource,
                Entry::LfsrStep,
                Entry::Comparator,
                Entry::FifoWrite,
                Entry::FifoRead,
            ]),
            bus: e(&[Entry::BusTransfer, Entry::HostBusWait]),
            stalls: e(&[Entry::HostStall]),
            leakage: e(&[Entry::CoprocLeakage]),
        }
    }

    fn time(l: &Ledger, per: f64) -> Split {
        let t = |x: Entry| l.get(x).count as f64 * l.host_period_s / per;
        Split {
            compute: t(Entry::HostCompute),
            mask_bits: t(Entry::HostSoftwareRng),
            bus: t(Entry::HostBusWait),
            stalls: t(Entry::HostStall),
            leakage: 0.0,
        }
    }
}

/// One architecture's result on the actor workload.
#[derive(Debug, Clone, Serialize)]
pub struct ActorEpp {
    pub architecture: String,
    pub kind: GenKind,
    /// Keep probability the architecture's bits have (PCMOS: its operating point).
    pub keep_p: f64,
    pub workload: ActorWorkload,
    /// Mask bits per forward pass.
    pub mask_bits_per_forward: u64,
    /// Host compute cycles per forward pass (the deterministic part).
    pub host_cycles_per_forward: u64,
    /// F = mask bits per forward / host compute cycles per forward.
    pub flux: f64,
    pub gamma_eq4: Option<f64>,
    pub gamma_eq5: Option<f64>,
    pub eq5_terms: Eq5Terms,
    pub energy_per_forward_j: f64,
    pub time_per_forward_s: f64,
    pub baseline_energy_per_forward_j: f64,
    pub baseline_time_per_forward_s: f64,
    /// Architecture: energy per forward by part, J.
    pub energy_split_j: Split,
    /// Architecture: time per forward by part, s.
    pub time_split_s: Split,
    /// Baseline: energy per forward by part, J.
    pub baseline_energy_split_j: Split,
    /// Baseline: time per forward by part, s.
    pub baseline_time_split_s: Split,
    /// The architecture's energy per mask bit (everything but compute), J.
    pub energy_per_mask_bit_j: f64,
    pub stall_fraction: f64,
    /// Host saturations of the fixed-point forward passes (input, accumulator, narrowing).
    pub saturations: u64,
    #[serde(skip)]
    pub arch_run: RunReport,
    #[serde(skip)]
    pub baseline_run: RunReport,
}

/// Run the actor workload `w` on `model` and on its software baseline.
pub fn evaluate(model: &HwModel, w: &ActorWorkload) -> Result<ActorEpp> {
    let cfg = |masks| RunConfig {
        layers: w.layers.clone(),
        keep: w.keep,
        dropout_at: w.dropout_at.clone(),
        forwards: w.forwards,
        masks,
        seed: w.seed,
    };
    let uses_masks = !w.dropout_at.is_empty() && w.keep < KeepP::ONE;
    // The keep p the architecture really makes (a PCMOS operating point, an LFSR threshold):
    // the baseline makes its software bits at the same p.
    let keep_p = if uses_masks {
        Hardware::new(model, Some(w.keep), w.seed)?.keep_p()
    } else {
        1.0
    };
    let arch_masks = if model.mask_generator.kind() == GenKind::Software {
        MaskMode::Software
    } else {
        MaskMode::Hw
    };
    let arch = run(
        model,
        &RunConfig {
            keep: w.keep,
            ..cfg(arch_masks)
        },
    )?;
    // Without masks no bit is drawn; the baseline's RNG just needs a p it accepts.
    let base_keep = if uses_masks {
        KeepP::new(keep_p)?
    } else {
        KeepP::constant(0.5)
    };
    let base = run(
        model,
        &RunConfig {
            keep: base_keep,
            ..cfg(MaskMode::Software)
        },
    )?;
    let f = w.forwards as f64;
    let bits = arch.mask_bits_consumed / w.forwards.max(1);
    let cycles = arch.per_forward.cycles;
    if cycles == 0 {
        return Err(Error::internal("a forward pass of zero host cycles"));
    }
    let flux = bits as f64 / cycles as f64;
    let (mut gamma_eq5, eq5_terms) = predicted_gamma(&model.host, flux);
    if model.mask_generator.kind() == GenKind::Software {
        gamma_eq5 = Some(1.0);
    }
    let es = Split::energy(&arch.ledger, f);
    let sat = arch.saturations.total();
    Ok(ActorEpp {
        architecture: model.name.clone(),
        kind: model.mask_generator.kind(),
        keep_p,
        workload: w.clone(),
        mask_bits_per_forward: bits,
        host_cycles_per_forward: cycles,
        flux,
        gamma_eq4: measured_gamma(&base.ledger, &arch.ledger),
        gamma_eq5,
        eq5_terms,
        energy_per_forward_j: arch.energy_per_forward_j,
        time_per_forward_s: arch.time_per_forward_s,
        baseline_energy_per_forward_j: base.energy_per_forward_j,
        baseline_time_per_forward_s: base.time_per_forward_s,
        energy_split_j: es,
        time_split_s: Split::time(&arch.ledger, f),
        baseline_energy_split_j: Split::energy(&base.ledger, f),
        baseline_time_split_s: Split::time(&base.ledger, f),
        energy_per_mask_bit_j: if bits > 0 {
            (es.mask_bits + es.bus + es.stalls + es.leakage) / bits as f64
        } else {
            f64::NAN
        },
        stall_fraction: arch.stall_fraction,
        saturations: sat,
        arch_run: arch,
        baseline_run: base,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(dropout_at: Vec<usize>, forwards: u64) -> ActorWorkload {
        ActorWorkload {
            layers: DEFAULT_LAYERS.to_vec(),
            dropout_at,
            keep: KeepP::constant(0.8),
            forwards,
            seed: 3,
        }
    }

    #[test]
    fn baseline_pays_cycles_per_bit_and_the_gain_follows() {
        let m = HwModel::default_model();
        let r = evaluate(&m, &w(vec![0], 2000)).unwrap();
        assert_eq!(r.mask_bits_per_forward, 11);
        // The baseline's software RNG: cycles_per_bit host cycles per mask bit.
        let rng_cycles = r.baseline_run.ledger.get(Entry::HostSoftwareRng).count as f64 / 2000.0;
        assert!(
            (rng_cycles - 11.0 * m.host.software_rng.cycles_per_bit).abs() < 1e-9,
            "{rng_cycles}"
        );
        assert!(r.gamma_eq4.unwrap() > 1.0 && r.gamma_eq5.unwrap() > 1.0, "{r:?}");
        // Energies split into parts that add up to the total.
        let s = r.energy_split_j;
        let sum = s.compute + s.mask_bits + s.bus + s.stalls + s.leakage;
        assert!((sum / r.energy_per_forward_j - 1.0).abs() < 1e-12);
        // Without dropout there are no mask bits and nothing to gain: an idle coprocessor only
        // fills its FIFO once and leaks, so Γ falls just below 1, by exactly that share.
        let none = evaluate(&m, &w(vec![], 500)).unwrap();
        assert_eq!(none.mask_bits_per_forward, 0);
        let g = none.gamma_eq4.unwrap();
        let s = none.energy_split_j;
        let idle = (s.mask_bits + s.bus + s.stalls + s.leakage) / none.energy_per_forward_j;
        assert!(
            g < 1.0 && ((1.0 - g) - idle).abs() < 1e-12,
            "Γ {g}, idle coprocessor share {idle}"
        );
    }
}
