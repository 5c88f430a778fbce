//! Planning speed: expanding a 10,000-run grid (10 keep rates × 10 batch sizes × 100 seeds)
//! into checked, resolved runs (`psoc sweep plan` without its file writes).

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

criterion_group!(benches, expand_10k);
criterion_main!(benches);
