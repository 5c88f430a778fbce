//! The cycle-level coprocessor (docs/design.md §4); the host's view of it is [`super::soc::Soc`].
//!
//! # What is modelled
//!
//! L lanes (a [`LaneBank`]) run at the coprocessor clock f_c (`mask_generator.clock_hz`, or for
//! PCMOS switches with a delay model the operating point's min(clock_hz, f_max(Vdd))) and emit
//! L bits per cycle into a word register of the bus width W; each full word enters an output
//! FIFO of depth D words.
//! The host (clock f_h) reads words over the bus: a transfer pops one word, costs the bus's
//! energy and occupies the host for `bus.latency_cycles` host cycles. When the host needs bits
//! and the FIFO is empty, the host stalls until the next word is complete; stall cycles are
//! counted. When the FIFO is full the lanes are clock-gated (only leakage is drawn), or, with
//! `clock_gating` false, the lanes keep evaluating and their bits are discarded.
//!
//! Gating rule: a cycle is *blocked* when the FIFO has fewer free words than the cycle would
//! complete (one for L ≤ W, L/W for L > W). A blocked cycle is gated (or discarded). The word
//! register holds its partial word while blocked. The noise source of a PCMOS array is off in
//! gated cycles (it is gated with the lanes); leakage is drawn in every cycle.
//!
//! # Time base
//!
//! Both clocks live on one time base of integer cycle counts. The ratio f_c/f_h is kept as an
//! exact fraction num/den of integers ([`ClockRatio`]): coprocessor cycles completed by host
//! cycle n are ⌊n·num/den⌋, computed from n itself (never accumulated), so there is no drift.
//! A word completed in coprocessor cycle c is visible to the host from host cycle
//! ⌈c·den/num⌉ on: bits become visible in the FIFO at the cycle they are produced.
//!
//! # Speed
//!
//! The coprocessor is advanced lazily, only when the host looks (a read, or the end of a host
//! operation), and in bulk: a stretch of active cycles copies its bits in 64-bit chunks from
//! a look-ahead buffer the bank fills in batches ([`LaneBank::fill_words`]); a gated stretch
//! is one addition. Events are priced when the cycles run, not when the look-ahead is filled,
//! so the ledger is exact at every host-visible instant.
//!
//! # Energy
//!
//! Every event is priced from the hardware file into [`Ledger`] entries ([`CoprocPrices`]);
//! a missing energy number is an error when the file loads, never a zero. The host's own cycles
//! are priced at `host.energy_per_cycle_j` (compute, bus wait) and
//! `host.stall_energy_per_cycle_j` (stall).

use super::bitring::{copy_bits, get_bits};
use super::clock::{ClockRatio, gcd};
use super::prices::{CoprocPrices, LaneKind};
use crate::chip::bank::LaneBank;
use crate::chip::ledger::{Entry, Ledger};
use crate::chip::vcd::VcdRecorder;
use crate::error::{Error, Result};
use crate::hw::{HwModel, KeepP, OperatingPointSpec};
use serde::Serialize;

use super::factory::DEFAULT_KEEP_P;

/// Largest look-ahead batch of lane bits, bits (the batch is rounded up to whole cycles and
/// whole 64-bit words; one cycle of 4096 lanes already takes 4096 bits).
const LOOKAHEAD_BITS: usize = 8192;

/// The keep probability a model runs at: `keep_p` if given, else the PCMOS file's own
/// (target_p, or p at its vdd_v), else [`DEFAULT_KEEP_P`].
pub fn resolve_keep_p(model: &HwModel, keep_p: Option<KeepP>) -> Result<f64> {
    if let Some(p) = keep_p {
        // Any p in (0, 1] is a keep p (`KeepP`); whether this generator makes it is the model's.
        crate::hw::check_keep_for(&model.mask_generator, "keep", p.get()).map_err(Error::into_unservable)?;
        return Ok(p.get());
    }
    Ok(match model.mask_generator.pcmos() {
        Some(pc) => match pc.operating_point {
            OperatingPointSpec::TargetP(p) => p,
            OperatingPointSpec::Vdd(v) => pc.p_at_vdd(v),
        },
        None => DEFAULT_KEEP_P,
    })
}

/// Counters of one run of the bit supply (software or coprocessor).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct SupplyStats {
    /// Bits the host has taken (`take_bits`), bits.
    pub bits_consumed: u64,
    /// Bits the lanes (or the software RNG) produced, kept or discarded, bits.
    pub bits_produced: u64,
    /// Bits produced while the FIFO was full and the clock not gated, then dropped, bits.
    pub bits_discarded: u64,
    /// Bits in the FIFO and the word register now, bits.
    pub bits_in_fifo: u64,
    /// Bits transferred to the host but not yet taken (the rest of its last word), bits.
    pub bits_held_by_host: u64,
    /// Coprocessor cycles with the lanes evaluating into the FIFO, cycles.
    pub coproc_cycles_active: u64,
    /// Coprocessor cycles clock-gated by a full FIFO, cycles.
    pub coproc_cycles_gated: u64,
    /// Coprocessor cycles evaluated into a full FIFO (bits discarded), cycles.
    pub coproc_cycles_discarded: u64,
    /// Words written into the FIFO, words.
    pub fifo_words_written: u64,
    /// Words read out of the FIFO (bus transfers), words.
    pub fifo_words_read: u64,
    /// Most words the FIFO has held, words.
    pub fifo_max_words: u64,
    /// Host cycles stalled on an empty FIFO, host cycles.
    pub stall_cycles: u64,
    /// Number of stalls (reads that found the FIFO empty).
    pub stall_events: u64,
    /// Host cycles occupied by bus transfers, host cycles.
    pub bus_wait_cycles: u64,
}

/// The cycle-level coprocessor: lanes, word register, FIFO, bus side. The host side is in
/// [`Soc`], which owns the ledger and calls into this.
pub struct Coprocessor {
    bank: Box<dyn LaneBank>,
    prices: CoprocPrices,
    pub(super) ratio: ClockRatio,
    lanes: u64,
    word_bits: u64,
    depth_words: u64,
    /// Words a cycle completes at most: 1 for L ≤ W, L/W for L > W.
    words_per_cycle: u64,
    gating: bool,
    pub(super) bus_latency_cycles: u64,
    /// Coprocessor cycles elapsed (active + gated + discarded).
    pub(super) cycles: u64,
    // Look-ahead of lane bits from the bank, cycle-major, `pend_cycles` cycles.
    pend: Vec<u64>,
    pend_cycles: u64,
    pend_pos: u64,
    /// For static activity: rising transitions of cycles 0..t of the look-ahead at index t.
    rise_prefix: Vec<u64>,
    /// The lanes' outputs in the cycle before the look-ahead (static activity), bits.
    prev_cycle: Vec<u64>,
    lfsr_steps_per_bit: u64,
    // FIFO + word register + the host's current word, as a bit queue in a ring.
    pub(super) ring: Vec<u64>,
    pub(super) ring_mask: usize,
    /// Bits pushed into the word register / FIFO (global count).
    pub(super) bits_in: u64,
    /// Bits popped off the FIFO by the bus (a multiple of W).
    pub(super) bits_out: u64,
    pub(super) stats: SupplyStats,
    pub(super) trace: Option<Box<VcdRecorder>>,
}

impl std::fmt::Debug for Coprocessor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Coprocessor")
            .field("lanes", &self.lanes)
            .field("word_bits", &self.word_bits)
            .field("depth_words", &self.depth_words)
            .field("cycles", &self.cycles)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl Coprocessor {
    /// A coprocessor of `model`'s shape (lanes, FIFO, bus) around `bank`, priced by `prices`
    /// and clocked at the clock they are priced at (`prices.clock_hz`: the effective clock of a
    /// PCMOS operating point). The bank must have `mask_generator.lanes` lanes.
    pub fn new(model: &HwModel, bank: Box<dyn LaneBank>, prices: CoprocPrices) -> Result<Self> {
        let c = model.mask_generator.coproc().ok_or_else(|| {
            Error::bad_input("field `mask_generator.kind`: `software` has no coprocessor to model")
        })?;
        let bus = &c.bus;
        // Lanes and bus width are valid (the model was checked when it loaded): L divides W
        // or is a multiple of it.
        let lanes = u64::from(c.lanes);
        if bank.lanes() as u64 != lanes {
            return Err(Error::internal(format!(
                "lane bank has {} lanes, mask_generator.lanes is {lanes}",
                bank.lanes()
            )));
        }
        let word_bits = u64::from(bus.width_bits);
        let depth_words = u64::from(c.fifo_depth_words);
        let words_per_cycle = (lanes / word_bits).max(1);
        if depth_words < words_per_cycle {
            return Err(Error::bad_input(format!(
                "field `mask_generator.fifo_depth_words`: value {depth_words} is below the {words_per_cycle} words one cycle of {lanes} lanes completes; valid: ≥ {words_per_cycle}"
            )));
        }
        let ratio = ClockRatio::new(prices.clock_hz, model.host.clock_hz)?;
        let gating = c.clock_gating;
        // Look-ahead: whole cycles in whole words; lcm(L, 64) bits is the smallest such batch.
        let l = lanes as usize;
        let unit_bits = l / gcd(l as u128, 64) as usize * 64;
        let batch_bits = unit_bits * (LOOKAHEAD_BITS / unit_bits).max(1);
        let pend_cycles = (batch_bits / l) as u64;
        // The ring holds the FIFO, the word register and the host's word, at most
        // (D + 2)·W bits; it starts small and grows on demand (a deep FIFO that never fills
        // costs no memory).
        let need_bits = (depth_words + 2) * word_bits + 64;
        let ring_words = need_bits.div_ceil(64).next_power_of_two().min(1024) as usize;
        Ok(Coprocessor {
            bank,
            ratio,
            lanes,
            word_bits,
            depth_words,
            words_per_cycle,
            gating,
            bus_latency_cycles: bus.latency_cycles as u64,
            cycles: 0,
            pend: vec![0; batch_bits / 64],
            pend_cycles,
            pend_pos: pend_cycles,
            rise_prefix: if prices.static_activity {
                vec![0; pend_cycles as usize + 1]
            } else {
                Vec::new()
            },
            prev_cycle: vec![0; l.div_ceil(64)],
            lfsr_steps_per_bit: prices.lfsr_steps_per_bit,
            prices,
            ring: vec![0; ring_words],
            ring_mask: ring_words - 1,
            bits_in: 0,
            bits_out: 0,
            stats: SupplyStats::default(),
            trace: None,
        })
    }

    /// Number of lanes L.
    pub fn lanes(&self) -> u64 {
        self.lanes
    }

    /// Bus / FIFO word width W, bits.
    pub fn word_bits(&self) -> u64 {
        self.word_bits
    }

    /// FIFO depth D, words.
    pub fn depth_words(&self) -> u64 {
        self.depth_words
    }

    /// The exact clock ratio f_c / f_h.
    pub fn clock_ratio(&self) -> ClockRatio {
        self.ratio
    }

    /// The clock the coprocessor runs at, f_c, Hz (`mask_generator.clock_hz`, or the PCMOS
    /// operating point's effective clock min(clock_hz, f_max(Vdd))).
    pub fn clock_hz(&self) -> f64 {
        self.prices.clock_hz
    }

    /// The prices in use.
    pub fn prices(&self) -> &CoprocPrices {
        &self.prices
    }

    /// Coprocessor cycles elapsed.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// Words in the FIFO now (not counting the partial word register).
    #[inline]
    pub fn fifo_words(&self) -> u64 {
        (self.bits_in - self.bits_out) / self.word_bits
    }

    /// Whether the next cycle is blocked by a full FIFO.
    #[inline]
    fn blocked(&self) -> bool {
        self.depth_words - self.fifo_words() < self.words_per_cycle
    }

    /// Active cycles the lanes can run before the FIFO blocks them (from an unblocked state).
    #[inline]
    fn cycles_until_blocked(&self) -> u64 {
        let free = self.depth_words - self.fifo_words();
        if self.lanes <= self.word_bits {
            let reg_cycles = (self.bits_in % self.word_bits) / self.lanes;
            free * (self.word_bits / self.lanes) - reg_cycles
        } else {
            free / self.words_per_cycle
        }
    }

    /// Active cycles from now until the next word is complete (FIFO not blocked).
    #[inline]
    pub(super) fn cycles_to_next_word(&self) -> u64 {
        if self.lanes <= self.word_bits {
            (self.word_bits - self.bits_in % self.word_bits) / self.lanes
        } else {
            1
        }
    }

    /// Refill the look-ahead from the bank; for static activity, count rising transitions.
    fn refill(&mut self) -> Result<()> {
        let ev = self.bank.fill_words(&mut self.pend);
        let evals = self.pend_cycles * self.lanes;
        if ev.evaluations != evals {
            return Err(Error::internal(format!(
                "lane bank reported {} evaluations for {evals} lane-cycles",
                ev.evaluations
            )));
        }
        if self.prices.kind == LaneKind::Lfsr {
            if !ev.lfsr_steps.is_multiple_of(evals) {
                return Err(Error::internal(format!(
                    "LFSR bank reported {} steps for {evals} mask bits (not a whole number per bit)",
                    ev.lfsr_steps
                )));
            }
            let spb = ev.lfsr_steps / evals;
            if self.lfsr_steps_per_bit == 0 {
                self.lfsr_steps_per_bit = spb;
            } else if self.lfsr_steps_per_bit != spb {
                return Err(Error::internal(format!(
                    "LFSR bank reported {spb} steps per mask bit, priced at {}",
                    self.lfsr_steps_per_bit
                )));
            }
        }
        if self.prices.static_activity {
            let l = self.lanes;
            let mut acc = 0u64;
            self.rise_prefix[0] = 0;
            for t in 0..self.pend_cycles {
                let mut k = 0u64;
                let mut j = 0usize;
                while k < l {
                    let len = (l - k).min(64) as u32;
                    let cur = get_bits(&self.pend, usize::MAX, t * l + k, len);
                    acc += (cur & !self.prev_cycle[j]).count_ones() as u64;
                    self.prev_cycle[j] = cur;
                    k += len as u64;
                    j += 1;
                }
                self.rise_prefix[t as usize + 1] = acc;
            }
            // Banks that count transitions themselves (same convention: outputs start at 0)
            // must agree with the count that prices the cycles; 0 means "not counted".
            if ev.rising_transitions != 0 && ev.rising_transitions != acc {
                return Err(Error::internal(format!(
                    "lane bank reported {} rising transitions in a batch where the coprocessor counts {acc}",
                    ev.rising_transitions
                )));
            }
        }
        self.pend_pos = 0;
        Ok(())
    }

    /// Grow the ring so that it holds every live bit up to global bit `upto`. Live bits start
    /// at the host's current word at the earliest: `bits_out − W`.
    fn ensure_ring(&mut self, upto: u64) {
        let lo_word = self.bits_out.saturating_sub(self.word_bits) / 64;
        let hi_word = upto.div_ceil(64);
        let live = (hi_word - lo_word) as usize;
        if live <= self.ring.len() {
            return;
        }
        let new_len = live.next_power_of_two();
        let mut ring = vec![0u64; new_len];
        let new_mask = new_len - 1;
        // Global word g lives at g mod len in either ring; copy the live ones across.
        for g in lo_word..self.bits_in.div_ceil(64) {
            ring[g as usize & new_mask] = self.ring[g as usize & self.ring_mask];
        }
        self.ring = ring;
        self.ring_mask = new_mask;
    }

    /// Price `k` evaluating cycles (lanes on) with `rising` output 0→1 transitions.
    #[inline]
    fn charge_evaluations(&self, led: &mut Ledger, k: u64, rising: u64) {
        let evals = k * self.lanes;
        let p = &self.prices;
        match p.kind {
            LaneKind::Pcmos => {
                let priced = if p.static_activity { rising } else { evals };
                led.add(Entry::SwitchEval, evals, priced as f64 * p.switch_energy_j);
                led.add(Entry::Latch, evals, evals as f64 * p.latch_energy_j);
                led.add(
                    Entry::NoiseSource,
                    k,
                    k as f64 * p.noise_source_energy_per_cycle_j,
                );
            }
            LaneKind::Lfsr => {
                let steps = evals * self.lfsr_steps_per_bit;
                led.add(Entry::LfsrStep, steps, steps as f64 * p.lfsr_step_energy_j);
                led.add(Entry::Comparator, evals, evals as f64 * p.comparator_energy_j);
            }
        }
    }

    /// Run `m` evaluating cycles, taking their bits from the look-ahead; `keep` pushes them
    /// into the FIFO (the caller guarantees room), otherwise they are discarded.
    fn run_evaluating(&mut self, led: &mut Ledger, m: u64, keep: bool) -> Result<()> {
        let mut left = m;
        while left > 0 {
            if self.pend_pos == self.pend_cycles {
                self.refill()?;
            }
            let k = left.min(self.pend_cycles - self.pend_pos);
            let rising = if self.prices.static_activity {
                self.rise_prefix[(self.pend_pos + k) as usize] - self.rise_prefix[self.pend_pos as usize]
            } else {
                0
            };
            let nbits = k * self.lanes;
            if keep {
                self.ensure_ring(self.bits_in + nbits);
                let words_before = self.bits_in / self.word_bits;
                copy_bits(
                    &self.pend,
                    usize::MAX,
                    self.pend_pos * self.lanes,
                    &mut self.ring,
                    self.ring_mask,
                    self.bits_in,
                    nbits,
                );
                self.bits_in += nbits;
                let written = self.bits_in / self.word_bits - words_before;
                led.add(
                    Entry::FifoWrite,
                    written,
                    written as f64 * self.prices.fifo_write_energy_j,
                );
                self.stats.fifo_words_written += written;
                self.stats.coproc_cycles_active += k;
                self.stats.fifo_max_words = self.stats.fifo_max_words.max(self.fifo_words());
            } else {
                led.add(Entry::DiscardedBits, nbits, 0.0);
                self.stats.bits_discarded += nbits;
                self.stats.coproc_cycles_discarded += k;
            }
            self.charge_evaluations(led, k, rising);
            self.stats.bits_produced += nbits;
            self.pend_pos += k;
            left -= k;
        }
        Ok(())
    }

    /// Run the coprocessor up to coprocessor cycle `target` (no host action in between).
    pub(super) fn advance_to(&mut self, led: &mut Ledger, target: u64) -> Result<()> {
        if target <= self.cycles {
            return Ok(());
        }
        if self.trace.is_some() {
            while self.cycles < target {
                self.step_traced(led)?;
            }
            return Ok(());
        }
        let total = target - self.cycles;
        while self.cycles < target {
            let remaining = target - self.cycles;
            if self.blocked() {
                if self.gating {
                    led.add(Entry::ClockGated, remaining, 0.0);
                    self.stats.coproc_cycles_gated += remaining;
                } else {
                    self.run_evaluating(led, remaining, false)?;
                }
                self.cycles = target;
            } else {
                let m = remaining.min(self.cycles_until_blocked());
                self.run_evaluating(led, m, true)?;
                self.cycles += m;
            }
        }
        led.add(
            Entry::CoprocLeakage,
            total,
            total as f64 * self.prices.leakage_energy_per_cycle_j,
        );
        Ok(())
    }

    /// One cycle, recorded into the VCD trace.
    fn step_traced(&mut self, led: &mut Ledger) -> Result<()> {
        let blocked = self.blocked();
        let words_before = self.bits_in / self.word_bits;
        let lane_bits = if blocked && self.gating {
            None
        } else {
            if self.pend_pos == self.pend_cycles {
                self.refill()?;
            }
            let shown = self.lanes.min(8) as u32;
            Some(get_bits(&self.pend, usize::MAX, self.pend_pos * self.lanes, shown) as u8)
        };
        if blocked {
            if self.gating {
                led.add(Entry::ClockGated, 1, 0.0);
                self.stats.coproc_cycles_gated += 1;
            } else {
                self.run_evaluating(led, 1, false)?;
            }
        } else {
            self.run_evaluating(led, 1, true)?;
        }
        self.cycles += 1;
        led.add(Entry::CoprocLeakage, 1, self.prices.leakage_energy_per_cycle_j);
        let pushed = self.bits_in / self.word_bits - words_before;
        let c = self.cycles;
        if let Some(tr) = self.trace.as_mut() {
            tr.coproc_cycle(c, lane_bits, pushed as u32, blocked);
        }
        Ok(())
    }

    /// Pop one word for the bus (FIFO must hold one).
    pub(super) fn pop_word(&mut self, led: &mut Ledger) {
        debug_assert!(self.fifo_words() > 0);
        self.bits_out += self.word_bits;
        led.add(Entry::FifoRead, 1, self.prices.fifo_read_energy_j);
        led.add(Entry::BusTransfer, 1, self.prices.bus_transfer_energy_j);
        self.stats.fifo_words_read += 1;
    }
}
