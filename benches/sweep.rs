//! Planning speed: expanding a 10,000-run grid (10 keep rates × 10 batch sizes × 100 seeds)
//! into checked, resolved runs (`psoc sweep plan` without its file writes); and the report's
//! bootstrap at its intended use, one setting of 20 runs at 10,000 replications (a report of
//! 1,000 settings makes 1,000 of them per interval).

use criterion::{Criterion, criterion_group, criterion_main};
use psoc::sweep::grid;
use std::hint::black_box;

fn expand_10k(c: &mut Criterion) {
    let text = r#"{ "format": "psoc-sweep/1", "name": "bench",
      "base": { "algo": "ddpg", "env": "Hopper-v5", "dropout_at": "input" },
      "axes": { "keep": [0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 1.0],
                "ddpg.batch_size": [8, 16, 24, 32, 40, 48, 56, 64, 96, 128],
                "seed": [SEEDS] } }"#
        .replace(
            "SEEDS",
            &(1..=100).map(|s| s.to_string()).collect::<Vec<_>>().join(", "),
        );
    let g = grid::parse(&text, "bench.json").unwrap();
    assert_eq!(grid::expand(&g, "bench.json").unwrap().len(), 10_000);
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("expand_10000_runs", |b| {
        b.iter(|| black_box(grid::expand(&g, "bench.json").unwrap()))
    });
    group.finish();
}

/// 20 runs' scores of one setting (a seeded draw of RL-like returns, fixed here).
const RUNS: [f64; 20] = [
    212.0, 180.5, 251.2, 199.9, 230.1, 175.3, 260.0, 205.4, 163.2, 240.8, 188.1, 221.7, 171.9, 254.3, 209.6,
    196.2, 233.5, 168.4, 245.0, 215.9,
];

fn bootstrap(c: &mut Criterion) {
    use psoc::stats::{bootstrap_iqm_interval, bootstrap_poi_interval};
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("bootstrap_iqm_20_runs_10000_reps", |b| {
        b.iter(|| black_box(bootstrap_iqm_interval(&[&RUNS], 10_000, 0.05, 1)))
    });
    group.bench_function("bootstrap_poi_20_vs_20_runs_10000_reps", |b| {
        b.iter(|| black_box(bootstrap_poi_interval(&[&RUNS], &[&RUNS[..]], 10_000, 0.05, 1)))
    });
    group.finish();
}

criterion_group!(benches, expand_10k, bootstrap);
criterion_main!(benches);
