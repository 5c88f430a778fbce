//! The exploration signature of a mask source (`psoc explore`, `docs/EXPLORATION.md`).
//!
//! Dropout in the actor explores: on the acting path the masked action differs from the
//! clean one. For a trained policy (a run's `policy.json`) and a mask source this module
//! measures that perturbation, Δa_t = clip(μ_mask(s_t)) − clip(μ_clean(s_t)), along one path of
//! states, and compares sources with ideal masks.
//!
//! # The states
//!
//! The clean policy (the float network, dropout off, no exploration noise) is rolled out for N
//! steps on the run's environment, the first reset seeded, later resets continuing the reset
//! stream as a run's do; an episode that ends (terminal or time limit) is followed by a reset.
//! Every source is measured on these same states, so differences between sources are the
//! masks' alone.
//!
//! # The perturbation
//!
//! At each state the source gives a fresh mask (its own stream, one mask per step, in step
//! order, as acting takes them), and the masked action is computed by the acting path itself
//! ([`Acting`] on the float host: [`crate::nn::Mlp::forward`] with the given mask, kept units
//! scaled by 1/keep). Both actions are clipped to [−1, 1] as acting clips (a no-op for DDPG's
//! tanh output); OU noise is not added.
//!
//! # The signature
//!
//! Per action dimension: mean, variance (1/(N−1)) and mean |Δa|, and the autocorrelation at
//! lags 1 … [`MAX_LAG`] computed **within episodes and pooled**: r_k = γ_k / c_0 with
//! γ_k = Σ over pairs (t, t+k) inside one episode of (x_t − x̄)(x_{t+k} − x̄), divided by the
//! number of such pairs, c_0 = Σ (x_t − x̄)² / N and x̄ the mean over all N steps. Pairs across
//! a reset are left out: the state jumps there, and a run resets its OU noise there. The
//! reference is rllab's OU process (θ 0.15, σ 0.3, dt 1), analytically ρ_k = (1 − θ·dt)^k with
//! stationary variance σ²·dt / (1 − (1 − θ·dt)²), and sampled on the same episodes (reset to
//! μ at each start, as rllab resets it) with the same estimator.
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
//!
//! Determinism: every stream is seeded from the settings' seed (states, each source's masks,
//! each comparison's swaps, the sampled OU), one thread, fixed summation order: the same
//! inputs give bit-identical files.

use super::acting::{Acting, MaskPlan};
use super::config::{Algo, HostKind};
pub use super::policy::{RunPolicy, load_policy};
use super::sources::{build_source, plan_for, stream_lanes};
use crate::error::{Error, Result};
use crate::mask::MaskSource;
use crate::mask::SourceSpec;
use crate::nn::{Masks, Tape, position_name};
use crate::report::format::csv_line;
use crate::rl::ddpg::scale_action;
use crate::rl::ou::{OuNoise, OuParams};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal};
use std::path::Path;

/// Largest lag of the autocorrelations (lags 1 ..= MAX_LAG).
pub const MAX_LAG: usize = 10;
/// Fewest steps a measurement takes (lag-10 pairs need episodes longer than 10 steps).
pub const MIN_STEPS: usize = 100;
/// Most steps a measurement takes (memory ~ 8·N·(obs + 3·actions) bytes; time ~ N·B).
pub const MAX_STEPS: usize = 1_000_000;
/// Default number of steps: enough to see a lag-1 difference of 0.05 (`docs/EXPLORATION.md`).
pub const DEFAULT_STEPS: usize = 50_000;
/// Range and default of the number of swaps B of a test.
pub const MIN_PERMUTATIONS: usize = 99;
pub const MAX_PERMUTATIONS: usize = 100_000;
pub const DEFAULT_PERMUTATIONS: usize = 1999;
/// Default family-wise level of each family of tests.
pub const DEFAULT_ALPHA: f64 = 0.05;
/// Format tag of `explore.json`.
pub const FORMAT: &str = "psoc-explore/1";

/// Power at which the smallest detectable lag-1 difference is reported.
const MDE_POWER: f64 = 0.8;
/// A perturbation below this (action units, a millionth of the range) is rounding, not
/// exploration: a step *moved* the action when |Δa| exceeds it, and an action dimension whose
/// Δa has an rms below it under both sources compared is *frozen* (a saturated tanh output):
/// it is reported but left out of the tests and their families.
pub const MOVE_EPS: f64 = 1e-6;

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// Holm over the entries where `live` holds; the others get 1 (not tested).
fn holm_live(p: &[f64], live: &[bool]) -> Vec<f64> {
    // A live entry whose test gave NaN counts as significant (0), as it always has here: the
    // signature never reports "no difference" for a test it could not compute.
    let tested: Vec<f64> = p
        .iter()
        .zip(live)
        .filter(|(_, l)| **l)
        .map(|(v, _)| if v.is_nan() { 0.0 } else { *v })
        .collect();
    let adj = crate::quality::verdict::holm(&tested);
    let mut it = adj.into_iter();
    live.iter()
        .map(|&l| if l { it.next().unwrap_or(1.0) } else { 1.0 })
        .collect()
}

/// Streams of the settings' seed (third argument of [`sub_seed`]).
mod stream {
    pub const ENV: u64 = 1;
    pub const MASKS: u64 = 2;
    pub const SWAPS: u64 = 3;
    pub const OU: u64 = 4;
    pub const TWIN: u64 = 5;
    pub const FLIPS: u64 = 6;
}

/// Seed of stream `stream` of item `index` (0 = the reference, i ≥ 1 = the i-th source) of
/// `seed`: SplitMix64 mixing, so nearby inputs give unrelated seeds.
fn sub_seed(seed: u64, index: u64, stream: u64) -> u64 {
    use crate::rng::seed::splitmix64 as mix;
    mix(mix(seed ^ 0x5851_f42d_4c95_7f2d) ^ mix(index.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ stream))
}

/// What a measurement takes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// Steps N of the state path, [`MIN_STEPS`] ..= [`MAX_STEPS`].
    pub steps: usize,
    /// Seed of every stream of the measurement.
    pub seed: u64,
    /// Swaps B of each test, [`MIN_PERMUTATIONS`] ..= [`MAX_PERMUTATIONS`].
    pub permutations: usize,
    /// Family-wise level of each family, (0, 0.5].
    pub alpha: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            steps: DEFAULT_STEPS,
            seed: 1,
            permutations: DEFAULT_PERMUTATIONS,
            alpha: DEFAULT_ALPHA,
        }
    }
}

impl Settings {
    /// Check the ranges; errors name the flag, the value and the range.
    pub fn validate(&self) -> Result<()> {
        if !(MIN_STEPS..=MAX_STEPS).contains(&self.steps) {
            return Err(Error::out_of_range(
                "steps",
                self.steps,
                &format!("[{MIN_STEPS}, {MAX_STEPS}]"),
            ));
        }
        if !(MIN_PERMUTATIONS..=MAX_PERMUTATIONS).contains(&self.permutations) {
            return Err(Error::out_of_range(
                "permutations",
                self.permutations,
                &format!("[{MIN_PERMUTATIONS}, {MAX_PERMUTATIONS}]"),
            ));
        }
        if !(self.alpha > 0.0 && self.alpha <= 0.5) {
            return Err(Error::out_of_range("alpha", self.alpha, "(0, 0.5]"));
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// The run's actor

/// The actor of the run in `dir` ([`load_policy`]), which must have dropout: without it there
/// are no masks to measure.
pub fn load_run(dir: &Path) -> Result<RunPolicy> {
    let pol = load_policy(dir)?;
    if pol.positions.is_empty() || pol.cfg.keep.get() >= 1.0 {
        return Err(Error::bad_input(format!(
            "{}: fields `keep` = {} and `dropout_at` = `{}`: the run's actor has no dropout, so there are no \
             masks to measure; valid: keep in (0, 1) with dropout_at naming input or hidden layers",
            dir.join("config.json").display(),
            pol.cfg.keep,
            pol.cfg.dropout_at
        )));
    }
    Ok(pol)
}

// ---------------------------------------------------------------------------------------
// The states and the perturbations

/// The clean policy's path: the states every source is measured on.
#[derive(Debug, Clone)]
pub struct StatePath {
    /// Observations, N × obs_dim, row-major.
    pub obs: Vec<f64>,
    /// Clean actions clip(μ_clean(s_t)), N × action_dim, row-major.
    pub clean: Vec<f64>,
    /// Episodes as step ranges [start, end) covering 0 … N (the last may be cut by N).
    pub episodes: Vec<(usize, usize)>,
    /// Undiscounted returns of the episodes that ended inside the path.
    pub returns: Vec<f64>,
    pub obs_dim: usize,
    pub action_dim: usize,
}

impl StatePath {
    /// Steps N.
    pub fn len(&self) -> usize {
        self.obs.len() / self.obs_dim.max(1)
    }

    /// Whether the path has no steps.
    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }

    /// Pairs (t, t+k) inside one episode, for k = 1 ..= [`MAX_LAG`].
    pub fn pairs_per_lag(&self) -> Vec<usize> {
        pairs_per_lag(&self.episodes)
    }
}

fn pairs_per_lag(episodes: &[(usize, usize)]) -> Vec<usize> {
    (1..=MAX_LAG)
        .map(|k| episodes.iter().map(|&(s, e)| (e - s).saturating_sub(k)).sum())
        .collect()
}

fn check_finite(what: &str, t: usize, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::internal(format!(
            "{what} at step {t} is not finite: {v:?}"
        )))
    }
}

/// Roll out the clean policy (dropout off, no noise) for `steps` steps from reset seed
/// `seed` (see the module docs).
pub fn clean_path(policy: &RunPolicy, steps: usize, seed: u64) -> Result<StatePath> {
    let mut env = crate::env::make_task(&policy.cfg.env)?;
    let (od, ad) = (env.obs_dim(), env.action_dim());
    let (lo, hi) = {
        let (l, h) = env.action_bounds();
        (l.to_vec(), h.to_vec())
    };
    let mut tape = Tape::new();
    let mut a = vec![0.0; ad];
    let mut a_env = vec![0.0; ad];
    let mut path = StatePath {
        obs: Vec::with_capacity(steps * od),
        clean: Vec::with_capacity(steps * ad),
        episodes: Vec::new(),
        returns: Vec::new(),
        obs_dim: od,
        action_dim: ad,
    };
    let (mut obs, _) = env.reset(Some(seed));
    let (mut start, mut ret) = (0, 0.0);
    for t in 0..steps {
        policy.net.forward(&obs, &[], 1, Masks::Off, &mut tape)?;
        for (c, &m) in a.iter_mut().zip(tape.output()) {
            *c = m.clamp(-1.0, 1.0);
        }
        check_finite("clean action", t, &a)?;
        path.obs.extend_from_slice(&obs);
        path.clean.extend_from_slice(&a);
        scale_action(&a, &lo, &hi, &mut a_env);
        let s = env.step(&a_env)?;
        ret += s.reward;
        if s.terminated || s.truncated {
            path.episodes.push((start, t + 1));
            path.returns.push(ret);
            (start, ret) = (t + 1, 0.0);
            obs = env.reset(None).0;
        } else {
            obs = s.obs;
        }
    }
    if start < steps {
        path.episodes.push((start, steps));
    }
    Ok(path)
}

/// One column of N values per action dimension.
pub type Columns = Vec<Vec<f64>>;

/// Δa along `path` with masks from `source` (one fresh mask per step, in step order, the
/// acting path on the float host): one column of N values per action dimension, and the
/// source back (to continue a trace).
pub fn deltas(
    policy: &RunPolicy,
    plan: &MaskPlan,
    path: &StatePath,
    source: Box<dyn MaskSource>,
) -> Result<(Columns, Box<dyn MaskSource>)> {
    let mut cfg = policy.cfg.clone();
    cfg.host = Some(HostKind::Float);
    cfg.per_episode_masks = false;
    let mut acting = Acting::new(&cfg, &plan.model, &policy.net, Some(source), None, 0)?;
    let (od, ad) = (path.obs_dim, path.action_dim);
    let n = path.len();
    let mut cols = vec![Vec::with_capacity(n); ad];
    let mut out = vec![0.0; ad];
    let mut ep = path.episodes.iter().peekable();
    for t in 0..n {
        if ep.peek().is_some_and(|&&(s, _)| s == t) {
            acting.begin_episode();
            ep.next();
        }
        acting.act(&policy.net, &path.obs[t * od..(t + 1) * od], &mut out)?;
        check_finite("masked action", t, &out)?;
        for (d, col) in cols.iter_mut().enumerate() {
            col.push(out[d].clamp(-1.0, 1.0) - path.clean[t * ad + d]);
        }
    }
    let src = acting
        .into_parts()
        .0
        .ok_or_else(|| Error::internal("deltas: the acting path lost its mask source"))?;
    Ok((cols, src))
}

// ---------------------------------------------------------------------------------------
// The signature

/// The signature of one action dimension of Δa (action units: the actor's output in [−1, 1]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DimSignature {
    /// Mean of Δa.
    pub mean: f64,
    /// Variance of Δa (1/(N−1)).
    pub var: f64,
    /// Mean of |Δa|.
    pub mean_abs: f64,
    /// Fraction of steps at which the mask moved the action (|Δa| > [`MOVE_EPS`]); a saturated
    /// tanh output leaves it at 0.
    pub moved: f64,
    /// Autocorrelation at lags 1 ..= [`MAX_LAG`], within episodes, pooled (module docs).
    pub acf: Vec<f64>,
}

/// Mean, variance (1/(N−1)) and the pooled within-episode autocorrelation of `x` into `acf`;
/// `scratch` holds the centred values (same length as `x`).
fn moments(
    x: &[f64],
    episodes: &[(usize, usize)],
    pairs: &[usize],
    scratch: &mut Vec<f64>,
    acf: &mut [f64],
) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    scratch.clear();
    scratch.extend(x.iter().map(|v| v - m));
    let c0: f64 = scratch.iter().map(|c| c * c).sum();
    let mut g = [0.0f64; MAX_LAG];
    for &(s, e) in episodes {
        let ep = &scratch[s..e];
        for (k, gk) in g.iter_mut().enumerate().take(ep.len().saturating_sub(1)) {
            let lag = k + 1;
            let mut acc = 0.0;
            for t in 0..ep.len() - lag {
                acc += ep[t] * ep[t + lag];
            }
            *gk += acc;
        }
    }
    for (k, r) in acf.iter_mut().enumerate() {
        *r = if pairs[k] > 0 && c0 > 0.0 {
            (g[k] / pairs[k] as f64) / (c0 / n)
        } else {
            f64::NAN
        };
    }
    (m, c0 / (n - 1.0))
}

/// The signature of one column of Δa over `episodes`.
pub fn signature(x: &[f64], episodes: &[(usize, usize)]) -> DimSignature {
    let pairs = pairs_per_lag(episodes);
    let mut acf = vec![0.0; MAX_LAG];
    let (mean, var) = moments(x, episodes, &pairs, &mut Vec::new(), &mut acf);
    DimSignature {
        mean,
        var,
        mean_abs: x.iter().map(|v| v.abs()).sum::<f64>() / x.len() as f64,
        moved: x.iter().filter(|v| v.abs() > MOVE_EPS).count() as f64 / x.len() as f64,
        acf,
    }
}

/// rllab's OU exploration noise beside the masks: analytically, and sampled on the path's
/// episodes with the same estimator.
#[derive(Debug, Clone, Serialize)]
pub struct OuReference {
    pub theta: f64,
    pub sigma: f64,
    pub dt: f64,
    /// Stationary variance σ²·dt / (1 − (1 − θ·dt)²), action units².
    pub var_stationary: f64,
    /// ρ_k = (1 − θ·dt)^k, k = 1 ..= [`MAX_LAG`].
    pub acf_analytic: Vec<f64>,
    /// Seed of the sampled process.
    pub seed: u64,
    /// The sampled process per action dimension (reset to μ at every episode start).
    pub sampled: Vec<DimSignature>,
}

/// [`OuReference`] for `path` with rllab's parameters, sampled from `seed`.
pub fn ou_reference(path: &StatePath, seed: u64) -> OuReference {
    let p = OuParams::default();
    let a = 1.0 - p.theta * p.dt;
    let mut ou = OuNoise::new(p, path.action_dim);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut cols = vec![Vec::with_capacity(path.len()); path.action_dim];
    for &(s, e) in &path.episodes {
        ou.reset();
        for _ in s..e {
            for (c, &v) in cols.iter_mut().zip(ou.sample(&mut rng)) {
                c.push(v);
            }
        }
    }
    OuReference {
        theta: p.theta,
        sigma: p.sigma,
        dt: p.dt,
        var_stationary: p.sigma * p.sigma * p.dt / (1.0 - a * a),
        acf_analytic: (1..=MAX_LAG).map(|k| a.powi(k as i32)).collect(),
        seed,
        sampled: cols.iter().map(|c| signature(c, &path.episodes)).collect(),
    }
}

// ---------------------------------------------------------------------------------------
// The comparison with ideal masks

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
    let pairs = pairs_per_lag(episodes);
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
    let mut c_var = vec![0usize; dims];
    let mut c_acf = vec![vec![0usize; MAX_LAG]; dims];
    let mut s1 = vec![vec![0.0f64; MAX_LAG]; dims];
    let mut s2 = vec![vec![0.0f64; MAX_LAG]; dims];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut swap = vec![0u64; n.div_ceil(64)];
    let (mut xs, mut ys) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..permutations {
        for w in swap.iter_mut() {
            *w = rng.next_u64();
        }
        for d in (0..dims).filter(|&d| live[d]) {
            for t in 0..n {
                let sw = (swap[t >> 6] >> (t & 63)) & 1 == 1;
                let (a, b) = if sw {
                    (y[d][t], x[d][t])
                } else {
                    (x[d][t], y[d][t])
                };
                xs[t] = a;
                ys[t] = b;
            }
            let (_, vx) = moments(&xs, episodes, &pairs, &mut scratch, &mut ax);
            let (_, vy) = moments(&ys, episodes, &pairs, &mut scratch, &mut ay);
            if (vx / vy).ln().abs() >= t_var[d].abs() {
                c_var[d] += 1;
            }
            for k in 0..MAX_LAG {
                let diff = ax[k] - ay[k];
                if diff.abs() >= t_acf[d][k].abs() {
                    c_acf[d][k] += 1;
                }
                s1[d][k] += diff;
                s2[d][k] += diff * diff;
            }
        }
    }
    let b = permutations as f64;
    // A statistic that cannot be computed (a dimension the masks never move) is not testable:
    // p = 1, never a rejection.
    let pv = |c: usize, t: f64, l: bool| {
        if t.is_finite() && l {
            (1.0 + c as f64) / (b + 1.0)
        } else {
            1.0
        }
    };
    let var_p: Vec<f64> = (0..dims).map(|d| pv(c_var[d], t_var[d], live[d])).collect();
    let var_holm = holm_live(&var_p, &live);
    let live_k: Vec<bool> = live.iter().flat_map(|&l| [l; MAX_LAG]).collect();
    let acf_p: Vec<f64> = c_acf
        .iter()
        .flatten()
        .zip(t_acf.iter().flatten())
        .zip(&live_k)
        .map(|((&c, &t), &l)| pv(c, t, l))
        .collect();
    let acf_holm = holm_live(&acf_p, &live_k);
    let n_live = live.iter().filter(|&&l| l).count();
    let m_acf = n_live * MAX_LAG;
    let normal = Normal::new(0.0, 1.0).map_err(|e| Error::internal(e.to_string()))?;
    let z = normal.inverse_cdf(1.0 - alpha / (2.0 * m_acf.max(1) as f64)) + normal.inverse_cdf(MDE_POWER);
    let mut out = Vec::with_capacity(dims);
    let mut mde: f64 = if n_live > 0 { 0.0 } else { f64::NAN };
    for d in 0..dims {
        let sd: Vec<f64> = (0..MAX_LAG)
            .map(|k| {
                let m = s1[d][k] / b;
                (s2[d][k] / b - m * m).max(0.0).sqrt()
            })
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

// ---------------------------------------------------------------------------------------
// The masks' own temporal correlation (twin streams)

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

/// Lag products Σ e_t·e_{t+k} within episodes (k = 1 ..= MAX_LAG) of the signed sequence.
fn lag_sums(e: &[f64], episodes: &[(usize, usize)], out: &mut [f64; MAX_LAG]) {
    *out = [0.0; MAX_LAG];
    for &(s, end) in episodes {
        let ep = &e[s..end];
        for (k, o) in out.iter_mut().enumerate().take(ep.len().saturating_sub(1)) {
            let lag = k + 1;
            let mut acc = 0.0;
            for t in 0..ep.len() - lag {
                acc += ep[t] * ep[t + lag];
            }
            *o += acc;
        }
    }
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
    let pairs = pairs_per_lag(episodes);
    let live: Vec<bool> = (0..dims)
        .map(|d| rms(&x[d]) >= MOVE_EPS || rms(&twin[d]) >= MOVE_EPS)
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut sign = vec![0u64; n.div_ceil(64)];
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
    let mut count = vec![[0usize; MAX_LAG]; dims];
    let mut s1 = vec![[0.0f64; MAX_LAG]; dims];
    let mut s2 = vec![[0.0f64; MAX_LAG]; dims];
    let mut flipped = vec![0.0; n];
    let mut g = [0.0f64; MAX_LAG];
    for _ in 0..permutations {
        for w in sign.iter_mut() {
            *w = rng.next_u64();
        }
        for d in (0..dims).filter(|&d| live[d]) {
            for (t, (f, &v)) in flipped.iter_mut().zip(&es[d]).enumerate() {
                *f = if (sign[t >> 6] >> (t & 63)) & 1 == 1 {
                    -v
                } else {
                    v
                };
            }
            lag_sums(&flipped, episodes, &mut g);
            for k in 0..MAX_LAG {
                let r = acf_of(g[k], k, c0[d]);
                if r.abs() >= acf_of(obs[d][k], k, c0[d]).abs() {
                    count[d][k] += 1;
                }
                if r.is_finite() {
                    s1[d][k] += r;
                    s2[d][k] += r * r;
                }
            }
        }
    }
    let b = permutations as f64;
    let acf: Vec<Vec<f64>> = (0..dims)
        .map(|d| (0..MAX_LAG).map(|k| acf_of(obs[d][k], k, c0[d])).collect())
        .collect();
    let p: Vec<Vec<f64>> = (0..dims)
        .map(|d| {
            (0..MAX_LAG)
                .map(|k| {
                    if acf[d][k].is_finite() && live[d] {
                        (1.0 + count[d][k] as f64) / (b + 1.0)
                    } else {
                        1.0
                    }
                })
                .collect()
        })
        .collect();
    let flat: Vec<f64> = p.iter().flatten().copied().collect();
    let live_k: Vec<bool> = live.iter().flat_map(|&l| [l; MAX_LAG]).collect();
    let holm = holm_live(&flat, &live_k);
    let p_holm: Vec<Vec<f64>> = holm.chunks(MAX_LAG).map(|c| c.to_vec()).collect();
    let differs: Vec<Vec<bool>> = p_holm
        .iter()
        .map(|r| r.iter().map(|&v| v < alpha).collect())
        .collect();
    let null_sd: Vec<Vec<f64>> = (0..dims)
        .map(|d| {
            (0..MAX_LAG)
                .map(|k| {
                    let m = s1[d][k] / b;
                    (s2[d][k] / b - m * m).max(0.0).sqrt()
                })
                .collect()
        })
        .collect();
    let family = live.iter().filter(|&&l| l).count() * MAX_LAG;
    let normal = Normal::new(0.0, 1.0).map_err(|e| Error::internal(e.to_string()))?;
    let z = normal.inverse_cdf(1.0 - alpha / (2.0 * family.max(1) as f64)) + normal.inverse_cdf(MDE_POWER);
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

// ---------------------------------------------------------------------------------------
// Lane geometry

/// Unit pairs (unit j at step t, unit j′ at step t+k) whose mask bits come from the same lane
/// of a hardware source: where a lane's own temporal correlation can reach Δa.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneShare {
    /// Lag k, steps.
    pub lag: usize,
    /// Pairs (j, j′) with both bits from one lane (the same for every t).
    pub unit_pairs: usize,
    /// Those pairs' distance in the lane's own evaluations (coprocessor cycles), distinct values.
    pub cycles_apart: Vec<u64>,
    /// Pairs whose bits come from one coprocessor cycle (where common-mode noise can reach Δa),
    /// averaged over the phases of the step in the lane stream.
    pub same_cycle_pairs: f64,
}

/// [`LaneShare`] for lags 1 ..= `max_lag` when each step takes `bits` consecutive bits of a
/// stream in which bit i comes from lane i mod `lanes` of cycle ⌊i / lanes⌋ (the acting path's
/// order, [`crate::mask::MaskSource::fill`] per step). Lags with neither kind of pair are left out.
pub fn lane_sharing(bits: usize, lanes: usize, max_lag: usize) -> Vec<LaneShare> {
    let (b, l) = (bits as u64, lanes.max(1) as u64);
    // The step's offset in the lane stream, b·t mod l, repeats every l / gcd(b, l) steps.
    let gcd = |mut a: u64, mut c: u64| {
        while c != 0 {
            (a, c) = (c, a % c);
        }
        a
    };
    let phases = l / gcd(b.max(1), l);
    (1..=max_lag as u64)
        .filter_map(|k| {
            let mut pairs = 0;
            let mut apart = Vec::new();
            let mut same = 0u64;
            for j in 0..b {
                for jp in 0..b {
                    let diff = k * b + jp - j; // > 0: k·b ≥ b > j
                    if diff % l == 0 {
                        pairs += 1;
                        if !apart.contains(&(diff / l)) {
                            apart.push(diff / l);
                        }
                    }
                    for t in 0..phases {
                        if (t * b + j) / l == ((t + k) * b + jp) / l {
                            same += 1;
                        }
                    }
                }
            }
            apart.sort_unstable();
            let same_cycle_pairs = same as f64 / phases as f64;
            (pairs > 0 || same > 0).then_some(LaneShare {
                lag: k as usize,
                unit_pairs: pairs,
                cycles_apart: apart,
                same_cycle_pairs,
            })
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// The measurement

/// One measured source.
#[derive(Debug, Clone, Serialize)]
pub struct SourceResult {
    /// 0 for the ideal reference, i ≥ 1 for the i-th `--masks`.
    pub index: usize,
    /// The setting as given (`ideal`, `hw:FILE`, `trace:FILE`).
    pub spec: String,
    /// The architecture's name (hw:) or the kind of source.
    pub architecture: String,
    /// The keep probability the source produces (after its quantisation).
    pub keep_p: f64,
    /// Seed of the source's bits.
    pub mask_seed: u64,
    /// Lanes interleaved in the source's stream (hardware PCMOS or LFSR arrays).
    pub lanes: Option<u32>,
    /// Where the lanes can correlate Δa across steps (hardware arrays only).
    pub lane_sharing: Vec<LaneShare>,
    /// Per action dimension.
    pub dims: Vec<DimSignature>,
    /// Tests against the reference (`None` for the reference itself).
    pub comparison: Option<Comparison>,
    /// The autocorrelation of the source's own mask noise, against its twin, and its test.
    pub temporal: Temporal,
}

/// The run and the path a measurement used.
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    pub dir: String,
    pub env: String,
    pub algo: Algo,
    pub epochs: usize,
    pub keep: f64,
    pub dropout_at: Vec<String>,
    pub mask_bits_per_step: usize,
    pub action_dim: usize,
    /// The run's own acting setting, for the record (the measurement draws a fresh mask per
    /// step on the float host whatever it was).
    pub per_episode_masks: bool,
}

/// The state path's summary.
#[derive(Debug, Clone, Serialize)]
pub struct PathInfo {
    pub steps: usize,
    /// Seed of the first reset.
    pub env_seed: u64,
    pub episodes: usize,
    /// Episodes that ended inside the path (the last one may be cut by N).
    pub completed_episodes: usize,
    pub mean_episode_steps: f64,
    /// Mean undiscounted return of the completed episodes of the clean policy.
    pub clean_return_mean: f64,
}

/// Everything `psoc explore` writes.
#[derive(Debug, Clone, Serialize)]
pub struct Exploration {
    pub format: &'static str,
    pub run: RunInfo,
    pub settings: Settings,
    pub path: PathInfo,
    pub ou: OuReference,
    /// The ideal reference (index 0).
    pub ideal: SourceResult,
    pub sources: Vec<SourceResult>,
}

fn architecture_of(plan: &MaskPlan) -> String {
    match plan.spec {
        SourceSpec::Hw(_) => plan.model.name.clone(),
        SourceSpec::Ideal => "ideal (xoshiro256++ Bernoulli, 2^-16)".into(),
        SourceSpec::Trace { .. } => "recorded trace".into(),
    }
}

/// Measure the run in `dir` with each mask source of `specs` against ideal masks (module
/// docs). Every spec is loaded and checked before any rollout; `progress` hears one line per
/// stage.
pub fn explore(
    dir: &Path,
    specs: &[SourceSpec],
    s: &Settings,
    progress: &mut dyn FnMut(&str),
) -> Result<Exploration> {
    s.validate()?;
    if specs.is_empty() {
        return Err(Error::in_field(
            "masks",
            "no mask source given; valid: one or more of ideal, hw:FILE, trace:FILE",
        ));
    }
    let pol = load_run(dir)?;
    let keep = pol.cfg.keep.get();
    let plans = specs
        .iter()
        .map(|sp| plan_for(&pol.cfg, sp))
        .collect::<Result<Vec<_>>>()?;
    let ideal_plan = plan_for(&pol.cfg, &SourceSpec::Ideal)?;
    let env_seed = sub_seed(s.seed, 0, stream::ENV);
    progress(&format!(
        "clean path: {} steps of {} on {}",
        s.steps,
        dir.display(),
        pol.cfg.env
    ));
    let path = clean_path(&pol, s.steps, env_seed)?;
    let bits = pol.net.mask_bits_per_sample();
    let measure = |index: usize, spec: &str, plan: &MaskPlan| -> Result<(SourceResult, Vec<Vec<f64>>)> {
        let ctx = |e: Error| e.context(spec).in_field_context("masks");
        let seed = sub_seed(s.seed, index as u64, stream::MASKS);
        let src = build_source(plan, keep, seed).map_err(ctx)?;
        let keep_p = src.keep_p();
        let (cols, src) = deltas(&pol, plan, &path, src).map_err(ctx)?;
        // The twin: an independent copy (its own seed); a trace has one stream, so its twin is
        // the trace's next N masks.
        let twin_seed = sub_seed(s.seed, index as u64, stream::TWIN);
        let twin_src = match plan.spec {
            SourceSpec::Trace { .. } => src,
            _ => build_source(plan, keep, twin_seed).map_err(ctx)?,
        };
        let (twin, _) = deltas(&pol, plan, &path, twin_src).map_err(ctx)?;
        let temporal = temporal(
            &cols,
            &twin,
            &path.episodes,
            s.permutations,
            s.alpha,
            twin_seed,
            sub_seed(s.seed, index as u64, stream::FLIPS),
        )?;
        let lanes = stream_lanes(plan);
        Ok((
            SourceResult {
                index,
                spec: spec.to_string(),
                architecture: architecture_of(plan),
                keep_p,
                mask_seed: seed,
                lanes,
                lane_sharing: lanes.map_or_else(Vec::new, |l| lane_sharing(bits, l as usize, MAX_LAG)),
                dims: cols.iter().map(|c| signature(c, &path.episodes)).collect(),
                comparison: None,
                temporal,
            },
            cols,
        ))
    };
    progress("reference: ideal masks");
    let (ideal, ref_cols) = measure(0, "ideal", &ideal_plan)?;
    let mut sources = Vec::with_capacity(specs.len());
    for (i, (spec, plan)) in specs.iter().zip(&plans).enumerate() {
        progress(&format!("source {}/{}: {spec}", i + 1, specs.len()));
        let (mut r, cols) = measure(i + 1, &spec.to_string(), plan)?;
        r.comparison = Some(compare(
            &cols,
            &ref_cols,
            &path.episodes,
            s.permutations,
            s.alpha,
            sub_seed(s.seed, (i + 1) as u64, stream::SWAPS),
        )?);
        sources.push(r);
    }
    let ou = ou_reference(&path, sub_seed(s.seed, 0, stream::OU));
    let completed = path.returns.len();
    Ok(Exploration {
        format: FORMAT,
        run: RunInfo {
            dir: dir.display().to_string(),
            env: pol.cfg.env.to_string(),
            algo: pol.cfg.algo,
            epochs: pol.epochs,
            keep,
            dropout_at: pol.positions.iter().map(|&k| position_name(k)).collect(),
            mask_bits_per_step: bits,
            action_dim: path.action_dim,
            per_episode_masks: pol.cfg.per_episode_masks,
        },
        settings: s.clone(),
        path: PathInfo {
            steps: path.len(),
            env_seed,
            episodes: path.episodes.len(),
            completed_episodes: completed,
            mean_episode_steps: path.len() as f64 / path.episodes.len() as f64,
            clean_return_mean: if completed > 0 {
                path.returns.iter().sum::<f64>() / completed as f64
            } else {
                f64::NAN
            },
        },
        ou,
        ideal,
        sources,
    })
}

// ---------------------------------------------------------------------------------------
// Output

fn f(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".into()
    }
}

fn fp(p: f64) -> String {
    if !p.is_finite() {
        "—".into()
    } else if p < 0.001 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// The lags (1-based) flagged in `flags`, or `none`.
fn lags(flags: &[bool]) -> String {
    let l: Vec<String> = flags
        .iter()
        .enumerate()
        .filter(|(_, r)| **r)
        .map(|(k, _)| (k + 1).to_string())
        .collect();
    if l.is_empty() { "none".into() } else { l.join(", ") }
}

fn label(r: &SourceResult) -> String {
    if r.index == 0 {
        "ideal (reference)".to_string()
    } else {
        format!("{} `{}`", r.index, r.spec)
    }
}

/// The table of `psoc explore`: one row per source and action dimension (Markdown).
pub fn markdown_table(ex: &Exploration) -> String {
    let ou = &ex.ou;
    let mut s = String::new();
    s.push_str(
        "| source | dim | moved | var Δa | var ratio to ideal | p (Holm) | mean abs Δa | lag-1 acf | ideal | lag-5 acf | \
         ideal | lags told from ideal | mask-noise acf lag 1 | lag 5 | lags told from 0 | OU lag 1 / 5 |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in std::iter::once(&ex.ideal).chain(&ex.sources) {
        for (d, sig) in r.dims.iter().enumerate() {
            let id = &ex.ideal.dims[d];
            let o = &ou.sampled[d];
            let tm = &r.temporal;
            let (ratio, p, told) = match &r.comparison {
                Some(c) if !c.dims[d].tested => (f(c.dims[d].var_ratio, 3), "frozen".into(), "frozen".into()),
                Some(c) => (
                    f(c.dims[d].var_ratio, 3),
                    fp(c.dims[d].var_p_holm),
                    lags(&c.dims[d].acf_differs),
                ),
                None => ("1".into(), "—".into(), "—".into()),
            };
            let told0 = if tm.tested[d] {
                lags(&tm.differs[d])
            } else {
                "frozen".into()
            };
            s.push_str(&format!(
                "| {} | {d} | {:.0} % | {} | {ratio} | {p} | {} | {} | {} | {} | {} | {told} | {} | {} | {told0} | {} / {} |\n",
                label(r),
                100.0 * sig.moved,
                f(sig.var, 4),
                f(sig.mean_abs, 3),
                f(sig.acf[0], 3),
                f(id.acf[0], 3),
                f(sig.acf[4], 3),
                f(id.acf[4], 3),
                f(tm.acf[d][0], 3),
                f(tm.acf[d][4], 3),
                f(o.acf[0], 3),
                f(o.acf[4], 3),
            ));
        }
    }
    s
}

/// `explore.md`: what was measured, how, and the table.
pub fn markdown(ex: &Exploration) -> String {
    let r = &ex.run;
    let p = &ex.path;
    let st = &ex.settings;
    let ou = &ex.ou;
    let mut s = format!("# Exploration signature of `{}`\n\n", r.dir);
    s.push_str(&format!(
        "Policy: {} on {} after {} epochs, keep {} at {} ({} mask bits per step), {} action dimensions. \
         State path: {} steps of the clean policy (float actor, dropout off, no OU noise) from reset seed {}, \
         {} episodes ({} completed, mean {:.1} steps, mean clean return {}). Δa = clip(μ_mask) − clip(μ_clean) \
         with a fresh mask per step from each source (the float acting path), in action units ([−1, 1]); \
         *moved* is the share of steps with |Δa| > {MOVE_EPS:e}; a dimension whose Δa stays below that (a \
         saturated tanh output) is *frozen*: reported, not tested, and left out of the families.\n\n",
        format!("{:?}", r.algo).to_uppercase(),
        r.env,
        r.epochs,
        r.keep,
        r.dropout_at.join(", "),
        r.mask_bits_per_step,
        r.action_dim,
        p.steps,
        p.env_seed,
        p.episodes,
        p.completed_episodes,
        p.mean_episode_steps,
        f(p.clean_return_mean, 1),
    ));
    s.push_str(&format!(
        "Autocorrelations of Δa: within episodes, pooled (pairs across a reset left out), centred on the mean \
         over all steps; they include what the states give Δa (its state-dependent mean). The *mask-noise* \
         autocorrelation is that of e = (Δa − Δa′)/√2, Δa′ from an independent copy of the same source on the \
         same states: the state-driven part cancels, leaving the exploration noise the masks add (the analogue \
         of OU's ρ_k). OU reference (rllab: θ {}, σ {}, dt {}): ρ_1 = {:.3}, ρ_5 = {:.3} analytically, \
         stationary variance {:.4}; the table shows it sampled on the same episodes with the same estimator \
         (seed {}).\n\n",
        ou.theta, ou.sigma, ou.dt, ou.acf_analytic[0], ou.acf_analytic[4], ou.var_stationary, ou.seed
    ));
    let pairs = pairs_of(ex);
    s.push_str(&format!(
        "Tests, α = {} family-wise per source and family, Holm within the family, B = {} randomizations each, \
         two-sided; sample per source: {} steps (variance), {} within-episode pairs at lag 1 … {} at lag \
         {MAX_LAG} (autocorrelations). (1) *Against ideal masks* (reference masks seed {}): paired swap test — \
         at each step the two sources' Δa at that state swapped with probability ½, exact under the null \
         that the source's masks are ideal masks; families: the variance ratios of the {} dimensions, the lag \
         differences of the dimensions × {MAX_LAG} lags. (2) *Mask noise against 0*: sign flips of e, exact \
         under the null that the source's masks are independent across steps (whatever their law per step); \
         family: dimensions × {MAX_LAG} lags. Frozen dimensions are left out of every family (family sizes in \
         explore.json). Seeds of every source's masks, twin, swaps and flips in explore.json.\n\n",
        st.alpha,
        st.permutations,
        p.steps,
        pairs.first().copied().unwrap_or(0),
        pairs.last().copied().unwrap_or(0),
        ex.ideal.mask_seed,
        r.action_dim,
    ));
    s.push_str(&markdown_table(ex));
    s.push_str("\nVerdicts per source (Holm, α per family; the smallest differences each test sees with 80 % power at its first Holm step):\n\n");
    for x in std::iter::once(&ex.ideal).chain(&ex.sources) {
        let t = &x.temporal;
        let vs = match &x.comparison {
            Some(c) => format!(
                "against ideal: variance {}, autocorrelation {} (lag-1 difference ≥ {:.3}; swaps seed {}); ",
                if c.var_differs { "differs" } else { "not detected" },
                if c.acf_differs { "differs" } else { "not detected" },
                c.mde_lag1,
                c.seed
            ),
            None => String::new(),
        };
        s.push_str(&format!(
            "* {} ({}, keep {:.4}, masks seed {}): {vs}mask-noise autocorrelation {} (lag 1 ≥ {:.3}; twin seed {}, \
             flips seed {}).\n",
            label(x),
            x.architecture,
            x.keep_p,
            x.mask_seed,
            if t.any_differs { "differs from 0" } else { "not detected" },
            t.mde_lag1,
            t.twin_seed,
            t.seed,
        ));
    }
    if let Some(x) = ex.sources.iter().find(|x| x.lanes.is_some()) {
        s.push_str(&format!(
            "\nLane geometry ({} bits per step from {} interleaved lanes): lags at which unit pairs (j at t, j′ at \
             t+k) read the same lane, and how many read the same cycle:\n\n| lag | unit pairs on one lane | lane \
             evaluations apart | unit pairs in one cycle (mean over phases) |\n|---|---|---|---|\n",
            r.mask_bits_per_step,
            x.lanes.unwrap_or(0)
        ));
        for l in &x.lane_sharing {
            let apart: Vec<String> = l.cycles_apart.iter().map(|c| c.to_string()).collect();
            s.push_str(&format!(
                "| {} | {} | {} | {:.2} |\n",
                l.lag,
                l.unit_pairs,
                if apart.is_empty() {
                    "—".into()
                } else {
                    apart.join(", ")
                },
                l.same_cycle_pairs
            ));
        }
    }
    s
}

fn pairs_of(ex: &Exploration) -> Vec<usize> {
    ex.sources
        .first()
        .and_then(|x| x.comparison.as_ref())
        .map(|c| c.pairs_per_lag.clone())
        .unwrap_or_default()
}

/// Columns of `explore.csv` (one row per source and action dimension; OU rows at the end).
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "source_index",
        "masks_spec",
        "architecture",
        "action_dim_index",
        "steps_n",
        "episodes_n",
        "keep_p_source",
        "mask_seed",
        "delta_a_mean_action_units",
        "delta_a_var_action_units_sq",
        "delta_a_mean_abs_action_units",
        "delta_a_moved_fraction_of_steps",
        "tested_not_frozen",
        "var_ratio_to_ideal",
        "var_p_swap_two_sided",
        "var_p_holm_over_dims",
        "var_differs_at_alpha",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in 1..=MAX_LAG {
        h.push(format!("delta_a_acf_lag{k}"));
    }
    for k in 1..=MAX_LAG {
        h.push(format!("delta_a_acf_lag{k}_minus_ideal"));
    }
    for k in 1..=MAX_LAG {
        h.push(format!("delta_a_acf_lag{k}_p_holm_over_dims_x_lags"));
    }
    h.push("mask_noise_tested_not_frozen".into());
    h.push("mask_noise_var_action_units_sq".into());
    for k in 1..=MAX_LAG {
        h.push(format!("mask_noise_acf_lag{k}"));
    }
    for k in 1..=MAX_LAG {
        h.push(format!("mask_noise_acf_lag{k}_p_holm_over_dims_x_lags"));
    }
    for s in [
        "randomizations_n",
        "swap_seed",
        "twin_seed",
        "flip_seed",
        "alpha_familywise",
        "mde_lag1_acf_diff_80pct_power",
        "mde_lag1_mask_noise_acf_80pct_power",
    ] {
        h.push(s.into());
    }
    h
}

fn csv_number(v: f64) -> String {
    crate::report::format::csv_num(Some(v).filter(|x| x.is_finite()))
}

/// `explore.csv`.
pub fn csv(ex: &Exploration) -> String {
    let width = csv_header().len();
    let mut out = csv_line(&csv_header());
    let n = ex.path.steps.to_string();
    let e = ex.path.episodes.to_string();
    let empty = String::new;
    for r in std::iter::once(&ex.ideal).chain(&ex.sources) {
        let t = &r.temporal;
        for (d, sig) in r.dims.iter().enumerate() {
            let c = r.comparison.as_ref();
            let cd = c.map(|c| &c.dims[d]);
            let mut row = vec![
                r.index.to_string(),
                r.spec.clone(),
                r.architecture.clone(),
                d.to_string(),
                n.clone(),
                e.clone(),
                csv_number(r.keep_p),
                r.mask_seed.to_string(),
                csv_number(sig.mean),
                csv_number(sig.var),
                csv_number(sig.mean_abs),
                csv_number(sig.moved),
                cd.map_or_else(empty, |c| c.tested.to_string()),
                cd.map_or_else(|| "1".into(), |c| csv_number(c.var_ratio)),
                cd.map_or_else(empty, |c| csv_number(c.var_p)),
                cd.map_or_else(empty, |c| csv_number(c.var_p_holm)),
                cd.map_or_else(empty, |c| c.var_differs.to_string()),
            ];
            row.extend(sig.acf.iter().map(|&v| csv_number(v)));
            for k in 0..MAX_LAG {
                row.push(cd.map_or_else(empty, |c| csv_number(c.acf_diff[k])));
            }
            for k in 0..MAX_LAG {
                row.push(cd.map_or_else(empty, |c| csv_number(c.acf_p_holm[k])));
            }
            row.push(t.tested[d].to_string());
            row.push(csv_number(t.noise_var[d]));
            row.extend(t.acf[d].iter().map(|&v| csv_number(v)));
            row.extend(t.p_holm[d].iter().map(|&v| csv_number(v)));
            row.push(t.permutations.to_string());
            row.push(c.map_or_else(empty, |c| c.seed.to_string()));
            row.push(t.twin_seed.to_string());
            row.push(t.seed.to_string());
            row.push(csv_number(t.alpha));
            row.push(c.map_or_else(empty, |c| csv_number(c.mde_lag1)));
            row.push(csv_number(t.mde_lag1));
            debug_assert_eq!(row.len(), width);
            out.push_str(&csv_line(&row));
        }
    }
    // OU: sampled on the path's episodes, and the analytic process.
    for (d, sig) in ex.ou.sampled.iter().enumerate() {
        for sampled in [true, false] {
            let mut row = vec![
                String::new(),
                if sampled { "ou-sampled" } else { "ou-analytic" }.to_string(),
                format!("OU theta {} sigma {} dt {}", ex.ou.theta, ex.ou.sigma, ex.ou.dt),
                d.to_string(),
                n.clone(),
                e.clone(),
                String::new(),
                if sampled {
                    ex.ou.seed.to_string()
                } else {
                    String::new()
                },
                if sampled { csv_number(sig.mean) } else { "0".into() },
                csv_number(if sampled { sig.var } else { ex.ou.var_stationary }),
                if sampled {
                    csv_number(sig.mean_abs)
                } else {
                    String::new()
                },
                String::new(),
            ];
            row.extend(std::iter::repeat_n(String::new(), 5));
            let acf = if sampled { &sig.acf } else { &ex.ou.acf_analytic };
            row.extend(acf.iter().map(|&v| csv_number(v)));
            row.resize(width, String::new());
            out.push_str(&csv_line(&row));
        }
    }
    out
}

/// Write `explore.md`, `explore.csv` and `explore.json` into `out` (each atomically).
pub fn write(ex: &Exploration, out: &Path) -> Result<()> {
    crate::report::write_atomic(&out.join("explore.md"), markdown(ex).as_bytes())?;
    crate::report::write_atomic(&out.join("explore.csv"), csv(ex).as_bytes())?;
    crate::report::write_json(&out.join("explore.json"), ex)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value stability: the signature's committed measurements are seeded through this
    /// composition, so its outputs are pinned (computed independently from SplitMix64).
    #[test]
    fn sub_seed_values_are_pinned() {
        assert_eq!(sub_seed(1, 0, 0), 0x14c2_f043_5fae_17a7);
        assert_eq!(sub_seed(990, 2, 6), 0x55b0_d601_8f9a_edf2);
        assert_eq!(sub_seed(u64::MAX, 1, 1), 0x7cee_2383_8675_171b);
    }

    use rand::RngExt;

    #[test]
    fn pooled_autocorrelation_leaves_out_pairs_across_resets() {
        // Two episodes of an alternating sequence: within each, lag-1 products are all −1.
        let x = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let sig = signature(&x, &[(0, 4), (4, 8)]);
        assert_eq!(sig.moved, 1.0);
        assert!((sig.acf[0] + 1.0).abs() < 1e-12, "{:?}", sig.acf);
        assert!((sig.acf[1] - 1.0).abs() < 1e-12);
        assert_eq!(pairs_per_lag(&[(0, 4), (4, 8)])[..4], [6, 4, 2, 0]);
        assert!(sig.acf[3].is_nan(), "no pairs at lag 4 inside episodes of 4");
    }

    #[test]
    fn ar1_sequence_shows_its_coefficient_and_ou_matches_theory() {
        // AR(1) with ρ = 0.6, 200,000 steps in episodes of 1,000, seed 5: sd of r_1 ≈ 0.002.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let n = 200_000;
        let mut x = Vec::with_capacity(n);
        let mut a = 0.0;
        for _ in 0..n {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            a = 0.6 * a + 0.8 * z;
            x.push(a);
        }
        let eps: Vec<(usize, usize)> = (0..200).map(|i| (i * 1000, (i + 1) * 1000)).collect();
        let sig = signature(&x, &eps);
        assert!((sig.acf[0] - 0.6).abs() < 0.02, "{:?}", sig.acf);
        assert!((sig.acf[1] - 0.36).abs() < 0.02);
        let path = StatePath {
            obs: vec![0.0; n],
            clean: vec![0.0; n],
            episodes: eps,
            returns: vec![],
            obs_dim: 1,
            action_dim: 1,
        };
        let ou = ou_reference(&path, 3);
        assert!((ou.acf_analytic[0] - 0.85).abs() < 1e-15);
        // From a reset at μ the process is not yet stationary; over episodes of 1,000 steps the
        // pooled estimate sits within a few hundredths of theory.
        assert!(
            (ou.sampled[0].acf[0] - 0.85).abs() < 0.03,
            "{:?}",
            ou.sampled[0].acf
        );
        assert!((ou.sampled[0].var / ou.var_stationary - 1.0).abs() < 0.1);
    }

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

    #[test]
    fn lane_geometry_of_the_acting_stream() {
        // 32 bits a step on 32 lanes: unit j is always lane j, one evaluation apart at lag 1.
        let l = lane_sharing(32, 32, 3);
        assert_eq!(l[0].lag, 1);
        assert_eq!((l[0].unit_pairs, l[0].cycles_apart.clone()), (32, vec![1]));
        // Hopper's 11 input bits on 32 lanes: no pair shares a lane at lag 1; at lag 3 ten pairs
        // (j′ = j − 1) are one evaluation apart; 11·3 = 33 ≡ 1 (mod 32).
        let h = lane_sharing(11, 32, 10);
        let lag = |k: usize| h.iter().find(|x| x.lag == k).map_or(0, |x| x.unit_pairs);
        assert_eq!(lag(1), 0);
        assert_eq!(lag(2), 1);
        assert_eq!(lag(3), 10);
        assert_eq!(lag(6), 9);
        assert_eq!(lag(9), 8);
        assert_eq!(lag(4), 0);
        // Lag 1 shares cycles (common mode reaches it): steps t and t+1 often sit in one word.
        assert!(h[0].lag == 1 && h[0].same_cycle_pairs > 10.0, "{:?}", h[0]);
    }

    #[test]
    fn settings_are_checked() {
        let s = Settings {
            steps: 0,
            ..Settings::default()
        };
        assert!(s.validate().unwrap_err().message.contains("steps"));
        let s = Settings {
            steps: MAX_STEPS + 1,
            ..Settings::default()
        };
        assert!(s.validate().is_err());
        let s = Settings {
            permutations: 10,
            ..Settings::default()
        };
        assert!(s.validate().unwrap_err().message.contains("permutations"));
    }
}
