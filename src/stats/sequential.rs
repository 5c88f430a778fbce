//! Group-sequential testing of a family of comparisons: Lan–DeMets α-spending boundaries, and
//! Holm's procedure across hypotheses combined with them by the graphical approach of Maurer &
//! Bretz, "Multiple testing in group sequential trials using graphical approaches", Statistics in
//! Biopharmaceutical Research 5(4), 2013.
//!
//! Seeds come in groups: a comparison is looked at with n₀ seeds per arm, then n₀ + s, … up to
//! n_max, and stops as soon as it is decided. A look's information fraction is t = n/n_max. Under
//! H0 the look-by-look z-statistics behave as Z_k = B(t_k)/√t_k for a Brownian motion B, and a
//! spending function α(t) says how much of the type-I error may have been spent by t. The nominal
//! level of look k is the p-value threshold that makes P_H0(first crossing at look k) equal
//! α(t_k) − α(t_{k−1}); it is found by recursive numerical integration of B's sub-density over
//! the continuation region (Armitage, McPherson & Rowe 1969; Jennison & Turnbull 2000, ch. 19).
//!
//! The p-values compared with these levels are the t-test's (Welch for superiority, TOST for
//! equivalence), each exact for its own look; the Monte Carlo test of the whole procedure
//! (`procedure_controls_errors_and_has_power`) shows that this keeps the family-wise error at α
//! from five seeds per arm on, for normal and for RL-like skewed scores.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use serde::{Deserialize, Serialize};

use super::quadrature::{density, simpson_coefficient};
use crate::error::{Error, Result};
use crate::physics::{phi, phi_inv};

/// A Lan–DeMets spending function α(t): the type-I error spent by information fraction t.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Spending {
    /// O'Brien–Fleming-like: α(t) = 2 − 2Φ(z_{1−α/2}/√t). Spends almost nothing early.
    #[serde(rename = "obrien-fleming")]
    OBrienFleming,
    /// Pocock-like: α(t) = α·ln(1 + (e − 1)·t). Spends evenly.
    #[serde(rename = "pocock")]
    Pocock,
}

impl Spending {
    /// The names `parse` accepts, in the order of [`Spending::name`].
    pub const NAMES: [&'static str; 2] = ["obrien-fleming", "pocock"];

    /// `"obrien-fleming"` or `"pocock"`; anything else is bad input naming the value and the
    /// valid ones.
    pub fn parse(s: &str) -> Result<Spending> {
        match s {
            "obrien-fleming" => Ok(Spending::OBrienFleming),
            "pocock" => Ok(Spending::Pocock),
            _ => Err(Error::bad_input(format!(
                "spending function {s:?}: expected one of {}",
                Spending::NAMES.map(|n| format!("{n:?}")).join(", ")
            ))),
        }
    }

    /// The name `parse` accepts.
    pub fn name(self) -> &'static str {
        match self {
            Spending::OBrienFleming => Spending::NAMES[0],
            Spending::Pocock => Spending::NAMES[1],
        }
    }

    /// α(t), the error spent by information fraction t: 0 for t ≤ 0, `alpha` for t ≥ 1, NaN for
    /// a NaN t or α outside (0, 1).
    ///
    /// `alpha` is the whole error of the test in its own sidedness: the two-sided α for a
    /// two-sided test (the boundary is then ±z and α(t) the probability of crossing either side),
    /// the one-sided α for a one-sided test. The O'Brien–Fleming-like function has the same
    /// form in both cases, 2(1 − Φ(z_{1−α/2}/√t)) with the α given (Lan & DeMets 1983), which is
    /// α at t = 1. (gsDesign's and ldbounds' two-sided designs instead spend α/2 per side with
    /// the one-sided function; their boundaries are this module's one-sided ones at α/2.)
    pub fn spent(self, alpha: f64, t: f64) -> f64 {
        if t.is_nan() || !(alpha > 0.0 && alpha < 1.0) {
            return f64::NAN;
        }
        if t <= 0.0 {
            return 0.0;
        }
        if t >= 1.0 {
            return alpha;
        }
        match self {
            // 2Φ(−z/√t) rather than 2 − 2Φ(z/√t): no cancellation for small t.
            Spending::OBrienFleming => 2.0 * phi(phi_inv(alpha / 2.0) / t.sqrt()),
            Spending::Pocock => alpha * (1.0 + (std::f64::consts::E - 1.0) * t).ln(),
        }
    }
}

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
fn memoised_levels(spending: Spending, alpha: f64, fractions: &[f64], two_sided: bool) -> Vec<f64> {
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

// ---- the family: Holm across hypotheses with group-sequential boundaries ---------------------

/// The sidedness of a hypothesis's test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// Superiority, H0: d = 0: a two-sided p-value (Welch) against two-sided boundaries.
    TwoSided,
    /// Equivalence, H0: |d| ≥ δ: TOST's p-value against one-sided boundaries.
    OneSided,
}

/// One look at one hypothesis: the family's look number, the fraction, the p-value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Look {
    pub look: usize,
    pub fraction: f64,
    pub p: f64,
}

/// One hypothesis of a [`Family`]: its kind, its current weight (its level is α·weight; 0 once
/// rejected), its looks so far and the look that rejected it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hypothesis {
    pub kind: Kind,
    pub weight: f64,
    pub looks: Vec<Look>,
    pub rejected_at: Option<usize>,
}

/// Holm's procedure across a family of hypotheses combined with group-sequential boundaries:
/// the graphical approach of Maurer & Bretz (Stat. Biopharm. Res. 2013) with Holm's graph.
///
/// Each of the m hypotheses starts with weight 1/m, so level α/m. At a look, a hypothesis is
/// rejected when its p-value at some look it took part in is at or below that look's nominal
/// level from [`nominal_levels`] for level α·w over its own looks so far (its own fractions,
/// two-sided or one-sided by its [`Kind`]). When one is rejected, its weight is shared equally
/// among those not yet rejected, and they are tested again at once with their new levels —
/// including hypotheses whose testing has ended (their comparison stopped), against their
/// recorded looks — until nothing more is rejected. Checking past looks with the new level is
/// what the closed procedure allows: the weighted Bonferroni group-sequential test of every
/// intersection hypothesis is then a level-α test over all looks (Maurer & Bretz, §3); the
/// result does not depend on the order in which rejections are found.
///
/// The state serialises, so a report can be remade look by look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Family {
    alpha: f64,
    spending: Spending,
    hypotheses: Vec<Hypothesis>,
    looks: usize,
}

impl Family {
    /// A family at level α (in (0, 1)) of hypotheses of the given kinds, with equal weights.
    pub fn new(alpha: f64, spending: Spending, kinds: Vec<Kind>) -> Result<Family> {
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(Error::bad_input(format!(
                "family-wise α {alpha}: expected a value in (0, 1)"
            )));
        }
        let weight = 1.0 / kinds.len() as f64;
        let hypotheses = kinds
            .into_iter()
            .map(|kind| Hypothesis {
                kind,
                weight,
                looks: Vec::new(),
                rejected_at: None,
            })
            .collect();
        Ok(Family {
            alpha,
            spending,
            hypotheses,
            looks: 0,
        })
    }

    /// One look: `fractions[i]` and `p[i]` are hypothesis i's information fraction and p-value
    /// at this look; a NaN in either means "not tested at this look" (as does a rejected
    /// hypothesis). Returns the hypotheses rejected at this look, ascending. Bad input when the
    /// lengths differ from the family's size.
    pub fn look(&mut self, fractions: &[f64], p: &[f64]) -> Result<Vec<usize>> {
        let m = self.hypotheses.len();
        if fractions.len() != m || p.len() != m {
            return Err(Error::bad_input(format!(
                "family look: {} fractions and {} p-values for {m} hypotheses",
                fractions.len(),
                p.len()
            )));
        }
        let look = self.looks;
        self.looks += 1;
        let mut dirty = vec![false; m];
        for (i, h) in self.hypotheses.iter_mut().enumerate() {
            if h.rejected_at.is_none() && fractions[i] > 0.0 && !p[i].is_nan() {
                h.looks.push(Look {
                    look,
                    fraction: fractions[i],
                    p: p[i],
                });
                dirty[i] = true;
            }
        }
        let mut newly = Vec::new();
        let mut i = 0;
        while i < m {
            if dirty[i] && self.crosses(i) {
                self.reject(i, look);
                newly.push(i);
                for (j, d) in dirty.iter_mut().enumerate() {
                    *d = self.hypotheses[j].rejected_at.is_none();
                }
                i = 0;
                continue;
            }
            dirty[i] = false;
            i += 1;
        }
        newly.sort_unstable();
        Ok(newly)
    }

    /// Whether hypothesis i, not rejected, crosses its boundary at any of its looks at its
    /// current level.
    fn crosses(&self, i: usize) -> bool {
        let h = &self.hypotheses[i];
        if h.rejected_at.is_some() || h.looks.is_empty() || h.weight.is_nan() || h.weight <= 0.0 {
            return false;
        }
        let levels = self.levels_of(h);
        h.looks.iter().zip(&levels).any(|(l, &level)| l.p <= level)
    }

    fn levels_of(&self, h: &Hypothesis) -> Vec<f64> {
        let fractions: Vec<f64> = h.looks.iter().map(|l| l.fraction).collect();
        memoised_levels(
            self.spending,
            self.alpha * h.weight,
            &fractions,
            h.kind == Kind::TwoSided,
        )
    }

    /// Rejects hypothesis i at `look` and shares its weight equally among the others not yet
    /// rejected (Holm's graph).
    fn reject(&mut self, i: usize, look: usize) {
        let w = std::mem::replace(&mut self.hypotheses[i].weight, 0.0);
        self.hypotheses[i].rejected_at = Some(look);
        let open = self.hypotheses.iter().filter(|h| h.rejected_at.is_none()).count();
        for h in self.hypotheses.iter_mut().filter(|h| h.rejected_at.is_none()) {
            h.weight += w / open as f64;
        }
    }

    /// The family-wise α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The spending function.
    pub fn spending(&self) -> Spending {
        self.spending
    }

    /// How many looks have been made.
    pub fn looks(&self) -> usize {
        self.looks
    }

    /// The hypotheses, in the order given to [`Family::new`].
    pub fn hypotheses(&self) -> &[Hypothesis] {
        &self.hypotheses
    }

    /// The look (0-based) at which hypothesis i was rejected; None if not (or no such i).
    pub fn rejected_at(&self, i: usize) -> Option<usize> {
        self.hypotheses.get(i).and_then(|h| h.rejected_at)
    }

    /// Hypothesis i's current level α·wᵢ (0 once rejected; NaN for no such i).
    pub fn level(&self, i: usize) -> f64 {
        self.hypotheses.get(i).map_or(f64::NAN, |h| self.alpha * h.weight)
    }

    /// Hypothesis i's nominal p-value level at its latest look, at its current level (NaN if it
    /// has no looks, no such i; 0 once rejected).
    pub fn nominal_level(&self, i: usize) -> f64 {
        match self.hypotheses.get(i) {
            Some(h) if h.rejected_at.is_some() => 0.0,
            Some(h) if !h.looks.is_empty() => self.levels_of(h).last().copied().unwrap_or(f64::NAN),
            _ => f64::NAN,
        }
    }
}

// ---- the family of comparisons: one level per comparison, recycled to open ones -----------

/// One comparison of a [`ComparisonFamily`]: its hypotheses (whose nulls cannot be true
/// together, so each is tested at the comparison's whole level), its weight, its looks and,
/// once decided, the look and which hypotheses were rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Compared {
    pub kinds: Vec<Kind>,
    pub weight: f64,
    /// Per look the comparison took part in: the family's look, the fraction, one p per kind.
    pub looks: Vec<(usize, f64, Vec<f64>)>,
    pub decided_at: Option<usize>,
    /// Per kind: rejected when the comparison was decided.
    pub rejected: Vec<bool>,
}

/// Holm's procedure with group-sequential boundaries over a family of *comparisons*, each
/// holding one or more hypotheses whose nulls are mutually exclusive (superiority's d = 0 and
/// equivalence's |d| ≥ δ; or one two-sided test at −δ, whose two sides are harmless and
/// harmful). At most one of a comparison's nulls can be true, so each of its hypotheses may
/// take the comparison's whole level α·w (Shaffer's logic): a family of m comparisons starts
/// each at α/m, not α/(2m).
///
/// A comparison is decided at the first look where one of its hypotheses crosses its
/// Lan–DeMets boundary at the comparison's current level; all its hypotheses are then judged
/// at that level (superiority and equivalence may both be rejected), and it takes no more
/// seeds. Its level is passed on only when **every** one of its hypotheses is rejected: while
/// one is not, that null may still be true, and a true null's level may not be given away
/// (the Monte Carlo test `family_wise_error_is_at_most_alpha_paired_and_unpaired` measures a
/// family-wise error of 0.10 at α = 0.05 when a decided comparison's level is passed on
/// regardless). A freed level is shared equally among the comparisons still **open**, never
/// given to a decided one, whose unrejected hypothesis is retired with the level it had; the
/// open ones are then tested again at once, against every look they took part in, until
/// nothing more is decided. The Monte Carlo tests hold the family-wise error at ≤ α.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparisonFamily {
    alpha: f64,
    spending: Spending,
    comparisons: Vec<Compared>,
    looks: usize,
}

impl ComparisonFamily {
    /// A family at level α (in (0, 1)) of comparisons with the given hypothesis kinds, equal
    /// weights. Bad input for an empty family or a comparison without a hypothesis.
    pub fn new(alpha: f64, spending: Spending, comparisons: Vec<Vec<Kind>>) -> Result<ComparisonFamily> {
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(Error::bad_input(format!(
                "family-wise α {alpha}: expected a value in (0, 1)"
            )));
        }
        if comparisons.is_empty() || comparisons.iter().any(|k| k.is_empty()) {
            return Err(Error::bad_input(
                "a family needs at least one comparison, each with at least one hypothesis",
            ));
        }
        let w = 1.0 / comparisons.len() as f64;
        Ok(ComparisonFamily {
            alpha,
            spending,
            comparisons: comparisons
                .into_iter()
                .map(|kinds| Compared {
                    rejected: vec![false; kinds.len()],
                    kinds,
                    weight: w,
                    looks: Vec::new(),
                    decided_at: None,
                })
                .collect(),
            looks: 0,
        })
    }

    /// One look: per comparison its information fraction and one p-value per hypothesis (a
    /// NaN fraction or an empty list: not tested at this look; decided comparisons are never
    /// tested). Returns the comparisons decided at this look, ascending.
    pub fn look(&mut self, fractions: &[f64], p: &[Vec<f64>]) -> Result<Vec<usize>> {
        let m = self.comparisons.len();
        if fractions.len() != m || p.len() != m {
            return Err(Error::bad_input(format!(
                "family look: {} fractions and {} p-value lists for {m} comparisons",
                fractions.len(),
                p.len()
            )));
        }
        let look = self.looks;
        self.looks += 1;
        for (i, c) in self.comparisons.iter_mut().enumerate() {
            if c.decided_at.is_none() && fractions[i] > 0.0 && !p[i].is_empty() {
                if p[i].len() != c.kinds.len() {
                    return Err(Error::bad_input(format!(
                        "family look: comparison {i} has {} hypotheses and {} p-values",
                        c.kinds.len(),
                        p[i].len()
                    )));
                }
                c.looks.push((look, fractions[i], p[i].clone()));
            }
        }
        let mut newly = Vec::new();
        loop {
            let next = (0..m).find(|&i| {
                let c = &self.comparisons[i];
                c.decided_at.is_none() && (0..c.kinds.len()).any(|h| self.crosses(i, h))
            });
            let Some(i) = next else { break };
            let rejected: Vec<bool> = (0..self.comparisons[i].kinds.len())
                .map(|h| self.crosses(i, h))
                .collect();
            let resolved = rejected.iter().all(|r| *r);
            let c = &mut self.comparisons[i];
            c.rejected = rejected;
            c.decided_at = Some(look);
            if resolved {
                let w = std::mem::replace(&mut c.weight, 0.0);
                let open = self.comparisons.iter().filter(|c| c.decided_at.is_none()).count();
                for c in self.comparisons.iter_mut().filter(|c| c.decided_at.is_none()) {
                    c.weight += w / open as f64;
                }
            }
            newly.push(i);
        }
        newly.sort_unstable();
        Ok(newly)
    }

    /// Whether hypothesis h of comparison i crosses its boundary at any of its looks at the
    /// comparison's current level.
    fn crosses(&self, i: usize, h: usize) -> bool {
        let c = &self.comparisons[i];
        if c.looks.is_empty() || !(c.weight > 0.0) {
            return false;
        }
        let fractions: Vec<f64> = c.looks.iter().map(|l| l.1).collect();
        let levels = memoised_levels(
            self.spending,
            self.alpha * c.weight,
            &fractions,
            c.kinds[h] == Kind::TwoSided,
        );
        c.looks.iter().zip(&levels).any(|(l, &level)| l.2[h] <= level)
    }

    /// The comparisons, in the order given to [`ComparisonFamily::new`].
    pub fn comparisons(&self) -> &[Compared] {
        &self.comparisons
    }

    /// Comparison i's current level α·wᵢ (0 once every hypothesis of it is rejected; a decided
    /// comparison with an unrejected hypothesis keeps the level it had).
    pub fn level(&self, i: usize) -> f64 {
        self.comparisons
            .get(i)
            .map_or(f64::NAN, |c| self.alpha * c.weight)
    }

    /// The nominal p-value threshold of comparison i's hypothesis h at its latest look, at the
    /// comparison's current level (NaN before any look or once decided).
    pub fn nominal_level(&self, i: usize, h: usize) -> f64 {
        let Some(c) = self.comparisons.get(i) else {
            return f64::NAN;
        };
        if c.decided_at.is_some() || c.looks.is_empty() || h >= c.kinds.len() {
            return f64::NAN;
        }
        let fractions: Vec<f64> = c.looks.iter().map(|l| l.1).collect();
        memoised_levels(
            self.spending,
            self.alpha * c.weight,
            &fractions,
            c.kinds[h] == Kind::TwoSided,
        )
        .last()
        .copied()
        .unwrap_or(f64::NAN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::compare::{tost, welch};
    use crate::stats::power::{n_for_equivalence, power_equivalence};
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn spending_functions() {
        assert_eq!(Spending::parse("pocock").unwrap(), Spending::Pocock);
        assert_eq!(
            Spending::parse("obrien-fleming").unwrap().name(),
            "obrien-fleming"
        );
        let e = Spending::parse("OBF").unwrap_err();
        assert!(
            e.message.contains("\"OBF\"") && e.message.contains("\"pocock\""),
            "{}",
            e.message
        );
        for s in [Spending::OBrienFleming, Spending::Pocock] {
            assert_eq!(s.spent(0.05, 0.0), 0.0);
            assert!((s.spent(0.05, 1.0 - 1e-12) - 0.05).abs() < 1e-10);
            assert_eq!(s.spent(0.05, 2.0), 0.05);
            assert!(s.spent(0.05, f64::NAN).is_nan() && s.spent(1.0, 0.5).is_nan());
        }
        // OBF at t = ½, α = 0.05: 2Φ(−1.959964/√½) = 2Φ(−2.771808) = 0.0055746.
        assert!((Spending::OBrienFleming.spent(0.05, 0.5) - 0.005_574_596_680_784_486).abs() < 1e-12);
        assert!(
            (Spending::Pocock.spent(0.05, 0.5) - 0.05 * (1.0 + (std::f64::consts::E - 1.0) / 2.0).ln()).abs()
                < 1e-15
        );
        let json = serde_json::to_string(&Spending::OBrienFleming).unwrap();
        assert_eq!(json, "\"obrien-fleming\"");
    }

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

    #[test]
    fn family_holm_without_looks_in_between() {
        // One look at t = 1: the family is plain Holm. p = (0.01, 0.04, 0.02) at α = 0.05:
        // 0.01 ≤ 0.05/3, then 0.02 ≤ 0.05/2, then 0.04 ≤ 0.05; with (0.01, 0.04, 0.03) Holm
        // stops after the first (0.03 > 0.025), and with (0.02, 0.04, 0.03) rejects nothing.
        let kinds = vec![Kind::TwoSided; 3];
        let mut f = Family::new(0.05, Spending::OBrienFleming, kinds.clone()).unwrap();
        assert_eq!(f.look(&[1.0; 3], &[0.01, 0.04, 0.02]).unwrap(), vec![0, 1, 2]);
        let mut f = Family::new(0.05, Spending::OBrienFleming, kinds.clone()).unwrap();
        assert_eq!(f.look(&[1.0; 3], &[0.01, 0.04, 0.03]).unwrap(), vec![0]);
        assert!((f.level(1) - 0.025).abs() < 1e-15 && f.level(0) == 0.0);
        let mut f = Family::new(0.05, Spending::OBrienFleming, kinds).unwrap();
        assert_eq!(
            f.look(&[1.0; 3], &[0.02, 0.04, 0.03]).unwrap(),
            Vec::<usize>::new()
        );
        assert!((f.level(0) - 0.05 / 3.0).abs() < 1e-15 && (f.nominal_level(0) - 0.05 / 3.0).abs() < 1e-12);
        assert!(f.look(&[1.0; 2], &[0.0; 3]).is_err());
        assert!(Family::new(0.0, Spending::Pocock, vec![Kind::OneSided]).is_err());
    }

    #[test]
    fn family_retests_ended_hypotheses_with_new_level() {
        // Hypothesis 0 is tested at t = ½ only (its comparison stopped); hypothesis 1 is
        // rejected at the second look, and then 0 is rejected at its old look with level α.
        let mut f = Family::new(0.05, Spending::Pocock, vec![Kind::OneSided, Kind::TwoSided]).unwrap();
        let solo = nominal_levels(Spending::Pocock, 0.05, &[0.5], false)[0];
        let p0 = 0.9 * solo; // below the level at α, above it at α/2
        assert!(p0 > nominal_levels(Spending::Pocock, 0.025, &[0.5], false)[0]);
        assert_eq!(f.look(&[0.5, 0.5], &[p0, 0.5]).unwrap(), Vec::<usize>::new());
        assert_eq!(f.look(&[f64::NAN, 1.0], &[f64::NAN, 1e-6]).unwrap(), vec![0, 1]);
        assert_eq!((f.rejected_at(0), f.rejected_at(1)), (Some(1), Some(1)));
        assert_eq!(f.hypotheses()[0].looks.len(), 1);
        // The state round-trips through JSON.
        let back: Family = serde_json::from_str(&serde_json::to_string(&f).unwrap()).unwrap();
        assert_eq!(back, f);
    }

    // ---- Monte Carlo of the whole procedure ------------------------------------------------

    /// Scores: N(0, 1), or RL-like returns with failed seeds: 80% N(300, 60²), 20% N(60, 30²)
    /// (mean 252, sd √12276 ≈ 110.8).
    #[derive(Clone, Copy, Debug)]
    enum Shape {
        Normal,
        Mixture,
    }

    impl Shape {
        fn sd(self) -> f64 {
            match self {
                Shape::Normal => 1.0,
                Shape::Mixture => 12276f64.sqrt(),
            }
        }
        fn draw(self, rng: &mut Xoshiro256PlusPlus) -> f64 {
            let z: f64 = rng.sample(StandardNormal);
            match self {
                Shape::Normal => z,
                Shape::Mixture if rng.random::<f64>() < 0.2 => 60.0 + 30.0 * z,
                Shape::Mixture => 300.0 + 60.0 * z,
            }
        }
    }

    const ALPHA: f64 = 0.05;
    const N0: usize = 5;
    const STEP: usize = 5;
    const N_MAX: usize = 20;

    /// One simulated study: 4 settings against one control, true mean differences `diffs`,
    /// looks at n = 5, 10, 15, 20 per arm (fractions n/20); hypotheses 2j (superiority of
    /// setting j, Welch's two-sided p) and 2j + 1 (equivalence within ±δ, TOST's p); a
    /// comparison takes no more seeds once one of its hypotheses is rejected. Returns which
    /// hypotheses were rejected.
    fn study(rng: &mut Xoshiro256PlusPlus, shape: Shape, diffs: [f64; 4], delta: f64) -> [bool; 8] {
        let control: Vec<f64> = (0..N_MAX).map(|_| shape.draw(rng)).collect();
        let arms: Vec<Vec<f64>> = diffs
            .iter()
            .map(|d| (0..N_MAX).map(|_| d + shape.draw(rng)).collect())
            .collect();
        let kinds = [Kind::TwoSided, Kind::OneSided].repeat(4);
        let mut family = Family::new(ALPHA, Spending::OBrienFleming, kinds).unwrap();
        let mut open = [true; 4];
        let mut n = N0;
        while n <= N_MAX && open.iter().any(|&o| o) {
            let (mut fr, mut p) = ([f64::NAN; 8], [f64::NAN; 8]);
            for j in (0..4).filter(|&j| open[j]) {
                let (a, b) = (&arms[j][..n], &control[..n]);
                fr[2 * j] = n as f64 / N_MAX as f64;
                fr[2 * j + 1] = fr[2 * j];
                p[2 * j] = welch(a, b).p;
                p[2 * j + 1] = tost(a, b, delta).p;
            }
            for i in family.look(&fr, &p).unwrap() {
                open[i / 2] = false;
            }
            n += STEP;
        }
        std::array::from_fn(|i| family.rejected_at(i).is_some())
    }

    /// Rate of trials where `event` holds, with its Monte Carlo standard error.
    fn rate(trials: usize, mut event: impl FnMut() -> bool) -> (f64, f64) {
        let hits = (0..trials).filter(|_| event()).count();
        let r = hits as f64 / trials as f64;
        (r, (r * (1.0 - r) / trials as f64).sqrt())
    }

    /// The whole procedure as used (4 settings vs one control, 8 hypotheses under Holm with
    /// O'Brien–Fleming spending at α = 0.05, n = 5, 10, 15, 20 per arm), seed 2013, 10,000
    /// studies per scenario:
    /// (a) all true differences 0, δ = 1.5 sd (so equivalences are often shown and pass their
    ///     weight on): any false better/worse at most α + 3σ, normal and skewed scores;
    /// (b) true differences +δ, −δ, +δ, −δ with δ = 1.5 sd (equivalence nulls on the boundary;
    ///     superiority often shown, passing weight on): any false "equivalent" at most α + 3σ,
    ///     normal and skewed;
    /// (c) power: true differences 0, normal, δ chosen so that the pooled-TOST power at n = 20
    ///     with α/8 (Bonferroni's share of the 8 hypotheses) is 0.8, i.e. n_for_equivalence = 20:
    ///     the fraction of comparisons ending "equivalent" by n_max is at least 0.8 − 3σ (σ from
    ///     the per-study fractions, since comparisons share the control).
    /// The rates are printed (`--nocapture`).
    #[test]
    fn procedure_controls_errors_and_has_power() {
        let trials = 20_000;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2013);
        for shape in [Shape::Normal, Shape::Mixture] {
            let delta = 1.5 * shape.sd();
            let (r, se) = rate(trials, || {
                let rej = study(&mut rng, shape, [0.0; 4], delta);
                (0..4).any(|j| rej[2 * j])
            });
            println!("(a) {shape:?}: any false better/worse {r:.4} ± {se:.4}");
            assert!(r <= ALPHA + 3.0 * se, "(a) {shape:?}: {r} ± {se}");
            let (r, se) = rate(trials, || {
                let rej = study(&mut rng, shape, [delta, -delta, delta, -delta], delta);
                (0..4).any(|j| rej[2 * j + 1])
            });
            println!("(b) {shape:?}: any false equivalent {r:.4} ± {se:.4}");
            assert!(r <= ALPHA + 3.0 * se, "(b) {shape:?}: {r} ± {se}");
        }
        let delta = planned_delta(N_MAX, ALPHA / 8.0, 0.8);
        assert_eq!(n_for_equivalence(1.0, delta, ALPHA / 8.0, 0.8, 1000), Some(N_MAX));
        for shape in [Shape::Normal, Shape::Mixture] {
            let (mean, se) = mean_fraction(trials, || {
                let rej = study(&mut rng, shape, [0.0; 4], delta * shape.sd());
                (0..4).filter(|&j| rej[2 * j + 1]).count() as f64 / 4.0
            });
            println!("(c) {shape:?}, δ = {delta:.4} sd: equivalent by n_max {mean:.4} ± {se:.4}");
            assert!(mean >= 0.8 - 3.0 * se, "(c) {shape:?}: {mean} ± {se}");
        }
    }

    /// One comparison on its own (no family), looks at n = 5, 10, 15, 20, seed 99, 40,000
    /// studies per case: Welch's two-sided p under d = 0 and TOST's p under d = δ = 1 sd against
    /// the nominal levels reject at most α + 3σ, for both spending functions, α = 0.05 and
    /// α/8, normal and skewed scores — t-based p-values with the normal-theory boundaries are
    /// not liberal from five seeds per arm on. (Measured: O'Brien–Fleming ≈ α, Pocock below.)
    #[test]
    fn single_comparison_is_calibrated_from_five_seeds() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
        let (trials, fractions) = (40_000, [0.25, 0.5, 0.75, 1.0]);
        for spending in [Spending::Pocock, Spending::OBrienFleming] {
            for alpha in [ALPHA, ALPHA / 8.0] {
                let two = nominal_levels(spending, alpha, &fractions, true);
                let one = nominal_levels(spending, alpha, &fractions, false);
                for shape in [Shape::Normal, Shape::Mixture] {
                    let delta = shape.sd();
                    let (mut sup, mut eq) = (0, 0);
                    for _ in 0..trials {
                        let mut draw = |shift: f64| -> Vec<f64> {
                            (0..N_MAX).map(|_| shift + shape.draw(&mut rng)).collect()
                        };
                        let (a, b, c) = (draw(0.0), draw(0.0), draw(delta));
                        let n = |k: usize| N0 + STEP * k;
                        sup += usize::from((0..4).any(|k| welch(&a[..n(k)], &b[..n(k)]).p <= two[k]));
                        eq += usize::from((0..4).any(|k| tost(&c[..n(k)], &b[..n(k)], delta).p <= one[k]));
                    }
                    let se = (alpha * (1.0 - alpha) / trials as f64).sqrt();
                    let (sup, eq) = (sup as f64 / trials as f64, eq as f64 / trials as f64);
                    println!(
                        "{spending:?} {shape:?} α = {alpha}: superiority {sup:.5}, TOST {eq:.5} (σ {se:.5})"
                    );
                    assert!(
                        sup <= alpha + 3.0 * se && eq <= alpha + 3.0 * se,
                        "{spending:?} {shape:?} {alpha}"
                    );
                }
            }
        }
    }

    /// The mean of a per-study fraction, with its standard error.
    fn mean_fraction(trials: usize, mut fraction: impl FnMut() -> f64) -> (f64, f64) {
        let v: Vec<f64> = (0..trials).map(|_| fraction()).collect();
        let mean = v.iter().sum::<f64>() / trials as f64;
        let var = v.iter().map(|f| (f - mean) * (f - mean)).sum::<f64>() / (trials - 1) as f64;
        (mean, (var / trials as f64).sqrt())
    }

    /// The δ (in sd units) at which TOST at level α with n per arm and true difference 0 has
    /// the given power (bisection; the power grows with δ).
    fn planned_delta(n: usize, alpha: f64, power: f64) -> f64 {
        let (mut lo, mut hi) = (0.01, 10.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if power_equivalence(1.0, n, mid, 0.0, alpha) >= power {
                hi = mid
            } else {
                lo = mid
            }
        }
        hi
    }
}
