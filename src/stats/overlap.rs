//! The difference of two arms whose runs share seeds: the partially overlapping samples t-test
//! (Derrick, Toher & White, "How to compare the means of two samples that include paired
//! observations and independent observations", The Quantitative Methods for Psychology 13(2),
//! 2017: the statistic T_new2, Welch-like, unequal variances).
//!
//! Arms of a design grid run seeds first, first + 1, …; an arm with n seeds and its control with
//! n_c ≥ n share the first n of them. Runs of one seed share the environment's and the networks'
//! initial draws, so their scores correlate, and pairing by seed removes that shared part of
//! the variance; the control's extra seeds (Dunnett's allocation gives the control √k times
//! the seeds of each of its k arms) are independent observations. With x̄₁, x̄₂ the means of
//! all of each arm's scores, S₁, S₂ their standard deviations, r the correlation of the n_p
//! paired scores, and n₁, n₂ the counts,
//!
//!   se² = S₁²/n₁ + S₂²/n₂ − 2·r·S₁·S₂·n_p/(n₁·n₂),
//!   df  = (n_p − 1) + (γ − n_p + 1)·(n_a + n_b)/(n_a + n_b + 2·n_p),
//!
//! γ Welch–Satterthwaite's df and n_a = n₁ − n_p, n_b = n₂ − n_p the unpaired counts. With every
//! score paired it is the paired t-test on the per-seed differences (df n − 1); with none it is
//! Welch's test. Tests here hold both reductions against scipy's `ttest_rel` and `ttest_ind`.

use super::compare::{mean_sd, t_cdf, t_quantile};

/// The difference d = mean(a) − mean(b) with its standard error and df.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Difference {
    /// d = x̄_a − x̄_b, each mean over all of its arm's scores.
    pub diff: f64,
    /// The standard error of d (NaN when undefined).
    pub se: f64,
    /// The degrees of freedom (NaN when undefined).
    pub df: f64,
    /// Scores in each arm and scores paired by seed.
    pub n_a: usize,
    pub n_b: usize,
    pub n_paired: usize,
}

impl Difference {
    /// p of H0: d ≥ shift against d < shift (one-sided): T_df((d − shift)/se).
    pub fn p_below(&self, shift: f64) -> f64 {
        self.tail((self.diff - shift) / self.se, self.diff < shift)
    }

    /// p of H0: d ≤ shift against d > shift (one-sided): 1 − T_df((d − shift)/se).
    pub fn p_above(&self, shift: f64) -> f64 {
        self.tail(-(self.diff - shift) / self.se, self.diff > shift)
    }

    /// Two-sided p of H0: d = shift.
    pub fn p_two_sided(&self, shift: f64) -> f64 {
        let (lo, hi) = (self.p_below(shift), self.p_above(shift));
        // f64::min drops a NaN; an undefined test must stay NaN.
        if lo.is_nan() || hi.is_nan() {
            f64::NAN
        } else {
            (2.0 * lo.min(hi)).min(1.0)
        }
    }

    /// TOST's p of H0: |d| ≥ δ: the larger of the two one-sided p-values.
    pub fn p_equivalence(&self, delta: f64) -> f64 {
        let (lo, hi) = (self.p_above(-delta), self.p_below(delta));
        if lo.is_nan() || hi.is_nan() {
            f64::NAN
        } else {
            lo.max(hi)
        }
    }

    /// The two-sided (1 − α) interval of d: d ± t(1 − α/2, df)·se.
    pub fn interval(&self, alpha: f64) -> (f64, f64) {
        if self.se == 0.0 {
            return (self.diff, self.diff);
        }
        let h = t_quantile(1.0 - alpha / 2.0, self.df) * self.se;
        (self.diff - h, self.diff + h)
    }

    /// T_df(x); with se = 0 the test is decided by the sign alone (`holds`: the alternative
    /// holds exactly).
    fn tail(&self, x: f64, holds: bool) -> f64 {
        if self.se.is_nan() || self.diff.is_nan() {
            f64::NAN
        } else if self.se == 0.0 {
            if holds { 0.0 } else { 1.0 }
        } else {
            t_cdf(x, self.df)
        }
    }
}

/// The partially overlapping samples test of `a` against `b`, each a list of (seed, score);
/// scores of one seed in both arms are paired. NaN se and df when an arm has fewer than two
/// scores, a seed repeats within an arm, or a score is NaN.
pub fn difference(a: &[(u64, f64)], b: &[(u64, f64)]) -> Difference {
    let xa: Vec<f64> = a.iter().map(|s| s.1).collect();
    let xb: Vec<f64> = b.iter().map(|s| s.1).collect();
    let (ma, sa, na) = mean_sd(&xa);
    let (mb, sb, nb) = mean_sd(&xb);
    let pairs: Vec<(f64, f64)> = a
        .iter()
        .filter_map(|(s, x)| b.iter().find(|(t, _)| t == s).map(|(_, y)| (*x, *y)))
        .collect();
    let np = pairs.len();
    let mut out = Difference {
        diff: ma - mb,
        se: f64::NAN,
        df: f64::NAN,
        n_a: na,
        n_b: nb,
        n_paired: np,
    };
    let repeats = |v: &[(u64, f64)]| (1..v.len()).any(|i| v[..i].iter().any(|(s, _)| *s == v[i].0));
    if na < 2 || nb < 2 || repeats(a) || repeats(b) || xa.iter().chain(&xb).any(|x| x.is_nan()) {
        return out;
    }
    let (va, vb) = (sa * sa / na as f64, sb * sb / nb as f64);
    // The paired scores' correlation r times S₁S₂ is their covariance scaled to the arms' sds;
    // with fewer than two pairs there is no covariance to use.
    let cov_term = if np >= 2 {
        2.0 * correlation(&pairs) * sa * sb * np as f64 / (na * nb) as f64
    } else {
        0.0
    };
    let se2 = (va + vb - cov_term).max(0.0);
    let gamma = if va + vb > 0.0 {
        (va + vb).powi(2) / (va * va / (na - 1) as f64 + vb * vb / (nb - 1) as f64)
    } else {
        f64::NAN
    };
    let unpaired = (na - np + nb - np) as f64;
    let df = if np == 0 {
        gamma
    } else if unpaired == 0.0 {
        (np - 1) as f64
    } else {
        (np - 1) as f64 + (gamma - np as f64 + 1.0) * unpaired / (unpaired + 2.0 * np as f64)
    };
    out.se = se2.sqrt();
    out.df = if df.is_nan() {
        (np.max(2) - 1) as f64
    } else {
        df.max(1.0)
    };
    out
}

/// Pearson's correlation of paired scores (0 when either side is constant, NaN below two
/// pairs): the r of the partially overlapping samples test.
pub fn correlation(pairs: &[(f64, f64)]) -> f64 {
    let (pa, pb): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let (mpa, spa, n) = mean_sd(&pa);
    let (mpb, spb, _) = mean_sd(&pb);
    if n < 2 {
        return f64::NAN;
    }
    if !(spa > 0.0 && spb > 0.0) {
        return 0.0;
    }
    pairs.iter().map(|(x, y)| (x - mpa) * (y - mpb)).sum::<f64>() / ((n - 1) as f64 * spa * spb)
}

/// The same arms analysed as independent samples (Welch), reported beside the paired test.
pub fn unpaired(a: &[(u64, f64)], b: &[(u64, f64)]) -> Difference {
    let strip = |v: &[(u64, f64)], tag: u64| -> Vec<(u64, f64)> {
        v.iter()
            .enumerate()
            .map(|(i, (_, x))| (tag + i as u64, *x))
            .collect()
    };
    // Disjoint seed labels: nothing pairs.
    difference(&strip(a, 0), &strip(b, 1 << 40))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seeded(v: &[f64]) -> Vec<(u64, f64)> {
        v.iter().enumerate().map(|(i, x)| (201 + i as u64, *x)).collect()
    }

    const A: [f64; 8] = [212.0, 180.5, 251.2, 199.9, 230.1, 175.3, 260.0, 205.4];
    const B: [f64; 8] = [200.1, 170.2, 240.9, 210.3, 215.0, 160.8, 255.5, 190.0];

    /// With every score paired: scipy.stats.ttest_rel(A, B) gives t = 2.946156, p = 0.021524
    /// (df 7); d̄ = 8.95.
    #[test]
    fn all_paired_is_the_paired_t_test() {
        let d = difference(&seeded(&A), &seeded(&B));
        assert_eq!(d.n_paired, 8);
        assert!((d.diff - 8.95).abs() < 1e-12);
        assert_eq!(d.df, 7.0);
        assert!((d.diff / d.se - 2.946156).abs() < 1e-5, "t {}", d.diff / d.se);
        assert!(
            (d.p_two_sided(0.0) - 0.021524).abs() < 1e-5,
            "p {}",
            d.p_two_sided(0.0)
        );
    }

    /// With nothing paired: scipy.stats.ttest_ind(A, B, equal_var=False): t = 0.565343,
    /// p = 0.580811, df = 13.962760.
    #[test]
    fn none_paired_is_welch() {
        let d = unpaired(&seeded(&A), &seeded(&B));
        assert_eq!(d.n_paired, 0);
        assert!((d.df - 13.962760).abs() < 1e-5, "df {}", d.df);
        assert!(
            (d.p_two_sided(0.0) - 0.580811).abs() < 1e-5,
            "p {}",
            d.p_two_sided(0.0)
        );
    }

    /// Shifted one-sided tests are the paired test of a − b − shift:
    /// scipy.stats.ttest_1samp(A − B, -10, alternative="greater"): t = 6.237951, p = 2.14566e-4.
    #[test]
    fn shifted_one_sided_p() {
        let d = difference(&seeded(&A), &seeded(&B));
        let t = (d.diff + 10.0) / d.se;
        assert!((t - 6.237951).abs() < 1e-5, "t {t}");
        assert!(
            (d.p_above(-10.0) - 2.14566e-4).abs() < 1e-8,
            "{}",
            d.p_above(-10.0)
        );
        assert!((d.p_above(-10.0) + d.p_below(-10.0) - 1.0).abs() < 1e-12);
        assert!(d.p_equivalence(10.0) > 0.3, "d̄ 8.95 sits near the margin 10");
    }

    /// The control's extra seeds enter as independent observations: the test lies between the
    /// paired test on the common seeds and Welch's on all, and its df between n_p − 1 and γ.
    #[test]
    fn extra_control_seeds_are_independent_observations() {
        let mut b = seeded(&B);
        b.extend([(300, 199.0), (301, 221.0), (302, 185.0), (303, 230.0)]);
        let d = difference(&seeded(&A), &b);
        assert_eq!((d.n_a, d.n_b, d.n_paired), (8, 12, 8));
        let w = unpaired(&seeded(&A), &b);
        assert!(
            d.se < w.se,
            "pairing must remove the shared variance: {} vs {}",
            d.se,
            w.se
        );
        assert!(d.df > 7.0 && d.df < w.df, "df {} not in (7, {})", d.df, w.df);
    }

    /// Under H0 the paired test with a larger control keeps its level: seed 7, 20,000 designs
    /// of 10 arm seeds and 23 control seeds with correlation 0.5 between the paired scores;
    /// the rejection rate at α = 0.05 must lie within 0.05 ± 0.008 (four binomial standard
    /// errors of 0.0015), which a test ignoring the correlation (rate ≈ 0.012) would miss.
    #[test]
    fn level_under_the_null_with_correlated_pairs() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let (trials, rho) = (20_000, 0.5f64);
        let mut hits = 0;
        for _ in 0..trials {
            let mut a = Vec::new();
            let mut b = Vec::new();
            for s in 0..23u64 {
                let shared: f64 = StandardNormal.sample(&mut rng);
                let own_b: f64 = StandardNormal.sample(&mut rng);
                b.push((s, rho.sqrt() * shared + (1.0 - rho).sqrt() * own_b));
                if s < 10 {
                    let own_a: f64 = StandardNormal.sample(&mut rng);
                    a.push((s, rho.sqrt() * shared + (1.0 - rho).sqrt() * own_a));
                }
            }
            if difference(&a, &b).p_two_sided(0.0) <= 0.05 {
                hits += 1;
            }
        }
        let rate = hits as f64 / trials as f64;
        assert!((rate - 0.05).abs() < 0.008, "rejection rate {rate}");
    }

    #[test]
    fn degenerate_inputs_give_nan() {
        let d = difference(&seeded(&A[..1]), &seeded(&B));
        assert!(d.se.is_nan() && d.p_two_sided(0.0).is_nan());
        let dup = vec![(1, 1.0), (1, 2.0), (2, 3.0)];
        assert!(difference(&dup, &seeded(&B)).se.is_nan());
        let nan = vec![(1, 1.0), (2, f64::NAN)];
        assert!(difference(&nan, &seeded(&B)).se.is_nan());
    }
}
