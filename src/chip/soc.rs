//! The host's view of its bit supply: [`Soc`], a host with a cycle-level coprocessor
//! ([`super::coprocessor::Coprocessor`]) or with the software baseline.
//!
//! # Software baseline
//!
//! For kind `software` (and for the baseline β of every EPP comparison) there is no
//! coprocessor: the host makes each mask bit itself, costing `software_rng.cycles_per_bit`
//! host cycles at `software_rng.energy_per_cycle_j` ([`Entry::HostSoftwareRng`]); the bit
//! values come from [`BernoulliWords`]. Fractional cycles per bit are charged so that the
//! first b bits have cost ⌈b·cycles_per_bit⌉ cycles in all (no drift, integer time).

use super::bitring::copy_bits;
use super::coprocessor::{Coprocessor, SupplyStats, resolve_keep_p};
use super::prices::{CoprocPrices, checked_energy};
use crate::chip::bank::LaneBank;
use crate::chip::ledger::{Entry, Ledger};
use crate::chip::vcd::VcdRecorder;
use crate::error::{Error, Result};
use crate::hw::{Generator, HwModel, KeepP};
use crate::rng::bernoulli::{BernoulliWords, DEFAULT_PRECISION_BITS};

/// The software random-bit generator of the host (the baseline β).
#[derive(Debug)]
struct SoftwareRng {
    rng: BernoulliWords,
    cycles_per_bit: f64,
    energy_per_cycle_j: f64,
    buf: Vec<u64>,
    /// Bits of `buf` already handed out.
    buf_pos: u64,
    /// Bits made so far.
    bits_made: u64,
    /// Host cycles charged so far: ⌈bits_made·cycles_per_bit⌉.
    cycles_charged: u64,
}

enum Supply {
    Software(Box<SoftwareRng>),
    Hardware(Box<Coprocessor>),
}

/// A host and its source of mask bits: the software RNG (the baseline) or a cycle-level
/// coprocessor. Owns the run's [`Ledger`]. This is the "host asks for n bits" interface used
/// by the EPP workload, the `simulate` command and mask sources.
///
/// At the end of every public operation the coprocessor has been run up to the host's
/// current time, so [`Soc::ledger`] and [`Soc::stats`] are always exact.
pub struct Soc {
    ledger: Ledger,
    energy_per_cycle_j: f64,
    stall_energy_per_cycle_j: f64,
    keep_p: f64,
    /// Host's bit position in the ring (bits of transferred words already taken).
    host_pos: u64,
    supply: Supply,
}

impl std::fmt::Debug for Soc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Soc")
            .field("keep_p", &self.keep_p)
            .field("host_cycles", &self.ledger.host_cycles)
            .field("stats", &self.stats())
            .finish_non_exhaustive()
    }
}

impl Soc {
    /// `model` as it is: the coprocessor of kinds `lfsr` / `pcmos` (banks from
    /// [`crate::chip::factory::build_bank`]), or the software RNG for kind `software`. `keep_p`
    /// overrides the keep probability ([`resolve_keep_p`]); `seed` seeds the bits.
    pub fn new(model: &HwModel, keep_p: Option<KeepP>, seed: u64) -> Result<Soc> {
        let p = resolve_keep_p(model, keep_p)?;
        let keep_p = keep_p.map(KeepP::get);
        match &model.mask_generator {
            Generator::Software => Soc::software(model, p, seed),
            Generator::Lfsr(_) => {
                // An LFSR has no p of its own: run it at the resolved keep p.
                let bank = crate::chip::factory::build_bank(model, Some(p), seed)?;
                Soc::with_bank(model, bank, CoprocPrices::from_model(model, None)?, p)
            }
            Generator::Pcmos(_) => {
                // The file's own operating point unless a keep p is asked (so that a file
                // giving vdd_v keeps its exact supply).
                let op = crate::chip::factory::operating_point(model, keep_p)?;
                let bank = crate::chip::factory::build_bank(model, keep_p, seed)?;
                let prices = CoprocPrices::from_model(model, Some(&op))?;
                Soc::with_bank(model, bank, prices, op.p_one())
            }
        }
    }

    /// The baseline β of `model`: its host alone, making bits in software at `keep_p`.
    pub fn software(model: &HwModel, keep_p: f64, seed: u64) -> Result<Soc> {
        let h = &model.host;
        let rng = BernoulliWords::new(keep_p, DEFAULT_PRECISION_BITS, seed)
            .map_err(|e| e.context("software RNG keep p"))?;
        Soc::with_host(model, keep_p, || {
            Ok(Supply::Software(Box::new(SoftwareRng {
                rng,
                cycles_per_bit: h.software_rng.cycles_per_bit,
                energy_per_cycle_j: checked_energy(
                    "host.software_rng.energy_per_cycle_j",
                    h.software_rng.energy_per_cycle_j,
                )?,
                buf: vec![0; 64],
                buf_pos: 64 * 64,
                bits_made: 0,
                cycles_charged: 0,
            })))
        })
    }

    /// `model`'s host with a coprocessor around an explicit `bank` and `prices` (for tests
    /// and for banks built elsewhere). `keep_p` is recorded for reports only.
    pub fn with_bank(
        model: &HwModel,
        bank: Box<dyn LaneBank>,
        prices: CoprocPrices,
        keep_p: f64,
    ) -> Result<Soc> {
        let cop = Coprocessor::new(model, bank, prices)?;
        Soc::with_host(model, keep_p, || Ok(Supply::Hardware(Box::new(cop))))
    }

    /// `model`'s host (its ledger and cycle prices, checked first) around the bit supply
    /// `supply` makes.
    fn with_host(model: &HwModel, keep_p: f64, supply: impl FnOnce() -> Result<Supply>) -> Result<Soc> {
        let h = &model.host;
        Ok(Soc {
            ledger: Ledger::new(1.0 / h.clock_hz),
            energy_per_cycle_j: checked_energy("host.energy_per_cycle_j", h.energy_per_cycle_j)?,
            stall_energy_per_cycle_j: checked_energy(
                "host.stall_energy_per_cycle_j",
                h.stall_energy_per_cycle_j,
            )?,
            keep_p,
            host_pos: 0,
            supply: supply()?,
        })
    }

    /// The keep probability the bits are made at.
    pub fn keep_p(&self) -> f64 {
        self.keep_p
    }

    /// The coprocessor, if the architecture has one.
    pub fn coprocessor(&self) -> Option<&Coprocessor> {
        match &self.supply {
            Supply::Hardware(c) => Some(c),
            Supply::Software(_) => None,
        }
    }

    /// Record the run into a VCD recorder from now on (coprocessor architectures only;
    /// cycle-by-cycle, so slow: for short runs).
    pub fn start_trace(&mut self, rec: VcdRecorder) -> Result<()> {
        match &mut self.supply {
            Supply::Hardware(c) => {
                c.trace = Some(Box::new(rec));
                Ok(())
            }
            Supply::Software(_) => Err(Error::in_field(
                "vcd",
                "kind `software` has no coprocessor to trace",
            )),
        }
    }

    /// Stop recording and hand the recorder back (to [`VcdRecorder::finish`] it).
    pub fn take_trace(&mut self) -> Option<VcdRecorder> {
        match &mut self.supply {
            Supply::Hardware(c) => c.trace.take().map(|b| *b),
            Supply::Software(_) => None,
        }
    }

    /// The ledger so far (exact at the host's current time).
    pub fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    /// Host cycles elapsed.
    pub fn host_cycles(&self) -> u64 {
        self.ledger.host_cycles
    }

    /// Counters of the run so far.
    pub fn stats(&self) -> SupplyStats {
        match &self.supply {
            Supply::Software(s) => SupplyStats {
                bits_consumed: self.host_pos,
                bits_produced: s.bits_made,
                ..Default::default()
            },
            Supply::Hardware(c) => {
                let mut st = c.stats;
                st.bits_consumed = self.host_pos;
                st.bits_in_fifo = c.bits_in - c.bits_out;
                st.bits_held_by_host = c.bits_out - self.host_pos;
                st.stall_cycles = self.ledger.get(Entry::HostStall).count;
                st.bus_wait_cycles = self.ledger.get(Entry::HostBusWait).count;
                st
            }
        }
    }

    /// Run the coprocessor up to the host's current time.
    fn sync(&mut self) -> Result<()> {
        if let Supply::Hardware(c) = &mut self.supply {
            let target = c.ratio.coproc_cycles_by(self.ledger.host_cycles);
            c.advance_to(&mut self.ledger, target)?;
            if let Some(tr) = c.trace.as_mut() {
                tr.host_at(self.ledger.host_cycles);
            }
        }
        Ok(())
    }

    /// The host does `cycles` cycles of deterministic work ([`Entry::HostCompute`]); the
    /// coprocessor runs meanwhile.
    pub fn host_compute(&mut self, cycles: u64) -> Result<()> {
        self.ledger.add(
            Entry::HostCompute,
            cycles,
            cycles as f64 * self.energy_per_cycle_j,
        );
        self.ledger.host_cycles = self
            .ledger
            .host_cycles
            .checked_add(cycles)
            .ok_or_else(|| Error::bad_input("host cycle count overflows 2^64"))?;
        self.sync()
    }

    /// The host spends `cycles` cycles on work accounted elsewhere (another supply of the same
    /// host, in a workload with several): time passes and the coprocessor runs, but no host
    /// energy is charged here.
    pub fn host_wait(&mut self, cycles: u64) -> Result<()> {
        self.ledger.host_cycles = self
            .ledger
            .host_cycles
            .checked_add(cycles)
            .ok_or_else(|| Error::bad_input("host cycle count overflows 2^64"))?;
        self.sync()
    }

    /// Record host work that costs energy but no time of its own — [`Entry::HostMac`] and
    /// [`Entry::HostMemory`], whose cycles the caller spends with [`Soc::host_compute`] — so
    /// that a host model and its mask supply share one ledger. Entries that carry host cycles
    /// (compute, software RNG, stall, bus wait) and coprocessor entries are refused, as is a
    /// negative or non-finite energy.
    pub fn charge_host(&mut self, entry: Entry, count: u64, energy_j: f64) -> Result<()> {
        if !matches!(entry, Entry::HostMac | Entry::HostMemory) {
            return Err(Error::internal(format!(
                "charge_host: entry `{}` is not a time-free host entry (use host_compute / take_bits)",
                entry.name()
            )));
        }
        if !(energy_j.is_finite() && energy_j >= 0.0) {
            return Err(Error::internal(format!(
                "charge_host: energy {energy_j} J for `{}` is not a finite value ≥ 0",
                entry.name()
            )));
        }
        self.ledger.add(entry, count, energy_j);
        Ok(())
    }

    /// The host takes the next `n` mask bits into `out` (bit i at `out[i / 64]` bit `i % 64`;
    /// bits of `out` beyond `n` are left as they were). With a coprocessor: leftover bits of
    /// the last transferred word first, then words over the bus, stalling while the FIFO is
    /// empty. In software: the host makes them, at `cycles_per_bit` cycles each.
    pub fn take_bits(&mut self, n: usize, out: &mut [u64]) -> Result<()> {
        if (out.len() as u128) * 64 < n as u128 {
            return Err(Error::internal(format!(
                "take_bits: {n} bits asked into a buffer of {} bits",
                out.len() * 64
            )));
        }
        let n = n as u64;
        match &mut self.supply {
            Supply::Software(s) => {
                let total = s.bits_made + n;
                let cycles_total = (total as f64 * s.cycles_per_bit).ceil() as u64;
                let cycles = cycles_total - s.cycles_charged;
                s.cycles_charged = cycles_total;
                s.bits_made = total;
                self.ledger.add(
                    Entry::HostSoftwareRng,
                    cycles,
                    cycles as f64 * s.energy_per_cycle_j,
                );
                self.ledger.host_cycles += cycles;
                let buf_bits = s.buf.len() as u64 * 64;
                let mut done = 0u64;
                while done < n {
                    if s.buf_pos == buf_bits {
                        s.rng.fill(&mut s.buf);
                        s.buf_pos = 0;
                    }
                    let k = (n - done).min(buf_bits - s.buf_pos);
                    copy_bits(&s.buf, usize::MAX, s.buf_pos, out, usize::MAX, done, k);
                    s.buf_pos += k;
                    done += k;
                }
                self.host_pos += n;
                Ok(())
            }
            Supply::Hardware(_) => {
                let mut done = 0u64;
                while done < n {
                    let Supply::Hardware(c) = &mut self.supply else {
                        unreachable!()
                    };
                    let avail = c.bits_out - self.host_pos;
                    if avail == 0 {
                        self.fetch_word()?;
                        continue;
                    }
                    let k = avail.min(n - done);
                    copy_bits(&c.ring, c.ring_mask, self.host_pos, out, usize::MAX, done, k);
                    self.host_pos += k;
                    done += k;
                }
                self.sync()
            }
        }
    }

    /// Bring one word over the bus into the host, stalling while the FIFO is empty.
    fn fetch_word(&mut self) -> Result<()> {
        self.sync()?;
        let Supply::Hardware(c) = &mut self.supply else {
            return Err(Error::internal("fetch_word without a coprocessor"));
        };
        if c.fifo_words() == 0 {
            // The FIFO is empty, so the lanes run; the next word lands after a known number
            // of cycles, and the host waits until that cycle has completed on its own clock.
            let done_at = c.cycles + c.cycles_to_next_word();
            let host_at = c.ratio.host_cycle_of(done_at);
            let now = self.ledger.host_cycles;
            let stall = host_at.saturating_sub(now);
            debug_assert!(stall > 0);
            self.ledger.add(
                Entry::HostStall,
                stall,
                stall as f64 * self.stall_energy_per_cycle_j,
            );
            c.stats.stall_events += 1;
            if let Some(tr) = c.trace.as_mut() {
                tr.host_stall(now, host_at);
            }
            self.ledger.host_cycles = host_at;
            let target = c.ratio.coproc_cycles_by(host_at);
            c.advance_to(&mut self.ledger, target)?;
            if c.fifo_words() == 0 {
                return Err(Error::internal("coprocessor produced no word after a stall"));
            }
        }
        c.pop_word(&mut self.ledger);
        let lat = c.bus_latency_cycles;
        if let Some(tr) = c.trace.as_mut() {
            tr.bus_transfer(self.ledger.host_cycles, lat);
        }
        self.ledger
            .add(Entry::HostBusWait, lat, lat as f64 * self.energy_per_cycle_j);
        self.ledger.host_cycles += lat;
        Ok(())
    }
}
