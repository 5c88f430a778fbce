//! VCD waveforms (IEEE 1364 value change dump) of a coprocessor run, for GTKWave.
//!
//! A [`VcdRecorder`] is handed to [`crate::chip::coprocessor::Soc::start_trace`]; the coprocessor
//! then runs cycle by cycle and reports each cycle, each host stall and each bus transfer.
//! [`VcdRecorder::to_vcd`] writes the dump with `$timescale 1ps`.
//!
//! Signals (module `psoc`): `host_clk`, `cop_clk` (free-running coprocessor clock), `gated`
//! (the lanes' clock is gated, or with gating off their bits are discarded, because the FIFO
//! is full), `stall` (the host waits on an empty FIFO), `bus_valid` (a bus transfer is in
//! flight: for `latency_cycles` host cycles, or half a host cycle when the latency is 0; it
//! stays high through back-to-back transfers),
//! `fifo_level` (words in the FIFO), `lane0` … `lane7` (the outputs of the first lanes,
//! changing at the clock edge that ends the cycle which produced them).
//!
//! Time. Both clocks are placed exactly on one integer tick base: with f_c/f_h = num/den, a
//! tick is T_h/(2·num), so a host half-period is `num` ticks and a coprocessor half-period
//! `den` ticks. Ticks are converted to picoseconds by rounding, which keeps the order of
//! events (events at one picosecond are merged and only their net change is written).

use crate::chip::clock::ClockRatio;
use std::fmt::Write as _;

/// Largest number of coprocessor cycles a recorder keeps (memory bound of a trace).
pub const MAX_TRACE_CYCLES: u64 = 250_000;

#[derive(Debug, Clone, Copy)]
struct CopRec {
    /// 1-based index of the coprocessor cycle.
    cycle: u64,
    /// Outputs of the first lanes in this cycle (None when gated: outputs hold).
    lanes: Option<u8>,
    /// Words this cycle pushed into the FIFO.
    pushed: u32,
    /// The cycle was blocked by a full FIFO.
    blocked: bool,
}

/// Records a coprocessor run for a VCD dump.
#[derive(Debug, Clone)]
pub struct VcdRecorder {
    lanes_shown: u32,
    fifo_depth_words: u64,
    ratio: ClockRatio,
    host_hz: f64,
    cycles: Vec<CopRec>,
    /// (from, to) host cycles of each stall.
    stalls: Vec<(u64, u64)>,
    /// (host cycle, latency cycles) of each transfer (each pops one FIFO word).
    transfers: Vec<(u64, u64)>,
    truncated: bool,
}

/// What happened at one tick.
#[derive(Debug, Clone, Copy)]
enum Ev {
    Lanes(u8),
    Fifo(i64),
    Gated(bool),
    Stall(bool),
    Bus(i64),
}

impl VcdRecorder {
    /// A recorder for a coprocessor of `lanes` lanes, FIFO depth `fifo_depth_words`, clock
    /// ratio `ratio` (f_c/f_h) and host clock `host_hz`.
    pub fn new(lanes: u64, fifo_depth_words: u64, ratio: ClockRatio, host_hz: f64) -> Self {
        VcdRecorder {
            lanes_shown: lanes.min(8) as u32,
            fifo_depth_words,
            ratio,
            host_hz,
            cycles: Vec::new(),
            stalls: Vec::new(),
            transfers: Vec::new(),
            truncated: false,
        }
    }

    /// Whether the run outgrew [`MAX_TRACE_CYCLES`] and later cycles were not recorded.
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    /// Coprocessor cycle `cycle` (1-based) ran: lane outputs (None if gated), words pushed,
    /// and whether it was blocked by a full FIFO.
    pub fn coproc_cycle(&mut self, cycle: u64, lanes: Option<u8>, pushed: u32, blocked: bool) {
        if self.cycles.len() as u64 >= MAX_TRACE_CYCLES {
            self.truncated = true;
            return;
        }
        self.cycles.push(CopRec {
            cycle,
            lanes,
            pushed,
            blocked,
        });
    }

    /// The host stalled from host cycle `from` to `to`.
    pub fn host_stall(&mut self, from: u64, to: u64) {
        self.stalls.push((from, to));
    }

    /// A bus transfer began at host cycle `at` and occupies `latency` host cycles.
    pub fn bus_transfer(&mut self, at: u64, latency: u64) {
        self.transfers.push((at, latency));
    }

    /// The dump of the run, which lasted `host_cycles` host cycles.
    pub fn to_vcd(&self, host_cycles: u64, title: &str) -> String {
        let num = self.ratio.num as u128;
        let den = self.ratio.den as u128;
        // Tick = T_h / (2·num): host half-period `num` ticks, coprocessor half-period `den`.
        let tick_ps = 1e12 / (self.host_hz * 2.0 * num as f64);
        let host_t = |n: u64| n as u128 * 2 * num;
        let cop_t = |c: u64| c as u128 * 2 * den;
        let mut end_tick = host_t(host_cycles);
        if self.truncated {
            // Stop where the coprocessor record stops, so no signal runs on without it.
            if let Some(last) = self.cycles.last() {
                end_tick = end_tick.min(cop_t(last.cycle));
            }
        }
        let cop_cycles = self.ratio.coproc_cycles_by(host_cycles);

        let mut evs: Vec<(u128, Ev)> = Vec::with_capacity(self.cycles.len() * 3);
        for r in &self.cycles {
            // Blocked state holds for the whole cycle, from its opening edge.
            evs.push((cop_t(r.cycle - 1), Ev::Gated(r.blocked)));
            if let Some(l) = r.lanes {
                evs.push((cop_t(r.cycle), Ev::Lanes(l)));
            }
            if r.pushed > 0 {
                evs.push((cop_t(r.cycle), Ev::Fifo(r.pushed as i64)));
            }
        }
        for &(a, b) in &self.stalls {
            evs.push((host_t(a), Ev::Stall(true)));
            evs.push((host_t(b), Ev::Stall(false)));
        }
        for &(at, lat) in &self.transfers {
            evs.push((host_t(at), Ev::Fifo(-1)));
            evs.push((host_t(at), Ev::Bus(1)));
            let end = if lat == 0 {
                host_t(at) + num
            } else {
                host_t(at + lat)
            };
            evs.push((end, Ev::Bus(-1)));
        }
        evs.sort_by_key(|e| e.0);

        let fifo_bits = (64 - self.fifo_depth_words.leading_zeros()).max(1);
        let mut out = String::new();
        // Header. No $date: the same run must give the same bytes.
        let _ = writeln!(out, "$comment {} $end", title.replace("$end", ""));
        let _ = writeln!(out, "$version psoc {} $end", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(out, "$timescale 1ps $end");
        let _ = writeln!(out, "$scope module psoc $end");
        let _ = writeln!(out, "$var wire 1 ! host_clk $end");
        let _ = writeln!(out, "$var wire 1 \" cop_clk $end");
        let _ = writeln!(out, "$var wire 1 # gated $end");
        let _ = writeln!(out, "$var wire 1 $ stall $end");
        let _ = writeln!(out, "$var wire 1 % bus_valid $end");
        let _ = writeln!(
            out,
            "$var wire {fifo_bits} & fifo_level [{}:0] $end",
            fifo_bits - 1
        );
        let lane_id = |i: u32| (b'\'' + i as u8) as char;
        for i in 0..self.lanes_shown {
            let _ = writeln!(out, "$var wire 1 {} lane{i} $end", lane_id(i));
        }
        let _ = writeln!(out, "$upscope $end");
        let _ = writeln!(out, "$enddefinitions $end");

        // State: host_clk, cop_clk, gated, stall, bus count, fifo, lanes.
        #[derive(Clone, Copy, PartialEq)]
        struct St {
            hclk: bool,
            cclk: bool,
            gated: bool,
            stall: bool,
            bus: i64,
            fifo: i64,
            lanes: u8,
        }
        let mut st = St {
            hclk: false,
            cclk: false,
            gated: false,
            stall: false,
            bus: 0,
            fifo: 0,
            lanes: 0,
        };
        let mut shown: Option<St> = None;
        let mut hedge = 0u128; // next host half-cycle edge index
        let mut cedge = 0u128;
        let host_edges = host_cycles as u128 * 2;
        let cop_edges = cop_cycles as u128 * 2;
        let mut i = 0usize;
        let mut last_ps: Option<u64> = None;
        loop {
            let th = if hedge < host_edges {
                Some(hedge * num)
            } else {
                None
            };
            let tc = if cedge < cop_edges {
                Some(cedge * den)
            } else {
                None
            };
            let te = evs.get(i).map(|e| e.0);
            let Some(t) = [th, tc, te].into_iter().flatten().min() else {
                break;
            };
            if t > end_tick {
                break;
            }
            let ps = (t as f64 * tick_ps).round() as u64;
            // Emit the state of the previous picosecond group before moving on.
            if last_ps.is_some_and(|lp| lp != ps) {
                emit(
                    &mut out,
                    last_ps.unwrap(),
                    &st,
                    &mut shown,
                    fifo_bits,
                    self.lanes_shown,
                );
            }
            last_ps = Some(ps);
            if th == Some(t) {
                st.hclk = hedge.is_multiple_of(2);
                hedge += 1;
            }
            if tc == Some(t) {
                st.cclk = cedge.is_multiple_of(2);
                cedge += 1;
            }
            while i < evs.len() && evs[i].0 == t {
                match evs[i].1 {
                    Ev::Lanes(l) => st.lanes = l,
                    Ev::Fifo(d) => st.fifo += d,
                    Ev::Gated(g) => st.gated = g,
                    Ev::Stall(s) => st.stall = s,
                    Ev::Bus(d) => st.bus += d,
                }
                i += 1;
            }
        }
        if let Some(lp) = last_ps {
            emit(&mut out, lp, &st, &mut shown, fifo_bits, self.lanes_shown);
        }
        let end_ps = (end_tick as f64 * tick_ps).round() as u64;
        if last_ps.is_none_or(|lp| end_ps > lp) {
            let _ = writeln!(out, "#{end_ps}");
        }

        fn emit(
            out: &mut String,
            ps: u64,
            st: &St,
            shown: &mut Option<St>,
            fifo_bits: u32,
            lanes_shown: u32,
        ) {
            let b = |v: bool| if v { '1' } else { '0' };
            let first = shown.is_none();
            let prev = shown.unwrap_or(*st);
            if !first && prev == *st {
                return;
            }
            let _ = writeln!(out, "#{ps}");
            if first {
                let _ = writeln!(out, "$dumpvars");
            }
            if first || prev.hclk != st.hclk {
                let _ = writeln!(out, "{}!", b(st.hclk));
            }
            if first || prev.cclk != st.cclk {
                let _ = writeln!(out, "{}\"", b(st.cclk));
            }
            if first || prev.gated != st.gated {
                let _ = writeln!(out, "{}#", b(st.gated));
            }
            if first || prev.stall != st.stall {
                let _ = writeln!(out, "{}$", b(st.stall));
            }
            if first || (prev.bus > 0) != (st.bus > 0) {
                let _ = writeln!(out, "{}%", b(st.bus > 0));
            }
            if first || prev.fifo != st.fifo {
                let v = st.fifo.max(0) as u64;
                let _ = writeln!(out, "b{:0w$b} &", v, w = fifo_bits as usize);
            }
            for l in 0..lanes_shown {
                let bit = |x: u8| (x >> l) & 1 == 1;
                if first || bit(prev.lanes) != bit(st.lanes) {
                    let _ = writeln!(out, "{}{}", b(bit(st.lanes)), (b'\'' + l as u8) as char);
                }
            }
            if first {
                let _ = writeln!(out, "$end");
            }
            *shown = Some(*st);
        }
        out
    }
}
