//! The cycle-level coprocessor and the host's view of it (docs/design.md §4).
//!
//! # What is modelled
//!
//! L lanes (a [`LaneBank`]) run at the coprocessor clock f_c and emit L bits per cycle into a
//! word register of the bus width W; each full word enters an output FIFO of depth D words.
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
//! a missing energy number is an error at construction, never a zero. The host's own cycles
//! are priced at `host.energy_per_cycle_j` (compute, bus wait) and
//! `host.stall_energy_per_cycle_j` (stall).
//!
//! # Software baseline
//!
//! For kind `software` (and for the baseline β of every EPP comparison) there is no
//! coprocessor: the host makes each mask bit itself, costing `software_rng.cycles_per_bit`
//! host cycles at `software_rng.energy_per_cycle_j` ([`Entry::HostSoftwareRng`]); the bit
//! values come from [`BernoulliWords`]. Fractional cycles per bit are charged so that the
//! first b bits have cost ⌈b·cycles_per_bit⌉ cycles in all (no drift, integer time).

use super::clock::{ClockRatio, gcd};
use crate::chip::bank::LaneBank;
use crate::chip::ledger::{Entry, Ledger};
use crate::chip::switch::OperatingPoint;
use crate::chip::vcd::VcdRecorder;
use crate::error::{Error, Result};
use crate::hw::{Activity, GenKind, HwModel};
use crate::rng::bernoulli::{BernoulliWords, DEFAULT_PRECISION_BITS};
use serde::Serialize;

/// Keep probability used when neither the command line nor the hardware file fixes one
/// (kinds `software` and `lfsr` carry no p of their own): 0.8, inside the paper's dropout
/// range 0.5 … 1.
pub const DEFAULT_KEEP_P: f64 = 0.8;

/// Largest look-ahead batch of lane bits, bits (the batch is rounded up to whole cycles and
/// whole 64-bit words; one cycle of 4096 lanes already takes 4096 bits).
const LOOKAHEAD_BITS: usize = 8192;

// ---------------------------------------------------------------------------------------
// Bit-queue helpers. Positions are global bit indices; a ring is indexed modulo its length
// (a power of two, `mask` = words − 1); a linear buffer uses `mask = usize::MAX`.

#[inline]
fn low_mask(len: u32) -> u64 {
    if len >= 64 { u64::MAX } else { (1u64 << len) - 1 }
}

/// Read `len` (1..=64) bits at bit `pos`.
#[inline]
fn get_bits(words: &[u64], mask: usize, pos: u64, len: u32) -> u64 {
    let w = (pos / 64) as usize;
    let off = (pos % 64) as u32;
    let mut v = words[w & mask] >> off;
    if off != 0 && off + len > 64 {
        v |= words[(w + 1) & mask] << (64 - off);
    }
    v & low_mask(len)
}

/// Write the low `len` (1..=64) bits of `v` at bit `pos`, leaving other bits unchanged.
#[inline]
fn put_bits(words: &mut [u64], mask: usize, pos: u64, len: u32, v: u64) {
    let w = (pos / 64) as usize;
    let off = (pos % 64) as u32;
    let m = low_mask(len);
    let v = v & m;
    let i = w & mask;
    words[i] = (words[i] & !(m << off)) | (v << off);
    if off != 0 && off + len > 64 {
        let j = (w + 1) & mask;
        let hi = off + len - 64;
        words[j] = (words[j] & !low_mask(hi)) | (v >> (64 - off));
    }
}

/// Copy `n` bits from `src` at `sp` to `dst` at `dp`.
#[inline]
fn copy_bits(src: &[u64], smask: usize, sp: u64, dst: &mut [u64], dmask: usize, dp: u64, n: u64) {
    let mut done = 0u64;
    // Fast path: both sides word-aligned.
    if sp.is_multiple_of(64) && dp.is_multiple_of(64) {
        while n - done >= 64 {
            let s = ((sp + done) / 64) as usize & smask;
            let d = ((dp + done) / 64) as usize & dmask;
            dst[d] = src[s];
            done += 64;
        }
    }
    while done < n {
        let len = (n - done).min(64) as u32;
        let v = get_bits(src, smask, sp + done, len);
        put_bits(dst, dmask, dp + done, len, v);
        done += len as u64;
    }
}

/// What kind of lanes the prices are for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneKind {
    /// PCMOS switches: switched capacitance, latch, noise source.
    Pcmos,
    /// LFSR + comparator lanes.
    Lfsr,
}

/// The price of every coprocessor event, J (from the hardware file and the operating point).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoprocPrices {
    pub kind: LaneKind,
    /// PCMOS: C·Vdd², J, drawn per evaluation (`dynamic`) or per 0→1 output transition
    /// (`static`). Unused for LFSR lanes.
    pub switch_energy_j: f64,
    /// PCMOS activity model: true = static (priced per rising transition).
    pub static_activity: bool,
    /// PCMOS sampling latch, J per evaluation.
    pub latch_energy_j: f64,
    /// PCMOS noise source, J per active coprocessor cycle (power / f_c).
    pub noise_source_energy_per_cycle_j: f64,
    /// LFSR, J per single-bit step.
    pub lfsr_step_energy_j: f64,
    /// LFSR single-bit steps per mask bit (from the bank's event counts when 0).
    pub lfsr_steps_per_bit: u64,
    /// LFSR comparator, J per comparison (one per mask bit).
    pub comparator_energy_j: f64,
    /// FIFO, J per word written.
    pub fifo_write_energy_j: f64,
    /// FIFO, J per word read.
    pub fifo_read_energy_j: f64,
    /// Bus, J per transfer (one word).
    pub bus_transfer_energy_j: f64,
    /// Leakage of the whole coprocessor, J per coprocessor cycle (power / f_c).
    pub leakage_energy_per_cycle_j: f64,
}

fn need<T: Copy>(v: Option<T>, path: &str) -> Result<T> {
    v.ok_or_else(|| {
        Error::bad_input(format!(
            "field `{path}`: required by the coprocessor model (a missing energy number is never taken as zero)"
        ))
    })
}

fn energy(path: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Error::out_of_range(path, v, "a finite energy ≥ 0 J"))
    }
}

impl CoprocPrices {
    /// Prices of `model`'s coprocessor; `op` is the PCMOS operating point (required for
    /// kind `pcmos`, ignored for LFSR lanes). Errors for kind `software` and for any missing
    /// number.
    pub fn from_model(model: &HwModel, op: Option<&OperatingPoint>) -> Result<CoprocPrices> {
        let g = &model.mask_generator;
        let bus = model
            .bus
            .as_ref()
            .ok_or_else(|| Error::bad_input("field `bus`: required by the coprocessor model"))?;
        let f_c = need(g.clock_hz, "mask_generator.clock_hz")?;
        let leak = need(g.leakage_power_w, "mask_generator.leakage_power_w")?;
        let mut p = CoprocPrices {
            kind: LaneKind::Pcmos,
            switch_energy_j: 0.0,
            static_activity: false,
            latch_energy_j: 0.0,
            noise_source_energy_per_cycle_j: 0.0,
            lfsr_step_energy_j: 0.0,
            lfsr_steps_per_bit: 0,
            comparator_energy_j: 0.0,
            fifo_write_energy_j: energy(
                "mask_generator.fifo_write_energy_j",
                need(g.fifo_write_energy_j, "mask_generator.fifo_write_energy_j")?,
            )?,
            fifo_read_energy_j: energy(
                "mask_generator.fifo_read_energy_j",
                need(g.fifo_read_energy_j, "mask_generator.fifo_read_energy_j")?,
            )?,
            bus_transfer_energy_j: energy("bus.energy_per_transfer_j", bus.energy_per_transfer_j)?,
            leakage_energy_per_cycle_j: energy("mask_generator.leakage_power_w", leak / f_c)?,
        };
        match g.kind {
            GenKind::Software => {
                return Err(Error::bad_input(
                    "field `mask_generator.kind`: `software` has no coprocessor to model",
                ));
            }
            GenKind::Pcmos => {
                let op =
                    op.ok_or_else(|| Error::internal("PCMOS prices need the resolved operating point"))?;
                p.kind = LaneKind::Pcmos;
                p.switch_energy_j = energy("mask_generator.pcmos (C·Vdd²)", op.charge_energy_j)?;
                p.static_activity = op.activity == Activity::Static;
                p.latch_energy_j = energy("mask_generator.pcmos.latch_energy_j", op.latch_energy_j)?;
                p.noise_source_energy_per_cycle_j = energy(
                    "mask_generator.pcmos.noise_source_power_w",
                    op.noise_source_power_w / f_c,
                )?;
            }
            GenKind::Lfsr => {
                let l = g.lfsr.as_ref().ok_or_else(|| {
                    Error::bad_input("field `mask_generator.lfsr`: required for kind `lfsr`")
                })?;
                p.kind = LaneKind::Lfsr;
                p.lfsr_step_energy_j = energy("mask_generator.lfsr.energy_per_step_j", l.energy_per_step_j)?;
                p.comparator_energy_j =
                    energy("mask_generator.lfsr.comparator_energy_j", l.comparator_energy_j)?;
                // 0: taken from the bank's own event counts (its steps per mask bit).
                p.lfsr_steps_per_bit = 0;
            }
        }
        Ok(p)
    }
}

/// The keep probability a model runs at: `keep_p` if given, else the PCMOS file's own
/// (target_p, or p at its vdd_v), else [`DEFAULT_KEEP_P`].
pub fn resolve_keep_p(model: &HwModel, keep_p: Option<f64>) -> Result<f64> {
    if let Some(p) = keep_p {
        crate::hw::check_keep_for(&model.mask_generator, "--keep", p).map_err(Error::into_unservable)?;
        return Ok(p);
    }
    if let (GenKind::Pcmos, Some(pc)) = (model.mask_generator.kind, &model.mask_generator.pcmos) {
        return Ok(match (pc.target_p, pc.vdd_v) {
            (Some(p), _) => p,
            (None, Some(v)) => crate::physics::p_for_vdd(v, pc.sigma_v()),
            (None, None) => {
                return Err(Error::bad_input(
                    "fields `mask_generator.pcmos.vdd_v` / `target_p`: one of them is required",
                ));
            }
        });
    }
    Ok(DEFAULT_KEEP_P)
}

// ---------------------------------------------------------------------------------------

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
    ratio: ClockRatio,
    lanes: u64,
    word_bits: u64,
    depth_words: u64,
    /// Words a cycle completes at most: 1 for L ≤ W, L/W for L > W.
    words_per_cycle: u64,
    gating: bool,
    bus_latency_cycles: u64,
    /// Coprocessor cycles elapsed (active + gated + discarded).
    cycles: u64,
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
    ring: Vec<u64>,
    ring_mask: usize,
    /// Bits pushed into the word register / FIFO (global count).
    bits_in: u64,
    /// Bits popped off the FIFO by the bus (a multiple of W).
    bits_out: u64,
    stats: SupplyStats,
    trace: Option<Box<VcdRecorder>>,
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
    /// A coprocessor of `model`'s shape (lanes, clock, FIFO, bus) around `bank`, priced by
    /// `prices`. The bank must have `mask_generator.lanes` lanes.
    pub fn new(model: &HwModel, bank: Box<dyn LaneBank>, prices: CoprocPrices) -> Result<Self> {
        let g = &model.mask_generator;
        let bus = model
            .bus
            .as_ref()
            .ok_or_else(|| Error::bad_input("field `bus`: required by the coprocessor model"))?;
        let lanes = need(g.lanes, "mask_generator.lanes")? as u64;
        if bank.lanes() as u64 != lanes {
            return Err(Error::internal(format!(
                "lane bank has {} lanes, mask_generator.lanes is {lanes}",
                bank.lanes()
            )));
        }
        let word_bits = bus.width_bits as u64;
        if lanes == 0 || !(word_bits.is_multiple_of(lanes) || lanes.is_multiple_of(word_bits)) {
            return Err(Error::out_of_range(
                "mask_generator.lanes",
                lanes,
                &format!("a divisor or multiple of bus.width_bits = {word_bits}"),
            ));
        }
        let depth_words = need(g.fifo_depth_words, "mask_generator.fifo_depth_words")? as u64;
        let words_per_cycle = (lanes / word_bits).max(1);
        if depth_words < words_per_cycle {
            return Err(Error::bad_input(format!(
                "field `mask_generator.fifo_depth_words`: value {depth_words} is below the {words_per_cycle} words one cycle of {lanes} lanes completes; valid: ≥ {words_per_cycle}"
            )));
        }
        let ratio = ClockRatio::new(need(g.clock_hz, "mask_generator.clock_hz")?, model.host.clock_hz)?;
        let gating = need(g.clock_gating, "mask_generator.clock_gating")?;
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
    fn cycles_to_next_word(&self) -> u64 {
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
    fn advance_to(&mut self, led: &mut Ledger, target: u64) -> Result<()> {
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
    fn pop_word(&mut self, led: &mut Ledger) {
        debug_assert!(self.fifo_words() > 0);
        self.bits_out += self.word_bits;
        led.add(Entry::FifoRead, 1, self.prices.fifo_read_energy_j);
        led.add(Entry::BusTransfer, 1, self.prices.bus_transfer_energy_j);
        self.stats.fifo_words_read += 1;
    }
}

// ---------------------------------------------------------------------------------------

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
    pub fn new(model: &HwModel, keep_p: Option<f64>, seed: u64) -> Result<Soc> {
        let p = resolve_keep_p(model, keep_p)?;
        match model.mask_generator.kind {
            GenKind::Software => Soc::software(model, p, seed),
            GenKind::Lfsr => {
                // An LFSR has no p of its own: run it at the resolved keep p.
                let bank = crate::chip::factory::build_bank(model, Some(p), seed)?;
                Soc::with_bank(model, bank, CoprocPrices::from_model(model, None)?, p)
            }
            GenKind::Pcmos => {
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
        Ok(Soc {
            ledger: Ledger::new(1.0 / h.clock_hz),
            energy_per_cycle_j: energy("host.energy_per_cycle_j", h.energy_per_cycle_j)?,
            stall_energy_per_cycle_j: energy("host.stall_energy_per_cycle_j", h.stall_energy_per_cycle_j)?,
            keep_p,
            host_pos: 0,
            supply: Supply::Software(Box::new(SoftwareRng {
                rng,
                cycles_per_bit: h.software_rng.cycles_per_bit,
                energy_per_cycle_j: energy(
                    "host.software_rng.energy_per_cycle_j",
                    h.software_rng.energy_per_cycle_j,
                )?,
                buf: vec![0; 64],
                buf_pos: 64 * 64,
                bits_made: 0,
                cycles_charged: 0,
            })),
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
        let h = &model.host;
        let cop = Coprocessor::new(model, bank, prices)?;
        Ok(Soc {
            ledger: Ledger::new(1.0 / h.clock_hz),
            energy_per_cycle_j: energy("host.energy_per_cycle_j", h.energy_per_cycle_j)?,
            stall_energy_per_cycle_j: energy("host.stall_energy_per_cycle_j", h.stall_energy_per_cycle_j)?,
            keep_p,
            host_pos: 0,
            supply: Supply::Hardware(Box::new(cop)),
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
            Supply::Software(_) => Err(Error::bad_input(
                "--vcd: kind `software` has no coprocessor to trace",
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

#[cfg(test)]
mod tests {
    use super::*;

    /// copy_bits between a ring and a linear buffer agrees with a bit-by-bit copy at every
    /// offset and length, across the ring's wrap.
    #[test]
    fn copy_bits_matches_bitwise_copy() {
        let mut x = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let src: Vec<u64> = (0..8).map(|_| next()).collect();
        let bit = |w: &[u64], mask: usize, k: u64| (w[(k / 64) as usize & mask] >> (k % 64)) & 1;
        for sp in [0u64, 1, 63, 64, 100, 333, 500] {
            for dp in [0u64, 5, 64, 127, 200] {
                for n in [0u64, 1, 7, 63, 64, 65, 130, 200] {
                    let mut dst = vec![0u64; 8];
                    for w in dst.iter_mut() {
                        *w = next();
                    }
                    let before = dst.clone();
                    copy_bits(&src, 7, sp, &mut dst, usize::MAX, dp, n);
                    for k in 0..(dst.len() as u64 * 64) {
                        let want = if k >= dp && k < dp + n {
                            bit(&src, 7, sp + (k - dp))
                        } else {
                            bit(&before, usize::MAX, k)
                        };
                        assert_eq!(bit(&dst, usize::MAX, k), want, "sp {sp} dp {dp} n {n} k {k}");
                    }
                }
            }
        }
    }

    #[test]
    fn clock_ratio_reduces_and_rounds_up() {
        let r = ClockRatio::new(100e6, 206e6).unwrap();
        assert_eq!((r.num, r.den), (50, 103));
        // host_cycle_of is the inverse of coproc_cycles_by: the first n with ⌊n·num/den⌋ ≥ c.
        for c in 0..500u64 {
            let n = r.host_cycle_of(c);
            assert!(r.coproc_cycles_by(n) >= c);
            assert!(n == 0 || r.coproc_cycles_by(n - 1) < c);
        }
        assert!(ClockRatio::new(0.0, 1.0).is_err());
        assert!(ClockRatio::new(1.0, f64::NAN).is_err());
    }
}
