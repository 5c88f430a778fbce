//! One bit supply per distinct probability, all on the host's one time base: the machinery the
//! sampling workloads share (Bayesian-network inference, the random neural network, the
//! probabilistic cellular automaton, hyper-encryption).
//!
//! A workload that asks for bits at a few fixed probabilities gets one [`Soc`] per probability:
//! - kind `pcmos`: one operating point per probability, a switch bank at q = max(p, 1 − p)
//!   whose bits the host inverts when p < ½ (a complement switch). p = ½ cannot be served
//!   (Φ(Vdd/2σ) = ½ needs Vdd = 0), nor a q whose Vdd exceeds the file's `vdd_max_v`: both are
//!   [`crate::error::ErrorKind::Unservable`];
//! - kind `lfsr`: one LFSR bank per probability, its comparators at p;
//! - the baseline β (and kind `software`): the host's software RNG at each p.
//!
//! A bank is one lane ([`Lanes::One`], a single switch per probability, paying 1/L of the
//! file's noise-source power and leakage, which the file gives for its L lanes together) or the
//! file's lanes ([`Lanes::File`], for a workload with one probability and a high demand).
//!
//! The host's compute is charged once (on the first supply); each supply's stalls, bus waits
//! and software-RNG cycles are charged by that supply while the others wait
//! ([`Soc::host_wait`]), so every supply's clock stays on the host's and the merged
//! [`Supplies::ledger`] counts the host's time once.

use crate::chip::ledger::Ledger;
use crate::chip::soc::Soc;
use crate::error::{Error, Result};
use crate::hw::{GenKind, HwModel, KeepP};
use std::collections::BTreeMap;

/// The seed of supply `k`: SplitMix64 of (seed, k), so supplies draw unrelated streams.
pub fn supply_seed(seed: u64, k: u64) -> u64 {
    use crate::rng::seed::{GOLDEN_GAMMA, mix64};
    mix64(seed ^ k.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA))
}

/// How many lanes each probability's bank has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lanes {
    /// One lane: a single probabilistic switch (or LFSR lane) per probability, 1/L of the
    /// file's lane array ([`HwModel::one_lane`]). It pays 1/L of the two figures the file gives
    /// for all L lanes together: the noise sources' power (`pcmos.noise_source_power_w`, one
    /// amplifier per lane; charging the whole figure made a single switch pay 32 amplifiers on
    /// `pcmos-sa1100`) and the coprocessor's leakage (`leakage_power_w`, PCMOS and LFSR alike).
    /// Every other price is per event and stays: FIFO energies per word, the bus's per
    /// transfer, C·Vdd² and the latch per evaluation, the LFSR's per step and comparison. Each
    /// bank keeps a FIFO and a bus word of its own.
    One,
    /// The file's `mask_generator.lanes`, all at the one probability.
    File,
}

/// What a workload's supplies are: their banks' width and the name of the probabilities in
/// errors ("CPT probability", "level", …).
#[derive(Debug, Clone, Copy)]
pub struct Shape {
    pub lanes: Lanes,
    pub what: &'static str,
}

/// One supply per distinct probability: its bits, and whether the host inverts them.
pub struct Supplies {
    socs: Vec<Soc>,
    invert: Vec<bool>,
    /// Probability → supply index.
    of: BTreeMap<u64, usize>,
    word: Vec<u64>,
    /// Lanes per supply.
    lanes: u32,
}

impl Supplies {
    /// The architecture's supplies (`software`: the host's RNG) or the baseline's (`baseline`),
    /// one per entry of `ps` (distinct probabilities in (0, 1)).
    pub fn new(model: &HwModel, ps: &[f64], seed: u64, baseline: bool, shape: Shape) -> Result<Supplies> {
        let kind = if baseline {
            GenKind::Software
        } else {
            model.mask_generator.kind()
        };
        let bank = match shape.lanes {
            Lanes::One => model.one_lane(),
            Lanes::File => model.clone(),
        };
        let lanes = bank.mask_generator.coproc().map_or(1, |c| c.lanes);
        let what = shape.what;
        let (mut socs, mut invert, mut of) = (Vec::new(), Vec::new(), BTreeMap::new());
        for (k, &p) in ps.iter().enumerate() {
            let s = supply_seed(seed, k as u64);
            let (soc, inv) = match kind {
                GenKind::Software => (Soc::software(model, p, s)?, false),
                GenKind::Lfsr => (Soc::new(&bank, Some(KeepP::new(p)?), s)?, false),
                GenKind::Pcmos => {
                    if p == 0.5 {
                        return Err(Error::unservable(format!(
                            "{what} 0.5: a PCMOS switch cannot make p = 1/2 (Φ(Vdd/2σ) = 1/2 needs Vdd = 0); valid on `{}`: p in (0, 1) other than 1/2, with Vdd(max(p, 1 − p)) ≤ vdd_max_v",
                            model.name
                        )));
                    }
                    let q = p.max(1.0 - p);
                    // The model is valid, so a refusal here is about q: beyond the supply.
                    let soc = Soc::new(&bank, Some(KeepP::new(q)?), s)
                        .map_err(|e| e.context(format!("{what} {p} (a switch at q = {q})")))?;
                    (soc, p < 0.5)
                }
            };
            socs.push(soc);
            invert.push(inv);
            of.insert(p.to_bits(), k);
        }
        if socs.is_empty() {
            return Err(Error::internal("a workload with no probability to supply"));
        }
        Ok(Supplies {
            socs,
            invert,
            of,
            word: vec![0u64; 1],
            lanes: if kind == GenKind::Software { 0 } else { lanes },
        })
    }

    /// A workload's two sides, built alike: the architecture's supplies at `ps` (the host's
    /// RNG when `model` is a software architecture) and the baseline's at `base_ps` — the same
    /// probabilities, unless the architecture draws others than the baseline (hyper-encryption
    /// on PCMOS: raw bits at p ≠ ½ that the host debiases, against the baseline's ½). A supply
    /// the architecture cannot make is reported as "architecture `NAME`, {`what`}: …"; the
    /// baseline's errors come as they are.
    pub fn pair(
        model: &HwModel,
        ps: &[f64],
        base_ps: &[f64],
        seed: u64,
        shape: Shape,
        what: &str,
    ) -> Result<(Supplies, Supplies)> {
        let software = model.mask_generator.kind() == GenKind::Software;
        let arch = Supplies::new(model, ps, seed, software, shape)
            .map_err(|e| e.context(format!("architecture `{}`, {what}", model.name)))?;
        let base = Supplies::new(model, base_ps, seed, true, shape)?;
        Ok((arch, base))
    }

    /// Supplies (one per distinct probability).
    pub fn len(&self) -> usize {
        self.socs.len()
    }

    /// Whether there is no supply (never: [`Supplies::new`] refuses an empty list).
    pub fn is_empty(&self) -> bool {
        self.socs.is_empty()
    }

    /// Probabilistic switches (or LFSR lanes) in all: lanes per supply × supplies; 0 when the
    /// host makes its bits in software.
    pub fn switches(&self) -> usize {
        self.lanes as usize * self.socs.len()
    }

    /// The host computes `cycles` cycles: charged on the first supply, the others wait.
    pub fn compute(&mut self, cycles: u64) -> Result<()> {
        if let Some((first, rest)) = self.socs.split_first_mut() {
            first.host_compute(cycles)?;
            for s in rest {
                s.host_wait(cycles)?;
            }
        }
        Ok(())
    }

    fn index(&self, p: f64) -> Result<usize> {
        self.of
            .get(&p.to_bits())
            .copied()
            .ok_or_else(|| Error::internal(format!("no supply for probability {p}")))
    }

    /// Supply `k` takes `n` bits into `out` (as [`Soc::take_bits`]); the others wait for what
    /// it spent.
    fn take(&mut self, k: usize, n: usize, out: &mut [u64]) -> Result<()> {
        let before = self.socs[k].host_cycles();
        self.socs[k].take_bits(n, out)?;
        let spent = self.socs[k].host_cycles() - before;
        for (j, s) in self.socs.iter_mut().enumerate() {
            if j != k && spent > 0 {
                s.host_wait(spent)?;
            }
        }
        Ok(())
    }

    /// One bit at probability `p` (0 < p < 1, one of the supplied probabilities).
    pub fn bit(&mut self, p: f64) -> Result<bool> {
        let k = self.index(p)?;
        let mut w = std::mem::take(&mut self.word);
        let r = self.take(k, 1, &mut w);
        self.word = w;
        r?;
        Ok((self.word[0] & 1 == 1) != self.invert[k])
    }

    /// The next `n` ≤ 64 bits at probability `p` in one request (bit i of the result is the
    /// i-th bit; the bus carries them a word at a time).
    pub fn bits(&mut self, p: f64, n: usize) -> Result<u64> {
        if n == 0 || n > 64 {
            return Err(Error::internal(format!("bits: {n} bits asked; valid: 1 to 64")));
        }
        let k = self.index(p)?;
        let mut w = [0u64; 1];
        self.take(k, n, &mut w)?;
        let mask = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
        Ok(if self.invert[k] { !w[0] & mask } else { w[0] & mask })
    }

    /// All supplies' ledgers in one (the host's time counted once).
    pub fn ledger(&self) -> Ledger {
        let mut l = self.socs[0].ledger().clone();
        for s in &self.socs[1..] {
            let mut o = s.ledger().clone();
            o.host_cycles = 0;
            l.merge(&o);
        }
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value stability: every multi-supply workload's committed numbers are seeded through
    /// this composition, so its outputs are pinned (computed independently from SplitMix64).
    #[test]
    fn supply_seed_values_are_pinned() {
        assert_eq!(supply_seed(1, 0), 0xe4d9_7177_1b65_2c20);
        assert_eq!(supply_seed(42, 3), 0x581c_e1ff_0e4a_e394);
        assert_eq!(supply_seed(u64::MAX, u64::MAX), 0xb4d0_55fc_f2cb_bd7b);
    }
    use crate::chip::ledger::Entry;
    use std::path::Path;

    fn shipped(file: &str) -> HwModel {
        HwModel::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("hw-models").join(file)).unwrap()
    }

    /// Energy per counted event of a ledger entry (per coprocessor cycle for the noise source
    /// and the leakage), after 50 rounds of a 64-bit request at each probability.
    fn per_cycle(model: &HwModel, lanes: Lanes, entry: Entry) -> f64 {
        let ps = [0.3, 0.8];
        let shape = Shape { lanes, what: "p" };
        let mut s = Supplies::new(model, &ps, 7, false, shape).unwrap();
        for _ in 0..50 {
            s.compute(100).unwrap();
            for p in ps {
                s.bits(p, 64).unwrap();
            }
        }
        let t = s.ledger().get(entry);
        assert!(t.count > 0 && t.energy_j > 0.0, "{entry:?}: {t:?}");
        t.energy_j / t.count as f64
    }

    /// A one-lane bank pays its lane's share of what the file gives for all its lanes: 1/L of
    /// the noise sources' power per active cycle (PCMOS) and 1/L of the leakage per cycle
    /// (PCMOS and LFSR); the file's lanes pay the whole.
    #[test]
    fn a_one_lane_bank_pays_one_lanes_noise_source_and_leakage() {
        for file in ["pcmos-sa1100.json", "pcmos-modern.json", "cmos-lfsr.json"] {
            let m = shipped(file);
            let c = m.mask_generator.coproc().unwrap();
            let (l, f) = (f64::from(c.lanes), c.clock_hz);
            let shape = Shape {
                lanes: Lanes::One,
                what: "p",
            };
            assert_eq!(Supplies::new(&m, &[0.8], 1, false, shape).unwrap().switches(), 1);
            // `whole`: the file's figure per coprocessor cycle, which the file's L lanes pay
            // and one lane pays 1/L of.
            let check = |entry: Entry, whole: f64| {
                for (lanes, want) in [(Lanes::One, whole / l), (Lanes::File, whole)] {
                    let got = per_cycle(&m, lanes, entry);
                    assert!(
                        (got / want - 1.0).abs() < 1e-12,
                        "{file}, {lanes:?}: {entry:?} {got} J a cycle, want {want}"
                    );
                }
            };
            check(Entry::CoprocLeakage, c.leakage_power_w / f);
            if let Some(p) = m.mask_generator.pcmos() {
                // No delay block on these files: the lanes run at `clock_hz`.
                check(Entry::NoiseSource, p.noise_source_power_w / f);
            }
        }
    }
}
