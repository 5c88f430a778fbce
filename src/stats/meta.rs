//! Summaries across the levels of one non-ideality: the dose-response line and the
//! random-effects pool (DerSimonian & Laird, "Meta-analysis in clinical trials", Controlled
//! Clinical Trials 7, 1986). Summaries beside the per-level verdicts, not replacements: the
//! levels share one control, so their differences are positively correlated and both
//! summaries, which treat them as independent, understate their own uncertainty somewhat.
//!
//! Each level enters as (dose x, difference d, standard error se), d the level's metric minus
//! the control's in the metric's units, x the non-ideality's size in its own unit (0 is the
//! ideal, where d = 0 by definition).

use crate::physics::{phi, phi_inv};
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The weighted least-squares line through the origin, d = b·x, with weights 1/se².
#[derive(Debug, Clone, Serialize)]
pub struct DoseFit {
    /// Levels fitted.
    pub levels: usize,
    /// The slope b, metric units per unit of dose, with its standard error.
    pub slope: f64,
    pub slope_se: f64,
    /// The harshest dose and the fitted effect there with its 95% interval.
    pub x_max: f64,
    pub effect_at_max: f64,
    pub effect_at_max_ci95: (f64, f64),
    /// Two-sided p of the fitted effect at x_max against −δ (the margin test of the harshest
    /// level, read off the line).
    pub p_margin_at_max: f64,
    /// Lack of fit: Q = Σ w(d − b·x)² against χ² with levels − 1 df.
    pub lack_of_fit_q: f64,
    pub lack_of_fit_p: f64,
}

/// Fit the dose-response line (normal theory). None with no level of positive dose or a
/// non-finite input.
pub fn dose_response(points: &[(f64, f64, f64)], delta: f64) -> Option<DoseFit> {
    if points
        .iter()
        .any(|(x, d, se)| !(x.is_finite() && d.is_finite() && se.is_finite() && *se > 0.0))
    {
        return None;
    }
    let sxx: f64 = points.iter().map(|(x, _, se)| x * x / (se * se)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let b = points.iter().map(|(x, d, se)| x * d / (se * se)).sum::<f64>() / sxx;
    let b_se = (1.0 / sxx).sqrt();
    let x_max = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let (e, e_se) = (b * x_max, b_se * x_max);
    let z = phi_inv(0.975);
    let q: f64 = points.iter().map(|(x, d, se)| ((d - b * x) / se).powi(2)).sum();
    let df = points.len() as f64 - 1.0;
    let lof_p = if df >= 1.0 {
        ChiSquared::new(df).map(|c| 1.0 - c.cdf(q)).unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    let zm = (e + delta) / e_se;
    Some(DoseFit {
        levels: points.len(),
        slope: b,
        slope_se: b_se,
        x_max,
        effect_at_max: e,
        effect_at_max_ci95: (e - z * e_se, e + z * e_se),
        p_margin_at_max: (2.0 * phi(-zm.abs())).min(1.0),
        lack_of_fit_q: q,
        lack_of_fit_p: lof_p,
    })
}

/// The random-effects pool of the levels' differences.
#[derive(Debug, Clone, Serialize)]
pub struct Pooled {
    pub levels: usize,
    /// The pooled difference with its standard error and 95% interval.
    pub estimate: f64,
    pub se: f64,
    pub ci95: (f64, f64),
    /// Between-level variance τ² (DerSimonian–Laird, truncated at 0), Cochran's Q, its p and
    /// I² = max(0, (Q − df)/Q).
    pub tau2: f64,
    pub q: f64,
    pub q_p: f64,
    pub i2: f64,
    /// The 95% prediction interval of a new level's difference (normal: estimate ±
    /// 1.96·√(τ² + se²)).
    pub prediction95: (f64, f64),
    /// Two-sided p of the pooled difference against −δ.
    pub p_margin: f64,
}

/// Pool `(d, se)` by DerSimonian–Laird. None with fewer than two levels or bad input.
pub fn random_effects(points: &[(f64, f64)], delta: f64) -> Option<Pooled> {
    if points.len() < 2
        || points
            .iter()
            .any(|(d, se)| !(d.is_finite() && se.is_finite() && *se > 0.0))
    {
        return None;
    }
    let w: Vec<f64> = points.iter().map(|(_, se)| 1.0 / (se * se)).collect();
    let sw: f64 = w.iter().sum();
    let fixed = points.iter().zip(&w).map(|((d, _), w)| w * d).sum::<f64>() / sw;
    let q: f64 = points
        .iter()
        .zip(&w)
        .map(|((d, _), w)| w * (d - fixed).powi(2))
        .sum();
    let df = points.len() as f64 - 1.0;
    let c = sw - w.iter().map(|w| w * w).sum::<f64>() / sw;
    let tau2 = ((q - df) / c).max(0.0);
    let wr: Vec<f64> = points.iter().map(|(_, se)| 1.0 / (se * se + tau2)).collect();
    let swr: f64 = wr.iter().sum();
    let est = points.iter().zip(&wr).map(|((d, _), w)| w * d).sum::<f64>() / swr;
    let se = (1.0 / swr).sqrt();
    let z = phi_inv(0.975);
    let pi = (tau2 + se * se).sqrt();
    Some(Pooled {
        levels: points.len(),
        estimate: est,
        se,
        ci95: (est - z * se, est + z * se),
        tau2,
        q,
        q_p: ChiSquared::new(df).map(|c| 1.0 - c.cdf(q)).unwrap_or(f64::NAN),
        i2: if q > 0.0 { ((q - df) / q).max(0.0) } else { 0.0 },
        prediction95: (est - z * pi, est + z * pi),
        p_margin: (2.0 * phi(-((est + delta) / se).abs())).min(1.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on the line d = −2x with equal se: slope −2 exactly, no lack of fit; the
    /// harshest level's effect −8 ± 1.96·4·se/√Σx².
    #[test]
    fn a_line_is_recovered() {
        let pts: Vec<(f64, f64, f64)> = [1.0, 2.0, 4.0].iter().map(|&x| (x, -2.0 * x, 1.0)).collect();
        let f = dose_response(&pts, 10.0).unwrap();
        assert!((f.slope + 2.0).abs() < 1e-12 && f.lack_of_fit_q.abs() < 1e-20);
        assert!((f.slope_se - (1.0f64 / 21.0).sqrt()).abs() < 1e-12);
        assert_eq!(f.x_max, 4.0);
        assert!((f.effect_at_max + 8.0).abs() < 1e-12);
        assert!(dose_response(&[(0.0, 1.0, 1.0)], 1.0).is_none());
    }

    /// DerSimonian–Laird on (1, 1), (3, 1), (8, 2): fixed-effect mean 2.222…, Q = 6.889,
    /// C = 2.25 − 0.5625/2.25 = 2.0, τ² = (6.889 − 2)/2.0 = 2.444; the pooled estimate is the
    /// weighted mean with weights 1/(se² + τ²) (checked against the formula written out).
    #[test]
    fn dersimonian_laird_by_hand() {
        let p = random_effects(&[(1.0, 1.0), (3.0, 1.0), (8.0, 2.0)], 5.0).unwrap();
        let fixed = (1.0 + 3.0 + 8.0 / 4.0) / 2.25;
        let q = (1.0f64 - fixed).powi(2) + (3.0 - fixed).powi(2) + (8.0 - fixed).powi(2) / 4.0;
        assert!((p.q - q).abs() < 1e-12);
        let tau2 = (q - 2.0) / (2.25 - (1.0 + 1.0 + 1.0 / 16.0) / 2.25);
        assert!((p.tau2 - tau2).abs() < 1e-12, "{} vs {tau2}", p.tau2);
        let w = [1.0 / (1.0 + tau2), 1.0 / (1.0 + tau2), 1.0 / (4.0 + tau2)];
        let est = (w[0] * 1.0 + w[1] * 3.0 + w[2] * 8.0) / w.iter().sum::<f64>();
        assert!((p.estimate - est).abs() < 1e-12);
        assert!(p.i2 > 0.0 && p.prediction95.0 < p.ci95.0);
        // Homogeneous levels: τ² = 0 and the pool is the fixed-effect mean.
        let h = random_effects(&[(2.0, 1.0), (2.0, 1.0)], 5.0).unwrap();
        assert_eq!((h.tau2, h.estimate), (0.0, 2.0));
    }
}
