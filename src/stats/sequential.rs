//! Group-sequential testing of a family of comparisons: Lan–DeMets α-spending boundaries, and
//! Holm's procedure across hypotheses combined with them by the graphical approach of Maurer &
//! Bretz, "Multiple testing in group sequential trials using graphical approaches", Statistics in
//! Biopharmaceutical Research 5(4), 2013.
//!
//! Each look's nominal level comes from [`super::boundaries`] under a spending function of
//! [`super::spending`]. The p-values compared with these levels are the t-test's (Welch for
//! superiority, TOST for equivalence), each exact for its own look; the Monte Carlo test of the
//! whole procedure (`sequential_mc`, `procedure_controls_errors_and_has_power`) shows that this
//! keeps the family-wise error at α from five seeds per arm on, for normal and for RL-like
//! skewed scores.

use serde::{Deserialize, Serialize};

use super::boundaries::memoised_levels;
use super::spending::Spending;
use crate::error::{Error, Result};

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
    use crate::stats::boundaries::nominal_levels;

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
}
