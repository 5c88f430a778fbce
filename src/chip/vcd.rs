//! VCD waveforms (IEEE 1364 value change dump) of a coprocessor run, for GTKWave.
//!
//! A [`VcdRecorder`] is handed to [`crate::chip::soc::Soc::start_trace`]; the coprocessor
//! then runs cycle by cycle and reports each cycle, each host stall and each bus transfer. The
//! dump (`$timescale 1ps`) is written to the recorder's sink as the run goes: events are held
//! only until no later report can precede them (the host promises, at the end of each of its
//! operations, that nothing it does later happens earlier), so memory stays flat however long
//! the run; [`VcdRecorder::finish`] writes the tail.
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
use std::io::{self, Write};

/// Pending events beyond which a coprocessor cycle report writes out what is final.
const FLUSH_EVENTS: usize = 1 << 14;

/// What happened at one tick.
#[derive(Debug, Clone, Copy)]
enum TickEvent {
    Lanes(u8),
    Fifo(i64),
    Gated(bool),
    Stall(bool),
    Bus(i64),
}

/// The order of events at one tick: coprocessor cycles, then stalls, then transfers, each in
/// the order reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Source {
    Cycle,
    Stall,
    Transfer,
}

/// Signal values: host_clk, cop_clk, gated, stall, bus count, fifo, lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct St {
    hclk: bool,
    cclk: bool,
    gated: bool,
    stall: bool,
    bus: i64,
    fifo: i64,
    lanes: u8,
}

/// Records a coprocessor run as a VCD dump written to a sink as the run goes.
pub struct VcdRecorder {
    lanes_shown: u32,
    fifo_bits: u32,
    ratio: ClockRatio,
    /// Picoseconds per tick (a tick is T_h / (2·num)).
    tick_ps: f64,
    sink: Box<dyn Write + Send>,
    /// The first write error; later writes are skipped and [`VcdRecorder::finish`] returns it.
    error: Option<io::Error>,
    /// Events not yet written: (tick, source, sequence number, event).
    pending: Vec<(u128, Source, u64, TickEvent)>,
    seq: u64,
    /// Coprocessor cycles reported so far.
    cycles_seen: u64,
    /// No host-side report will come before this host cycle.
    host_floor: u64,
    st: St,
    shown: Option<St>,
    /// Next host / coprocessor half-cycle edge to place.
    hedge: u128,
    cedge: u128,
    last_ps: Option<u64>,
}

impl std::fmt::Debug for VcdRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VcdRecorder")
            .field("cycles_seen", &self.cycles_seen)
            .field("pending", &self.pending.len())
            .finish_non_exhaustive()
    }
}

impl VcdRecorder {
    /// A recorder for a coprocessor of `lanes` lanes, FIFO depth `fifo_depth_words`, clock
    /// ratio `ratio` (f_c/f_h) and host clock `host_hz`, writing to `sink`. The header,
    /// with `title` as its comment, is written at once.
    pub fn new(
        lanes: u64,
        fifo_depth_words: u64,
        ratio: ClockRatio,
        host_hz: f64,
        title: &str,
        sink: Box<dyn Write + Send>,
    ) -> Self {
        let mut r = VcdRecorder {
            lanes_shown: lanes.min(8) as u32,
            fifo_bits: (64 - fifo_depth_words.leading_zeros()).max(1),
            ratio,
            tick_ps: 1e12 / (host_hz * 2.0 * ratio.num as f64),
            sink,
            error: None,
            pending: Vec::new(),
            seq: 0,
            cycles_seen: 0,
            host_floor: 0,
            st: St {
                hclk: false,
                cclk: false,
                gated: false,
                stall: false,
                bus: 0,
                fifo: 0,
                lanes: 0,
            },
            shown: None,
            hedge: 0,
            cedge: 0,
            last_ps: None,
        };
        let mut h = String::new();
        // No $date: the same run must give the same bytes.
        h += &format!("$comment {} $end\n", title.replace("$end", ""));
        h += &format!("$version psoc {} $end\n", env!("CARGO_PKG_VERSION"));
        h += "$timescale 1ps $end\n$scope module psoc $end\n";
        h += "$var wire 1 ! host_clk $end\n$var wire 1 \" cop_clk $end\n$var wire 1 # gated $end\n";
        h += "$var wire 1 $ stall $end\n$var wire 1 % bus_valid $end\n";
        h += &format!(
            "$var wire {} & fifo_level [{}:0] $end\n",
            r.fifo_bits,
            r.fifo_bits - 1
        );
        for i in 0..r.lanes_shown {
            h += &format!("$var wire 1 {} lane{i} $end\n", (b'\'' + i as u8) as char);
        }
        h += "$upscope $end\n$enddefinitions $end\n";
        r.write(h.as_bytes());
        r
    }

    fn host_t(&self, n: u64) -> u128 {
        n as u128 * 2 * self.ratio.num as u128
    }

    fn cop_t(&self, c: u64) -> u128 {
        c as u128 * 2 * self.ratio.den as u128
    }

    fn push(&mut self, t: u128, src: Source, ev: TickEvent) {
        self.pending.push((t, src, self.seq, ev));
        self.seq += 1;
    }

    /// Coprocessor cycle `cycle` (1-based) ran: lane outputs (None if gated), words pushed,
    /// and whether it was blocked by a full FIFO.
    pub fn coproc_cycle(&mut self, cycle: u64, lanes: Option<u8>, pushed: u32, blocked: bool) {
        // Blocked state holds for the whole cycle, from its opening edge.
        self.push(self.cop_t(cycle - 1), Source::Cycle, TickEvent::Gated(blocked));
        if let Some(l) = lanes {
            self.push(self.cop_t(cycle), Source::Cycle, TickEvent::Lanes(l));
        }
        if pushed > 0 {
            self.push(self.cop_t(cycle), Source::Cycle, TickEvent::Fifo(pushed as i64));
        }
        self.cycles_seen = cycle;
        if self.pending.len() >= FLUSH_EVENTS {
            self.write_final();
        }
    }

    /// The host stalled from host cycle `from` to `to`.
    pub fn host_stall(&mut self, from: u64, to: u64) {
        self.push(self.host_t(from), Source::Stall, TickEvent::Stall(true));
        self.push(self.host_t(to), Source::Stall, TickEvent::Stall(false));
    }

    /// A bus transfer began at host cycle `at` and occupies `latency` host cycles.
    pub fn bus_transfer(&mut self, at: u64, latency: u64) {
        let t = self.host_t(at);
        self.push(t, Source::Transfer, TickEvent::Fifo(-1));
        self.push(t, Source::Transfer, TickEvent::Bus(1));
        let end = if latency == 0 {
            t + self.ratio.num as u128
        } else {
            self.host_t(at + latency)
        };
        self.push(end, Source::Transfer, TickEvent::Bus(-1));
    }

    /// The host is at host cycle `n`, and nothing it reports later happens before it.
    pub fn host_at(&mut self, n: u64) {
        self.host_floor = self.host_floor.max(n);
        self.write_final();
    }

    /// Write out every event that no later report can precede.
    fn write_final(&mut self) {
        let limit = self.host_t(self.host_floor).min(self.cop_t(self.cycles_seen));
        let host_edges = 2 * self.host_floor as u128;
        let cop_edges = 2 * self.cycles_seen as u128;
        self.run_until(limit, false, host_edges, cop_edges);
    }

    /// Place clock edges and events at ticks below `limit` (up to and including it when
    /// `inclusive`), at most `host_edges` host and `cop_edges` coprocessor half-cycle edges.
    fn run_until(&mut self, limit: u128, inclusive: bool, host_edges: u128, cop_edges: u128) {
        self.pending.sort_unstable_by_key(|e| (e.0, e.1, e.2));
        let (num, den) = (self.ratio.num as u128, self.ratio.den as u128);
        let mut i = 0usize;
        let mut out = String::new();
        loop {
            let th = (self.hedge < host_edges).then(|| self.hedge * num);
            let tc = (self.cedge < cop_edges).then(|| self.cedge * den);
            let te = self.pending.get(i).map(|e| e.0);
            let Some(t) = [th, tc, te].into_iter().flatten().min() else {
                break;
            };
            if t > limit || (!inclusive && t == limit) {
                break;
            }
            let ps = (t as f64 * self.tick_ps).round() as u64;
            // Emit the state of the previous picosecond group before moving on.
            if let Some(lp) = self.last_ps
                && lp != ps
            {
                self.emit(&mut out, lp);
            }
            self.last_ps = Some(ps);
            if th == Some(t) {
                self.st.hclk = self.hedge.is_multiple_of(2);
                self.hedge += 1;
            }
            if tc == Some(t) {
                self.st.cclk = self.cedge.is_multiple_of(2);
                self.cedge += 1;
            }
            while i < self.pending.len() && self.pending[i].0 == t {
                match self.pending[i].3 {
                    TickEvent::Lanes(l) => self.st.lanes = l,
                    TickEvent::Fifo(d) => self.st.fifo += d,
                    TickEvent::Gated(g) => self.st.gated = g,
                    TickEvent::Stall(s) => self.st.stall = s,
                    TickEvent::Bus(d) => self.st.bus += d,
                }
                i += 1;
            }
        }
        self.pending.drain(..i);
        self.write(out.as_bytes());
    }

    /// Write the state at picosecond `ps` if it changed since the last write.
    fn emit(&mut self, out: &mut String, ps: u64) {
        use std::fmt::Write as _;
        let st = self.st;
        let b = |v: bool| if v { '1' } else { '0' };
        let first = self.shown.is_none();
        let prev = self.shown.unwrap_or(st);
        if !first && prev == st {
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
            let _ = writeln!(out, "b{:0w$b} &", v, w = self.fifo_bits as usize);
        }
        for l in 0..self.lanes_shown {
            let bit = |x: u8| (x >> l) & 1 == 1;
            if first || bit(prev.lanes) != bit(st.lanes) {
                let _ = writeln!(out, "{}{}", b(bit(st.lanes)), (b'\'' + l as u8) as char);
            }
        }
        if first {
            let _ = writeln!(out, "$end");
        }
        self.shown = Some(st);
    }

    fn write(&mut self, bytes: &[u8]) {
        if self.error.is_none()
            && let Err(e) = self.sink.write_all(bytes)
        {
            self.error = Some(e);
        }
    }

    /// End the dump of a run that lasted `host_cycles` host cycles: write what remains and the
    /// closing time stamp, flush the sink, and report the first write error, if any.
    pub fn finish(mut self, host_cycles: u64) -> io::Result<()> {
        let end_tick = self.host_t(host_cycles);
        let cop_edges = 2 * self.ratio.coproc_cycles_by(host_cycles) as u128;
        self.run_until(end_tick, true, 2 * host_cycles as u128, cop_edges);
        let mut tail = String::new();
        if let Some(lp) = self.last_ps {
            self.emit(&mut tail, lp);
        }
        let end_ps = (end_tick as f64 * self.tick_ps).round() as u64;
        if self.last_ps.is_none_or(|lp| end_ps > lp) {
            tail += &format!("#{end_ps}\n");
        }
        self.write(tail.as_bytes());
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.sink.flush()
    }
}
