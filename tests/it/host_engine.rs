//! The fixed-point host engine: tanh unit error against its bound, output error against the
//! derived bound on random networks / inputs / masks, saturation counting, exact arithmetic,
//! the per-forward cost and its ledger entries, and the `host run` workload.

use psoc::chip::ledger::{Entry, Ledger};
use psoc::host::run::{MaskMode, RunConfig, run};
use psoc::host::{FixedMlp, HostScratch, QFormat, TanhUnit};
use psoc::hw::{FormatMode, HwModel, KeepP, Rounding};
use psoc::mask::{MaskBits, MaskSource, MaskVec};
use psoc::nn::{Activation, Dropout, Init, LayerSpec, Masks, Mlp, MlpSpec, Tape};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A seeded Bernoulli(p) test source.
struct TestSource(Xoshiro256PlusPlus, f64);

impl MaskSource for TestSource {
    fn keep_p(&self) -> f64 {
        self.1
    }
    fn fill(&mut self, mask: &mut MaskBits) -> psoc::Result<()> {
        for mut b in mask.iter_mut() {
            *b = ((self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64) < self.1;
        }
        Ok(())
    }
}

fn unit(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn model_with(word: u32, frac: u32, acc: u32, rounding: Rounding, saturate: bool, segs: u32) -> HwModel {
    let mut m = HwModel::default_model();
    let fp = &mut m.host.fixed_point;
    fp.word_bits = word;
    fp.frac_bits = frac;
    fp.acc_bits = acc;
    fp.rounding = rounding;
    fp.saturate = saturate;
    fp.tanh_segments = segs;
    fp.mode = FormatMode::Fixed;
    m.validate().unwrap();
    m
}

/// The default architecture with its host in `fixed` mode (one Q16.10 format).
fn fixed_default() -> HwModel {
    let mut m = HwModel::default_model();
    m.host.fixed_point.mode = FormatMode::Fixed;
    m
}

/// The tanh unit never errs by more than its stated bound, checked on every input word for
/// several formats; and the bound is useful (within 3× the measured error + 1 LSB).
#[test]
fn tanh_unit_error_stays_within_its_bound() {
    for &(w, f, r, s) in &[
        (16, 10, Rounding::NearestEven, 64),
        (16, 10, Rounding::Truncate, 64),
        (8, 4, Rounding::NearestEven, 16),
        (12, 8, Rounding::Truncate, 32),
        (16, 12, Rounding::NearestEven, 256),
        (20, 16, Rounding::NearestEven, 1024),
        (16, 15, Rounding::NearestEven, 64),
    ] {
        let fmt = QFormat::new(w, f, 32.max(w), r, true).unwrap();
        let t = TanhUnit::new(fmt, s).unwrap();
        let measured = t.measured_max_error();
        let bound = t.max_error_bound();
        assert!(
            measured <= bound,
            "Q{w}.{f} S={s}: measured {measured} > bound {bound}"
        );
        assert!(
            bound <= 3.0 * measured + fmt.lsb(),
            "Q{w}.{f} S={s}: bound {bound} loose vs {measured}"
        );
    }
}

fn random_spec(rng: &mut Xoshiro256PlusPlus) -> MlpSpec {
    let input = 1 + (rng.next_u64() % 20) as usize;
    let n_hidden = 1 + (rng.next_u64() % 3) as usize;
    let mut layers = Vec::new();
    for _ in 0..n_hidden {
        let act = if rng.next_u64().is_multiple_of(2) {
            Activation::Relu
        } else {
            Activation::Tanh
        };
        layers.push(LayerSpec {
            units: 1 + (rng.next_u64() % 40) as usize,
            activation: act,
            w_init: Init::GLOROT_UNIFORM,
            b_init: Init::Uniform { a: 0.2 },
        });
    }
    let out_act = if rng.next_u64().is_multiple_of(2) {
        Activation::Tanh
    } else {
        Activation::Linear
    };
    layers.push(LayerSpec {
        units: 1 + (rng.next_u64() % 6) as usize,
        activation: out_act,
        w_init: Init::GLOROT_UNIFORM,
        b_init: Init::Uniform { a: 0.2 },
    });
    MlpSpec {
        input,
        layers,
        concat: None,
    }
}

/// For 300 random networks (seed 1) × 20 random inputs and masks, in four formats, the fixed
/// output is within the derived bound of the float network's output with the same masks;
/// the host's own float reference equals the learner's float MLP. A missing 1/p fold, a
/// wrong rounding or a broken tanh unit each push the error past the bound (checked by the
/// companion test below for the fold).
#[test]
fn outputs_stay_within_the_derived_error_bound() {
    let formats = [
        model_with(16, 10, 32, Rounding::NearestEven, true, 64),
        model_with(16, 10, 40, Rounding::Truncate, true, 64),
        model_with(24, 16, 56, Rounding::NearestEven, true, 512),
        model_with(12, 7, 28, Rounding::NearestEven, false, 32),
    ];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut worst_ratio = 0.0f64;
    for case in 0..300 {
        let spec = random_spec(&mut rng);
        let mut net = Mlp::new(&spec, case).unwrap();
        let n_hidden = spec.layers.len() - 1;
        let positions: Vec<usize> = (0..=n_hidden)
            .filter(|_| rng.next_u64().is_multiple_of(2))
            .collect();
        let keep = 0.5 + 0.5 * unit(&mut rng);
        let dropout = if positions.is_empty() {
            None
        } else {
            Some(Dropout::new(KeepP::new(keep).unwrap(), &positions).unwrap())
        };
        net.set_dropout(dropout.clone()).unwrap();
        let model = &formats[case as usize % formats.len()];
        let fixed = FixedMlp::from_float(&net, &model.host, dropout.as_ref()).unwrap();
        assert_eq!(fixed.mask_bits(), net.mask_bits_per_sample());
        let mut src = TestSource(Xoshiro256PlusPlus::seed_from_u64(case + 1000), keep);
        let mut scratch = HostScratch::default();
        let mut tape = Tape::new();
        for _ in 0..20 {
            let x: Vec<f64> = (0..spec.input).map(|_| 2.0 * unit(&mut rng) - 1.0).collect();
            let mut m = MaskVec::repeat(false, fixed.mask_bits());
            src.fill(&mut m).unwrap();
            let mref = (fixed.mask_bits() > 0).then_some(&m[..]);
            let mut out = vec![0.0; fixed.output_dim()];
            let mut sat = fixed.new_saturations();
            fixed.forward(&x, mref, &mut scratch, &mut out, &mut sat).unwrap();
            assert_eq!(sat.total(), 0, "case {case}: unexpected overflow {sat:?}");
            let mut reference = vec![0.0; fixed.output_dim()];
            let bound = fixed.error_bound(&x, mref, &mut reference).unwrap();
            let masks = if fixed.mask_bits() > 0 {
                Masks::Given(&m)
            } else {
                Masks::Off
            };
            net.forward(&x, &[], 1, masks, &mut tape).unwrap();
            for j in 0..out.len() {
                assert!(
                    (reference[j] - tape.output()[j]).abs() < 1e-12,
                    "case {case}: reference differs"
                );
                let err = (out[j] - tape.output()[j]).abs();
                assert!(
                    err <= bound,
                    "case {case} output {j}: error {err} > bound {bound}"
                );
                worst_ratio = worst_ratio.max(err / bound);
            }
        }
    }
    // The bound is not absurdly loose: somewhere the error reaches a visible part of it.
    assert!(worst_ratio > 0.01, "worst error/bound ratio {worst_ratio}");
}

/// The bound is a worst case that grows with ‖W‖₁ layer after layer, but for the actor the
/// host actually runs (17 → 32 → 32 → 6, Q16.10, input dropout at keep 0.8) it stays below
/// 0.02 (1 % of the action range [−1, 1]; seed 6, 200 inputs).
#[test]
fn the_bound_is_useful_for_the_ddpg_actor() {
    let model = fixed_default();
    let net = Mlp::new(&MlpSpec::ddpg_actor(17, &[32, 32], 6), 6).unwrap();
    let d = Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap();
    let f = FixedMlp::from_float(&net, &model.host, Some(&d)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    let mut src = TestSource(Xoshiro256PlusPlus::seed_from_u64(7), 0.8);
    let mut m = MaskVec::repeat(false, 17);
    let mut reference = [0.0; 6];
    for _ in 0..200 {
        let x: Vec<f64> = (0..17).map(|_| 2.0 * unit(&mut rng) - 1.0).collect();
        src.fill(&mut m).unwrap();
        let b = f.error_bound(&x, Some(&m), &mut reference).unwrap();
        assert!(b < 0.02, "bound {b}");
    }
}

/// Without folding 1/p the host would compute p·(the right answer): a network whose input is
/// dropped at keep 0.5 with all-ones masks gives exactly twice the dropout-free output.
#[test]
fn one_over_p_is_folded_into_the_next_layer() {
    let spec = MlpSpec::chain(
        4,
        &[],
        1,
        Activation::Linear,
        Init::Zeros,
        Activation::Linear,
        Init::Zeros,
        Init::Zeros,
    );
    let mut net = Mlp::new(&spec, 0).unwrap();
    net.params_mut().copy_from_slice(&[0.25, 0.25, 0.25, 0.25, 0.0]);
    let model = model_with(16, 10, 32, Rounding::NearestEven, true, 64);
    let d = Dropout::new(KeepP::new(0.5).unwrap(), &[0]).unwrap();
    let fixed = FixedMlp::from_float(&net, &model.host, Some(&d)).unwrap();
    let plain = FixedMlp::from_float(&net, &model.host, None).unwrap();
    let x = [0.5, 0.25, -0.75, 1.0];
    let ones = MaskVec::repeat(true, 4);
    let (mut o1, mut o2) = ([0.0], [0.0]);
    let mut s = HostScratch::default();
    let mut sat = fixed.new_saturations();
    fixed.forward(&x, Some(&ones), &mut s, &mut o1, &mut sat).unwrap();
    plain.forward(&x, None, &mut s, &mut o2, &mut sat).unwrap();
    assert_eq!(o1[0], 2.0 * o2[0]);
    assert_eq!(o2[0], 0.25);
    // Dropping units 0 and 3: 2·0.25·(0.25 − 0.75) = −0.25 exactly.
    let mut m = MaskVec::repeat(true, 4);
    m.set(0, false);
    m.set(3, false);
    fixed.forward(&x, Some(&m), &mut s, &mut o1, &mut sat).unwrap();
    assert_eq!(o1[0], -0.25);
    assert_eq!(sat.total(), 0);
    // Wrong mask length is an error, not a panic.
    assert!(fixed.forward(&x, None, &mut s, &mut o1, &mut sat).is_err());
}

/// Every kind of overflow is counted, in saturating and wrapping formats; with no actual
/// overflow, the per-MAC-checked path agrees exactly with the 64-bit fast path.
#[test]
fn saturations_are_counted_never_silent() {
    let spec = MlpSpec::chain(
        3,
        &[4],
        2,
        Activation::Relu,
        Init::Zeros,
        Activation::Linear,
        Init::Zeros,
        Init::Zeros,
    );
    let mut net = Mlp::new(&spec, 0).unwrap();
    for w in net.params_mut().iter_mut() {
        *w = 20.0;
    }
    for saturate in [true, false] {
        let model = model_with(16, 10, 32, Rounding::NearestEven, saturate, 64);
        let fixed = FixedMlp::from_float(&net, &model.host, None).unwrap();
        let mut s = HostScratch::default();
        let mut out = [0.0; 2];
        let mut sat = fixed.new_saturations();
        // 100 is outside Q16.10's ±32: input overflow; 20·x sums overflow the word.
        fixed
            .forward(&[100.0, 1.0, 1.0], None, &mut s, &mut out, &mut sat)
            .unwrap();
        assert!(sat.input >= 1, "{saturate}: {sat:?}");
        assert!(sat.output >= 1, "{saturate}: {sat:?}");
        if saturate {
            assert_eq!(out[0], 32767.0 / 1024.0);
        }
    }
    // A 16-bit accumulator overflows on products of Q16.10 words.
    let model = model_with(16, 10, 16, Rounding::NearestEven, true, 64);
    let fixed = FixedMlp::from_float(&net, &model.host, None).unwrap();
    assert!(!fixed.all_layers_fast());
    let mut sat = fixed.new_saturations();
    let mut out = [0.0; 2];
    fixed
        .forward(
            &[1.0, 1.0, 1.0],
            None,
            &mut HostScratch::default(),
            &mut out,
            &mut sat,
        )
        .unwrap();
    assert!(sat.accumulator >= 1, "{sat:?}");
    // Weight overflow when quantizing (20/0.5 = 40 > 32), counted once.
    let d = Dropout::new(KeepP::new(0.5).unwrap(), &[0]).unwrap();
    let model = model_with(16, 10, 32, Rounding::NearestEven, true, 64);
    let fixed = FixedMlp::from_float(&net, &model.host, Some(&d)).unwrap();
    assert_eq!(fixed.weight_saturations(), 12);
    assert_eq!(fixed.new_saturations().weight, 12);

    // Checked path (acc 32 bits cannot be proven safe for these weights) vs 64-bit fast path,
    // on inputs that overflow nothing: identical outputs.
    let mut small = Mlp::new(&MlpSpec::ddpg_actor(17, &[32, 32], 6), 3).unwrap();
    for w in small.params_mut().iter_mut() {
        *w *= 8.0;
    }
    let checked = FixedMlp::from_float(
        &small,
        &model_with(16, 10, 24, Rounding::NearestEven, true, 64).host,
        None,
    )
    .unwrap();
    let fast = FixedMlp::from_float(
        &small,
        &model_with(16, 10, 64, Rounding::NearestEven, true, 64).host,
        None,
    )
    .unwrap();
    // A 24-bit accumulator of 16-bit words is watched in i32 lanes; a 36-bit one of 20-bit
    // words in i64 lanes (compared with the same words in a provably safe 64-bit one).
    let q20 = |acc| {
        FixedMlp::from_float(
            &small,
            &model_with(20, 14, acc, Rounding::NearestEven, true, 64).host,
            None,
        )
        .unwrap()
    };
    let (wide, wide_fast) = (q20(36), q20(64));
    assert!(!checked.all_layers_fast() && fast.all_layers_fast());
    assert!(!wide.all_layers_fast() && wide_fast.all_layers_fast());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut s = HostScratch::default();
    let mut compared = 0;
    for _ in 0..200 {
        let x: Vec<f64> = (0..17).map(|_| 0.1 * (2.0 * unit(&mut rng) - 1.0)).collect();
        let (mut a, mut b, mut c) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        let (mut sa, mut sb, mut sc) = (
            checked.new_saturations(),
            fast.new_saturations(),
            wide.new_saturations(),
        );
        checked.forward(&x, None, &mut s, &mut a, &mut sa).unwrap();
        fast.forward(&x, None, &mut s, &mut b, &mut sb).unwrap();
        wide.forward(&x, None, &mut s, &mut c, &mut sc).unwrap();
        let mut d = [0.0; 6];
        wide_fast.forward(&x, None, &mut s, &mut d, &mut sc).unwrap();
        assert_eq!(sc.total(), 0);
        assert_eq!(c, d);
        if sa.total() == 0 {
            assert_eq!(a, b);
            compared += 1;
        }
    }
    assert!(compared > 100, "only {compared} overflow-free inputs");
}

/// Hand-checked words: Q16.10, 1 → 1 linear, w = 0.5, b = 0.125, x = 0.25 gives 0.25 exactly;
/// with truncation a product's dropped bits round toward −∞.
#[test]
fn arithmetic_is_exact_where_it_should_be() {
    let spec = MlpSpec::chain(
        1,
        &[],
        1,
        Activation::Linear,
        Init::Zeros,
        Activation::Linear,
        Init::Zeros,
        Init::Zeros,
    );
    let mut net = Mlp::new(&spec, 0).unwrap();
    net.params_mut().copy_from_slice(&[0.5, 0.125]);
    let m = model_with(16, 10, 32, Rounding::NearestEven, true, 64);
    let f = FixedMlp::from_float(&net, &m.host, None).unwrap();
    let mut out = [0.0];
    let mut sat = f.new_saturations();
    f.forward(&[0.25], None, &mut HostScratch::default(), &mut out, &mut sat)
        .unwrap();
    assert_eq!(out[0], 0.25);
    // x = −1 LSB, w = 0.5: product −0.5 LSB → nearest-even 0, truncate −1 LSB.
    net.params_mut().copy_from_slice(&[0.5, 0.0]);
    let lsb = 1.0 / 1024.0;
    for (r, want) in [(Rounding::NearestEven, 0.0), (Rounding::Truncate, -lsb)] {
        let m = model_with(16, 10, 32, r, true, 64);
        let f = FixedMlp::from_float(&net, &m.host, None).unwrap();
        f.forward(&[-lsb], None, &mut HostScratch::default(), &mut out, &mut sat)
            .unwrap();
        assert_eq!(out[0], want, "{r:?}");
    }
}

/// The cost of a (17 → 32 → 32 → 6) forward pass with input dropout, computed by hand from
/// the host parameters (units, cycles per MAC, word and read widths), and its ledger posting.
#[test]
fn forward_cost_and_ledger_entries() {
    let model = fixed_default();
    let net = Mlp::new(&MlpSpec::ddpg_actor(17, &[32, 32], 6), 1).unwrap();
    let d = Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap();
    let f = FixedMlp::from_float(&net, &model.host, Some(&d)).unwrap();
    let c = *f.cost();
    let h = &model.host;
    let macs = 17 * 32 + 32 * 32 + 32 * 6 + 6; // dense layers + one per tanh output
    assert_eq!(c.macs, macs);
    let per_layer = |m: u64| (m as f64 * h.mac.cycles_per_mac / h.mac.units as f64).ceil() as u64;
    assert_eq!(
        c.mac_cycles,
        per_layer(17 * 32) + per_layer(32 * 32) + per_layer(32 * 6 + 6)
    );
    let words = 17 + (17 * 32 + 32) + (32 * 32 + 32) + (32 * 6 + 6);
    let word_bytes = h.fixed_point.word_bits.div_ceil(8) as u64;
    assert_eq!(
        c.memory_reads,
        (word_bytes * words as u64).div_ceil(h.memory.bytes_per_read as u64)
    );
    assert_eq!(c.memory_cycles, c.memory_reads * h.memory.read_cycles as u64);
    assert_eq!(c.activation_cycles, 70);
    assert_eq!(c.mask_cycles, 17);
    assert_eq!(c.mask_bits, 17);
    assert_eq!(c.cycles, c.mac_cycles + c.memory_cycles + 70 + 17);
    let mut ledger = Ledger::new(1.0 / model.host.clock_hz);
    let mut src = TestSource(Xoshiro256PlusPlus::seed_from_u64(2), 0.8);
    let mut m = MaskVec::repeat(false, 17);
    let mut s = HostScratch::default();
    let mut out = [0.0; 6];
    let mut sat = f.new_saturations();
    for _ in 0..3 {
        src.fill(&mut m).unwrap();
        f.forward_accounted(&[0.1; 17], Some(&m), &mut s, &mut out, &mut sat, &mut ledger)
            .unwrap();
    }
    assert_eq!(ledger.host_cycles, 3 * c.cycles);
    assert_eq!(ledger.get(Entry::HostCompute).count, 3 * c.cycles);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(
        ledger.get(Entry::HostCompute).energy_j,
        3.0 * c.cycles as f64 * h.energy_per_cycle_j
    ));
    assert_eq!(ledger.get(Entry::HostMac).count, 3 * macs);
    assert_eq!(ledger.get(Entry::HostMemory).count, 3 * c.memory_reads);
    assert!(close(
        ledger.get(Entry::HostMemory).energy_j,
        3.0 * c.memory_reads as f64 * h.memory.energy_per_read_j
    ));
    assert!(close(
        ledger.get(Entry::HostMac).energy_j,
        3.0 * macs as f64 * h.mac.energy_per_mac_j
    ));
}

/// The workload: ideal masks cost the host only; hardware masks add coprocessor entries on
/// the same time base; the same seed gives the same report; the software baseline pays for
/// its bits in host cycles.
#[test]
fn host_run_ideal_vs_hardware_masks() {
    let model = HwModel::default_model();
    let mut cfg = RunConfig {
        layers: vec![17, 32, 32, 6],
        keep: KeepP::new(0.8).unwrap(),
        dropout_at: vec![0],
        forwards: 300,
        masks: MaskMode::Ideal,
        seed: 4,
    };
    let ideal = run(&model, &cfg).unwrap();
    assert_eq!(ideal.mask_bits_consumed, 300 * 17);
    assert_eq!(ideal.host_cycles, 300 * ideal.per_forward.cycles);
    assert_eq!(ideal.ledger.coproc_energy_j(), 0.0);
    assert_eq!(ideal.stall_fraction, 0.0);
    assert_eq!(ideal.saturations.total(), 0);
    cfg.masks = MaskMode::Hw;
    let hw = run(&model, &cfg).unwrap();
    let again = run(&model, &cfg).unwrap();
    assert_eq!(hw.ledger, again.ledger);
    assert_eq!(hw.mean_output0, again.mean_output0);
    assert!(hw.ledger.coproc_energy_j() > 0.0);
    assert!(hw.ledger.get(Entry::BusTransfer).count > 0);
    assert_eq!(
        hw.ledger.get(Entry::HostMac).count,
        ideal.ledger.get(Entry::HostMac).count
    );
    assert!(hw.host_cycles >= ideal.host_cycles);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hw-models/software-baseline.json"
    ));
    if let Ok(text) = text {
        let base = HwModel::from_json_str(&text, "software-baseline.json").unwrap();
        let b = run(&base, &cfg).unwrap();
        assert!(b.ledger.get(Entry::HostSoftwareRng).count > 0);
        assert!(b.host_cycles > b.per_forward.cycles * 300);
    }
    cfg.layers = vec![17, 0, 6];
    assert!(run(&model, &cfg).is_err());
}

/// A tanh unit between two formats (`auto` mode: pre-activation Q16.9 in, Q16.14 out) keeps
/// its bound on every input word, and the bound is useful.
#[test]
fn tanh_unit_between_formats_stays_within_its_bound() {
    for &(fi, fo, s) in &[(9, 14, 64), (12, 14, 64), (6, 13, 128), (14, 14, 32)] {
        let fin = QFormat::new(16, fi, 32, Rounding::NearestEven, true).unwrap();
        let fout = QFormat::new(16, fo, 32, Rounding::NearestEven, true).unwrap();
        let t = TanhUnit::between(fin, fout, s).unwrap();
        let (measured, bound) = (t.measured_max_error(), t.max_error_bound());
        assert!(measured <= bound, "Q.{fi}→Q.{fo}: {measured} > {bound}");
        assert!(
            bound <= 3.0 * measured + fout.lsb(),
            "Q.{fi}→Q.{fo}: {bound} loose vs {measured}"
        );
    }
}

fn auto_model(word: u32, acc: u32, headroom: u32) -> HwModel {
    let mut m = HwModel::default_model();
    let fp = &mut m.host.fixed_point;
    fp.word_bits = word;
    fp.acc_bits = acc;
    fp.mode = FormatMode::Auto;
    fp.headroom_bits = headroom;
    m.validate().unwrap();
    m
}

/// `auto` formats, 300 random networks (seed 11) with random dropout and a calibration set of
/// 40 observations whose channels have scales from 0.05 to 40: on every calibration
/// observation, under 5 random masks each, nothing overflows (the interval bound covers
/// every mask, with no headroom at all), the output is within the derived bound, and each
/// layer's measured error is within that layer's bound. An interval that forgot the dropped
/// units, or a narrowing shift off by one, breaks the first or the second assertion.
#[test]
fn auto_formats_cover_the_calibration_set_under_every_mask() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let models = [
        auto_model(16, 32, 0),
        auto_model(12, 24, 0),
        auto_model(16, 24, 0),
    ];
    let mut worst_ratio = 0.0f64;
    for case in 0..300u64 {
        let spec = random_spec(&mut rng);
        let mut net = Mlp::new(&spec, case).unwrap();
        let n_hidden = spec.layers.len() - 1;
        let positions: Vec<usize> = (0..=n_hidden)
            .filter(|_| rng.next_u64().is_multiple_of(2))
            .collect();
        let keep = 0.5 + 0.5 * unit(&mut rng);
        let dropout =
            (!positions.is_empty()).then(|| Dropout::new(KeepP::new(keep).unwrap(), &positions).unwrap());
        net.set_dropout(dropout.clone()).unwrap();
        let scales: Vec<f64> = (0..spec.input)
            .map(|_| 0.05 * (800.0f64).powf(unit(&mut rng)))
            .collect();
        let cal: Vec<f64> = (0..40)
            .flat_map(|_| {
                scales
                    .iter()
                    .map(|s| s * (2.0 * unit(&mut rng) - 1.0))
                    .collect::<Vec<_>>()
            })
            .collect();
        let model = &models[case as usize % models.len()];
        let fixed = FixedMlp::quantize(&net, &model.host, dropout.as_ref(), &cal).unwrap();
        assert_eq!(fixed.formats().calibration_samples, 40);
        assert_eq!(fixed.weight_saturations(), 0, "case {case}");
        let mut src = TestSource(Xoshiro256PlusPlus::seed_from_u64(case + 7), keep);
        let mut scratch = HostScratch::default();
        for x in cal.chunks(spec.input) {
            for _ in 0..5 {
                let mut m = MaskVec::repeat(false, fixed.mask_bits());
                src.fill(&mut m).unwrap();
                let mref = (fixed.mask_bits() > 0).then_some(&m[..]);
                let mut out = vec![0.0; fixed.output_dim()];
                let mut sat = fixed.new_saturations();
                fixed.forward(x, mref, &mut scratch, &mut out, &mut sat).unwrap();
                assert_eq!(
                    sat.total(),
                    0,
                    "case {case}: overflow {sat:?} with {:?}",
                    fixed.formats().layers
                );
                let mut reference = vec![0.0; out.len()];
                let bound = fixed.error_bound(x, mref, &mut reference).unwrap();
                let (layers, overflowed) = fixed.layer_errors(x, mref).unwrap();
                assert!(!overflowed);
                assert_eq!(layers.last().unwrap().bound, bound);
                for (k, l) in layers.iter().enumerate() {
                    assert!(l.measured <= l.bound, "case {case} layer {k}: {l:?}");
                }
                for (o, r) in out.iter().zip(&reference) {
                    let err = (o - r).abs();
                    assert!(err <= bound, "case {case}: error {err} > bound {bound}");
                    worst_ratio = worst_ratio.max(err / bound);
                }
            }
        }
    }
    assert!(worst_ratio > 0.01, "worst error/bound ratio {worst_ratio}");
}

/// Where Q16.10 cannot hold the observations (HalfCheetah-like velocities up to ±40), `auto`
/// gives the inputs the integer bits they need and nothing overflows, while `fixed` counts
/// input saturations; where the values are small, `auto` spends the bits on fraction and its
/// bound is tighter than Q16.10's (seed 3, 17 → 32 → 32 → 6, input dropout at keep 0.8).
#[test]
fn auto_formats_fit_the_ranges_q16_10_cannot() {
    let net = Mlp::new(&MlpSpec::ddpg_actor(17, &[32, 32], 6), 3).unwrap();
    let d = Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for (scale, fixed_saturates) in [(40.0, true), (0.5, false)] {
        let cal: Vec<f64> = (0..200 * 17)
            .map(|_| scale * (2.0 * unit(&mut rng) - 1.0))
            .collect();
        let auto = FixedMlp::quantize(&net, &auto_model(16, 32, 1).host, Some(&d), &cal).unwrap();
        let fixed = FixedMlp::from_float(&net, &fixed_default().host, Some(&d)).unwrap();
        let mut src = TestSource(Xoshiro256PlusPlus::seed_from_u64(4), 0.8);
        let (mut sa, mut sf) = (auto.new_saturations(), fixed.new_saturations());
        let (mut ba, mut bf) = (0.0f64, 0.0f64);
        let mut s = HostScratch::default();
        let mut out = [0.0; 6];
        let mut reference = [0.0; 6];
        for x in cal.chunks(17) {
            let mut m = MaskVec::repeat(false, 17);
            src.fill(&mut m).unwrap();
            auto.forward(x, Some(&m), &mut s, &mut out, &mut sa).unwrap();
            fixed.forward(x, Some(&m), &mut s, &mut out, &mut sf).unwrap();
            ba = ba.max(auto.error_bound(x, Some(&m), &mut reference).unwrap());
            bf = bf.max(fixed.error_bound(x, Some(&m), &mut reference).unwrap());
        }
        assert_eq!(sa.total(), 0, "scale {scale}: auto overflowed {sa:?}");
        assert_eq!(sf.input > 0, fixed_saturates, "scale {scale}: fixed {sf:?}");
        if !fixed_saturates {
            assert!(ba < bf, "scale {scale}: auto bound {ba} vs Q16.10 {bf}");
        }
    }
    // Auto without a calibration set is an error naming the mode.
    let e = FixedMlp::from_float(&net, &auto_model(16, 32, 1).host, Some(&d)).unwrap_err();
    assert!(e.to_string().contains("auto"), "{e}");
}
