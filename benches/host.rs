//! Speed of the host's fixed-point engine: one forward pass of the (17 → 32 → 32 → 6) actor
//! with input dropout, masks from the ideal source, and the cost posted into a ledger, as
//! `psoc host run --masks ideal` does per forward; in `fixed` mode (one Q16.10 format) and in
//! `auto` mode (per-layer formats calibrated on 1000 observations with channels up to ±10,
//! about Hopper's range).

use criterion::{Criterion, criterion_group, criterion_main};
use psoc::chip::ledger::Ledger;
use psoc::host::{FixedMlp, HostScratch};
use psoc::hw::{FormatMode, HwModel, KeepP};
use psoc::mask::{Ideal, MaskSource, MaskVec};
use psoc::nn::{Dropout, Mlp, MlpSpec};
use std::hint::black_box;

fn forward(c: &mut Criterion) {
    let mut g = c.benchmark_group("host_forward");
    for (mode, prefix) in [(FormatMode::Fixed, ""), (FormatMode::Auto, "auto_")] {
        let mut model = HwModel::default_model();
        model.host.fixed_point.mode = mode;
        let net = Mlp::new(&MlpSpec::ddpg_actor(17, &[32, 32], 6), 1).unwrap();
        let d = Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap();
        let cal: Vec<f64> = (0..17_000).map(|i| 10.0 * (i as f64 * 0.731).sin()).collect();
        let fixed = FixedMlp::quantize(&net, &model.host, Some(&d), &cal).unwrap();
        let plain = FixedMlp::quantize(&net, &model.host, None, &cal).unwrap();
        let mut src = Ideal::new(KeepP::new(0.8).unwrap(), 1).unwrap();
        let mut masks = MaskVec::repeat(false, fixed.mask_bits());
        let x: Vec<f64> = (0..17).map(|i| 8.0 * (i as f64 * 0.37).sin()).collect();
        let mut out = [0.0; 6];
        let mut scratch = HostScratch::default();
        let mut sat = fixed.new_saturations();
        let mut ledger = Ledger::new(1.0 / model.host.clock_hz);
        g.bench_function(format!("{prefix}17-32-32-6_input_dropout_ideal_ledger"), |b| {
            b.iter(|| {
                src.fill(&mut masks).unwrap();
                fixed
                    .forward_accounted(
                        black_box(&x),
                        Some(&masks),
                        &mut scratch,
                        &mut out,
                        &mut sat,
                        &mut ledger,
                    )
                    .unwrap();
                black_box(&out);
            })
        });
        g.bench_function(format!("{prefix}17-32-32-6_no_dropout_ledger"), |b| {
            b.iter(|| {
                plain
                    .forward_accounted(black_box(&x), None, &mut scratch, &mut out, &mut sat, &mut ledger)
                    .unwrap();
                black_box(&out);
            })
        });
        black_box(&ledger);
    }
    g.finish();
}

criterion_group!(benches, forward);
criterion_main!(benches);
