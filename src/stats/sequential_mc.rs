//! The Monte Carlo tests of the group-sequential procedure ([`super::sequential`]) as the sweep
//! uses it: its family-wise error, its power and the seeds it saves, on normal and on skewed,
//! RL-like scores; and one comparison's calibration from five seeds per arm on. Tests only.

use super::boundaries::nominal_levels;
use super::compare::{tost, welch};
use super::power::{n_for_equivalence, power_equivalence};
use super::sequential::{Family, Kind};
use super::spending::Spending;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Scores: N(0, 1), or RL-like returns with failed seeds: 80% N(300, 60²), 20% N(60, 30²)
/// (mean 252, sd √12276 ≈ 110.8).
#[derive(Clone, Copy, Debug)]
enum Shape {
    Normal,
    Mixture,
}

impl Shape {
    fn sd(self) -> f64 {
        match self {
            Shape::Normal => 1.0,
            Shape::Mixture => 12276f64.sqrt(),
        }
    }
    fn draw(self, rng: &mut Xoshiro256PlusPlus) -> f64 {
        let z: f64 = rng.sample(StandardNormal);
        match self {
            Shape::Normal => z,
            Shape::Mixture if rng.random::<f64>() < 0.2 => 60.0 + 30.0 * z,
            Shape::Mixture => 300.0 + 60.0 * z,
        }
    }
}

const ALPHA: f64 = 0.05;
const N0: usize = 5;
const STEP: usize = 5;
const N_MAX: usize = 20;

/// One simulated study: 4 settings against one control, true mean differences `diffs`,
/// looks at n = 5, 10, 15, 20 per arm (fractions n/20); hypotheses 2j (superiority of
/// setting j, Welch's two-sided p) and 2j + 1 (equivalence within ±δ, TOST's p); a
/// comparison takes no more seeds once one of its hypotheses is rejected. Returns which
/// hypotheses were rejected.
fn study(rng: &mut Xoshiro256PlusPlus, shape: Shape, diffs: [f64; 4], delta: f64) -> [bool; 8] {
    let control: Vec<f64> = (0..N_MAX).map(|_| shape.draw(rng)).collect();
    let arms: Vec<Vec<f64>> = diffs
        .iter()
        .map(|d| (0..N_MAX).map(|_| d + shape.draw(rng)).collect())
        .collect();
    let kinds = [Kind::TwoSided, Kind::OneSided].repeat(4);
    let mut family = Family::new(ALPHA, Spending::OBrienFleming, kinds).unwrap();
    let mut open = [true; 4];
    let mut n = N0;
    while n <= N_MAX && open.iter().any(|&o| o) {
        let (mut fr, mut p) = ([f64::NAN; 8], [f64::NAN; 8]);
        for j in (0..4).filter(|&j| open[j]) {
            let (a, b) = (&arms[j][..n], &control[..n]);
            fr[2 * j] = n as f64 / N_MAX as f64;
            fr[2 * j + 1] = fr[2 * j];
            p[2 * j] = welch(a, b).p;
            p[2 * j + 1] = tost(a, b, delta).p;
        }
        for i in family.look(&fr, &p).unwrap() {
            open[i / 2] = false;
        }
        n += STEP;
    }
    std::array::from_fn(|i| family.rejected_at(i).is_some())
}

/// Rate of trials where `event` holds, with its Monte Carlo standard error.
fn rate(trials: usize, mut event: impl FnMut() -> bool) -> (f64, f64) {
    let hits = (0..trials).filter(|_| event()).count();
    let r = hits as f64 / trials as f64;
    (r, (r * (1.0 - r) / trials as f64).sqrt())
}

/// The whole procedure as used (4 settings vs one control, 8 hypotheses under Holm with
/// O'Brien–Fleming spending at α = 0.05, n = 5, 10, 15, 20 per arm), seed 2013, 10,000
/// studies per scenario:
/// (a) all true differences 0, δ = 1.5 sd (so equivalences are often shown and pass their
///     weight on): any false better/worse at most α + 3σ, normal and skewed scores;
/// (b) true differences +δ, −δ, +δ, −δ with δ = 1.5 sd (equivalence nulls on the boundary;
///     superiority often shown, passing weight on): any false "equivalent" at most α + 3σ,
///     normal and skewed;
/// (c) power: true differences 0, normal, δ chosen so that the pooled-TOST power at n = 20
///     with α/8 (Bonferroni's share of the 8 hypotheses) is 0.8, i.e. n_for_equivalence = 20:
///     the fraction of comparisons ending "equivalent" by n_max is at least 0.8 − 3σ (σ from
///     the per-study fractions, since comparisons share the control).
/// The rates are printed (`--nocapture`).
#[test]
fn procedure_controls_errors_and_has_power() {
    let trials = 20_000;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2013);
    for shape in [Shape::Normal, Shape::Mixture] {
        let delta = 1.5 * shape.sd();
        let (r, se) = rate(trials, || {
            let rej = study(&mut rng, shape, [0.0; 4], delta);
            (0..4).any(|j| rej[2 * j])
        });
        println!("(a) {shape:?}: any false better/worse {r:.4} ± {se:.4}");
        assert!(r <= ALPHA + 3.0 * se, "(a) {shape:?}: {r} ± {se}");
        let (r, se) = rate(trials, || {
            let rej = study(&mut rng, shape, [delta, -delta, delta, -delta], delta);
            (0..4).any(|j| rej[2 * j + 1])
        });
        println!("(b) {shape:?}: any false equivalent {r:.4} ± {se:.4}");
        assert!(r <= ALPHA + 3.0 * se, "(b) {shape:?}: {r} ± {se}");
    }
    let delta = planned_delta(N_MAX, ALPHA / 8.0, 0.8);
    assert_eq!(n_for_equivalence(1.0, delta, ALPHA / 8.0, 0.8, 1000), Some(N_MAX));
    for shape in [Shape::Normal, Shape::Mixture] {
        let (mean, se) = mean_fraction(trials, || {
            let rej = study(&mut rng, shape, [0.0; 4], delta * shape.sd());
            (0..4).filter(|&j| rej[2 * j + 1]).count() as f64 / 4.0
        });
        println!("(c) {shape:?}, δ = {delta:.4} sd: equivalent by n_max {mean:.4} ± {se:.4}");
        assert!(mean >= 0.8 - 3.0 * se, "(c) {shape:?}: {mean} ± {se}");
    }
}

/// One comparison on its own (no family), looks at n = 5, 10, 15, 20, seed 99, 40,000
/// studies per case: Welch's two-sided p under d = 0 and TOST's p under d = δ = 1 sd against
/// the nominal levels reject at most α + 3σ, for both spending functions, α = 0.05 and
/// α/8, normal and skewed scores — t-based p-values with the normal-theory boundaries are
/// not liberal from five seeds per arm on. (Measured: O'Brien–Fleming ≈ α, Pocock below.)
#[test]
fn single_comparison_is_calibrated_from_five_seeds() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    let (trials, fractions) = (40_000, [0.25, 0.5, 0.75, 1.0]);
    for spending in [Spending::Pocock, Spending::OBrienFleming] {
        for alpha in [ALPHA, ALPHA / 8.0] {
            let two = nominal_levels(spending, alpha, &fractions, true);
            let one = nominal_levels(spending, alpha, &fractions, false);
            for shape in [Shape::Normal, Shape::Mixture] {
                let delta = shape.sd();
                let (mut sup, mut eq) = (0, 0);
                for _ in 0..trials {
                    let mut draw = |shift: f64| -> Vec<f64> {
                        (0..N_MAX).map(|_| shift + shape.draw(&mut rng)).collect()
                    };
                    let (a, b, c) = (draw(0.0), draw(0.0), draw(delta));
                    let n = |k: usize| N0 + STEP * k;
                    sup += usize::from((0..4).any(|k| welch(&a[..n(k)], &b[..n(k)]).p <= two[k]));
                    eq += usize::from((0..4).any(|k| tost(&c[..n(k)], &b[..n(k)], delta).p <= one[k]));
                }
                let se = (alpha * (1.0 - alpha) / trials as f64).sqrt();
                let (sup, eq) = (sup as f64 / trials as f64, eq as f64 / trials as f64);
                println!(
                    "{spending:?} {shape:?} α = {alpha}: superiority {sup:.5}, TOST {eq:.5} (σ {se:.5})"
                );
                assert!(
                    sup <= alpha + 3.0 * se && eq <= alpha + 3.0 * se,
                    "{spending:?} {shape:?} {alpha}"
                );
            }
        }
    }
}

/// The mean of a per-study fraction, with its standard error.
fn mean_fraction(trials: usize, mut fraction: impl FnMut() -> f64) -> (f64, f64) {
    let v: Vec<f64> = (0..trials).map(|_| fraction()).collect();
    let mean = v.iter().sum::<f64>() / trials as f64;
    let var = v.iter().map(|f| (f - mean) * (f - mean)).sum::<f64>() / (trials - 1) as f64;
    (mean, (var / trials as f64).sqrt())
}

/// The δ (in sd units) at which TOST at level α with n per arm and true difference 0 has
/// the given power (bisection; the power grows with δ).
fn planned_delta(n: usize, alpha: f64, power: f64) -> f64 {
    let (mut lo, mut hi) = (0.01, 10.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if power_equivalence(1.0, n, mid, 0.0, alpha) >= power {
            hi = mid
        } else {
            lo = mid
        }
    }
    hi
}
