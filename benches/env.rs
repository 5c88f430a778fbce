//! Speed of the MuJoCo environments (feature `mujoco`).
//!
//! - `{task}/raw_mj_step_xN`: N = frame_skip bare `mj_step` calls on the same model, and
//!   `{task}/env_step`: one `Env::step` (ctrl write, N `mj_step` with warning checks,
//!   `mj_rnePostConstraint`, observation, reward, info). Both follow the same schedule — the
//!   same actions, back to the same start state every 50 steps — so their ratio is the
//!   environment's overhead over the simulator (target ≤ 5 %).
//! - `{task}/random_actions`: env steps per second with pregenerated U(−1, 1) actions and a
//!   reset (with noise) whenever an episode ends, as Gymnasium's figure was measured.
//!
//! - Before the criterion benches, a paired measurement prints the overhead directly: raw and
//!   env segments alternate, and the ratio of their fastest (least disturbed) rounds is shown.
//!
//! Run: `cargo bench --features bench --bench env -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group};
use psoc::env::sim::Sim;
use psoc::env::{Env, HalfCheetah, HalfCheetahParams, Hopper, HopperParams};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Steps between returns to the start state in the overhead comparison; shorter than the
/// time either task takes to end an episode under the small actions used.
const SEGMENT: u64 = 50;

fn actions(n: usize, dim: usize, amplitude: f64, seed: u64) -> Vec<Vec<f64>> {
    use rand::RngExt;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            (0..dim)
                .map(|_| rng.random_range(-amplitude..amplitude))
                .collect()
        })
        .collect()
}

fn bench_task(c: &mut Criterion, name: &str, mut env: Box<dyn Env>, xml: &str, frame_skip: usize) {
    let dim = env.action_dim();
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(1));

    // Overhead: identical schedules for the bare simulator and the environment.
    let small = actions(SEGMENT as usize, dim, 0.1, 1);
    env.reset(Some(0));
    let (q0, v0) = (env.qpos().to_vec(), env.qvel().to_vec());
    let mut sim = Sim::from_xml_str(name, xml).unwrap();
    group.bench_function(format!("raw_mj_step_x{frame_skip}"), |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for i in 0..iters {
                let k = i % SEGMENT;
                if k == 0 {
                    sim.set_state(&q0, &v0);
                }
                sim.set_ctrl(&small[k as usize]);
                for _ in 0..frame_skip {
                    sim.mj_step();
                }
            }
            black_box(sim.qpos()[0]);
            start.elapsed()
        })
    });
    // The same plus the one mj_rnePostConstraint Gymnasium calls after the substeps.
    group.bench_function(format!("raw_mj_step_x{frame_skip}_rne_post_constraint"), |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for i in 0..iters {
                let k = i % SEGMENT;
                if k == 0 {
                    sim.set_state(&q0, &v0);
                }
                sim.set_ctrl(&small[k as usize]);
                for _ in 0..frame_skip {
                    sim.mj_step();
                }
                sim.rne_post_constraint();
            }
            black_box(sim.qpos()[0]);
            start.elapsed()
        })
    });
    group.bench_function("env_step", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let start = Instant::now();
            for i in 0..iters {
                let k = i % SEGMENT;
                if k == 0 {
                    env.reset_to(&q0, &v0).unwrap();
                }
                let s = env.step(&small[k as usize]).unwrap();
                assert!(
                    !s.terminated && !s.truncated,
                    "segment too long for {}",
                    env.name()
                );
                black_box(s);
            }
            total += start.elapsed();
            total
        })
    });

    // Throughput under random actions with resets, like Gymnasium's reference figure.
    let random = actions(10_000, dim, 1.0, 2);
    env.reset(Some(3));
    let mut i = 0usize;
    group.bench_function("random_actions", |b| {
        b.iter(|| {
            let s = env.step(&random[i % random.len()]).unwrap();
            i += 1;
            if s.terminated || s.truncated {
                env.reset(None);
            }
            black_box(s.reward)
        })
    });
    group.finish();
}

/// Time of `rounds` alternations of one segment of raw stepping and one of env stepping, on
/// the schedule of the criterion benches; returns the ratios env/raw of the fastest round of
/// each and of the medians. Alternating keeps both sides under the same machine load (this
/// machine is shared), and the minimum is the least disturbed estimate.
fn paired_overhead(env: &mut dyn Env, xml: &str, frame_skip: usize, rounds: usize) -> (f64, f64) {
    let small = actions(SEGMENT as usize, env.action_dim(), 0.1, 1);
    env.reset(Some(0));
    let (q0, v0) = (env.qpos().to_vec(), env.qvel().to_vec());
    let mut sim = Sim::from_xml_str(env.name(), xml).unwrap();
    let (mut raw, mut full) = (Vec::with_capacity(rounds), Vec::with_capacity(rounds));
    for _ in 0..rounds {
        let t = Instant::now();
        for _ in 0..4 {
            sim.set_state(&q0, &v0);
            for a in &small {
                sim.set_ctrl(a);
                for _ in 0..frame_skip {
                    sim.mj_step();
                }
            }
        }
        raw.push(t.elapsed().as_secs_f64());
        black_box(sim.qpos()[0]);
        let t = Instant::now();
        for _ in 0..4 {
            env.reset_to(&q0, &v0).unwrap();
            for a in &small {
                black_box(env.step(a).unwrap());
            }
        }
        full.push(t.elapsed().as_secs_f64());
    }
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (min(&full) / min(&raw), median(&mut full) / median(&mut raw))
}

fn overhead_report() {
    let mut h = Hopper::new(HopperParams::default()).unwrap();
    let mut c = HalfCheetah::new(HalfCheetahParams::default()).unwrap();
    for (env, xml, fs) in [
        (&mut h as &mut dyn Env, psoc::env::hopper::HOPPER_XML, 4),
        (&mut c, psoc::env::half_cheetah::HALF_CHEETAH_XML, 5),
    ] {
        let (by_min, by_median) = paired_overhead(env, xml, fs, 60);
        println!(
            "{}: env step overhead over {fs} x mj_step (paired, 60 rounds of 200 steps): \
             {:+.1}% (fastest rounds), {:+.1}% (medians)",
            env.name(),
            (by_min - 1.0) * 100.0,
            (by_median - 1.0) * 100.0
        );
    }
}

fn envs(c: &mut Criterion) {
    let hopper = Hopper::new(HopperParams::default()).unwrap();
    bench_task(c, "Hopper-v5", Box::new(hopper), psoc::env::hopper::HOPPER_XML, 4);
    let cheetah = HalfCheetah::new(HalfCheetahParams::default()).unwrap();
    bench_task(
        c,
        "HalfCheetah-v5",
        Box::new(cheetah),
        psoc::env::half_cheetah::HALF_CHEETAH_XML,
        5,
    );
}

criterion_group!(benches, envs);

fn main() {
    overhead_report();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
