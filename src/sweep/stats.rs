//! Statistics over seeds (DESIGN §11): Student-t intervals, Welch's t-test, Holm's
//! correction and the smallest difference a design can detect. Distributions from statrs.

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
fn t_quantile(q: f64, df: f64) -> f64 {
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

/// Holm's step-down adjusted p-values, in the order given: sort ascending, adjusted
/// p₍ᵢ₎ = max over j ≤ i of min(1, (m − j + 1)·p₍ⱼ₎). NaN p-values stay NaN and do not count
/// in m.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    idx.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = idx.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut run = 0.0f64;
    for (j, &i) in idx.iter().enumerate() {
        run = run.max(((m - j) as f64 * p[i]).min(1.0));
        out[i] = run;
    }
    out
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
    fn holm_adjusts_step_down() {
        // p = (0.01, 0.04, 0.03) with m = 3: sorted 0.01·3 = 0.03, 0.03·2 = 0.06, 0.04·1 → max 0.06.
        let h = holm(&[0.01, 0.04, 0.03]);
        assert!((h[0] - 0.03).abs() < 1e-12 && (h[2] - 0.06).abs() < 1e-12 && (h[1] - 0.06).abs() < 1e-12);
        assert!(holm(&[f64::NAN, 0.2])[0].is_nan());
        assert_eq!(holm(&[f64::NAN, 0.2])[1], 0.2);
    }

    #[test]
    fn detectable_difference_is_about_two_sd_at_five_seeds() {
        // DESIGN §11: n = 5, α = 0.05, power 0.8: Δ ≈ (2.306 + 0.889)·s·0.632 ≈ 2.02·s.
        let d = detectable_difference(1.0, 5, 0.05, 0.8);
        assert!((d - 2.0207).abs() < 1e-3, "{d}");
    }
}
