//! Speed of the host's fixed-point engine: one forward pass of the (17 → 32 → 32 → 6) actor
//! with input dropout, masks from the ideal source, and the cost posted into a ledger, as
//! `psoc host run --masks ideal` does per forward.

use criterion::{Criterion, criterion_group, criterion_main};
use psoc::chip::ledger::Ledger;
use psoc::host::{FixedMlp, HostScratch};
use psoc::hw::HwModel;
use psoc::mask::{Ideal, MaskSource, MaskVec};
use psoc::nn::{Dropout, Mlp, MlpSpec};
use std::hint::black_box;

fn forward(c: &mut Criterion) {
    let model = HwModel::default_model();
    let net = Mlp::new(&MlpSpec::ddpg_actor(17, &[32, 32], 6), 1).unwrap();
    let d = Dropout::new(0.8, &[0]).unwrap();
    let fixed = FixedMlp::from_float(&net, &model.host, Some(&d)).unwrap();
    let plain = FixedMlp::from_float(&net, &model.host, None).unwrap();
    let mut src = Ideal::new(0.8, 1).unwrap();
    let mut masks = MaskVec::repeat(false, fixed.mask_bits());
    let x: Vec<f64> = (0..17).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut out = [0.0; 6];
    let mut scratch = HostScratch::default();
    let mut sat = fixed.new_saturations();
    let mut ledger = Ledger::new(1.0 / model.host.clock_hz);
    let mut g = c.benchmark_group("host_forward");
    g.bench_function("17-32-32-6_input_dropout_ideal_ledger", |b| {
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
    g.bench_function("17-32-32-6_no_dropout_ledger", |b| {
        b.iter(|| {
            plain
                .forward_accounted(black_box(&x), None, &mut scratch, &mut out, &mut sat, &mut ledger)
                .unwrap();
            black_box(&out);
        })
    });
    g.finish();
    black_box(&ledger);
}

criterion_group!(benches, forward);
criterion_main!(benches);
