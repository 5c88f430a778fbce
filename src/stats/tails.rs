//! Distribution functions the battery needs: χ² tails, exact binomial tails and the
//! Clopper–Pearson interval, and a χ² goodness-of-fit with pooling of sparse cells.

use statrs::function::gamma::{gamma_ur, ln_gamma};

/// Upper tail of χ² with `dof` degrees of freedom at `x` (igamc(dof/2, x/2)).
pub(crate) fn chi2_sf(x: f64, dof: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return 1.0;
    }
    if !x.is_finite() {
        return 0.0;
    }
    gamma_ur(dof / 2.0, x / 2.0).clamp(0.0, 1.0)
}

/// A tail whose first term is below e^NEGLIGIBLE_LN is reported as 0: with at most 2⁴⁰
/// terms it is below 10⁻²⁹⁰, far under any significance level, and summing it term by term
/// through subnormal numbers would take millions of steps.
const NEGLIGIBLE_LN: f64 = -700.0;

/// ln of the Binomial(n, p) probability of k, for 0 < p < 1.
fn ln_pmf(n: u64, k: u64, p: f64) -> f64 {
    let (nf, kf) = (n as f64, k as f64);
    ln_gamma(nf + 1.0) - ln_gamma(kf + 1.0) - ln_gamma(nf - kf + 1.0) + kf * p.ln() + (nf - kf) * (-p).ln_1p()
}

/// P(X ≤ k) for X ~ Binomial(n, p), summed exactly from the probability mass function
/// (outward from k until the terms vanish), so it is accurate for n up to 2⁴⁰ and in the far
/// tails where normal approximations fail. Cost O(√(n·p·(1−p))) terms.
fn binom_cdf(n: u64, k: u64, p: f64) -> f64 {
    if k >= n || p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return 0.0;
    }
    let mean = n as f64 * p;
    if (k as f64) > mean {
        // Sum the smaller upper tail instead and take the complement.
        return (1.0 - binom_sf_ge(n, k + 1, p)).clamp(0.0, 1.0);
    }
    // Terms fall geometrically below k: pmf(j−1)/pmf(j) = j(1−p)/((n−j+1)p) < 1.
    let ln_first = ln_pmf(n, k, p);
    if ln_first < NEGLIGIBLE_LN {
        // The tail is below e^-700 · n (no more than n terms, each smaller than the first).
        return 0.0;
    }
    let mut term = ln_first.exp();
    let mut sum = term;
    let ratio_base = (1.0 - p) / p;
    let mut j = k;
    while j > 0 && term > sum * 1e-17 {
        term *= j as f64 * ratio_base / (n - j + 1) as f64;
        sum += term;
        j -= 1;
    }
    sum.min(1.0)
}

/// P(X ≥ k) for X ~ Binomial(n, p), exact as [`binom_cdf`].
fn binom_sf_ge(n: u64, k: u64, p: f64) -> f64 {
    if k == 0 || p >= 1.0 {
        return 1.0;
    }
    if k > n || p <= 0.0 {
        return 0.0;
    }
    let mean = n as f64 * p;
    if (k as f64) < mean {
        return (1.0 - binom_cdf(n, k - 1, p)).clamp(0.0, 1.0);
    }
    let ln_first = ln_pmf(n, k, p);
    if ln_first < NEGLIGIBLE_LN {
        return 0.0;
    }
    let mut term = ln_first.exp();
    let mut sum = term;
    let ratio_base = p / (1.0 - p);
    let mut j = k;
    while j < n && term > sum * 1e-17 {
        term *= (n - j) as f64 * ratio_base / (j + 1) as f64;
        sum += term;
        j += 1;
    }
    sum.min(1.0)
}

/// Exact two-sided binomial p-value of k successes in n trials at p (twice the smaller tail,
/// capped at 1). p = 1 (or 0) gives 1 when k agrees and 0 otherwise.
pub fn binom_two_sided(n: u64, k: u64, p: f64) -> f64 {
    if p >= 1.0 {
        return if k == n { 1.0 } else { 0.0 };
    }
    if p <= 0.0 {
        return if k == 0 { 1.0 } else { 0.0 };
    }
    (2.0 * binom_cdf(n, k, p).min(binom_sf_ge(n, k, p))).min(1.0)
}

/// Clopper–Pearson (exact) confidence interval for a binomial proportion at confidence
/// 1 − `alpha`, found by bisection on the exact tails. Returns (lower, upper).
pub(crate) fn clopper_pearson(n: u64, k: u64, alpha: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let half = alpha / 2.0;
    // Lower: P(X ≥ k | p) = α/2, increasing in p.
    let lower = if k == 0 {
        0.0
    } else {
        bisect(|p| binom_sf_ge(n, k, p) - half)
    };
    // Upper: P(X ≤ k | p) = α/2, decreasing in p.
    let upper = if k == n {
        1.0
    } else {
        bisect(|p| half - binom_cdf(n, k, p))
    };
    (lower, upper)
}

/// Root of an increasing function on (0, 1) by 60 bisection steps.
fn bisect(f: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Result of a pooled χ² goodness-of-fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Gof {
    pub chi2: f64,
    /// Degrees of freedom: pooled cells − 1 − `fitted` parameters.
    pub dof: f64,
    /// Number of cells after pooling.
    pub cells: usize,
    pub p_value: f64,
}

/// χ² goodness-of-fit of `observed` counts against cell probabilities `probs` (summing to 1).
/// Adjacent cells are pooled, left to right, until each pooled cell expects at least 5
/// counts (the usual validity rule); a remainder joins the last cell. `None` when fewer than
/// two cells remain (too little data for the test).
pub(crate) fn chi2_gof(observed: &[u64], probs: &[f64]) -> Option<Gof> {
    chi2_gof_pooled(observed, probs, 5.0)
}

/// [`chi2_gof`] pooling neighbouring cells until each holds at least `min_expected`
/// expected counts. Five is the textbook rule; tests with many cells need more for the χ²
/// law to hold at the small p-values a family-wise verdict reads (docs/quality.md).
pub(crate) fn chi2_gof_pooled(observed: &[u64], probs: &[f64], min_expected: f64) -> Option<Gof> {
    debug_assert_eq!(observed.len(), probs.len());
    let total: u64 = observed.iter().sum();
    if total == 0 {
        return None;
    }
    let t = total as f64;
    let mut groups: Vec<(f64, f64)> = Vec::new();
    let (mut o, mut e) = (0.0, 0.0);
    for (&ob, &pr) in observed.iter().zip(probs) {
        o += ob as f64;
        e += pr * t;
        if e >= min_expected {
            groups.push((o, e));
            o = 0.0;
            e = 0.0;
        }
    }
    if e > 0.0 || o > 0.0 {
        match groups.last_mut() {
            Some(g) => {
                g.0 += o;
                g.1 += e;
            }
            None => groups.push((o, e)),
        }
    }
    if groups.len() < 2 {
        return None;
    }
    let mut chi2 = 0.0;
    for &(o, e) in &groups {
        if e > 0.0 {
            chi2 += (o - e) * (o - e) / e;
        } else if o > 0.0 {
            chi2 = f64::INFINITY;
        }
    }
    let dof = (groups.len() - 1) as f64;
    Some(Gof {
        chi2,
        dof,
        cells: groups.len(),
        p_value: chi2_sf(chi2, dof),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_tails_match_direct_sums() {
        // Direct sums of the pmf for a small n.
        let (n, p) = (40u64, 0.8);
        let pmf = |k: u64| ln_pmf(n, k, p).exp();
        for k in 0..=n {
            let le: f64 = (0..=k).map(pmf).sum();
            let ge: f64 = (k..=n).map(pmf).sum();
            assert!((binom_cdf(n, k, p) - le).abs() < 1e-12, "cdf k={k}");
            assert!((binom_sf_ge(n, k, p) - ge).abs() < 1e-12, "sf k={k}");
        }
    }

    #[test]
    fn large_n_tail_agrees_with_normal_limit() {
        // n = 10^8, 3σ above the mean: the exact tail is close to the normal 0.00135.
        let n = 100_000_000u64;
        let p = 0.5;
        let sd = (n as f64 * p * (1.0 - p)).sqrt();
        let k = (n as f64 * p + 3.0 * sd) as u64;
        let t = binom_sf_ge(n, k, p);
        // P(Z > 3) of the standard normal.
        let normal_sf_3 = crate::physics::phi(-3.0);
        assert!((t - normal_sf_3).abs() < 2e-5, "{t}");
        assert!((binom_two_sided(n, n / 2, p) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn clopper_pearson_known_values() {
        // k = 0 of n = 10 at 95 %: upper = 1 − 0.025^(1/10) = 0.30850.
        let (lo, hi) = clopper_pearson(10, 0, 0.05);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.308_50).abs() < 1e-4, "{hi}");
        // k = 5 of n = 10 at 95 %: (0.18709, 0.81291) (standard tables).
        let (lo, hi) = clopper_pearson(10, 5, 0.05);
        assert!(
            (lo - 0.187_09).abs() < 1e-4 && (hi - 0.812_91).abs() < 1e-4,
            "{lo} {hi}"
        );
    }

    #[test]
    fn chi2_tail_is_sane_for_many_dof() {
        // χ²(16384) at its mean + 2 sd: Wilson–Hilferty gives ≈ 0.0233.
        let k: f64 = 16384.0;
        let x = k + 2.0 * (2.0 * k).sqrt();
        let p = chi2_sf(x, k);
        assert!((p - 0.0233).abs() < 0.003, "{p}");
        assert!((chi2_sf(3.841_458_8, 1.0) - 0.05).abs() < 1e-6);
    }

    #[test]
    fn pooling_merges_sparse_cells() {
        let g = chi2_gof(&[50, 30, 16, 3, 1], &[0.5, 0.3, 0.16, 0.03, 0.01]).unwrap();
        // Cells 4 and 5 expect 3 and 1 (together < 5): pooled into the third.
        assert_eq!(g.cells, 3);
        assert!(g.chi2 < 1e-12);
        assert!(chi2_gof(&[3], &[1.0]).is_none());
    }
}
