//! Learner-side costs of DDPG and TRPO on Hopper-v5's shapes (11 observations, 3 actions),
//! without the environment (whole-run speeds incl. MuJoCo: `psoc train`, docs/training.md).
//!
//! * `ddpg_update/32x32_b32`, `ddpg_update/400x300_b100`: one DDPG update (targets, critic
//!   step, actor step, soft updates) from a replay pool of random transitions, plus the
//!   minibatch draw;
//! * `replay_sample/b32_of_100000`: one batch-32 draw from a full 100,000-transition pool (the
//!   pool of a 100-epoch run, larger than the caches);
//! * `trpo_update/5000`: one TRPO update (gradient, 10 CG iterations of Fisher-vector
//!   products, line search) on 5,000 random steps, without and with input dropout.

use criterion::{Criterion, criterion_group, criterion_main};
use psoc::hw::KeepP;
use psoc::mask::{Ideal, MaskSource, MaskVec};
use psoc::nn::Dropout;
use psoc::rl::ddpg::{Ddpg, DdpgParams, UpdateStats};
use psoc::rl::replay::{Batch, ReplayPool};
use psoc::rl::trpo::{Samples, Trpo, TrpoParams};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;

const OBS: usize = 11;
const ACT: usize = 3;

fn pool(rng: &mut Xoshiro256PlusPlus) -> ReplayPool {
    let mut p = ReplayPool::new(OBS, ACT, 100_000).unwrap();
    for _ in 0..20_000 {
        let o: Vec<f64> = (0..OBS).map(|_| rng.sample(StandardNormal)).collect();
        let o2: Vec<f64> = (0..OBS).map(|_| rng.sample(StandardNormal)).collect();
        let a: Vec<f64> = (0..ACT).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect();
        p.add(
            &o,
            &a,
            rng.sample(StandardNormal),
            &o2,
            rng.random::<f64>() < 0.01,
        );
    }
    p
}

fn replay_sample(c: &mut Criterion) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut p = ReplayPool::new(OBS, ACT, 100_000).unwrap();
    let (o, a) = ([0.5; OBS], [0.25; ACT]);
    for k in 0..100_000 {
        p.add(&o, &a, k as f64, &o, k % 100 == 0);
    }
    let mut b = Batch::default();
    c.bench_function("replay_sample/b32_of_100000", |bch| {
        bch.iter(|| {
            p.sample(32, &mut rng, &mut b);
            black_box(&b);
        })
    });
}

fn ddpg(c: &mut Criterion) {
    let mut g = c.benchmark_group("ddpg_update");
    for (name, hidden, batch) in [
        ("32x32_b32", vec![32, 32], 32),
        ("400x300_b100", vec![400, 300], 100),
    ] {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let pool = pool(&mut rng);
        let params = DdpgParams {
            policy_hidden_sizes: hidden.clone(),
            qf_hidden_sizes: hidden,
            batch_size: batch,
            ..Default::default()
        };
        for dropout in [false, true] {
            let d = dropout.then(|| Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap());
            let mut learner = Ddpg::new(params.clone(), OBS, ACT, d, 1).unwrap();
            let mut masks = Ideal::new(KeepP::new(0.8).unwrap(), 2).unwrap();
            let mut b = Batch::default();
            let mut st = UpdateStats::default();
            let label = format!("{name}{}", if dropout { "_dropout_input" } else { "" });
            g.bench_function(label, |bch| {
                bch.iter(|| {
                    pool.sample(batch, &mut rng, &mut b);
                    learner.update(black_box(&b), &mut masks, &mut st).unwrap();
                })
            });
        }
    }
    g.finish();
}

fn trpo(c: &mut Criterion) {
    let mut g = c.benchmark_group("trpo_update");
    g.sample_size(10);
    for dropout in [false, true] {
        let d = dropout.then(|| Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap());
        let mut t = Trpo::new(TrpoParams::default(), OBS, ACT, d, 3).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let n = 5000;
        let bits = t.policy.mean.mask_bits_per_sample();
        let mut s = Samples {
            obs: (0..n * OBS).map(|_| rng.sample(StandardNormal)).collect(),
            actions: (0..n * ACT).map(|_| rng.sample(StandardNormal)).collect(),
            masks: MaskVec::repeat(false, n * bits),
            advantages: (0..n).map(|_| rng.sample(StandardNormal)).collect(),
        };
        Ideal::new(KeepP::new(0.8).unwrap(), 5)
            .unwrap()
            .fill(&mut s.masks)
            .unwrap();
        let start = t.policy.flat();
        g.bench_function(if dropout { "5000_dropout_input" } else { "5000" }, |bch| {
            bch.iter(|| {
                t.policy.set_flat(&start).unwrap();
                black_box(t.update(&s).unwrap());
            })
        });
    }
    g.finish();
}

criterion_group!(benches, replay_sample, ddpg, trpo);
criterion_main!(benches);
