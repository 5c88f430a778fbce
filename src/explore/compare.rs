//! The tests of a source's Δa: against ideal masks on the same states (paired swaps), and its
//! own mask noise against 0 (sign flips of the difference from its twin).
//!
//!
//! # The comparison with ideal masks
//!
//! Against a reference of ideal masks at the run's keep probability (its own stream), on the
//! same states. The test is a **paired swap (randomization) test**: under the null hypothesis
//! that the source's masks are ideal masks — independent across steps, with the ideal law —
//! the two perturbations measured at one state are exchangeable given the states and
//! independent across steps. Swapping the pair at every step with probability ½ therefore
//! draws from the exact null distribution of any statistic, while each step keeps its state.
//! The autocorrelation that the states themselves give Δa (a slowly varying state-dependent
//! mean) is in both members of every pair and is never broken up, so it is accounted for
//! exactly; blocks are not needed because no step moves in time (block length 1 in time, the
//! pair as the exchangeable unit). Statistics: ln(var_source / var_ideal) per dimension
//! (family: the action dimensions) and r_k(source) − r_k(ideal) per dimension and lag
//! (family: dimensions × lags). Two-sided p = (1 + #{|T*| ≥ |T|}) / (B + 1) over B swaps;
//! Holm's step-down within each family, rejected when p(Holm) < α. A rejection of the
//! autocorrelation family with the variance family not rejected is temporal structure; when the
//! variance differs too, the normalised r_k moves with it (the state-driven part of the
//! covariance is shared by both), so read the sign and the lags. The families are per source,
//! not across sources. An action dimension whose Δa stays below [`MOVE_EPS`] under both
//! sources (a saturated tanh output: the masks move it by rounding only) is *frozen*: reported,
//! not tested, and left out of the families.
//!
//! # The masks' own temporal correlation
//!
//! The autocorrelation of Δa includes the states' (its mean moves with the state), and a
//! source whose masks have another law per step (offsets, common mode) moves the normalised
//! r_k through that part too. To isolate what the masks add, each source is measured twice on
//! the same states, with independent bits (its *twin*: the same architecture, another seed; a
//! trace's next N masks): e_t = (Δa_t − Δa′_t)/√2 has no state-driven part, and its
//! autocorrelation (uncentred, within episodes, pooled) is that of the exploration noise the
//! masks add, the analogue of OU's ρ_k; its mean square is the noise's variance. When the
//! source's masks are independent across steps, whatever their law per step, e_t is symmetric
//! given the states and independent across steps, so random sign flips of e_t draw from the
//! exact null distribution ([`temporal`]; Holm over dimensions × lags).

use super::signature::{MAX_LAG, MOVE_EPS, moments, rms};
use crate::error::{Error, Result};
use crate::stats::multiplicity::holm_where;
use crate::stats::permutation::{detectable_z, lag_sums, p_value, pairs_per_lag, spread, tally};
use serde::Serialize;

/// Power at which the smallest detectable lag-1 difference is reported.
const MDE_POWER: f64 = 0.8;

/// One action dimension's tests against the ideal reference.
#[derive(Debug, Clone, Serialize)]
pub struct DimComparison {
    /// False for a frozen dimension ([`MOVE_EPS`]): not tested, p = 1.
    pub tested: bool,
    /// var(source) / var(ideal).
    pub var_ratio: f64,
    /// Two-sided swap-test p of ln(var ratio).
    pub var_p: f64,
    /// Holm-adjusted over the action dimensions.
    pub var_p_holm: f64,
    pub var_differs: bool,
    /// r_k(source) − r_k(ideal), k = 1 ..= [`MAX_LAG`].
    pub acf_diff: Vec<f64>,
    /// Two-sided swap-test p per lag.
    pub acf_p: Vec<f64>,
    /// Holm-adjusted over dimensions × lags.
    pub acf_p_holm: Vec<f64>,
    pub acf_differs: Vec<bool>,
    /// Standard deviation of the difference over the swaps (its null spread), per lag.
    pub acf_null_sd: Vec<f64>,
}

/// A source's tests against the ideal reference (see the module docs for the method).
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub method: &'static str,
    /// Seed of the swaps.
    pub seed: u64,
    /// Swaps B.
    pub permutations: usize,
    /// Family-wise level of each family.
    pub alpha: f64,
    /// Sample size of the variance tests: steps N per source.
    pub steps: usize,
    /// Sample size of the lag-k tests: within-episode pairs per source, k = 1 ..= MAX_LAG.
    pub pairs_per_lag: Vec<usize>,
    /// Tests in the variance family (action dimensions not frozen) and the autocorrelation
    /// family (those dimensions × lags).
    pub var_family: usize,
    pub acf_family: usize,
    pub dims: Vec<DimComparison>,
    /// Whether some dimension's variance differs (Holm, α).
    pub var_differs: bool,
    /// Whether some (dimension, lag) autocorrelation differs (Holm, α).
    pub acf_differs: bool,
    /// The smallest lag-1 difference the autocorrelation family detects with 80 % power at
    /// its first Holm step (normal approximation of the swap distribution: (z_{1−α/(2m)} +
    /// z_{0.8}) · its sd), largest over the dimensions.
    pub mde_lag1: f64,
}

/// Test `x` (the source's Δa columns) against `y` (the ideal reference's, on the same
/// states) with `permutations` swaps seeded `seed` (module docs).
pub fn compare(
    x: &[Vec<f64>],
    y: &[Vec<f64>],
    episodes: &[(usize, usize)],
    permutations: usize,
    alpha: f64,
    seed: u64,
) -> Result<Comparison> {
    let dims = x.len();
    let n = x.first().map_or(0, |c| c.len());
    if y.len() != dims || x.iter().chain(y).any(|c| c.len() != n) || n < 2 {
        return Err(Error::internal(
            "compare: the two sources' columns differ in shape",
        ));
    }
    let pairs = pairs_per_lag(episodes, MAX_LAG);
    let live: Vec<bool> = (0..dims)
        .map(|d| rms(&x[d]) >= MOVE_EPS || rms(&y[d]) >= MOVE_EPS)
        .collect();
    let mut scratch = Vec::with_capacity(n);
    let (mut ax, mut ay) = (vec![0.0; MAX_LAG], vec![0.0; MAX_LAG]);
    // Observed statistics: ln var ratio, and the lag differences.
    let mut t_var = vec![0.0; dims];
    let mut t_acf = vec![vec![0.0; MAX_LAG]; dims];
    let mut ratio = vec![0.0; dims];
    for d in 0..dims {
        let (_, vx) = moments(&x[d], episodes, &pairs, &mut scratch, &mut ax);
        let (_, vy) = moments(&y[d], episodes, &pairs, &mut scratch, &mut ay);
        ratio[d] = vx / vy;
        t_var[d] = ratio[d].ln();
        for k in 0..MAX_LAG {
            t_acf[d][k] = ax[k] - ay[k];
        }
    }
    // The swap test's statistics per dimension: ln var ratio, then the lag differences.
    let observed: Vec<Vec<f64>> = (0..dims)
        .map(|d| {
            std::iter::once(t_var[d])
                .chain(t_acf[d].iter().copied())
                .collect()
        })
        .collect();
    let (mut xs, mut ys) = (vec![0.0; n], vec![0.0; n]);
    let tallies = tally(n, seed, permutations, &live, &observed, false, |swap, d, out| {
        for t in 0..n {
            let (a, b) = if swap.get(t) {
                (y[d][t], x[d][t])
            } else {
                (x[d][t], y[d][t])
            };
            xs[t] = a;
            ys[t] = b;
        }
        let (_, vx) = moments(&xs, episodes, &pairs, &mut scratch, &mut ax);
        let (_, vy) = moments(&ys, episodes, &pairs, &mut scratch, &mut ay);
        out[0] = (vx / vy).ln();
        for k in 0..MAX_LAG {
            out[1 + k] = ax[k] - ay[k];
        }
    });
    let c_var: Vec<usize> = tallies.exceed.iter().map(|e| e[0]).collect();
    let c_acf: Vec<&[usize]> = tallies.exceed.iter().map(|e| &e[1..]).collect();
    // A statistic that cannot be computed (a dimension the masks never move) is not testable:
    // p = 1, never a rejection.
    let pv = |c: usize, t: f64, l: bool| {
        if t.is_finite() && l {
            p_value(c, permutations)
        } else {
            1.0
        }
    };
    let var_p: Vec<f64> = (0..dims).map(|d| pv(c_var[d], t_var[d], live[d])).collect();
    let var_holm = holm_where(&var_p, &live);
    let live_k: Vec<bool> = live.iter().flat_map(|&l| [l; MAX_LAG]).collect();
    let acf_p: Vec<f64> = c_acf
        .iter()
        .copied()
        .flatten()
        .zip(t_acf.iter().flatten())
        .zip(&live_k)
        .map(|((&c, &t), &l)| pv(c, t, l))
        .collect();
    let acf_holm = holm_where(&acf_p, &live_k);
    let n_live = live.iter().filter(|&&l| l).count();
    let m_acf = n_live * MAX_LAG;
    let z = detectable_z(alpha, m_acf, MDE_POWER)?;
    let mut out = Vec::with_capacity(dims);
    let mut mde: f64 = if n_live > 0 { 0.0 } else { f64::NAN };
    for d in 0..dims {
        let sd: Vec<f64> = (0..MAX_LAG)
            .map(|k| spread(tallies.sum[d][1 + k], tallies.sum_sq[d][1 + k], permutations))
            .collect();
        if live[d] {
            mde = mde.max(z * sd[0]);
        }
        let ph: Vec<f64> = acf_holm[d * MAX_LAG..(d + 1) * MAX_LAG].to_vec();
        out.push(DimComparison {
            tested: live[d],
            var_ratio: ratio[d],
            var_p: var_p[d],
            var_p_holm: var_holm[d],
            var_differs: var_holm[d] < alpha,
            acf_diff: t_acf[d].clone(),
            acf_p: acf_p[d * MAX_LAG..(d + 1) * MAX_LAG].to_vec(),
            acf_differs: ph.iter().map(|&p| p < alpha).collect(),
            acf_p_holm: ph,
            acf_null_sd: sd,
        });
    }
    Ok(Comparison {
        method: "paired swap test: at each step the two sources' perturbations at that state are swapped with \
                 probability 1/2 (exact under the null that the source's masks are ideal masks); two-sided; \
                 Holm within each family",
        seed,
        permutations,
        alpha,
        steps: n,
        pairs_per_lag: pairs,
        var_family: n_live,
        acf_family: m_acf,
        var_differs: out.iter().any(|c| c.var_differs),
        acf_differs: out.iter().any(|c| c.acf_differs.iter().any(|&r| r)),
        dims: out,
        mde_lag1: mde,
    })
}

/// The autocorrelation of the mask-driven part of Δa, from the source and an independent copy
/// of it (its twin) measured on the same states, with its sign-flip test (module docs).
#[derive(Debug, Clone, Serialize)]
pub struct Temporal {
    pub method: &'static str,
    /// Seed of the twin's bits and of the sign flips.
    pub twin_seed: u64,
    pub seed: u64,
    /// Sign flips B.
    pub permutations: usize,
    /// Family-wise level, and tests in the family (dimensions not frozen × lags).
    pub alpha: f64,
    pub family: usize,
    /// Per dimension: false when frozen ([`MOVE_EPS`]; not tested, p = 1).
    pub tested: Vec<bool>,
    /// Per action dimension: the variance of the mask noise e (action units²): E[e²] with
    /// e_t = (Δa_t − Δa′_t)/√2.
    pub noise_var: Vec<f64>,
    /// Per action dimension: the autocorrelation of e at lags 1 ..= [`MAX_LAG`].
    pub acf: Vec<Vec<f64>>,
    pub p: Vec<Vec<f64>>,
    /// Holm-adjusted over dimensions × lags.
    pub p_holm: Vec<Vec<f64>>,
    pub differs: Vec<Vec<bool>>,
    /// sd of the statistic over the sign flips, per dimension and lag.
    pub null_sd: Vec<Vec<f64>>,
    /// Whether some (dimension, lag) differs from 0 (Holm, α).
    pub any_differs: bool,
    /// Smallest lag-1 mask-noise autocorrelation detected with 80 % power at the first Holm
    /// step (normal approximation), largest over the dimensions.
    pub mde_lag1: f64,
}

/// The mask-noise autocorrelation of source columns `x` against its twin `twin` (same
/// states, independent bits of the same source), tested against 0 by `permutations` random
/// sign flips of e_t = (x_t − twin_t)/√2 seeded `seed`.
///
/// Why it works: x_t and twin_t are two draws at one state, so their difference has no
/// state-driven part; when the source's masks are independent across steps (whatever their
/// law per step, even one that depends on the step's place in the lane stream), e_t is
/// symmetric given the states and independent across steps, so flipping its signs draws from
/// the exact null distribution of its autocorrelation. Masks that are correlated across steps
/// correlate e across steps the same way (x and its twin are alike), so this is the
/// autocorrelation of the exploration noise itself, the analogue of OU's ρ_k.
pub fn temporal(
    x: &[Vec<f64>],
    twin: &[Vec<f64>],
    episodes: &[(usize, usize)],
    permutations: usize,
    alpha: f64,
    twin_seed: u64,
    seed: u64,
) -> Result<Temporal> {
    let dims = x.len();
    let n = x.first().map_or(0, |c| c.len());
    if twin.len() != dims || x.iter().chain(twin).any(|c| c.len() != n) || n < 2 {
        return Err(Error::internal(
            "temporal: the source and its twin differ in shape",
        ));
    }
    let pairs = pairs_per_lag(episodes, MAX_LAG);
    let live: Vec<bool> = (0..dims)
        .map(|d| rms(&x[d]) >= MOVE_EPS || rms(&twin[d]) >= MOVE_EPS)
        .collect();
    let mut es: Vec<Vec<f64>> = Vec::with_capacity(dims);
    let mut c0 = vec![0.0; dims];
    let mut obs = vec![[0.0f64; MAX_LAG]; dims];
    for d in 0..dims {
        let e: Vec<f64> = x[d]
            .iter()
            .zip(&twin[d])
            .map(|(a, b)| (a - b) * std::f64::consts::FRAC_1_SQRT_2)
            .collect();
        c0[d] = e.iter().map(|v| v * v).sum::<f64>() / n as f64;
        lag_sums(&e, episodes, &mut obs[d]);
        es.push(e);
    }
    let acf_of = |g: f64, k: usize, c: f64| {
        if pairs[k] > 0 && c > 0.0 {
            g / pairs[k] as f64 / c
        } else {
            f64::NAN
        }
    };
    let observed: Vec<Vec<f64>> = (0..dims)
        .map(|d| (0..MAX_LAG).map(|k| acf_of(obs[d][k], k, c0[d])).collect())
        .collect();
    let mut flipped = vec![0.0; n];
    let mut g = [0.0f64; MAX_LAG];
    let tallies = tally(n, seed, permutations, &live, &observed, true, |sign, d, out| {
        for (t, (f, &v)) in flipped.iter_mut().zip(&es[d]).enumerate() {
            *f = if sign.get(t) { -v } else { v };
        }
        lag_sums(&flipped, episodes, &mut g);
        for k in 0..MAX_LAG {
            out[k] = acf_of(g[k], k, c0[d]);
        }
    });
    let acf = observed;
    let p: Vec<Vec<f64>> = (0..dims)
        .map(|d| {
            (0..MAX_LAG)
                .map(|k| {
                    if acf[d][k].is_finite() && live[d] {
                        p_value(tallies.exceed[d][k], permutations)
                    } else {
                        1.0
                    }
                })
                .collect()
        })
        .collect();
    let flat: Vec<f64> = p.iter().flatten().copied().collect();
    let live_k: Vec<bool> = live.iter().flat_map(|&l| [l; MAX_LAG]).collect();
    let holm = holm_where(&flat, &live_k);
    let p_holm: Vec<Vec<f64>> = holm.chunks(MAX_LAG).map(|c| c.to_vec()).collect();
    let differs: Vec<Vec<bool>> = p_holm
        .iter()
        .map(|r| r.iter().map(|&v| v < alpha).collect())
        .collect();
    let null_sd: Vec<Vec<f64>> = (0..dims)
        .map(|d| {
            (0..MAX_LAG)
                .map(|k| spread(tallies.sum[d][k], tallies.sum_sq[d][k], permutations))
                .collect()
        })
        .collect();
    let family = live.iter().filter(|&&l| l).count() * MAX_LAG;
    let z = detectable_z(alpha, family, MDE_POWER)?;
    Ok(Temporal {
        method: "sign-flip test of the autocorrelation of e_t = (Δa_t − Δa′_t)/√2, Δa′ from an independent \
                 copy of the source on the same states (exact under the null that the source's masks are \
                 independent across steps); two-sided; Holm over dimensions × lags",
        twin_seed,
        seed,
        permutations,
        alpha,
        family,
        noise_var: c0,
        any_differs: differs.iter().flatten().any(|&r| r),
        mde_lag1: null_sd
            .iter()
            .zip(&live)
            .filter(|(_, l)| **l)
            .map(|(r, _)| z * r[0])
            .fold(if family > 0 { 0.0 } else { f64::NAN }, f64::max),
        tested: live,
        acf,
        p,
        p_holm,
        differs,
        null_sd,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn swap_test_rejects_a_correlated_source_and_not_an_identical_law() {
        // Columns: the reference is i.i.d. N(0,1) plus a slow shared "state" term; the source
        // adds AR(1) ρ = 0.5 noise instead of i.i.d. noise; a second i.i.d. stream is the null.
        // 20,000 steps, episodes of 500, B = 499, seeds 11/12/13/14, α = 0.05.
        let n = 20_000;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let state: Vec<f64> = (0..n).map(|t| (t as f64 / 40.0).sin()).collect();
        let iid = |rng: &mut Xoshiro256PlusPlus| -> Vec<f64> {
            state
                .iter()
                .map(|s| s + rng.sample::<f64, _>(rand_distr::StandardNormal))
                .collect()
        };
        let reference = iid(&mut rng);
        let second = iid(&mut rng);
        let mut a = 0.0;
        let corr: Vec<f64> = state
            .iter()
            .map(|s| {
                a = 0.5 * a + (0.75f64).sqrt() * rng.sample::<f64, _>(rand_distr::StandardNormal);
                s + a
            })
            .collect();
        let eps: Vec<(usize, usize)> = (0..40).map(|i| (i * 500, (i + 1) * 500)).collect();
        let c = compare(&[corr], std::slice::from_ref(&reference), &eps, 499, 0.05, 12).unwrap();
        assert!(
            c.acf_differs && c.dims[0].acf_differs[0],
            "{:?}",
            c.dims[0].acf_p_holm
        );
        let c0 = compare(&[second], &[reference], &eps, 499, 0.05, 13).unwrap();
        assert!(!c0.acf_differs && !c0.var_differs, "{:?}", c0.dims[0].acf_p_holm);
        assert!(c0.mde_lag1 > 0.0 && c0.mde_lag1 < 0.1, "{}", c0.mde_lag1);
    }

    #[test]
    fn sign_flip_test_sees_correlated_noise_through_a_state_term() {
        // x = state + noise, twin = state + independent noise of the same kind. AR(1) ρ = 0.4
        // noise: the mask-noise lag-1 autocorrelation is ≈ 0.4 and rejected; i.i.d. noise with
        // the same strong state term: nothing rejected. 20,000 steps, episodes of 500, B = 499,
        // seeds 21–24, α = 0.05 over 10 lags.
        let n = 20_000;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
        let state: Vec<f64> = (0..n).map(|t| 3.0 * (t as f64 / 40.0).sin()).collect();
        let ar = |rng: &mut Xoshiro256PlusPlus, rho: f64| -> Vec<f64> {
            let mut a = 0.0;
            let innov = (1.0 - rho * rho).sqrt();
            state
                .iter()
                .map(|s| {
                    a = rho * a + innov * rng.sample::<f64, _>(rand_distr::StandardNormal);
                    s + a
                })
                .collect()
        };
        let (x, xt) = (ar(&mut rng, 0.4), ar(&mut rng, 0.4));
        let (y, yt) = (ar(&mut rng, 0.0), ar(&mut rng, 0.0));
        let eps: Vec<(usize, usize)> = (0..40).map(|i| (i * 500, (i + 1) * 500)).collect();
        let t = temporal(&[x], &[xt], &eps, 499, 0.05, 0, 22).unwrap();
        assert!((t.acf[0][0] - 0.4).abs() < 0.03, "{:?}", t.acf[0]);
        assert!(t.differs[0][0] && t.any_differs);
        assert!((t.noise_var[0] - 1.0).abs() < 0.05, "{}", t.noise_var[0]);
        let t0 = temporal(&[y], &[yt], &eps, 499, 0.05, 0, 23).unwrap();
        assert!(!t0.any_differs, "{:?}", t0.p_holm[0]);
        assert!(
            t0.acf[0][0].abs() < 0.03,
            "the state term cancels: {:?}",
            t0.acf[0]
        );
        // A column the masks never move is not testable: p = 1, no rejection.
        let z = vec![0.0; n];
        let tz = temporal(
            std::slice::from_ref(&z),
            std::slice::from_ref(&z),
            &eps,
            99,
            0.05,
            0,
            24,
        )
        .unwrap();
        assert!(!tz.any_differs && tz.p[0].iter().all(|&p| p == 1.0));
        assert!(!tz.tested[0] && tz.family == 0 && tz.mde_lag1.is_nan());
        let cz = compare(&[vec![0.0; n]], &[vec![0.0; n]], &eps, 99, 0.05, 25).unwrap();
        assert!(!cz.dims[0].tested && !cz.var_differs && !cz.acf_differs && cz.acf_family == 0);
    }
}
