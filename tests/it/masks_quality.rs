//! The quality battery against the sources it exists to judge: the ideal source must pass
//! (and fail only at the rate α says), and each hardware non-ideality must be caught by the
//! test meant for it.

use psoc::hw::{HwModel, KeepP};
use psoc::mask::{Hardware, Ideal, MaskSource, MaskVec, StreamId};
use psoc::quality::{self, BERNOULLI_TESTS, NIST_TESTS, Report, Verdict};

fn draw(src: &mut dyn MaskSource, bits: usize) -> Vec<u64> {
    let mut v = MaskVec::repeat(false, bits);
    src.fill(&mut v).unwrap();
    v.into_vec()
}

fn ideal_report(p: f64, seed: u64, stream: u64, bits: usize, lanes: u32, alpha: f64) -> Report {
    let mut src = Ideal::with_stream(
        KeepP::new(p).unwrap(),
        16,
        seed,
        StreamId {
            run: 0,
            index: stream,
        },
    )
    .unwrap();
    let words = draw(&mut src, bits);
    let level = quality::Level::new(alpha).unwrap();
    quality::analyze("ideal", &words, bits as u64, lanes, src.keep_p(), level).unwrap()
}

fn failed(r: &Report) -> Vec<&'static str> {
    r.tests
        .iter()
        .filter(|t| t.verdict == Verdict::Fail)
        .map(|t| t.name)
        .collect()
}

#[test]
fn ideal_passes_everything_at_half_and_point_eight() {
    // Fixed seeds 1 and 2 (stream 0, the stream `psoc masks analyze --ideal --seed S` uses);
    // 2^22 bits (4 Mbit) each. The verdict is family-wise at α = 0.01, so a correct battery
    // fails a given seed with probability ≤ 0.01 (before issue 12 the per-test verdicts
    // failed about 14 % of seeds, and these two seeds were fixed then as passing ones); the
    // rate itself is pinned by `false_failure_rate_matches_alpha` and docs/quality.md's
    // calibration table. What this test catches is a systematic defect at realistic sizes
    // (4 Mbit gives every test high power against a wrong null law).
    for seed in [1u64, 2] {
        for (p, lanes) in [(0.5, 1u32), (0.5, 32), (0.8, 1), (0.8, 32)] {
            let r = ideal_report(p, seed, 0, 1 << 22, lanes, 0.01);
            assert!(
                r.all_passed(),
                "seed {seed}, p = {p}, L = {lanes}: failed {:?}\n{}",
                failed(&r),
                r.render_text()
            );
            let ran: Vec<_> = r
                .tests
                .iter()
                .filter(|t| t.verdict != Verdict::Skipped)
                .map(|t| t.name)
                .collect();
            // Every Bernoulli test runs (lane tests only with lanes), and NIST exactly at ½.
            for name in BERNOULLI_TESTS {
                let lane_test = name == "cross_lane_correlation" || name == "per_lane_bias";
                assert_eq!(
                    ran.contains(&name),
                    !lane_test || lanes > 1,
                    "{name} p={p} L={lanes}"
                );
            }
            for name in NIST_TESTS {
                assert_eq!(ran.contains(&name), p == 0.5, "{name} p={p}");
            }
        }
    }
}

#[test]
fn false_failure_rate_matches_alpha() {
    // 200 independent streams (jumps of one seed, 0x5eed), 2^16 bits each, α = 0.05, so each
    // test is expected to fail 10 times. The count of failures of every test must be
    // consistent with Binomial(200, 0.05): exact two-sided p-value ≥ 0.001 (that bound is
    // loose enough for 17 tests at once, and catches a test whose p-values are not uniform,
    // e.g. a wrong null distribution giving 25+ or ≤ 1 failures). p = ½ with one lane runs
    // the NIST tests; p = 0.8 with 8 lanes runs the lane tests. Rank and spectral run at both
    // (2^16 bits is too short for linear complexity's 200 blocks). The battery's family-wise
    // FAIL must then be rare: at most 10 + 3σ ≈ 19 of the 200 streams.
    let alpha = 0.05;
    let seeds = 200u64;
    for (p, lanes) in [(0.5, 1u32), (0.8, 8)] {
        let mut fails = std::collections::BTreeMap::<&str, u64>::new();
        let mut runs = std::collections::BTreeMap::<&str, u64>::new();
        let mut battery_fails = 0;
        for s in 0..seeds {
            let r = ideal_report(p, 0x5eed, s, 1 << 16, lanes, alpha);
            battery_fails += u64::from(r.verdict == Verdict::Fail);
            for t in &r.tests {
                if t.verdict != Verdict::Skipped {
                    *runs.entry(t.name).or_default() += 1;
                }
                // Each test's own p-value (the verdict is family-wise, Holm-adjusted).
                if t.p_value.is_some_and(|p| p < alpha) {
                    *fails.entry(t.name).or_default() += 1;
                }
            }
        }
        assert!(runs.len() >= if p == 0.5 { 17 } else { 11 }, "{runs:?}");
        assert!(runs.contains_key("binary_rank") && runs.contains_key("spectral_dft"));
        for (name, &n) in &runs {
            assert_eq!(n, seeds, "{name} must run on every stream");
            let k = fails.get(name).copied().unwrap_or(0);
            let pv = psoc::stats::tails::binom_two_sided(n, k, alpha);
            assert!(
                pv >= 0.001,
                "p = {p}: {name} failed {k} of {n} times at α = {alpha} (binomial p-value {pv:.2e})"
            );
        }
        assert!(
            battery_fails <= 19,
            "p = {p}: the battery failed {battery_fails} of 200 perfect streams"
        );
    }
}

/// The non-ideal SA-1100 architecture with every non-ideality off except the ones `tweak`
/// turns on (exact evaluation mode either way).
fn model_with(tweak: impl Fn(&mut psoc::hw::PcmosParams)) -> HwModel {
    let mut m = HwModel::load(std::path::Path::new("hw-models/pcmos-sa1100-nonideal.json")).unwrap();
    {
        let pc = m.mask_generator.pcmos_mut().unwrap();
        pc.nonideal.temporal_correlation = false;
        pc.nonideal.common_mode_fraction = 0.0;
        pc.nonideal.offset_sigma_v = 0.0;
        pc.eval_mode = psoc::hw::EvalMode::Exact;
        tweak(pc);
    }
    m.validate().unwrap();
    m
}

/// 2^20 bits (32 lanes × 32768 cycles) of the architecture at its own operating point,
/// judged against keep p = 0.8 at α = 0.01.
fn hw_report(m: &HwModel, seed: u64) -> Report {
    let mut hw = Hardware::new(m, None, seed).unwrap();
    let bits = 1 << 20;
    let words = draw(&mut hw, bits);
    assert!(
        hw.ledger().unwrap().energy_j() > 0.0,
        "the ledger records the cost"
    );
    let level = quality::Level::new(0.01).unwrap();
    quality::analyze(&m.name, &words, bits as u64, hw.lanes(), 0.8, level).unwrap()
}

fn verdict(r: &Report, name: &str) -> Verdict {
    r.test(name).unwrap_or_else(|| panic!("no test {name}")).verdict
}

#[test]
fn exact_mode_without_nonidealities_passes() {
    let r = hw_report(&model_with(|_| {}), 7);
    assert!(r.all_passed(), "{}", r.render_text());
}

#[test]
fn temporal_correlation_is_caught_by_autocorrelation_and_runs() {
    // ρ = exp(−2π · 10 MHz / 50 MHz) ≈ 0.285 on the noise of each lane.
    let r = hw_report(&model_with(|pc| pc.nonideal.temporal_correlation = true), 7);
    assert_eq!(
        verdict(&r, "autocorrelation"),
        Verdict::Fail,
        "{}",
        r.render_text()
    );
    assert!(
        verdict(&r, "runs_ones") == Verdict::Fail || verdict(&r, "runs_zeros") == Verdict::Fail,
        "{}",
        r.render_text()
    );
    // It does not look like common-mode coupling.
    assert_eq!(
        verdict(&r, "cross_lane_correlation"),
        Verdict::Pass,
        "{}",
        r.render_text()
    );
}

#[test]
fn common_mode_noise_is_caught_by_cross_lane_correlation() {
    let r = hw_report(&model_with(|pc| pc.nonideal.common_mode_fraction = 0.1), 7);
    assert_eq!(
        verdict(&r, "cross_lane_correlation"),
        Verdict::Fail,
        "{}",
        r.render_text()
    );
    assert_eq!(
        verdict(&r, "autocorrelation"),
        Verdict::Pass,
        "{}",
        r.render_text()
    );
}

#[test]
fn process_variation_is_caught_by_per_lane_bias() {
    // Threshold offsets of σ = 17 mV per lane, drawn once per chip.
    let r = hw_report(&model_with(|pc| pc.nonideal.offset_sigma_v = 0.017), 7);
    assert_eq!(verdict(&r, "per_lane_bias"), Verdict::Fail, "{}", r.render_text());
    assert_eq!(
        verdict(&r, "cross_lane_correlation"),
        Verdict::Pass,
        "{}",
        r.render_text()
    );
}

#[test]
fn wrong_supply_voltage_is_caught_by_the_binomial_test() {
    // The regulator delivers 2 % less than the Vdd that p = 0.8 needs: p ≈ 0.7926.
    let m = model_with(|pc| {
        let vdd = psoc::physics::vdd_for_p(0.8, pc.sigma_v());
        pc.operating_point = psoc::hw::OperatingPointSpec::Vdd(0.98 * vdd);
    });
    let r = hw_report(&m, 7);
    assert_eq!(verdict(&r, "binomial"), Verdict::Fail, "{}", r.render_text());
    let b = r.test("binomial").unwrap();
    let hi = b.detail["ci_high"].as_f64().unwrap();
    assert!(hi < 0.8, "the keep-rate interval excludes 0.8: {hi}");
    // Dependence tests are about dependence, not about p: they still pass.
    assert_eq!(
        verdict(&r, "autocorrelation"),
        Verdict::Pass,
        "{}",
        r.render_text()
    );
    assert_eq!(
        verdict(&r, "cross_lane_correlation"),
        Verdict::Pass,
        "{}",
        r.render_text()
    );
}

#[test]
fn infeasible_keep_probability_is_a_clear_error() {
    let m = HwModel::load(std::path::Path::new("hw-models/pcmos-sa1100.json")).unwrap();
    for p in [0.5, 0.4, 1.0] {
        let e = Hardware::new(&m, Some(KeepP::new(p).unwrap()), 1)
            .err()
            .expect("infeasible p must fail");
        assert_eq!(e.exit_code(), 2, "{}", e.message);
        assert!(e.message.contains(&format!("{p}")), "{}", e.message);
    }
    // σ = 0.4 V and vdd_max 2.5 V cap p at Φ(3.125) ≈ 0.99911.
    let e = Hardware::new(&m, Some(KeepP::new(0.9995).unwrap()), 1)
        .err()
        .unwrap();
    assert!(e.message.contains("vdd_max_v"), "{}", e.message);
}
