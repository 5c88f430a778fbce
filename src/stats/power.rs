//! Power and sample size of two-arm comparisons (superiority and equivalence) through the
//! noncentral t, which is computed by our own quadrature over the chi distribution of the
//! standard deviation; Φ from [`crate::physics`]. Reference numbers in the tests:
//! `scripts/stats-reference.py` (scipy, statsmodels); scipy's noncentral t CDF is the table
//! `tests/data/stats/nct_scipy.csv`.

use statrs::function::gamma::ln_gamma;

use super::compare::t_quantile;
use crate::physics::phi;

// ---- quadrature over the chi distribution; the noncentral t ----------------------------------

/// Gauss–Kronrod 15-point nodes (positive half, QUADPACK's qk15) with the Kronrod weights and
/// the weights of the embedded 7-point Gauss rule (on nodes 1, 3, 5, 7).
const GK_X: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const GK_WK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
const GK_WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The Kronrod and Gauss estimates of ∫_a^b f.
fn gauss_kronrod(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let (mut k, mut g) = (0.0, 0.0);
    for i in 0..8 {
        let y = if i == 7 {
            f(c)
        } else {
            f(c - h * GK_X[i]) + f(c + h * GK_X[i])
        };
        k += GK_WK[i] * y;
        if i % 2 == 1 {
            g += GK_WG[i / 2] * y;
        }
    }
    (k * h, g * h)
}

/// ∫_a^b f by adaptive Gauss–Kronrod: a panel is halved until its Kronrod and Gauss estimates
/// agree within its share of `tol` (absolute), at most 400 halvings in all (the integrands here
/// are smooth and need far fewer; the budget bounds the work if rounding noise stalls the
/// estimates). NaN if f gives NaN.
fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    fn adapt(f: &dyn Fn(f64) -> f64, a: f64, b: f64, est: (f64, f64), tol: f64, budget: &mut u32) -> f64 {
        let (k, g) = est;
        if k.is_nan() || (k - g).abs() <= tol || *budget == 0 {
            return k;
        }
        *budget -= 1;
        let m = 0.5 * (a + b);
        let (left, right) = (gauss_kronrod(f, a, m), gauss_kronrod(f, m, b));
        adapt(f, a, m, left, 0.5 * tol, budget) + adapt(f, m, b, right, 0.5 * tol, budget)
    }
    adapt(f, a, b, gauss_kronrod(f, a, b), tol, &mut 400)
}

/// ln(1 + u) − u without cancellation: the series −u²/2 + u³/3 − … for |u| < 0.1, else directly.
fn ln_1p_minus(u: f64) -> f64 {
    if u.abs() >= 0.1 {
        return u.ln_1p() - u;
    }
    // Σ_{k≥2} (−1)^{k+1} u^k / k, summed from the smallest term (|u|^18/18 < 1e-19·u²).
    let mut sum = 0.0;
    for k in (2..=18).rev() {
        let sign = if k % 2 == 0 { -1.0 } else { 1.0 };
        sum = sum * u + sign / k as f64;
    }
    sum * u * u
}

/// ln Γ(a) − [(a − ½)·ln a − a + ½·ln 2π]: Stirling's series from a = 10 on (error below
/// 1e-16), statrs' ln Γ below.
fn ln_gamma_correction(a: f64) -> f64 {
    if a >= 10.0 {
        let r = 1.0 / (a * a);
        (1.0 / 12.0 - r * (1.0 / 360.0 - r * (1.0 / 1260.0 - r / 1680.0))) / a
    } else {
        ln_gamma(a) - ((a - 0.5) * a.ln() - a + 0.5 * (2.0 * std::f64::consts::PI).ln())
    }
}

/// The distribution of S = √(V/ν), V ~ χ²(ν): the ratio of a sample standard deviation with ν
/// degrees of freedom to the true one.
struct ChiScale {
    half_nu: f64,
    /// ln of the density's constant, arranged so that large ν loses no precision.
    ln_c: f64,
    /// S's range outside which each tail holds below e⁻⁴⁰ (Laurent–Massart bounds on χ²).
    lo: f64,
    hi: f64,
}

impl ChiScale {
    fn new(nu: f64) -> ChiScale {
        let a = 0.5 * nu;
        let ln_c = std::f64::consts::LN_2 + 0.5 * a.ln()
            - 0.5 * (2.0 * std::f64::consts::PI).ln()
            - ln_gamma_correction(a);
        let x = 40.0;
        let spread = 2.0 * (nu * x).sqrt();
        ChiScale {
            half_nu: a,
            ln_c,
            lo: ((nu - spread).max(0.0) / nu).sqrt(),
            hi: ((nu + spread + 2.0 * x) / nu).sqrt(),
        }
    }

    /// The density of S at s > 0: ln f = ln_c + a·(2(ln(1+u) − u) − u²) − ln s with u = s − 1,
    /// a = ν/2 (the same as 2ν^{ν/2}s^{ν−1}e^{−νs²/2}/(2^{ν/2}Γ(ν/2)), without cancellation).
    fn density(&self, s: f64) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        let u = s - 1.0;
        (self.ln_c + self.half_nu * (2.0 * ln_1p_minus(u) - u * u) - s.ln()).exp()
    }

    /// E[g(S); S ≤ upto] by adaptive quadrature over eight panels of S's range (to about
    /// 1e-12 absolute for the bounded g used here).
    fn expect(&self, g: &dyn Fn(f64) -> f64, upto: f64) -> f64 {
        let hi = self.hi.min(upto);
        if hi.is_nan() || hi <= self.lo {
            return 0.0;
        }
        let f = |s: f64| self.density(s) * g(s);
        let panels = 8;
        let w = (hi - self.lo) / panels as f64;
        (0..panels)
            .map(|i| integrate(&f, self.lo + i as f64 * w, self.lo + (i + 1) as f64 * w, 1e-12))
            .sum()
    }
}

/// P(T ≤ t) (`upper` false) or P(T > t) (`upper` true) for the noncentral t.
fn nct_tail(t: f64, df: f64, ncp: f64, upper: bool) -> f64 {
    if t.is_nan() || df.is_nan() || ncp.is_nan() || df <= 0.0 || ncp.is_infinite() {
        return f64::NAN;
    }
    if t.is_infinite() {
        return if (t > 0.0) == upper { 0.0 } else { 1.0 };
    }
    let sign = if upper { -1.0 } else { 1.0 };
    ChiScale::new(df)
        .expect(&|s| phi(sign * (t * s - ncp)), f64::INFINITY)
        .clamp(0.0, 1.0)
}

/// The CDF of the noncentral t with `df` degrees of freedom and noncentrality `ncp`, the law of
/// (Z + ncp)/√(V/df) with Z ~ N(0, 1), V ~ χ²(df): F(t) = E[Φ(t·S − ncp)], S = √(V/df), by
/// adaptive Gauss–Kronrod quadrature over S's density with [`crate::physics::phi`] (statrs has
/// no noncentral t). Within 1e-9 of scipy's `stats.nct.cdf` over df 2..200, ncp −10..10 (test
/// `nct_cdf_matches_scipy`). NaN for a NaN argument, df ≤ 0 or an infinite ncp.
pub fn nct_cdf(t: f64, df: f64, ncp: f64) -> f64 {
    nct_tail(t, df, ncp, false)
}

/// 1 − [`nct_cdf`], computed directly (E[Φ(ncp − t·S)]) so that small upper tails keep their
/// precision.
pub fn nct_sf(t: f64, df: f64, ncp: f64) -> f64 {
    nct_tail(t, df, ncp, true)
}

// ---- power and sample size -------------------------------------------------------------------

/// Whether the design's common arguments can be used: n ≥ 2, finite sd > 0, α in (0, 1).
fn design_ok(sd: f64, n: usize, alpha: f64) -> bool {
    n >= 2 && sd > 0.0 && sd.is_finite() && alpha > 0.0 && alpha < 1.0
}

/// Power of the two-sided pooled-variance t-test at level α of two arms of `n` with common
/// standard deviation `sd` when the true difference of means is `diff`: with df = 2n − 2,
/// ncp = diff/(sd·√(2/n)) and c = t(1 − α/2, df), P(T > c) + P(T < −c) for T noncentral t —
/// both tails, as statsmodels' `TTestIndPower().power(effect_size=diff/sd, nobs1=n,
/// alpha=alpha, ratio=1, alternative="two-sided")`. α itself at diff = 0. NaN when n < 2,
/// sd is not finite and > 0, α is not in (0, 1), or diff is NaN.
pub fn power_superiority(sd: f64, n: usize, diff: f64, alpha: f64) -> f64 {
    if !design_ok(sd, n, alpha) || diff.is_nan() {
        return f64::NAN;
    }
    let df = 2.0 * n as f64 - 2.0;
    let ncp = diff / (sd * (2.0 / n as f64).sqrt());
    power_two_sided(ncp, df, alpha)
}

/// Power of a two-sided t-test at level α whose statistic is noncentral t with `df` degrees of
/// freedom and noncentrality `ncp`: P(T > c) + P(T < −c) with c = t(1 − α/2, df).
pub fn power_two_sided(ncp: f64, df: f64, alpha: f64) -> f64 {
    let c = t_quantile(1.0 - alpha / 2.0, df);
    nct_sf(c, df, ncp) + nct_cdf(-c, df, ncp)
}

/// Φ(u) − Φ(l), 0 when l ≥ u; through the upper tail when both are positive (no cancellation).
fn normal_band(l: f64, u: f64) -> f64 {
    if l >= u {
        0.0
    } else if l > 0.0 {
        phi(-l) - phi(-u)
    } else {
        phi(u) - phi(l)
    }
}

/// Power of TOST within ±δ, each one-sided test at level α, for two arms of `n` with common
/// standard deviation `sd` and pooled-variance t-tests (df = 2n − 2), when the true difference
/// is `true_diff`: P(both one-sided nulls rejected). Exact (the bivariate noncentral t, Owen's
/// Q, written as one integral): with k = sd·√(2/n), c = t(1 − α, df) and S the ratio of the
/// pooled sample sd to sd,
/// power = E[max(0, Φ((δ − Δ)/k − c·S) − Φ((−δ − Δ)/k + c·S))],
/// integrated over S's chi density up to S = δ/(k·c), where the band closes.
///
/// The procedure itself uses Welch's df, a little below 2n − 2, so its power is a little lower
/// (see the test `equivalence_power_matches_monte_carlo`). statsmodels has no TOST power for two
/// independent means (its `tt_ind_solve_power` and `TTestIndPower` are superiority only), so
/// this is checked against a Monte Carlo of the pooled TOST and an independent scipy quadrature
/// of the same formula. NaN for the cases of [`power_superiority`] and α ≥ ½ (c ≤ 0); 0 for
/// δ ≤ 0.
pub fn power_equivalence(sd: f64, n: usize, delta: f64, true_diff: f64, alpha: f64) -> f64 {
    if !design_ok(sd, n, alpha) || alpha >= 0.5 || delta.is_nan() || true_diff.is_nan() {
        return f64::NAN;
    }
    if delta <= 0.0 {
        return 0.0;
    }
    let df = 2.0 * n as f64 - 2.0;
    let k = sd * (2.0 / n as f64).sqrt();
    let c = t_quantile(1.0 - alpha, df);
    let (upper, lower) = ((delta - true_diff) / k, (-delta - true_diff) / k);
    let band = |s: f64| normal_band(lower + c * s, upper - c * s);
    ChiScale::new(df).expect(&band, delta / (k * c)).clamp(0.0, 1.0)
}

/// The smallest n in [2, n_cap] with power(n) ≥ `target` (the powers here grow with n); None
/// when n_cap < 2, `target` is not in (0, 1) or power(n_cap) falls short or is NaN. The search
/// gallops from `guess` (the normal approximation, which the t-based n exceeds by a few at
/// most) to a bracket and bisects it, so it costs a handful of power evaluations instead of
/// the ~log₂(n_cap) of a bisection over [2, n_cap] — what keeps `sweep power` fast.
fn smallest_n(n_cap: usize, target: f64, guess: f64, power: impl Fn(usize) -> f64) -> Option<usize> {
    if n_cap < 2 || !(target > 0.0 && target < 1.0) {
        return None;
    }
    let ok = |n: usize| power(n) >= target;
    let g = if guess.is_finite() {
        (guess.ceil().max(2.0) as usize).min(n_cap)
    } else {
        n_cap
    };
    // A bracket: lo fails (or is 1, "too few", never evaluated), hi passes.
    let (mut lo, mut hi) = if ok(g) {
        let (mut hi, mut step) = (g, 1usize);
        loop {
            if hi <= 2 {
                break (1, hi);
            }
            let c = hi.saturating_sub(step).max(2);
            if ok(c) {
                hi = c;
                step *= 2;
            } else {
                break (c, hi);
            }
        }
    } else {
        let (mut lo, mut step) = (g, 1usize);
        loop {
            if lo >= n_cap {
                return None;
            }
            let c = (lo + step).min(n_cap);
            if ok(c) {
                break (lo, c);
            }
            lo = c;
            step *= 2;
        }
    };
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if ok(mid) { hi = mid } else { lo = mid }
    }
    Some(hi)
}

/// The normal approximation of the per-arm n: 2(z_a + z_b)²(sd/d)².
fn normal_n(sd: f64, d: f64, za: f64, zb: f64) -> f64 {
    2.0 * (za + zb) * (za + zb) * (sd / d) * (sd / d)
}

/// The smallest per-arm n ≥ 2 at which [`power_superiority`]`(sd, n, diff, alpha)` reaches
/// `power`; None beyond `n_cap` or for unusable arguments. ⌈statsmodels'
/// `TTestIndPower().solve_power(effect_size=diff/sd, alpha=alpha, power=power)`⌉.
pub fn n_for_superiority(sd: f64, diff: f64, alpha: f64, power: f64, n_cap: usize) -> Option<usize> {
    let guess = normal_n(
        sd,
        diff,
        crate::physics::phi_inv(1.0 - alpha / 2.0),
        crate::physics::phi_inv(power),
    );
    smallest_n(n_cap, power, guess, |n| power_superiority(sd, n, diff, alpha))
}

/// The smallest per-arm n ≥ 2 at which TOST within ±δ at level α reaches `power` when the
/// true difference is 0 ([`power_equivalence`]`(sd, n, delta, 0, alpha)`); None beyond `n_cap`
/// or for unusable arguments. For a family of m hypotheses under Holm, plan with α/m.
pub fn n_for_equivalence(sd: f64, delta: f64, alpha: f64, power: f64, n_cap: usize) -> Option<usize> {
    let guess = normal_n(
        sd,
        delta,
        crate::physics::phi_inv(1.0 - alpha),
        crate::physics::phi_inv((1.0 + power) / 2.0),
    );
    smallest_n(n_cap, power, guess, |n| {
        power_equivalence(sd, n, delta, 0.0, alpha)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::compare::{mean_sd, t_cdf};
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// scipy's `stats.nct.cdf(t, df, ncp)` for df in {2, 3, 7, 20, 61, 200}, ncp in −10..10 and t
    /// in −12..11 (scripts/stats-reference.py): all within 1e-9 (the brief asks 1e-7); the
    /// survival function agrees with 1 − CDF.
    #[test]
    fn nct_cdf_matches_scipy() {
        let mut worst: f64 = 0.0;
        for &(df, ncp, t, want) in &nct_scipy() {
            let got = nct_cdf(t, df, ncp);
            worst = worst.max((got - want).abs());
            assert!(
                (got - want).abs() < 1e-9,
                "nct_cdf({t}, {df}, {ncp}) = {got}, scipy {want}"
            );
            assert!((nct_sf(t, df, ncp) - (1.0 - want)).abs() < 1e-9);
        }
        println!("nct_cdf worst |error| against scipy: {worst:e}");
        // ncp = 0 is Student's t.
        assert!((nct_cdf(1.7, 9.0, 0.0) - t_cdf(1.7, 9.0)).abs() < 1e-12);
        assert!(nct_cdf(f64::NAN, 3.0, 0.0).is_nan() && nct_cdf(1.0, 0.0, 0.0).is_nan());
        assert_eq!(
            (
                nct_cdf(f64::INFINITY, 3.0, 1.0),
                nct_cdf(f64::NEG_INFINITY, 3.0, 1.0)
            ),
            (1.0, 0.0)
        );
        // Large df tends to the normal: no loss of precision in the chi density.
        assert!((nct_cdf(1.5, 1e9, 0.5) - phi(1.0)).abs() < 1e-7);
    }

    /// Power against statsmodels' `TTestIndPower().power(...)` (both tails added; one tail only,
    /// α instead of α/2, or df = n − 1 fail), and n against ⌈`solve_power`⌉.
    #[test]
    fn superiority_power_and_n_match_statsmodels() {
        let power = [
            (0.5, 20, 0.05, 0.3379390289250411),
            (1.0, 5, 0.05, 0.28629549338059757),
            (1.3, 12, 0.01, 0.6433423304218365),
            (0.2, 60, 0.05, 0.1923746457162748),
            (2.5, 3, 0.1, 0.8048600473591906),
            (-0.8, 15, 0.05, 0.5617848517410415),
        ];
        for (es, n, alpha, want) in power {
            let got = power_superiority(2.0, n, 2.0 * es, alpha);
            assert!((got - want).abs() < 1e-9, "{es} {n} {alpha}: {got} vs {want}");
        }
        assert!((power_superiority(1.0, 10, 0.0, 0.05) - 0.05).abs() < 1e-10);
        let n = [
            (0.5, 0.05, 0.8, 64),
            (1.0, 0.05, 0.8, 17),
            (1.0, 0.01, 0.9, 32),
            (2.0, 0.05, 0.8, 6),
            (0.3, 0.05, 0.8, 176),
            (0.8, 0.00625, 0.8, 42),
        ];
        for (es, alpha, target, want) in n {
            assert_eq!(
                n_for_superiority(1.0, es, alpha, target, 10_000),
                Some(want),
                "{es} {alpha} {target}"
            );
        }
        assert_eq!(n_for_superiority(1.0, 0.5, 0.05, 0.8, 63), None);
        assert_eq!(n_for_superiority(1.0, 0.5, 0.05, 0.8, 64), Some(64));
        assert_eq!(n_for_superiority(1.0, 0.5, 0.05, 1.0, 1000), None);
        assert!(
            power_superiority(1.0, 1, 1.0, 0.05).is_nan() && power_superiority(0.0, 5, 1.0, 0.05).is_nan()
        );
        assert!(
            power_superiority(1.0, 5, f64::NAN, 0.05).is_nan()
                && power_superiority(1.0, 5, 1.0, 1.0).is_nan()
        );
    }

    /// TOST power against an independent scipy quadrature of the same exact formula (scripts/
    /// stats-reference.py; statsmodels has no TOST power for two means) to 1e-9, and against a
    /// Monte Carlo of the pooled-variance TOST (seed 20240611, 200,000 trials per case, within
    /// 3 standard errors): a level of α/2 per side, or z instead of t quantiles, is caught by
    /// both.
    #[test]
    fn equivalence_power_matches_quadrature_and_monte_carlo() {
        let reference = [
            (1.0, 10, 1.0, 0.0, 0.05, 0.3909392221629169),
            (1.0, 10, 1.0, 0.3, 0.05, 0.3228665712663897),
            (2.0, 20, 1.5, -0.5, 0.05, 0.3912865993937571),
            (1.0, 5, 1.0, 0.0, 0.05, 0.0687032148583754),
            (1.0, 20, 1.0, 0.0, 0.00625, 0.41024094363757846),
            (1.0, 40, 0.5, 0.1, 0.025, 0.18143012006713333),
        ];
        for (sd, n, delta, diff, alpha, want) in reference {
            let got = power_equivalence(sd, n, delta, diff, alpha);
            assert!(
                (got - want).abs() < 1e-9,
                "{sd} {n} {delta} {diff} {alpha}: {got} vs {want}"
            );
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(20240611);
        for (sd, n, delta, diff, alpha, want) in reference.into_iter().take(4) {
            let (rate, se) = tost_power_monte_carlo(&mut rng, sd, n, delta, diff, alpha, 200_000);
            assert!(
                (rate - want).abs() <= 3.0 * se,
                "{n} {delta} {diff}: MC {rate} ± {se} vs {want}"
            );
        }
        assert_eq!(power_equivalence(1.0, 10, 0.0, 0.0, 0.05), 0.0);
        assert!(power_equivalence(1.0, 10, 1.0, 0.0, 0.5).is_nan());
        assert!(power_equivalence(1.0, 1, 1.0, 0.0, 0.05).is_nan());
    }

    /// The rate at which the pooled-variance TOST rejects, with its standard error.
    fn tost_power_monte_carlo(
        rng: &mut Xoshiro256PlusPlus,
        sd: f64,
        n: usize,
        delta: f64,
        diff: f64,
        alpha: f64,
        trials: usize,
    ) -> (f64, f64) {
        use rand::RngExt;
        let df = (2 * n - 2) as f64;
        let c = t_quantile(1.0 - alpha, df);
        let mut hits = 0usize;
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        for _ in 0..trials {
            for (x, y) in a.iter_mut().zip(b.iter_mut()) {
                *x = diff + sd * rng.sample::<f64, _>(rand_distr::StandardNormal);
                *y = sd * rng.sample::<f64, _>(rand_distr::StandardNormal);
            }
            let (ma, sa, _) = mean_sd(&a);
            let (mb, sb, _) = mean_sd(&b);
            let se = ((sa * sa + sb * sb) / n as f64).sqrt(); // pooled, equal n
            let d = ma - mb;
            hits += usize::from((d + delta) / se > c && (d - delta) / se < -c);
        }
        let rate = hits as f64 / trials as f64;
        (rate, (rate * (1.0 - rate) / trials as f64).sqrt())
    }

    #[test]
    fn n_for_equivalence_is_smallest() {
        let n = n_for_equivalence(1.0, 1.0, 0.05, 0.8, 1000).unwrap();
        assert!(power_equivalence(1.0, n, 1.0, 0.0, 0.05) >= 0.8);
        assert!(power_equivalence(1.0, n - 1, 1.0, 0.0, 0.05) < 0.8);
        assert_eq!(n_for_equivalence(1.0, 1.0, 0.05, 0.8, n - 1), None);
        assert_eq!(n_for_equivalence(1.0, 1.0, 0.05, 0.8, 1), None);
        assert_eq!(n_for_equivalence(1.0, f64::NAN, 0.05, 0.8, 100), None);
    }

    /// scipy `stats.nct.cdf(t, df, ncp)`: (df, ncp, t, cdf) from `tests/data/stats/nct_scipy.csv`.
    fn nct_scipy() -> Vec<(f64, f64, f64, f64)> {
        let text = include_str!("../../tests/data/stats/nct_scipy.csv");
        let rows: Vec<_> = text
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(|l| {
                let v: Vec<f64> = l.splitn(5, ',').take(4).map(|x| x.parse().unwrap()).collect();
                (v[0], v[1], v[2], v[3])
            })
            .collect();
        assert_eq!(rows.len(), 252);
        rows
    }
}
