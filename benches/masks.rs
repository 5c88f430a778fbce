//! Speed of the mask sources and of the quality battery (issue 3 targets, one core):
//! the ideal source ≥ 4 Gbit/s at p = 0.8 exact to 2⁻¹⁶ and ≥ 30 Gbit/s at p = ½; a batch of
//! 32 masks × 32 bits at p = 0.8 ≤ 0.5 µs; `masks analyze` (the full battery) ≥ 200 Mbit/s.
//! Throughputs are in bits per second (criterion "elements").
//!
//! Beside them, the Rust side of the Python binding's figures (issue 21, docs/python.md): the
//! ideal source's 2^18 bits (a 1024 × 256 mask) spread into one byte per bit, as a NumPy
//! `bool` array holds them, beside the cost of only writing those 256 KiB (the floor of any
//! byte-per-bit fill), and the hardware source (pcmos-sa1100 at p = 0.8) filling the same
//! 2^18 bits.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use psoc::hw::{HwModel, KeepP};
use psoc::mask::source::fill_bytes;
use psoc::mask::{Hardware, Ideal, MaskSource, MaskVec};
use psoc::quality;
use std::hint::black_box;

/// Bits per iteration of the source benches: 2^18 (32 KiB, stays in L2).
const BITS: usize = 1 << 18;

fn ideal_source(c: &mut Criterion) {
    let mut g = c.benchmark_group("ideal_fill");
    g.throughput(Throughput::Elements(BITS as u64));
    let mut mask = MaskVec::repeat(false, BITS);
    for p in [0.8, 0.5] {
        let mut src = Ideal::new(KeepP::new(p).unwrap(), 1).unwrap();
        g.bench_function(format!("p{p}_2^-16"), |b| {
            b.iter(|| {
                src.fill(&mut mask).unwrap();
                black_box(&mask);
            })
        });
    }
    g.finish();

    // The DDPG actor's shape: 32 masks of 32 units, one row-major batch.
    let mut g = c.benchmark_group("ideal_batch");
    g.throughput(Throughput::Elements(32 * 32));
    let mut batch = MaskVec::repeat(false, 32 * 32);
    let mut src = Ideal::new(KeepP::new(0.8).unwrap(), 2).unwrap();
    g.bench_function("32x32_p0.8", |b| {
        b.iter(|| {
            src.fill_batch(&mut batch, 32).unwrap();
            black_box(&batch);
        })
    });
    g.finish();
}

fn binding_shapes(c: &mut Criterion) {
    let mut g = c.benchmark_group("fill_bytes");
    g.throughput(Throughput::Elements(BITS as u64));
    let mut bytes = vec![0u8; BITS];
    // The floor of any byte-per-bit fill: writing the 256 KiB at all.
    g.bench_function("memset_1024x256", |b| {
        b.iter(|| {
            bytes.fill(black_box(1));
            black_box(&bytes);
        })
    });
    for p in [0.8, 0.5] {
        let mut src = Ideal::new(KeepP::new(p).unwrap(), 1).unwrap();
        g.bench_function(format!("ideal_p{p}_1024x256"), |b| {
            b.iter(|| {
                fill_bytes(&mut src, &mut bytes).unwrap();
                black_box(&bytes);
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("hardware_fill");
    g.throughput(Throughput::Elements(BITS as u64));
    let mut mask = MaskVec::repeat(false, BITS);
    let mut src = Hardware::new(&HwModel::default_model(), Some(KeepP::new(0.8).unwrap()), 1).unwrap();
    g.bench_function("pcmos-sa1100_p0.8", |b| {
        b.iter(|| {
            src.fill(&mut mask).unwrap();
            black_box(&mask);
        })
    });
    g.finish();
}

fn battery(c: &mut Criterion) {
    // 2^24 bits (16.8 Mbit) per run: at p = ½ on one lane every test runs, NIST included;
    // at p = 0.8 on 32 lanes the lane split and the lane tests run instead.
    let n = 1usize << 24;
    let mut g = c.benchmark_group("analyze");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(10);
    for (p, lanes) in [(0.5, 1u32), (0.8, 32)] {
        let mut src = Ideal::new(KeepP::new(p).unwrap(), 3).unwrap();
        let mut v = MaskVec::repeat(false, n);
        src.fill(&mut v).unwrap();
        let words = v.into_vec();
        let keep = src.keep_p();
        let level = quality::Level::new(0.01).unwrap();
        g.bench_function(format!("full_battery_p{p}_L{lanes}"), |b| {
            b.iter(|| {
                let r = quality::analyze("bench", &words, n as u64, lanes, keep, level).unwrap();
                black_box(r.tests_failed);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, ideal_source, binding_shapes, battery);
criterion_main!(benches);
