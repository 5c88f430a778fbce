//! Group-sequential boundaries: each look's nominal level under a Lan–DeMets spending function
//! ([`super::spending`]), and the probability of crossing given z-bounds.
//!
//! Seeds come in groups: a comparison is looked at with n₀ seeds per arm, then n₀ + s, … up to
//! n_max, and stops as soon as it is decided. A look's information fraction is t = n/n_max. Under
//! H0 the look-by-look z-statistics behave as Z_k = B(t_k)/√t_k for a Brownian motion B, and a
//! spending function α(t) says how much of the type-I error may have been spent by t. The nominal
//! level of look k is the p-value threshold that makes P_H0(first crossing at look k) equal
//! α(t_k) − α(t_{k−1}); it is found by recursive numerical integration of B's sub-density over
//! the continuation region (Armitage, McPherson & Rowe 1969; Jennison & Turnbull 2000, ch. 19).

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use super::quadrature::{density, simpson_coefficient};
use super::spending::Spending;
use crate::physics::{phi, phi_inv};

// ---- recursive numerical integration ------------------------------------------------------

/// Grid points per standard deviation of the Gaussian steps the grid must resolve.
const POINTS_PER_SD: f64 = 16.0;
/// The most points a look's grid may have (bounds the work for very close looks).
const MAX_GRID: usize = 4001;
/// A one-sided continuation region is cut at −TAIL·√t: the mass below is under 1e-17.
const TAIL: f64 = 8.5;

/// The sub-density of B(t) = Z·√t on the continuation region after the looks so far (the
/// paths not yet stopped), on a grid with Simpson's weights folded in: `mass[i]` is
/// w_i·g(x_i). Before the first look it is a unit point mass at 0, time 0.
struct Continuation {
    t: f64,
    x: Vec<f64>,
    mass: Vec<f64>,
}

impl Continuation {
    fn start() -> Continuation {
        Continuation {
            t: 0.0,
            x: vec![0.0],
            mass: vec![1.0],
        }
    }

    /// P(cross at a look at time t with z-bound c, not before): B(t) ≥ c√t (or |B(t)| ≥ c√t).
    fn crossing(&self, t: f64, c: f64, two_sided: bool) -> f64 {
        let (sd, h) = ((t - self.t).sqrt(), c * t.sqrt());
        let side = |x: f64| phi((x - h) / sd) + if two_sided { phi((-h - x) / sd) } else { 0.0 };
        self.x.iter().zip(&self.mass).map(|(&x, &m)| m * side(x)).sum()
    }

    /// d/dc of [`Continuation::crossing`].
    fn crossing_slope(&self, t: f64, c: f64, two_sided: bool) -> f64 {
        let (sd, h) = ((t - self.t).sqrt(), c * t.sqrt());
        let side = |x: f64| density((x - h) / sd) + if two_sided { density((h + x) / sd) } else { 0.0 };
        -t.sqrt() / sd
            * self
                .x
                .iter()
                .zip(&self.mass)
                .map(|(&x, &m)| m * side(x))
                .sum::<f64>()
    }

    /// The continuation after a look at time t with z-bound c, on a grid of at most `spacing`
    /// (the density of B(t) at y is Σ_i mass_i·φ((y − x_i)/σ)/σ, σ = √(t − t_prev)).
    fn advance(&self, t: f64, c: f64, two_sided: bool, spacing: f64) -> Continuation {
        let hi = c * t.sqrt();
        let lo = if two_sided { -hi } else { -TAIL * t.sqrt() };
        let sd = (t - self.t).sqrt();
        let x = simpson_grid(lo, hi, spacing);
        let w = simpson_weights(x.len(), if x.len() > 1 { x[1] - x[0] } else { 0.0 });
        let mass = x
            .iter()
            .zip(&w)
            .map(|(&y, &wy)| {
                let g: f64 = self
                    .x
                    .iter()
                    .zip(&self.mass)
                    .map(|(&xi, &m)| m * density((y - xi) / sd))
                    .sum();
                wy * g / sd
            })
            .collect();
        Continuation { t, x, mass }
    }
}

/// An odd number of equally spaced points from lo to hi, at most `spacing` apart (capped at
/// [`MAX_GRID`]); empty when hi ≤ lo.
fn simpson_grid(lo: f64, hi: f64, spacing: f64) -> Vec<f64> {
    if hi.is_nan() || hi <= lo {
        return Vec::new();
    }
    let half = ((hi - lo) / (2.0 * spacing))
        .ceil()
        .clamp(1.0, ((MAX_GRID - 1) / 2) as f64) as usize;
    let h = (hi - lo) / (2 * half) as f64;
    (0..=2 * half).map(|i| lo + i as f64 * h).collect()
}

/// Simpson's weights h/3·(1, 4, 2, 4, …, 4, 1) for an odd number of points.
fn simpson_weights(points: usize, h: f64) -> Vec<f64> {
    (0..points)
        .map(|i| simpson_coefficient(i, points) * h / 3.0)
        .collect()
}

/// The z-bound c at which the first-crossing probability at time t is `target`: safeguarded
/// Newton from the unconditional bound (an upper bound, as the continuation's mass is below 1).
fn solve_bound(cont: &Continuation, t: f64, target: f64, two_sided: bool) -> f64 {
    let mut hi = -phi_inv(if two_sided { target / 2.0 } else { target });
    let mut lo = 0.0;
    let mut c = hi;
    for _ in 0..100 {
        let f = cont.crossing(t, c, two_sided) - target;
        if f > 0.0 {
            lo = c;
        } else {
            hi = c;
        }
        let mut next = c - f / cont.crossing_slope(t, c, two_sided);
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - c).abs() <= 1e-13 * c.max(1.0) {
            return next;
        }
        c = next;
    }
    c
}

/// One look of a boundary computation: its index in the caller's list and its fraction.
struct LookAt {
    index: usize,
    t: f64,
}

/// The looks that carry information: fractions > 0 (NaN and ≤ 0 skipped), capped at 1, each
/// above the previous one kept.
fn informative_looks(fractions: &[f64]) -> Vec<LookAt> {
    let mut looks: Vec<LookAt> = Vec::new();
    for (index, &f) in fractions.iter().enumerate() {
        let t = if f > 0.0 { f.min(1.0) } else { continue }; // NaN fails f > 0
        if looks.last().is_none_or(|l| t > l.t) {
            looks.push(LookAt { index, t });
        }
    }
    looks
}

/// The grid spacing for the continuation after look k: fine enough for the Gaussian step into
/// look k (the density's own scale) and for the step to the next look.
fn spacing_after(looks: &[LookAt], k: usize) -> f64 {
    let prev = if k == 0 { 0.0 } else { looks[k - 1].t };
    let step_in = looks[k].t - prev;
    let step_out = looks.get(k + 1).map_or(step_in, |n| n.t - looks[k].t);
    step_in.min(step_out).sqrt() / POINTS_PER_SD
}

/// The nominal p-value levels of a group-sequential test with Lan–DeMets spending: for looks
/// at increasing information fractions t_1 < … < t_K ≤ 1 (the last may be below 1 when the
/// study stopped early), level k is the p-value threshold (two-sided p ≤ 2(1 − Φ(c_k)), or
/// one-sided p ≤ 1 − Φ(c_k)) of the z-bound c_k that makes the probability under H0 of
/// crossing first at look k equal α(t_k) − α(t_{k−1}), so that the probability of crossing by
/// look k is α(t_k). Computed by recursive numerical integration (Armitage–McPherson–Rowe):
/// Simpson's rule on a grid of 16 points per standard deviation of each Gaussian step, the
/// bound by safeguarded Newton. The z-bounds agree with an independent scipy computation within
/// 2e-5, which is scipy's (Genz's quasi-Monte Carlo) error: three times the grid density
/// changes nothing at that tolerance (test `levels_match_scipy_and_published_boundaries`).
///
/// Conventions: a NaN or non-positive fraction is not a look (level NaN); fractions above 1
/// count as 1; a look whose fraction does not exceed the previous look's adds no information
/// and gets level 0 (it can reject nothing). All levels are NaN when α is not in (0, 1).
pub fn nominal_levels(spending: Spending, alpha: f64, fractions: &[f64], two_sided: bool) -> Vec<f64> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return vec![f64::NAN; fractions.len()];
    }
    let mut levels: Vec<f64> = fractions
        .iter()
        .map(|&f| if f > 0.0 { 0.0 } else { f64::NAN })
        .collect();
    let looks = informative_looks(fractions);
    let (mut cont, mut spent) = (Continuation::start(), 0.0);
    for k in 0..looks.len() {
        let t = looks[k].t;
        let target = spending.spent(alpha, t) - spent;
        if target.is_nan() || target <= 0.0 {
            continue; // nothing left to spend here: level 0, the continuation unchanged
        }
        let c = solve_bound(&cont, t, target, two_sided);
        levels[looks[k].index] = if two_sided { 2.0 * phi(-c) } else { phi(-c) };
        spent += target;
        if k + 1 < looks.len() {
            cont = cont.advance(t, c, two_sided, spacing_after(&looks, k));
        }
    }
    levels
}

/// The probability under H0 of crossing at least one of the z-bounds `bounds[k]` at the
/// fractions `fractions[k]` (increasing, in (0, 1]; |Z_k| ≥ c_k when `two_sided`, else
/// Z_k ≥ c_k), by the same recursion as [`nominal_levels`]. NaN when the lengths differ or the
/// fractions are not increasing in (0, 1]. Used to check boundaries from other sources, such
/// as the classical O'Brien–Fleming ones.
pub fn crossing_probability(bounds: &[f64], fractions: &[f64], two_sided: bool) -> f64 {
    let looks = informative_looks(fractions);
    if bounds.len() != fractions.len() || looks.len() != fractions.len() || fractions.iter().any(|&f| f > 1.0)
    {
        return f64::NAN;
    }
    let (mut cont, mut total) = (Continuation::start(), 0.0);
    for (k, (look, &c)) in looks.iter().zip(bounds).enumerate() {
        total += cont.crossing(look.t, c, two_sided);
        if k + 1 < looks.len() {
            cont = cont.advance(look.t, c, two_sided, spacing_after(&looks, k));
        }
    }
    total
}

/// [`nominal_levels`] memoised (a pure function; the family procedure asks for the same few
/// argument lists over and over). The memo holds at most 4096 lists, then starts afresh.
pub(super) fn memoised_levels(
    spending: Spending,
    alpha: f64,
    fractions: &[f64],
    two_sided: bool,
) -> Vec<f64> {
    type Key = (Spending, u64, bool, Vec<u64>);
    static MEMO: OnceLock<Mutex<HashMap<Key, Vec<f64>>>> = OnceLock::new();
    let key = (
        spending,
        alpha.to_bits(),
        two_sided,
        fractions.iter().map(|f| f.to_bits()).collect(),
    );
    let memo = MEMO.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(v) = memo.lock().ok().and_then(|m| m.get(&key).cloned()) {
        return v;
    }
    let levels = nominal_levels(spending, alpha, fractions, two_sided);
    if let Ok(mut m) = memo.lock() {
        if m.len() >= 4096 {
            m.clear();
        }
        m.insert(key, levels.clone());
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn z_of(level: f64, two_sided: bool) -> f64 {
        -phi_inv(if two_sided { level / 2.0 } else { level })
    }

    /// The boundaries (z) against an independent computation with scipy's multivariate normal
    /// CDF (scripts/stats-reference.py) to 2e-5, and the one-sided α = 0.025 O'Brien–Fleming
    /// ones against gsDesign's published 2.9626, 1.9686 and 3.7103, 2.5114, 1.9930 (1e-3).
    #[test]
    fn levels_match_scipy_and_published_boundaries() {
        let third = 1.0 / 3.0;
        // (spending, α, fractions, two-sided, scipy's z-bounds)
        type Case<'a> = (Spending, f64, &'a [f64], bool, &'a [f64]);
        let cases: [Case; 9] = [
            (
                Spending::OBrienFleming,
                0.05,
                &[0.5, 1.0],
                true,
                &[2.771808, 1.979311],
            ),
            (
                Spending::OBrienFleming,
                0.05,
                &[third, 2.0 * third, 1.0],
                true,
                &[3.394757, 2.406733, 2.015247],
            ),
            (
                Spending::OBrienFleming,
                0.05,
                &[0.25, 0.5, 0.75, 1.0],
                true,
                &[3.919928, 2.773953, 2.298243, 2.042638],
            ),
            (
                Spending::Pocock,
                0.05,
                &[third, 2.0 * third, 1.0],
                true,
                &[2.279428, 2.294911, 2.295938],
            ),
            (
                Spending::OBrienFleming,
                0.025,
                &[0.5, 1.0],
                false,
                &[2.962588, 1.968596],
            ),
            (
                Spending::OBrienFleming,
                0.025,
                &[third, 2.0 * third, 1.0],
                false,
                &[3.710303, 2.511427, 1.993047],
            ),
            (
                Spending::Pocock,
                0.025,
                &[0.25, 0.5, 0.75, 1.0],
                false,
                &[2.368328, 2.367524, 2.358168, 2.350036],
            ),
            (
                Spending::OBrienFleming,
                0.00625,
                &[0.3, 0.55, 0.8],
                false,
                &[4.856699, 3.506911, 2.853866],
            ),
            (
                Spending::OBrienFleming,
                0.00625,
                &[0.25, 0.5, 0.75, 1.0],
                true,
                &[5.468738, 3.867025, 3.165217, 2.766335],
            ),
        ];
        let (mut worst, start) = (0.0f64, std::time::Instant::now());
        for (s, alpha, fr, two, want) in cases {
            let levels = nominal_levels(s, alpha, fr, two);
            for (k, (&l, &z)) in levels.iter().zip(want).enumerate() {
                let got = z_of(l, two);
                worst = worst.max((got - z).abs());
                assert!(
                    (got - z).abs() < 2e-5,
                    "{s:?} {alpha} {fr:?} {two} look {k}: {got} vs {z}"
                );
            }
        }
        println!(
            "worst |z − scipy| {worst:.2e}; 9 designs in {:?}",
            start.elapsed()
        );
        for (fr, published) in [
            (&[0.5, 1.0][..], &[2.9626, 1.9686][..]),
            (&[third, 2.0 * third, 1.0], &[3.7103, 2.5114, 1.9930]),
        ] {
            let levels = nominal_levels(Spending::OBrienFleming, 0.025, fr, false);
            for (&l, &z) in levels.iter().zip(published) {
                assert!((z_of(l, false) - z).abs() < 1e-3);
            }
        }
    }

    /// The brief's "published Lan–DeMets O'Brien–Fleming" two-sided α = 0.05 boundaries
    /// 2.7965, 1.9774 (K = 2) and 3.4710, 2.4544, 2.0040 (K = 3) are the classical O'Brien–
    /// Fleming (1979) bounds C·√(K/k), C = 1.9774 and 2.0040 (Jennison & Turnbull 2000, table
    /// 2.3), not those of the spending function (2.7718, 1.9793). The recursion must give them
    /// a total crossing probability of 0.05: the constant C it solves for is within 1e-3.
    #[test]
    fn classical_obrien_fleming_bounds_have_level_five_percent() {
        for (k, published) in [(2usize, &[2.7965, 1.9774][..]), (3, &[3.4710, 2.4544, 2.0040])] {
            let fr: Vec<f64> = (1..=k).map(|i| i as f64 / k as f64).collect();
            let bounds_for =
                |c: f64| -> Vec<f64> { (1..=k).map(|i| c * (k as f64 / i as f64).sqrt()).collect() };
            let (mut lo, mut hi) = (1.5, 3.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if crossing_probability(&bounds_for(mid), &fr, true) > 0.05 {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            for (b, p) in bounds_for(lo).iter().zip(published) {
                assert!((b - p).abs() < 1e-3, "K = {k}: {b} vs {p}");
            }
            let p = crossing_probability(published, &fr, true);
            assert!((p - 0.05).abs() < 1e-4, "K = {k}: {p}");
        }
        assert!(crossing_probability(&[2.0], &[0.5, 1.0], true).is_nan());
    }

    #[test]
    fn levels_conventions() {
        let l = nominal_levels(
            Spending::OBrienFleming,
            0.05,
            &[f64::NAN, 0.5, 0.5, 1.5, 0.0],
            true,
        );
        assert!(l[0].is_nan() && l[4].is_nan() && l[2] == 0.0, "{l:?}");
        let full = nominal_levels(Spending::OBrienFleming, 0.05, &[0.5, 1.0], true);
        assert!((l[1] - full[0]).abs() < 1e-15 && (l[3] - full[1]).abs() < 1e-12);
        assert!(nominal_levels(Spending::Pocock, 0.0, &[0.5], true)[0].is_nan());
        // First look: the level is α(t₁) itself.
        assert!((full[0] - Spending::OBrienFleming.spent(0.05, 0.5)).abs() < 1e-14);
        // A study that stopped early spends less than α.
        let early = nominal_levels(Spending::Pocock, 0.05, &[0.3, 0.6], false);
        assert!(early[1] < 0.05 && early[1] > 0.0);
    }

    /// Brownian-motion Monte Carlo (seed 7, 400,000 paths per design): the rate of crossing by
    /// look k equals α(t_k) within 3 standard errors, for two- and one-sided designs, equal and
    /// unequal fractions, both spending functions.
    #[test]
    fn levels_match_brownian_monte_carlo() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let designs: [(Spending, f64, &[f64], bool); 4] = [
            (Spending::OBrienFleming, 0.05, &[0.25, 0.5, 0.75, 1.0], true),
            (Spending::Pocock, 0.05, &[0.2, 0.45, 0.7, 1.0], true),
            (Spending::OBrienFleming, 0.025, &[0.3, 0.55, 0.8], false),
            (Spending::Pocock, 0.1, &[0.25, 0.5, 0.75, 1.0], false),
        ];
        let trials = 400_000;
        for (s, alpha, fr, two) in designs {
            let z: Vec<f64> = nominal_levels(s, alpha, fr, two)
                .iter()
                .map(|&l| z_of(l, two))
                .collect();
            let mut crossed_by = vec![0usize; fr.len()];
            for _ in 0..trials {
                let (mut b, mut t) = (0.0, 0.0);
                for (k, &tk) in fr.iter().enumerate() {
                    b += (tk - t).sqrt() * rng.sample::<f64, _>(StandardNormal);
                    t = tk;
                    let zk = b / tk.sqrt();
                    if (if two { zk.abs() } else { zk }) >= z[k] {
                        crossed_by[k..].iter_mut().for_each(|c| *c += 1);
                        break;
                    }
                }
            }
            for (k, &tk) in fr.iter().enumerate() {
                let (rate, want) = (crossed_by[k] as f64 / trials as f64, s.spent(alpha, tk));
                let se = (want * (1.0 - want) / trials as f64).sqrt();
                assert!(
                    (rate - want).abs() <= 3.0 * se,
                    "{s:?} {fr:?} look {k}: {rate} vs {want} ± {se}"
                );
            }
        }
    }
}
