//! Speed of the cycle-level coprocessor model with FIFO and ledger accounting on.
//!
//! Throughput is in simulated lane-cycles (lanes × coprocessor cycles in which the lanes
//! evaluated): a host that wants bits faster than the lanes make them keeps the lanes busy
//! every cycle, so every simulated cycle goes through the look-ahead, the FIFO bit queue,
//! the stall logic and the ledger. Gated stretches are excluded (they are one addition each
//! and would flatter the figure). Target (issue 2): ≥ 50 M lane-cycles/s on one core.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use psoc::chip::bank::{LaneBank, LaneEvents};
use psoc::chip::ledger::Entry;
use psoc::chip::prices::CoprocPrices;
use psoc::chip::soc::Soc;
use psoc::hw::HwModel;
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> HwModel {
    HwModel::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("hw-models").join(name)).unwrap()
}

/// A bank that costs (almost) nothing, to time the coprocessor model itself.
struct CounterBank {
    lanes: usize,
    x: u64,
}

impl LaneBank for CounterBank {
    fn lanes(&self) -> usize {
        self.lanes
    }
    fn fill_words(&mut self, words: &mut [u64]) -> LaneEvents {
        for w in words.iter_mut() {
            self.x = self
                .x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *w = self.x;
        }
        LaneEvents {
            evaluations: (words.len() * 64) as u64,
            ..Default::default()
        }
    }
}

/// Bits the host asks for per iteration.
const BITS: usize = 1 << 16;

fn saturating_host(c: &mut Criterion) {
    let mut g = c.benchmark_group("coprocessor_lane_cycles");
    let mut out = vec![0u64; BITS / 64];
    // The host takes BITS bits per iteration: BITS lane-cycles of evaluation, all active.
    g.throughput(Throughput::Elements(BITS as u64));
    for (label, file) in [
        ("pcmos_sa1100_fast", "pcmos-sa1100.json"),
        ("lfsr", "cmos-lfsr.json"),
        ("pcmos_sa1100_nonideal_exact", "pcmos-sa1100-nonideal.json"),
    ] {
        let m = load(file);
        let mut soc = Soc::new(&m, None, 1).unwrap();
        g.bench_function(label, |b| {
            b.iter(|| {
                soc.take_bits(BITS, &mut out).unwrap();
                black_box(&out);
            })
        });
        assert_eq!(
            soc.ledger().get(Entry::ClockGated).count,
            0,
            "{label}: lanes were idle"
        );
    }
    // The model alone, with a near-free bank.
    let m = load("pcmos-sa1100.json");
    let op = psoc::chip::factory::operating_point(&m, None).unwrap();
    let prices = CoprocPrices::from_model(&m, Some(&op)).unwrap();
    let mut soc = Soc::with_bank(&m, Box::new(CounterBank { lanes: 32, x: 1 }), prices, op.p).unwrap();
    g.bench_function("model_only_32_lanes", |b| {
        b.iter(|| {
            soc.take_bits(BITS, &mut out).unwrap();
            black_box(&out);
        })
    });
    // The host's usual request size: 32 bits after some compute, FIFO never empty.
    g.throughput(Throughput::Elements(32 * 256));
    let m = load("pcmos-sa1100.json");
    let mut soc = Soc::new(&m, None, 1).unwrap();
    let mut small = [0u64; 1];
    g.bench_function("pcmos_sa1100_32bit_requests", |b| {
        b.iter(|| {
            for _ in 0..256 {
                soc.host_compute(4).unwrap();
                soc.take_bits(32, &mut small).unwrap();
            }
            black_box(&small);
        })
    });
    g.finish();
}

criterion_group!(benches, saturating_host);
criterion_main!(benches);
