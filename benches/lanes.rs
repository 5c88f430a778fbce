//! Speed of the bit sources: bit-sliced Bernoulli words, PCMOS lanes (exact and fast mode)
//! and LFSR lanes. Throughputs are in elements per second: bits for word generators,
//! switch evaluations for lane banks.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use psoc::chip::factory::build_bank;
use psoc::hw::{EvalMode, Generator, HwModel, LfsrGen, LfsrParams};
use psoc::rng::bernoulli::{BernoulliWords, UniformWords};
use rand::{RngExt, SeedableRng};
use std::hint::black_box;

/// Words per iteration of the throughput benches: 32 KiB, stays in L1/L2.
const WORDS: usize = 4096;

fn bernoulli_words(c: &mut Criterion) {
    let mut g = c.benchmark_group("bernoulli_words");
    g.throughput(Throughput::Elements((WORDS * 64) as u64));
    let mut buf = vec![0u64; WORDS];
    let mut b08 = BernoulliWords::new(0.8, 16, 1).unwrap();
    g.bench_function("p0.8_2^-16", |b| {
        b.iter(|| {
            b08.fill(&mut buf);
            black_box(&buf);
        })
    });
    let mut half = UniformWords::new(1);
    g.bench_function("p0.5_uniform", |b| {
        b.iter(|| {
            half.fill(&mut buf);
            black_box(&buf);
        })
    });
    g.finish();

    // One batch of 32 masks × 32 bits = 16 words at p = 0.8 (the Ideal mask source's use).
    let mut g = c.benchmark_group("bernoulli_batch");
    g.throughput(Throughput::Elements(32 * 32));
    let mut batch = [0u64; 16];
    let mut batch_gen = BernoulliWords::new(0.8, 16, 2).unwrap();
    g.bench_function("32x32_p0.8", |b| {
        b.iter(|| {
            batch_gen.fill(&mut batch);
            black_box(&batch);
        })
    });
    g.finish();
}

/// The embedded default architecture (32 PCMOS lanes at p = 0.8) with the given evaluation
/// mode and, optionally, every non-ideality on.
fn pcmos_model(mode: EvalMode, nonideal: bool) -> HwModel {
    let mut m = HwModel::default_model();
    let p = m.mask_generator.pcmos_mut().unwrap();
    p.eval_mode = mode;
    if nonideal {
        p.nonideal.temporal_correlation = true;
        p.nonideal.common_mode_fraction = 0.1;
        p.nonideal.offset_sigma_v = 0.02;
    }
    m
}

fn lane_banks(c: &mut Criterion) {
    let mut g = c.benchmark_group("lane_banks");
    // Elements = switch / lane evaluations (bits).
    g.throughput(Throughput::Elements((WORDS * 64) as u64));
    let mut buf = vec![0u64; WORDS];
    let cases = [
        ("pcmos_exact_iid", pcmos_model(EvalMode::Exact, false)),
        ("pcmos_exact_nonideal", pcmos_model(EvalMode::Exact, true)),
        ("pcmos_fast_p0.8", pcmos_model(EvalMode::Fast, false)),
    ];
    for (name, model) in cases {
        let mut bank = build_bank(&model, None, 1).unwrap();
        g.bench_function(name, |b| b.iter(|| black_box(bank.fill_words(&mut buf))));
    }
    let mut normals = psoc::rng::normal::NormalStream::new(1);
    let mut zbuf = vec![0.0f64; 2048];
    g.throughput(Throughput::Elements(2048));
    g.bench_function("normal_stream", |b| {
        b.iter(|| {
            normals.fill(&mut zbuf);
            black_box(&zbuf);
        })
    });
    // The crate's well-kept alternative, for the comparison in docs/PERFORMANCE.md:
    // rand_distr's StandardNormal (also a ziggurat) on xoshiro256++, one draw at a time.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    g.bench_function("rand_distr_standard_normal", |b| {
        b.iter(|| {
            for z in zbuf.iter_mut() {
                *z = rng.sample(rand_distr::StandardNormal);
            }
            black_box(&zbuf);
        })
    });
    g.throughput(Throughput::Elements((WORDS * 64) as u64));
    let mut lfsr = HwModel::default_model();
    let coproc = lfsr.mask_generator.coproc().unwrap().clone();
    lfsr.mask_generator = Generator::Lfsr(LfsrGen {
        coproc,
        lfsr: LfsrParams {
            width_bits: 32,
            compare_bits: 16,
            energy_per_step_j: 1e-12,
            comparator_energy_j: 1e-12,
            seed: 1,
        },
    });
    let mut bank = build_bank(&lfsr, Some(0.8), 1).unwrap();
    g.bench_function("lfsr32_k16_p0.8", |b| {
        b.iter(|| black_box(bank.fill_words(&mut buf)))
    });
    g.finish();
}

criterion_group!(benches, bernoulli_words, lane_banks);
criterion_main!(benches);
