//! Float MLP: finite-difference gradient checks for every layer type with and without dropout
//! masks, the concat input, input gradients, Jacobian-vector products, dropout-off identity,
//! mask reuse, Adam against a hand-computed step, gradient clipping.

use psoc::Result;
use psoc::hw::KeepP;
use psoc::mask::{MaskBits, MaskSource, MaskVec};
use psoc::nn::linalg::Backend;
use psoc::nn::{
    Activation, Adam, Concat, Dropout, Init, LayerSpec, Masks, Mlp, MlpSpec, Tape, clip_grad_norm,
};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A seeded Bernoulli(p) test source (the crate's ideal source lives elsewhere).
struct TestSource {
    rng: Xoshiro256PlusPlus,
    p: f64,
}

impl TestSource {
    fn new(p: f64, seed: u64) -> Self {
        TestSource {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            p,
        }
    }
}

impl MaskSource for TestSource {
    fn keep_p(&self) -> f64 {
        self.p
    }
    fn fill(&mut self, mask: &mut MaskBits) -> Result<()> {
        for mut b in mask.iter_mut() {
            let u = (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            *b = u < self.p;
        }
        Ok(())
    }
}

fn uniform(n: usize, a: f64, rng: &mut Xoshiro256PlusPlus) -> Vec<f64> {
    (0..n)
        .map(|_| a * (2.0 * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) - 1.0))
        .collect()
}

fn spec(input: usize, widths: &[usize], acts: &[Activation], concat: Option<Concat>) -> MlpSpec {
    MlpSpec {
        input,
        layers: widths
            .iter()
            .zip(acts)
            .map(|(&u, &a)| LayerSpec {
                units: u,
                activation: a,
                w_init: Init::GLOROT_UNIFORM,
                b_init: Init::Uniform { a: 0.1 },
            })
            .collect(),
        concat,
    }
}

/// The scalar L = Σ c ⊙ output for fixed weights c, and its analytic gradient.
fn loss(net: &Mlp, x: &[f64], e: &[f64], batch: usize, masks: Option<&MaskBits>, c: &[f64]) -> f64 {
    let mut tape = Tape::new();
    let m = match masks {
        Some(m) => Masks::Given(m),
        None => Masks::Off,
    };
    net.forward(x, e, batch, m, &mut tape).unwrap();
    tape.output().iter().zip(c).map(|(a, b)| a * b).sum()
}

/// Central differences with step 1e-6 against the backward pass, for parameters, input and
/// extra input. Tolerance: |fd − analytic| ≤ 1e-6·(1 + |analytic|), far above the O(h²)
/// truncation and rounding error (~1e-9) and far below any real gradient bug (O(1) relative).
fn check_gradients(net: &Mlp, batch: usize, masks: Option<&MaskBits>, seed: u64) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let x = uniform(batch * net.input_dim(), 1.5, &mut rng);
    let e = uniform(batch * net.extra_dim(), 1.0, &mut rng);
    let c = uniform(batch * net.output_dim(), 1.0, &mut rng);
    let mut tape = Tape::new();
    let m = match masks {
        Some(m) => Masks::Given(m),
        None => Masks::Off,
    };
    net.forward(&x, &e, batch, m, &mut tape).unwrap();
    let mut grad = vec![0.0; net.n_params()];
    net.backward(&mut tape, &c, Some(&mut grad), true).unwrap();
    let h = 1e-6;
    let close = |fd: f64, an: f64, what: &str| {
        assert!(
            (fd - an).abs() <= 1e-6 * (1.0 + an.abs()),
            "{what}: finite difference {fd} vs analytic {an}"
        );
    };
    for i in 0..net.n_params() {
        let mut p = net.clone();
        p.params_mut()[i] += h;
        let lp = loss(&p, &x, &e, batch, masks, &c);
        p.params_mut()[i] -= 2.0 * h;
        let lm = loss(&p, &x, &e, batch, masks, &c);
        close((lp - lm) / (2.0 * h), grad[i], &format!("param {i}"));
    }
    for i in 0..x.len() {
        let mut xp = x.clone();
        xp[i] += h;
        let lp = loss(net, &xp, &e, batch, masks, &c);
        xp[i] -= 2.0 * h;
        let lm = loss(net, &xp, &e, batch, masks, &c);
        close((lp - lm) / (2.0 * h), tape.input_grad()[i], &format!("input {i}"));
    }
    for i in 0..e.len() {
        let mut ep = e.clone();
        ep[i] += h;
        let lp = loss(net, &x, &ep, batch, masks, &c);
        ep[i] -= 2.0 * h;
        let lm = loss(net, &x, &ep, batch, masks, &c);
        close((lp - lm) / (2.0 * h), tape.extra_grad()[i], &format!("extra {i}"));
    }
    // Jacobian-vector product along a random direction vs the finite difference of the outputs.
    let dir = uniform(net.n_params(), 1.0, &mut rng);
    let mut jv = vec![0.0; batch * net.output_dim()];
    net.jvp(&mut tape, &dir, &mut jv).unwrap();
    let out_at = |s: f64| {
        let mut p = net.clone();
        for (a, d) in p.params_mut().iter_mut().zip(&dir) {
            *a += s * d;
        }
        let mut t = Tape::new();
        let m = match masks {
            Some(m) => Masks::Given(m),
            None => Masks::Off,
        };
        p.forward(&x, &e, batch, m, &mut t).unwrap();
        t.output().to_vec()
    };
    let (op, om) = (out_at(h), out_at(-h));
    for i in 0..jv.len() {
        close((op[i] - om[i]) / (2.0 * h), jv[i], &format!("jvp output {i}"));
    }
    // vᵀ(Ju) = (Jᵀv)ᵀu: the backward pass is the adjoint of the JVP.
    let lhs: f64 = c.iter().zip(&jv).map(|(a, b)| a * b).sum();
    let rhs: f64 = grad.iter().zip(&dir).map(|(a, b)| a * b).sum();
    assert!(
        (lhs - rhs).abs() <= 1e-10 * (1.0 + lhs.abs()),
        "adjoint: {lhs} vs {rhs}"
    );
}

fn random_masks(bits: usize, p: f64, seed: u64) -> MaskVec {
    let mut m = MaskVec::repeat(false, bits);
    TestSource::new(p, seed).fill(&mut m).unwrap();
    m
}

#[test]
fn gradients_of_every_activation_without_masks() {
    for (i, act) in [Activation::Relu, Activation::Tanh, Activation::Linear]
        .into_iter()
        .enumerate()
    {
        let net = Mlp::new(&spec(5, &[7, 6, 3], &[act, act, act], None), 10 + i as u64).unwrap();
        check_gradients(&net, 4, None, 100 + i as u64);
    }
    // Mixed, as the DDPG actor: ReLU hidden, tanh output.
    let net = Mlp::new(
        &spec(
            4,
            &[8, 8, 2],
            &[Activation::Relu, Activation::Relu, Activation::Tanh],
            None,
        ),
        3,
    )
    .unwrap();
    check_gradients(&net, 3, None, 4);
}

#[test]
fn gradients_with_masks_at_every_position() {
    for (i, act) in [Activation::Relu, Activation::Tanh, Activation::Linear]
        .into_iter()
        .enumerate()
    {
        let mut net = Mlp::new(
            &spec(5, &[7, 6, 3], &[act, act, Activation::Linear], None),
            20 + i as u64,
        )
        .unwrap();
        net.set_dropout(Some(Dropout::new(KeepP::new(0.7).unwrap(), &[0, 1, 2]).unwrap()))
            .unwrap();
        let batch = 4;
        let m = random_masks(batch * net.mask_bits_per_sample(), 0.7, 5 + i as u64);
        assert!(m.count_zeros() > 0 && m.count_ones() > 0);
        check_gradients(&net, batch, Some(&m), 200 + i as u64);
    }
}

#[test]
fn gradients_with_concat_input_like_the_ddpg_critic() {
    let acts = [Activation::Relu, Activation::Relu, Activation::Linear];
    for layer in [0, 1, 2] {
        let net = Mlp::new(
            &spec(4, &[6, 5, 1], &acts, Some(Concat { layer, dim: 3 })),
            30 + layer as u64,
        )
        .unwrap();
        check_gradients(&net, 3, None, 300 + layer as u64);
    }
    // With dropout at the concat layer: only the running activation is masked, never the action.
    let mut net = Mlp::new(&spec(4, &[6, 5, 1], &acts, Some(Concat { layer: 1, dim: 2 })), 40).unwrap();
    net.set_dropout(Some(Dropout::new(KeepP::new(0.6).unwrap(), &[1]).unwrap()))
        .unwrap();
    assert_eq!(net.mask_bits_per_sample(), 6);
    let m = random_masks(3 * 6, 0.6, 41);
    check_gradients(&net, 3, Some(&m), 42);
}

/// `backward_extra` stops at the concat layer and leaves the very ∂L/∂extra of a full
/// backward pass with input gradients, bit for bit, with and without dropout at the concat
/// layer and whatever layer the action joins; the tape's input gradient is left empty.
#[test]
fn extra_gradient_alone_equals_the_full_pass_bit_for_bit() {
    let acts = [Activation::Relu, Activation::Relu, Activation::Linear];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(77);
    for (layer, dropout) in [(0, false), (1, false), (2, false), (1, true)] {
        let mut net = Mlp::new(&spec(4, &[6, 5, 1], &acts, Some(Concat { layer, dim: 3 })), 50).unwrap();
        if dropout {
            net.set_dropout(Some(Dropout::new(KeepP::new(0.6).unwrap(), &[1]).unwrap()))
                .unwrap();
        }
        let batch = 7;
        let x = uniform(batch * 4, 1.0, &mut rng);
        let e = uniform(batch * 3, 1.0, &mut rng);
        let d = uniform(batch, 1.0, &mut rng);
        let m = random_masks(batch * net.mask_bits_per_sample(), 0.6, 51);
        let masks = || if dropout { Masks::Given(&m) } else { Masks::Off };
        let mut full = Tape::new();
        net.forward(&x, &e, batch, masks(), &mut full).unwrap();
        net.backward(&mut full, &d, None, true).unwrap();
        let mut alone = Tape::new();
        net.forward(&x, &e, batch, masks(), &mut alone).unwrap();
        net.backward_extra(&mut alone, &d).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(alone.extra_grad()),
            bits(full.extra_grad()),
            "concat at {layer}"
        );
        assert!(alone.input_grad().is_empty());
    }
    let plain = Mlp::new(&spec(4, &[6, 1], &acts[1..], None), 1).unwrap();
    let mut t = Tape::new();
    plain.forward(&[0.0; 4], &[], 1, Masks::Off, &mut t).unwrap();
    assert!(plain.backward_extra(&mut t, &[1.0]).is_err());
}

/// A tape reused across passes with and without masks (the DDPG actor's update pass, then
/// its evaluation) gives each pass the output of a fresh tape: a layer that builds its input
/// in one pass and reads the previous output in place in the next never sees stale values.
#[test]
fn a_tape_reused_with_and_without_masks_matches_fresh_tapes() {
    let acts = [Activation::Relu, Activation::Relu, Activation::Tanh];
    let mut net = Mlp::new(&spec(5, &[8, 6, 2], &acts, None), 60).unwrap();
    net.set_dropout(Some(Dropout::new(KeepP::new(0.7).unwrap(), &[0, 1, 2]).unwrap()))
        .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(61);
    let x = uniform(4 * 5, 1.0, &mut rng);
    let m = random_masks(4 * net.mask_bits_per_sample(), 0.7, 62);
    let mut reused = Tape::new();
    for masked in [true, false, true, false] {
        let masks = || if masked { Masks::Given(&m) } else { Masks::Off };
        net.forward(&x, &[], 4, masks(), &mut reused).unwrap();
        let mut fresh = Tape::new();
        net.forward(&x, &[], 4, masks(), &mut fresh).unwrap();
        assert_eq!(reused.output(), fresh.output(), "masked {masked}");
        let d = [0.5; 8];
        let mut g1 = vec![0.0; net.n_params()];
        let mut g2 = vec![0.0; net.n_params()];
        net.backward(&mut reused, &d, Some(&mut g1), true).unwrap();
        net.backward(&mut fresh, &d, Some(&mut g2), true).unwrap();
        assert_eq!(g1, g2, "masked {masked}");
        assert_eq!(reused.input_grad(), fresh.input_grad());
    }
}

#[test]
fn ddpg_critic_spec_joins_the_action_at_the_second_layer() {
    let net = Mlp::new(&MlpSpec::ddpg_critic(11, &[32, 32], 3), 1).unwrap();
    let l = net.layers();
    assert_eq!(
        (l[0].n_in, l[1].n_main, l[1].n_in, l[2].n_in, l[2].n_out),
        (11, 32, 35, 32, 1)
    );
    // Output init U(±3e-3), hidden HeUniform(±√(3/fan_in)), hidden biases zero.
    let (w2, b2) = net.layer_params(2);
    assert!(w2.iter().chain(b2).all(|v| v.abs() <= 3e-3));
    let (w0, b0) = net.layer_params(0);
    let a = (3.0f64 / 11.0).sqrt();
    assert!(w0.iter().all(|v| v.abs() <= a) && w0.iter().any(|v| v.abs() > 0.9 * a));
    assert!(b0.iter().all(|&v| v == 0.0));
}

/// All-ones masks with keep 1 and dropout off must both give exactly the plain network, bit
/// for bit; with keep 0.5 and all-ones masks the input is exactly doubled.
#[test]
fn dropout_off_is_exactly_the_plain_mlp() {
    let s = spec(6, &[9, 4], &[Activation::Tanh, Activation::Linear], None);
    let plain = Mlp::new(&s, 7).unwrap();
    let mut dropped = plain.clone();
    dropped
        .set_dropout(Some(Dropout::new(KeepP::new(0.5).unwrap(), &[0, 1]).unwrap()))
        .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    let x = uniform(5 * 6, 1.0, &mut rng);
    let (mut t1, mut t2) = (Tape::new(), Tape::new());
    plain.forward(&x, &[], 5, Masks::Off, &mut t1).unwrap();
    dropped.forward(&x, &[], 5, Masks::Off, &mut t2).unwrap();
    assert_eq!(t1.output(), t2.output());
    assert!(!t2.masked());
    let mut keep1 = plain.clone();
    keep1
        .set_dropout(Some(Dropout::new(KeepP::new(1.0).unwrap(), &[0, 1]).unwrap()))
        .unwrap();
    let ones = MaskVec::repeat(true, 5 * keep1.mask_bits_per_sample());
    keep1.forward(&x, &[], 5, Masks::Given(&ones), &mut t2).unwrap();
    assert_eq!(t1.output(), t2.output());
    // keep 0.5, only the input position, all kept: same as the plain net on 2·x.
    let mut half = plain.clone();
    half.set_dropout(Some(Dropout::new(KeepP::new(0.5).unwrap(), &[0]).unwrap()))
        .unwrap();
    let ones = MaskVec::repeat(true, 5 * 6);
    half.forward(&x, &[], 5, Masks::Given(&ones), &mut t2).unwrap();
    let x2: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
    plain.forward(&x2, &[], 5, Masks::Off, &mut t1).unwrap();
    assert_eq!(t1.output(), t2.output());
}

/// Masks drawn from a source stay on the tape; feeding them back as given masks reproduces
/// the output and the gradient exactly (TRPO's stored masks); dropped input units get a zero
/// input gradient.
#[test]
fn drawn_masks_are_reused_by_backward_and_replayable() {
    let mut net = Mlp::new(
        &spec(8, &[10, 2], &[Activation::Relu, Activation::Linear], None),
        9,
    )
    .unwrap();
    net.set_dropout(Some(Dropout::new(KeepP::new(0.5).unwrap(), &[0]).unwrap()))
        .unwrap();
    let mut src = TestSource::new(0.5, 10);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let x = uniform(6 * 8, 1.0, &mut rng);
    let c = uniform(6 * 2, 1.0, &mut rng);
    let mut t = Tape::new();
    net.forward(&x, &[], 6, Masks::Draw(&mut src), &mut t).unwrap();
    let stored: MaskVec = t.masks().to_bitvec();
    assert_eq!(stored.len(), 48);
    let mut g1 = vec![0.0; net.n_params()];
    net.backward(&mut t, &c, Some(&mut g1), true).unwrap();
    let out1 = t.output().to_vec();
    for (i, bit) in stored.iter().by_vals().enumerate() {
        if !bit {
            assert_eq!(t.input_grad()[i], 0.0, "dropped input {i} has a gradient");
        }
    }
    let mut t2 = Tape::new();
    net.forward(&x, &[], 6, Masks::Given(&stored), &mut t2).unwrap();
    let mut g2 = vec![0.0; net.n_params()];
    net.backward(&mut t2, &c, Some(&mut g2), false).unwrap();
    assert_eq!(out1, t2.output());
    assert_eq!(g1, g2);
    // A fresh draw differs (48 bits at p = ½: equal with probability 2⁻⁴⁸).
    net.forward(&x, &[], 6, Masks::Draw(&mut src), &mut t2).unwrap();
    assert_ne!(stored.as_bitslice(), t2.masks());
}

#[test]
fn wrong_lengths_are_errors_not_panics() {
    let mut net = Mlp::new(
        &spec(3, &[4, 1], &[Activation::Relu, Activation::Linear], None),
        1,
    )
    .unwrap();
    let mut t = Tape::new();
    assert!(net.forward(&[0.0; 5], &[], 2, Masks::Off, &mut t).is_err());
    net.set_dropout(Some(Dropout::new(KeepP::new(0.5).unwrap(), &[0]).unwrap()))
        .unwrap();
    let m = MaskVec::repeat(true, 5);
    assert!(net.forward(&[0.0; 6], &[], 2, Masks::Given(&m), &mut t).is_err());
    assert!(net.set_params(&[0.0; 3]).is_err());
    assert!(
        net.set_dropout(Some(Dropout::new(KeepP::new(0.5).unwrap(), &[2]).unwrap()))
            .is_err()
    );
    net.forward(&[0.0; 6], &[], 2, Masks::Off, &mut t).unwrap();
    assert!(net.backward(&mut t, &[0.0; 3], None, false).is_err());
}

/// Same seed → identical parameters and outputs; both matrix backends agree to rounding.
#[test]
fn seeded_and_backend_independent() {
    let s = MlpSpec::ddpg_actor(17, &[400, 300], 6);
    let a = Mlp::new(&s, 5).unwrap();
    let b = Mlp::new(&s, 5).unwrap();
    assert_eq!(a.params(), b.params());
    assert_ne!(a.params(), Mlp::new(&s, 6).unwrap().params());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let x = uniform(32 * 17, 1.0, &mut rng);
    let c = uniform(32 * 6, 1.0, &mut rng);
    let mut outs = Vec::new();
    for be in [Backend::Loops, Backend::Nalgebra] {
        let mut n = a.clone();
        n.set_backend(be);
        let mut t = Tape::new();
        n.forward(&x, &[], 32, Masks::Off, &mut t).unwrap();
        let mut g = vec![0.0; n.n_params()];
        n.backward(&mut t, &c, Some(&mut g), true).unwrap();
        outs.push((t.output().to_vec(), g));
    }
    for (u, v) in outs[0].0.iter().zip(&outs[1].0) {
        assert!((u - v).abs() < 1e-12);
    }
    for (u, v) in outs[0].1.iter().zip(&outs[1].1) {
        assert!((u - v).abs() < 1e-10 * (1.0 + u.abs()));
    }
}

/// Two Adam steps on two parameters checked against the formulas evaluated by hand:
/// step 1: m = 0.1g, v = 0.001g², m̂ = g, v̂ = g², Δ = −lr·g/(|g| + ε);
/// step 2 with weight decay 0.5 (g' = g + 0.5θ) computed in closed form below.
#[test]
fn adam_matches_a_hand_computed_step() {
    let mut adam = Adam::new(2, 0.1);
    let mut th = [1.0, -2.0];
    adam.step(&mut th, &[0.5, -4.0]).unwrap();
    let eps = 1e-8;
    let want = [1.0 - 0.1 * 0.5 / (0.5 + eps), -2.0 - 0.1 * (-4.0) / (4.0 + eps)];
    assert!(
        (th[0] - want[0]).abs() < 1e-15 && (th[1] - want[1]).abs() < 1e-15,
        "{th:?} vs {want:?}"
    );
    // Second step, with weight decay: first parameter only, by hand.
    adam.weight_decay = 0.5;
    let th0 = th[0];
    adam.step(&mut th, &[0.2, 0.0]).unwrap();
    let g2 = 0.2 + 0.5 * th0;
    let m = 0.9 * (0.1 * 0.5) + 0.1 * g2;
    let v = 0.999 * (0.001 * 0.25) + 0.001 * g2 * g2;
    let mhat = m / (1.0 - 0.81);
    let vhat = v / (1.0 - 0.999f64 * 0.999);
    let want0 = th0 - 0.1 * mhat / (vhat.sqrt() + eps);
    assert!((th[0] - want0).abs() < 1e-14, "{} vs {want0}", th[0]);
    assert_eq!(adam.steps(), 2);
    assert!(adam.step(&mut th, &[0.0]).is_err());
}

#[test]
fn clipping_scales_to_the_max_norm_only_when_above() {
    let mut g = [3.0, 4.0];
    assert_eq!(clip_grad_norm(&mut g, 10.0), 5.0);
    assert_eq!(g, [3.0, 4.0]);
    assert_eq!(clip_grad_norm(&mut g, 1.0), 5.0);
    assert!((g[0] - 0.6).abs() < 1e-15 && (g[1] - 0.8).abs() < 1e-15);
}

/// Statistical check of inverted scaling: averaged over many masks, the dropped-out output of
/// a linear network equals the dropout-off output. Seed 12, 4000 masks of 20 inputs at
/// p = 0.8; the tolerance is 5 standard errors of the mean (significance ≈ 6e-7), while
/// omitting the 1/p scale would bias the mean by 20 % of the signal (≈ 40 standard errors).
#[test]
fn inverted_scaling_preserves_the_mean() {
    let mut net = Mlp::new(&spec(20, &[1], &[Activation::Linear], None), 13).unwrap();
    net.params_mut().iter_mut().for_each(|w| *w = 1.0);
    net.set_dropout(Some(Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap()))
        .unwrap();
    let n = 4000;
    let x: Vec<f64> = (0..n * 20).map(|i| 1.0 + (i % 20) as f64 * 0.05).collect();
    let mut t = Tape::new();
    net.forward(&x, &[], n, Masks::Draw(&mut TestSource::new(0.8, 12)), &mut t)
        .unwrap();
    let ys = t.output();
    let mean = ys.iter().sum::<f64>() / n as f64;
    let var = ys.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    net.forward(&x[..20], &[], 1, Masks::Off, &mut t).unwrap();
    let plain = t.output()[0];
    let se = (var / n as f64).sqrt();
    assert!(
        (mean - plain).abs() < 5.0 * se,
        "mean {mean} vs plain {plain} (se {se})"
    );
}
