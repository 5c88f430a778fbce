//! The tests of linear and periodic structure (binary rank, linear complexity, spectral DFT):
//! they catch what the counting tests cannot, their simulated nulls agree with the exact ones
//! where both exist, and the simulation is reproducible.

use psoc::hw::{HwModel, KeepP};
use psoc::mask::{Hardware, Ideal, MaskSource, MaskVec};
use psoc::quality::linear::{lc_null, rank_null};
use psoc::quality::null::{self, NullKind, SIM_LC_BLOCKS, SIM_MATRICES};
use psoc::quality::{self, Verdict};

fn draw(src: &mut dyn MaskSource, bits: usize) -> Vec<u64> {
    let mut v = MaskVec::repeat(false, bits);
    src.fill(&mut v).unwrap();
    v.into_vec()
}

/// At p = ½ a comparator on one LFSR bit is that bit: each lane's mask bits satisfy the
/// 32-bit LFSR's linear recurrence. At 2^20 bits (one seed) the counting tests pass, the
/// rank and lane linear-complexity tests fail family-wise.
#[test]
fn an_lfsr_at_one_half_fails_rank_and_linear_complexity() {
    let m = HwModel::load(std::path::Path::new("hw-models/cmos-lfsr.json")).unwrap();
    let mut hw = Hardware::new(&m, Some(KeepP::new(0.5).unwrap()), 1).unwrap();
    let bits = 1 << 20;
    let words = draw(&mut hw, bits);
    let level = quality::Level::new(0.01).unwrap();
    let r = quality::analyze("cmos-lfsr", &words, bits as u64, hw.lanes(), 0.5, level).unwrap();
    assert_eq!(r.verdict, Verdict::Fail, "{}", r.render_text());
    for name in ["binary_rank", "binary_rank_lanes", "linear_complexity_lanes"] {
        assert_eq!(
            r.test(name).unwrap().verdict,
            Verdict::Fail,
            "{name}\n{}",
            r.render_text()
        );
    }
    for name in ["binomial", "pairs", "autocorrelation", "nist_monobit"] {
        assert_ne!(
            r.test(name).unwrap().verdict,
            Verdict::Fail,
            "{name}\n{}",
            r.render_text()
        );
    }
}

/// A stream that repeats a 1000-bit stretch of ideal bits (p = 0.8, seed 5) puts lines in
/// the spectrum: the DFT test fails, on 2^20 bits; the same number of fresh ideal bits pass.
#[test]
fn a_repeating_pattern_fails_the_spectral_test() {
    let mut src = Ideal::new(KeepP::new(0.8).unwrap(), 5).unwrap();
    let n = 1 << 20;
    let fresh = draw(&mut src, n);
    let period = 1000;
    let mut rep = vec![0u64; n / 64];
    for i in 0..n {
        let j = i % period;
        let b = (fresh[j / 64] >> (j % 64)) & 1;
        rep[i / 64] |= b << (i % 64);
    }
    let level = quality::Level::new(0.01).unwrap();
    let r = quality::analyze("repeat", &rep, n as u64, 1, src.keep_p(), level).unwrap();
    assert_eq!(
        r.test("spectral_dft").unwrap().verdict,
        Verdict::Fail,
        "{}",
        r.render_text()
    );
    let f = quality::analyze("fresh", &fresh, n as u64, 1, src.keep_p(), level).unwrap();
    assert_ne!(
        f.test("spectral_dft").unwrap().verdict,
        Verdict::Fail,
        "{}",
        f.render_text()
    );
}

/// The simulation machinery against the exact laws: at p = ½ + 10⁻⁶ (simulated; the bits are
/// indistinguishable from p = ½ at these sizes) the rank probabilities are within 4 standard
/// errors of the exact ones (200,000 matrices: SE ≤ 0.0011) and the linear-complexity class
/// probabilities within 4 SE of NIST's (50,000 blocks). Simulated nulls are reproducible.
#[test]
fn simulated_nulls_agree_with_the_exact_ones_and_repeat() {
    let p = 0.5 + 1e-6;
    for (sim, exact, n) in [
        (rank_null(p), rank_null(0.5), SIM_MATRICES),
        (lc_null(p), lc_null(0.5), SIM_LC_BLOCKS),
    ] {
        for (s, e) in sim.iter().zip(&exact) {
            let se = (e * (1.0 - e) / n as f64).sqrt();
            assert!(
                (s - e).abs() <= 4.0 * se + 1e-6,
                "simulated {sim:?} vs exact {exact:?}"
            );
        }
    }
    assert_eq!(rank_null(0.8), rank_null(0.8));
    assert_ne!(
        null::seed_of(NullKind::Rank, 0.8),
        null::seed_of(NullKind::Rank, 0.8 + 1e-12)
    );
    // The spectral null: 95 % of the m/2 moduli below T, up to the DC term and O(1/m).
    let s = quality::spectral::spectral_null(0.8);
    let half = (quality::spectral::DFT_BLOCK_BITS / 2) as f64;
    assert!((s[0] / half - 0.95).abs() < 0.002, "{s:?}");
    assert!(s[1] > 0.0 && s[1] < half * 0.95 * 0.05 * 1.5, "{s:?}");
}
