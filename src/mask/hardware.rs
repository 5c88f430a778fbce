//! The hardware mask source: bits from the cycle-level coprocessor of an architecture
//! ([`crate::chip::soc::Soc`], the "host asks for n bits" interface), whose ledger records
//! what every mask cost — switch evaluations, latch, noise source, FIFO, bus, leakage, and
//! the host's stall and bus-wait cycles.
//!
//! The operating point follows the keep probability asked: for a PCMOS array the supply is
//! set to Vdd = 2σ·Φ⁻¹(p) (so its energy per bit follows), for an LFSR array the comparator
//! threshold, for the software baseline the host's own generator. A keep probability the
//! architecture cannot produce (p ≤ ½ or p ≥ 1 for a switch, a Vdd above `vdd_max_v`) is a
//! bad-input error from the constructor.

use super::source::{MaskBits, MaskSource};
use crate::chip::coprocessor::SupplyStats;
use crate::chip::ledger::Ledger;
use crate::chip::soc::Soc;
use crate::error::Result;
use crate::hw::{HwModel, KeepP};
use bitvec::domain::Domain;

/// Mask bits from an architecture's coprocessor (see the module docs).
pub struct Hardware {
    soc: Soc,
    lanes: u32,
    name: String,
    scratch: Vec<u64>,
}

impl Hardware {
    /// The architecture `model` set for keep probability `keep_p` (`None`: the file's own
    /// operating point), its bits seeded by `seed`.
    pub fn new(model: &HwModel, keep_p: Option<KeepP>, seed: u64) -> Result<Hardware> {
        let soc =
            Soc::new(model, keep_p, seed).map_err(|e| e.context(format!("architecture `{}`", model.name)))?;
        let lanes = model.mask_generator.coproc().map_or(1, |c| c.lanes);
        Ok(Hardware {
            soc,
            lanes,
            name: model.name.clone(),
            scratch: vec![0; 1],
        })
    }

    /// The software baseline β of `model`: its host making the bits itself at `keep_p`, with
    /// the software RNG's cycles and energy in the ledger (the other side of eq. 4).
    pub fn software_baseline(model: &HwModel, keep_p: KeepP, seed: u64) -> Result<Hardware> {
        let soc = Soc::software(model, keep_p.get(), seed)
            .map_err(|e| e.context(format!("baseline of `{}`", model.name)))?;
        Ok(Hardware {
            soc,
            lanes: 1,
            name: format!("{} (software baseline)", model.name),
            scratch: vec![0; 1],
        })
    }

    /// Lanes of the architecture (bits per coprocessor cycle; 1 for the software baseline).
    pub fn lanes(&self) -> u32 {
        self.lanes
    }

    /// The architecture's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The host and coprocessor behind the bits.
    pub fn soc(&self) -> &Soc {
        &self.soc
    }

    /// Take the next `64·out.len()` bits into raw words.
    pub fn fill_words(&mut self, out: &mut [u64]) -> Result<()> {
        self.soc.take_bits(out.len() * 64, out)
    }
}

impl MaskSource for Hardware {
    fn keep_p(&self) -> f64 {
        self.soc.keep_p()
    }

    fn fill(&mut self, mask: &mut MaskBits) -> Result<()> {
        match mask.domain_mut() {
            Domain::Region {
                head: None,
                body,
                tail,
            } => {
                self.soc.take_bits(body.len() * 64, body)?;
                if let Some(mut t) = tail {
                    let n = t.tail().into_inner() as usize;
                    self.soc.take_bits(n, &mut self.scratch[..1])?;
                    t.store_value(self.scratch[0]);
                }
            }
            _ => {
                // Unaligned destination: through a scratch buffer.
                let n = mask.len();
                let words = n.div_ceil(64);
                if self.scratch.len() < words {
                    self.scratch.resize(words, 0);
                }
                self.soc.take_bits(n, &mut self.scratch[..words])?;
                let bits =
                    bitvec::slice::BitSlice::<u64, bitvec::order::Lsb0>::from_slice(&self.scratch[..words]);
                mask.copy_from_bitslice(&bits[..n]);
            }
        }
        Ok(())
    }

    fn ledger(&self) -> Option<&Ledger> {
        Some(self.soc.ledger())
    }

    fn supply_stats(&self) -> Option<SupplyStats> {
        Some(self.soc.stats())
    }

    fn host_compute(&mut self, cycles: u64) -> Result<bool> {
        self.soc.host_compute(cycles)?;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chip::ledger::Entry;
    use crate::mask::ideal::Ideal;
    use crate::mask::source::MaskVec;

    /// The host's compute cycles reach the coprocessor through the trait: after a long
    /// stretch of host work the FIFO is full, so the next mask costs no stall, whereas asking
    /// for masks back to back (no host time in between) must stall.
    #[test]
    fn host_compute_advances_the_coprocessor_and_ideal_ignores_it() {
        let model = HwModel::default_model();
        let mut mask = MaskVec::repeat(false, 17);

        let mut hw: Box<dyn MaskSource> =
            Box::new(Hardware::new(&model, Some(KeepP::new(0.8).unwrap()), 1).unwrap());
        assert!(hw.host_compute(100_000).unwrap());
        hw.fill(&mut mask).unwrap();
        let l = hw.ledger().unwrap();
        assert_eq!(l.get(Entry::HostStall).count, 0);
        assert_eq!(l.get(Entry::HostCompute).count, 100_000);
        assert!(l.host_cycles >= 100_000);

        let mut cold: Box<dyn MaskSource> =
            Box::new(Hardware::new(&model, Some(KeepP::new(0.8).unwrap()), 1).unwrap());
        cold.fill(&mut mask).unwrap();
        assert!(cold.ledger().unwrap().get(Entry::HostStall).count > 0);

        let mut ideal: Box<dyn MaskSource> = Box::new(Ideal::new(KeepP::new(0.8).unwrap(), 1).unwrap());
        assert!(!ideal.host_compute(100_000).unwrap());
        assert!(ideal.ledger().is_none());
    }
}
