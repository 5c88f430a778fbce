//! Multiplicity: Holm's step-down adjustment (the crate's one copy; the battery, the sweep
//! report and the exploration signature use it), Holm over the live entries of a family, and
//! Dunnett's many-to-one critical value. Holm across group-sequential boundaries is
//! [`super::sequential`]'s.

use super::quadrature::{density, simpson};
use crate::physics::{phi, phi_inv};

/// Holm's adjusted p-values of `p` (same order): sorted ascending, the i-th smallest (from 0)
/// becomes max over j ≤ i of min(1, (m − j)·p₍ⱼ₎). Rejecting where the adjusted value is below
/// α controls the family-wise error at α under any dependence between the tests.
///
/// The NaN rule: a NaN p-value is no hypothesis. It is left out of the family (m counts only
/// the others) and its adjusted value is NaN. A caller for which a failed computation must
/// count as a rejection (the battery) maps NaN to 0 before it calls.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut run = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        run = run.max(((m - rank) as f64 * p[i]).min(1.0));
        out[i] = run;
    }
    out
}

/// [`holm`] over the entries where `live` holds (a NaN among them counts as p = 0: a test that
/// could not be computed is never reported as "no difference"); the others get 1 (not tested).
pub fn holm_where(p: &[f64], live: &[bool]) -> Vec<f64> {
    let tested: Vec<f64> = p
        .iter()
        .zip(live)
        .filter(|(_, l)| **l)
        .map(|(v, _)| if v.is_nan() { 0.0 } else { *v })
        .collect();
    let adj = holm(&tested);
    let mut it = adj.into_iter();
    live.iter()
        .map(|&l| if l { it.next().unwrap_or(1.0) } else { 1.0 })
        .collect()
}

/// Dunnett's many-to-one critical value for k equicorrelated (ρ) normal statistics at level α:
/// two-sided, P(max |Zᵢ| ≤ c) = ∫ φ(u)·[Φ((c + √ρ·u)/√(1−ρ)) − Φ((−c + √ρ·u)/√(1−ρ))]^k du
/// = 1 − α; one-sided, the same without the second Φ (Simpson's rule over u in [−8, 8], then
/// bisection in c).
pub fn dunnett_critical(k: usize, rho: f64, alpha: f64, two_sided: bool) -> f64 {
    let cover = |c: f64| -> f64 {
        let (sr, sq) = (rho.sqrt(), (1.0 - rho).sqrt());
        simpson(-8.0, 8.0, 1600, |u| {
            let inner = phi((c + sr * u) / sq) - if two_sided { phi((-c + sr * u) / sq) } else { 0.0 };
            density(u) * inner.powi(k as i32)
        })
    };
    let (mut a, mut b) = (0.0, phi_inv(1.0 - alpha / (2.0 * k as f64)) + 0.5);
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if cover(m) < 1.0 - alpha { a = m } else { b = m }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_matches_a_hand_computation() {
        // m = 4: sorted 0.01, 0.02, 0.03, 0.5 → 0.04, max(0.04, 0.06), max(.., 0.06), 0.5.
        let a = holm(&[0.03, 0.5, 0.01, 0.02]);
        let want = [0.06, 0.5, 0.04, 0.06];
        for (x, y) in a.iter().zip(want) {
            assert!((x - y).abs() < 1e-12, "{a:?}");
        }
        assert_eq!(holm(&[0.6, 0.7]), vec![1.0, 1.0]);
    }

    #[test]
    fn holm_leaves_nan_out_of_the_family() {
        // With the NaN counted, m would be 3 and 0.02 would become 0.06; left out, m = 2.
        let a = holm(&[f64::NAN, 0.02, 0.5]);
        assert!(a[0].is_nan());
        assert!((a[1] - 0.04).abs() < 1e-15 && (a[2] - 0.5).abs() < 1e-15, "{a:?}");
        assert!(holm(&[f64::NAN]).iter().all(|v| v.is_nan()));
        assert!(holm(&[]).is_empty());
    }

    /// Dunnett's many-to-one critical values at ρ = 0.5, α = 0.05, infinite df (Dunnett 1955,
    /// Tables 1a and 1b): two-sided k = 2 → 2.212, k = 4 → 2.442.
    /// With ρ = 0 they are Šidák's: Φ⁻¹(1 − (1 − (1 − α)^{1/k})/2).
    #[test]
    fn dunnett_critical_values() {
        let c = |k, r, two| dunnett_critical(k, r, 0.05, two);
        assert!((c(2, 0.5, true) - 2.212).abs() < 2e-3, "{}", c(2, 0.5, true));
        assert!((c(4, 0.5, true) - 2.442).abs() < 2e-3, "{}", c(4, 0.5, true));
        // One-sided, Table 1a: k = 2 → 1.916, k = 4 → 2.160.
        assert!((c(2, 0.5, false) - 1.916).abs() < 2e-3, "{}", c(2, 0.5, false));
        assert!((c(4, 0.5, false) - 2.160).abs() < 2e-3, "{}", c(4, 0.5, false));
        let sidak = phi_inv(1.0 - (1.0 - 0.95f64.powf(1.0 / 3.0)) / 2.0);
        assert!((c(3, 1e-9, true) - sidak).abs() < 1e-4);
    }

    #[test]
    fn holm_where_leaves_the_dead_entries_at_one() {
        let a = holm_where(&[0.01, 0.5, f64::NAN, 0.02], &[true, false, true, true]);
        assert_eq!(a[1], 1.0);
        assert_eq!(a[2], 0.0, "a NaN counts as significant");
        assert!(
            (a[0] - 0.02).abs() < 1e-15 && (a[3] - 0.02).abs() < 1e-15,
            "{a:?}"
        );
    }
}
