//! Comparisons of per-seed scores (docs/design.md §11): means with Student-t intervals,
//! Welch's t-test, the smallest difference a design can detect, and TOST for equivalence within
//! ±δ. Student's t from statrs.
//!
//! Conventions: `a` is a setting's per-seed scores, `b` the control's; differences are
//! mean(a) − mean(b). Functions return NaN (or `None`) rather than panic on empty, too short or
//! NaN input; each says which. The reference numbers in the tests come from
//! `scripts/stats-reference.py` (scipy, statsmodels, rliable).

use statrs::distribution::{ContinuousCDF, StudentsT};

/// Mean, sample standard deviation (n − 1 in the divisor) and count of `v`. The deviation is
/// NaN below two values.
pub fn mean_sd(v: &[f64]) -> (f64, f64, usize) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    let sd = if n < 2 {
        f64::NAN
    } else {
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64).sqrt()
    };
    (m, sd, n)
}

/// The q-quantile of Student's t with `df` degrees of freedom (NaN when df ≤ 0).
pub(crate) fn t_quantile(q: f64, df: f64) -> f64 {
    if df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    StudentsT::new(0.0, 1.0, df)
        .map(|t| t.inverse_cdf(q))
        .unwrap_or(f64::NAN)
}

/// A mean with its two-sided confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Interval {
    pub mean: f64,
    /// Half-width: t(1 − α/2, n − 1)·s/√n (NaN for n < 2).
    pub half_width: f64,
    pub sd: f64,
    pub n: usize,
}

impl Interval {
    /// Lower end.
    pub fn lo(&self) -> f64 {
        self.mean - self.half_width
    }
    /// Upper end.
    pub fn hi(&self) -> f64 {
        self.mean + self.half_width
    }
}

/// Mean ± t(1 − α/2, n − 1)·s/√n: the (1 − α) interval of the mean of `v`.
pub fn t_interval(v: &[f64], alpha: f64) -> Interval {
    let (mean, sd, n) = mean_sd(v);
    let half_width = if n < 2 {
        f64::NAN
    } else {
        t_quantile(1.0 - alpha / 2.0, (n - 1) as f64) * sd / (n as f64).sqrt()
    };
    Interval {
        mean,
        half_width,
        sd,
        n,
    }
}

/// Welch's two-sample t-test.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Welch {
    /// m_a − m_b.
    pub diff: f64,
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
    /// Standard error of the difference, √(s_a²/n_a + s_b²/n_b).
    pub se: f64,
}

impl Welch {
    /// The (1 − α) interval of m_a − m_b: diff ± t(1 − α/2, df)·se (NaN ends where the test
    /// is undefined; the point itself when both samples are constant).
    pub fn diff_interval(&self, alpha: f64) -> (f64, f64) {
        if self.se == 0.0 {
            return (self.diff, self.diff);
        }
        let h = t_quantile(1.0 - alpha / 2.0, self.df) * self.se;
        (self.diff - h, self.diff + h)
    }
}

/// Welch's t-test of `a` against `b`: t = (m_a − m_b)/√(s_a²/n_a + s_b²/n_b), two-sided p
/// from Student's t with the Welch–Satterthwaite df. NaN where a sample has fewer than two
/// values; p = 1 when both samples are constant and equal, 0 when constant and different.
pub fn welch(a: &[f64], b: &[f64]) -> Welch {
    let (ma, sa, na) = mean_sd(a);
    let (mb, sb, nb) = mean_sd(b);
    let diff = ma - mb;
    if na < 2 || nb < 2 {
        return Welch {
            diff,
            t: f64::NAN,
            df: f64::NAN,
            p: f64::NAN,
            se: f64::NAN,
        };
    }
    let (va, vb) = (sa * sa / na as f64, sb * sb / nb as f64);
    let se2 = va + vb;
    if se2 == 0.0 {
        let p = if diff == 0.0 { 1.0 } else { 0.0 };
        return Welch {
            diff,
            t: if diff == 0.0 {
                0.0
            } else {
                diff.signum() * f64::INFINITY
            },
            df: f64::NAN,
            p,
            se: 0.0,
        };
    }
    let t = diff / se2.sqrt();
    let df = se2 * se2 / (va * va / (na - 1) as f64 + vb * vb / (nb - 1) as f64);
    let p = StudentsT::new(0.0, 1.0, df)
        .map(|d| 2.0 * d.cdf(-t.abs()))
        .unwrap_or(f64::NAN);
    Welch {
        diff,
        t,
        df,
        p,
        se: se2.sqrt(),
    }
}

/// The smallest difference of means that a two-sided test at `alpha` detects with `power`,
/// for two groups of `n` with common standard deviation `sd`:
/// Δ = (t(1 − α/2, 2n − 2) + t(power, 2n − 2))·sd·√(2/n).
pub fn detectable_difference(sd: f64, n: usize, alpha: f64, power: f64) -> f64 {
    if n < 2 {
        return f64::NAN;
    }
    let df = (2 * n - 2) as f64;
    (t_quantile(1.0 - alpha / 2.0, df) + t_quantile(power, df)) * sd * (2.0 / n as f64).sqrt()
}

/// Student's t CDF with `df` degrees of freedom (NaN when x or df is NaN or df ≤ 0).
pub(crate) fn t_cdf(x: f64, df: f64) -> f64 {
    if x.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    StudentsT::new(0.0, 1.0, df).map(|t| t.cdf(x)).unwrap_or(f64::NAN)
}

/// The larger of two p-values, NaN if either is (`f64::max` would drop a NaN).
fn max_nan(x: f64, y: f64) -> f64 {
    if x.is_nan() || y.is_nan() {
        f64::NAN
    } else {
        x.max(y)
    }
}

// ---- equivalence: TOST ---------------------------------------------------------------------

/// Two one-sided Welch tests (TOST) of equivalence of `a` and `b` within ±δ.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tost {
    /// d = m_a − m_b.
    pub diff: f64,
    /// √(s_a²/n_a + s_b²/n_b).
    pub se: f64,
    /// Welch–Satterthwaite degrees of freedom (NaN when se = 0).
    pub df: f64,
    /// The margin δ as given.
    pub delta: f64,
    /// p of H0⁻: d ≤ −δ, that is 1 − T_df((d + δ)/se).
    pub p_lower: f64,
    /// p of H0⁺: d ≥ +δ, that is T_df((d − δ)/se).
    pub p_upper: f64,
    /// max(p_lower, p_upper): equivalence within ±δ is shown at level α when p ≤ α.
    pub p: f64,
}

/// TOST of d = mean(a) − mean(b) against the margin δ with Welch's standard error and df:
/// p⁻ = 1 − T_df((d + δ)/se), p⁺ = T_df((d − δ)/se), p = max(p⁻, p⁺). This is statsmodels'
/// `ttost_ind(a, b, -delta, delta, usevar="unequal")` (its p1, p2 and p).
///
/// Degenerate cases: fewer than two values in a sample, any NaN, or a NaN δ give NaN p-values
/// (and NaN se, df); both samples constant (se = 0) give p⁻ = 0 if d > −δ else 1 and
/// p⁺ = 0 if d < δ else 1, so p = 0 exactly when |d| < δ. A margin δ ≤ 0 is allowed but can
/// never show equivalence (p ≥ ½).
pub fn tost(a: &[f64], b: &[f64], delta: f64) -> Tost {
    let w = welch(a, b);
    let indicator = |holds: bool| if holds { 0.0 } else { 1.0 };
    let (p_lower, p_upper) = if w.se.is_nan() || delta.is_nan() {
        (f64::NAN, f64::NAN)
    } else if w.se == 0.0 {
        (indicator(w.diff > -delta), indicator(w.diff < delta))
    } else {
        // 1 − T(x) = T(−x): no cancellation for the small p-values that matter.
        (
            t_cdf(-(w.diff + delta) / w.se, w.df),
            t_cdf((w.diff - delta) / w.se, w.df),
        )
    };
    Tost {
        diff: w.diff,
        se: w.se,
        df: w.df,
        delta,
        p_lower,
        p_upper,
        p: max_nan(p_lower, p_upper),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_tables() {
        // scipy stats.t.ppf: 2.7764451051977934, 2.306004135204166, 0.8888895177670202.
        assert!((t_quantile(0.975, 4.0) - 2.776_445_105_197_793).abs() < 1e-8);
        assert!((t_quantile(0.975, 8.0) - 2.306_004_135_204_166).abs() < 1e-8);
        assert!((t_quantile(0.8, 8.0) - 0.888_889_517_767_020_2).abs() < 1e-8);
    }

    #[test]
    fn interval_and_welch_match_hand_computation() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let i = t_interval(&a, 0.05);
        assert_eq!(i.mean, 3.0);
        assert!((i.sd - 2.5f64.sqrt()).abs() < 1e-12);
        assert!((i.half_width - 2.776_445_105_197_793 * (2.5f64 / 5.0).sqrt()).abs() < 1e-8);
        // scipy 1.x stats.ttest_ind([1,2,3,4,5], [3,4,5,6,8], equal_var=False):
        // t = -1.9756583222945239, df = 7.711133400200603, p = 0.08495606629724337.
        let w = welch(&a, &[3.0, 4.0, 5.0, 6.0, 8.0]);
        assert!((w.t + 1.975_658_322_294_524).abs() < 1e-12, "{w:?}");
        assert!((w.df - 7.711_133_400_200_603).abs() < 1e-9, "{w:?}");
        assert!((w.p - 0.084_956_066_297_243_37).abs() < 1e-9, "{w:?}");
        // scipy ttest_ind(...).confidence_interval(0.95): (-4.784698226331204, 0.38469822633120376).
        let (lo, hi) = w.diff_interval(0.05);
        assert!((lo + 4.784_698_226_331_204).abs() < 1e-8 && (hi - 0.384_698_226_331_203_8).abs() < 1e-8);
    }

    #[test]
    fn detectable_difference_is_about_two_sd_at_five_seeds() {
        // docs/design.md §11: n = 5, α = 0.05, power 0.8: Δ ≈ (2.306 + 0.889)·s·0.632 ≈ 2.02·s.
        let d = detectable_difference(1.0, 5, 0.05, 0.8);
        assert!((d - 2.0207).abs() < 1e-3, "{d}");
    }

    // ---- the decisive comparisons' statistics; numbers from scripts/stats-reference.py ------

    const A: [f64; 8] = [312.4, 287.9, 301.2, 295.6, 330.1, 276.8, 305.3, 298.7];
    const B: [f64; 7] = [290.2, 305.8, 281.4, 299.9, 310.6, 268.3, 293.1];

    fn close(x: f64, y: f64, tol: f64) -> bool {
        (x - y).abs() <= tol * (1.0 + y.abs())
    }

    /// TOST against statsmodels' `ttost_ind(A, B, -δ, δ, usevar="unequal")` (scripts/
    /// stats-reference.py): δ = 30, 60 reject at 5%, δ = 5, 15 do not; p_lower is statsmodels'
    /// p1 and p_upper its p2, so swapping the sides, using a two-sided p or the pooled df fails.
    #[test]
    fn tost_matches_statsmodels() {
        // (δ, p, p1, p2, df)
        let reference = [
            (
                5.0,
                0.6561400674884181,
                0.0585600878564747,
                0.6561400674884181,
                12.965667973345019,
            ),
            (
                15.0,
                0.20361270304419615,
                0.005688210031988786,
                0.20361270304419615,
                12.965667973345019,
            ),
            (
                30.0,
                0.008158376924265413,
                0.00016034894229336705,
                0.008158376924265413,
                12.965667973345019,
            ),
            (
                60.0,
                9.226985463526521e-06,
                4.791444665036943e-07,
                9.226985463526521e-06,
                12.965667973345019,
            ),
        ];
        for (delta, p, p1, p2, df) in reference {
            let t = tost(&A, &B, delta);
            assert!(close(t.df, df, 1e-12), "{t:?}");
            assert!(
                close(t.p_lower, p1, 1e-9) && close(t.p_upper, p2, 1e-9),
                "{delta}: {t:?}"
            );
            assert!(close(t.p, p, 1e-9), "{delta}: {t:?}");
            assert_eq!(t.p <= 0.05, delta >= 30.0);
        }
        // The mirror image swaps the sides.
        let t = tost(&B, &A, 15.0);
        assert!(close(t.p_upper, 0.005688210031988786, 1e-9) && close(t.p_lower, 0.20361270304419615, 1e-9));
    }

    #[test]
    fn tost_degenerate_cases() {
        assert!(tost(&[1.0], &[1.0, 2.0], 1.0).p.is_nan());
        assert!(tost(&[], &[], 1.0).p.is_nan());
        assert!(tost(&[1.0, f64::NAN], &[1.0, 2.0], 1.0).p.is_nan());
        assert!(tost(&A, &B, f64::NAN).p.is_nan());
        let t = tost(&[2.0, 2.0], &[1.5, 1.5], 1.0);
        assert_eq!((t.se, t.p_lower, t.p_upper, t.p), (0.0, 0.0, 0.0, 0.0));
        let t = tost(&[2.0, 2.0], &[0.5, 0.5], 1.0);
        assert_eq!((t.p_lower, t.p_upper, t.p), (0.0, 1.0, 1.0));
        assert_eq!(tost(&[2.0, 2.0], &[1.0, 1.0], 1.0).p, 1.0); // |d| = δ is not inside
        assert!(tost(&A, &B, 0.0).p >= 0.5);
    }

    /// The 90% interval against scipy's `ttest_ind(A, B, equal_var=False)
    /// .confidence_interval(0.90)`; a 95% or a pooled-df interval would be off by far more.
    #[test]
    fn welch_90_interval_matches_scipy() {
        let (lo, hi) = welch(&A, &B).diff_interval(0.10);
        assert!(
            close(lo, -5.729854622091651, 1e-9) && close(hi, 22.21556890780591, 1e-9),
            "{lo} {hi}"
        );
    }
}
