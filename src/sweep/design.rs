//! A grid's `design` (`docs/sweeps.md`, "Designs"): the questions users ask, as families of
//! comparisons, each with its hypothesis, margin and control; seeds paired across arms; the
//! control sized for its arms (Dunnett's allocation); and the seeds taken in looks.
//!
//! A `design` is fixed in the grid file before any of its runs, like a `decision`, but where a
//! decision compares every setting with one control under one pair of hypotheses, a design
//! names its families (`fig7-ddpg`, `tolerance-corr`, …): each family is decided on its own at
//! the family-wise level α, and a setting may be an arm of one family and the control of
//! another (the ideal-mask arm of Figure 7 is the tolerance study's control).
//!
//! Tests per comparison ([`Test`]):
//! * `difference` — superiority (two-sided, d = 0) and equivalence within ±δ (TOST): *better*
//!   / *worse* (size not shown), *better* / *worse, by less than δ* (both rejected),
//!   *equivalent within ±δ*;
//! * `margin` — the two-sided test of d = −δ: *harmless* (a loss of δ or more excluded:
//!   non-inferiority) or *harmful* (a loss of more than δ shown), the architect's question.
//!
//! Seeds: every setting runs seeds `first`, `first` + 1, …; a control of k distinct arms runs
//! ⌈√k·n⌉ where its arms run n (`allocation: "sqrt-k"`), so at every look an arm's seeds are
//! the first of its control's and the comparison is paired on them (`pairing: "seed"`), the
//! control's other seeds entering as independent scores ([`crate::stats::overlap`]).

use super::metric::Metric;
use super::seeds::{Seeds, json_eq};
use crate::error::{Error, Result};
use crate::quality::PlanAlpha;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The hypotheses a comparison tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Test {
    /// Superiority (d = 0, two-sided) and equivalence (|d| ≥ δ, TOST).
    Difference,
    /// The two-sided test of d = −δ: harmless above, harmful below.
    Margin,
}

/// How comparisons use the seeds two arms share.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pairing {
    /// Scores of one seed are paired (the partially overlapping samples test).
    Seed,
    /// Every score independent (Welch).
    None,
}

/// How many seeds a control runs against its arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Allocation {
    /// As many as each arm.
    Equal,
    /// ⌈√k·n⌉ for a control of k distinct arms (Dunnett 1955): one control run serves k
    /// comparisons, and this split minimises their variance for a fixed number of runs.
    SqrtK,
}

/// One arm of a family: its setting (axis values) and, if not the family's, its test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    pub setting: Map<String, Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test: Option<Test>,
}

/// The paper's named best setting against the runner-up chosen on the pilot: a `difference`
/// comparison of `best` (the arm) with `runner_up` (its reference).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ordering {
    pub best: Map<String, Value>,
    pub runner_up: Map<String, Value>,
}

/// A family: one question, decided at the family-wise level α over its comparisons.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilySpec {
    /// Short name (`fig7-ddpg`).
    pub name: String,
    /// The question in its user's words.
    pub question: String,
    /// The margin δ in the metric's units (> 0).
    pub delta: f64,
    /// The setting every arm is compared with.
    pub control: Map<String, Value>,
    /// The test of the arms that name none.
    pub test: Test,
    pub arms: Vec<Arm>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ordering: Option<Ordering>,
}

/// A grid's design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// The progress.csv column scored. Default `AverageReturn`.
    #[serde(default = "default_column")]
    pub column: String,
    /// The primary metric.
    pub metric: Metric,
    /// The family-wise level of each family. Default 0.05.
    #[serde(default = "default_alpha")]
    pub alpha: PlanAlpha,
    /// The power the seeds were planned for. Default 0.8.
    #[serde(default = "default_power")]
    pub power: f64,
    pub pairing: Pairing,
    pub allocation: Allocation,
    /// Seeds per arm by look; a control runs its allocation's multiple.
    pub seeds: Seeds,
    pub families: Vec<FamilySpec>,
}

fn default_column() -> String {
    "AverageReturn".into()
}
fn default_alpha() -> PlanAlpha {
    PlanAlpha::constant(0.05)
}
fn default_power() -> f64 {
    0.8
}

/// One comparison of a resolved family: the arm's and the reference's setting indices.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub arm: usize,
    pub reference: usize,
    pub test: Test,
    /// Whether this is the family's ordering question.
    pub ordering: bool,
}

/// A family with its settings found.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    pub spec: FamilySpec,
    pub comparisons: Vec<Comparison>,
}

/// A design resolved against the grid's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub families: Vec<Family>,
    /// Per setting its seed multiple: 1, or √k for a control of k distinct arms.
    pub factor: Vec<f64>,
}

impl Design {
    /// Check the ranges; errors name the field as `design.<field>` in `origin`.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let ctx = |e: Error| e.context(origin.to_string());
        if !(self.power > 0.0 && self.power < 1.0) {
            return Err(ctx(Error::out_of_range("design.power", self.power, "(0, 1)")));
        }
        super::seeds::check_seeds(&self.seeds, "design").map_err(ctx)?;
        if self.families.is_empty() {
            return Err(ctx(Error::bad_input(
                "field `design.families`: empty; give at least one",
            )));
        }
        for (i, f) in self.families.iter().enumerate() {
            let field = |k: &str| format!("design.families[{i}].{k}");
            if f.name.trim().is_empty() || self.families[..i].iter().any(|g| g.name == f.name) {
                return Err(ctx(Error::bad_input(format!(
                    "field `{}`: `{}`; valid: a non-empty name no other family has",
                    field("name"),
                    f.name
                ))));
            }
            if !(f.delta.is_finite() && f.delta > 0.0) {
                return Err(ctx(Error::out_of_range(&field("delta"), f.delta, "> 0, finite")));
            }
            if f.arms.is_empty() {
                return Err(ctx(Error::bad_input(format!("field `{}`: empty", field("arms")))));
            }
        }
        Ok(())
    }

    /// Find every family's settings among `settings` (per setting its axis values, seed
    /// excluded): each named setting must match exactly one. Errors name the field.
    pub fn resolve(&self, settings: &[Vec<(String, Value)>], origin: &str) -> Result<Resolved> {
        let find = |spec: &Map<String, Value>, field: &str| -> Result<usize> {
            let hits: Vec<usize> = settings
                .iter()
                .enumerate()
                .filter(|(_, a)| {
                    !spec.is_empty()
                        && spec
                            .iter()
                            .all(|(k, v)| a.iter().any(|(ak, av)| ak == k && json_eq(av, v)))
                })
                .map(|(i, _)| i)
                .collect();
            match hits.as_slice() {
                [i] => Ok(*i),
                _ => Err(Error::bad_input(format!(
                    "{origin}: field `{field}`: {} matches {} settings; valid: axis values of exactly one setting",
                    Value::Object(spec.clone()),
                    hits.len()
                ))),
            }
        };
        let mut families = Vec::new();
        let mut arms_of: Vec<Vec<usize>> = vec![Vec::new(); settings.len()];
        for (i, f) in self.families.iter().enumerate() {
            let control = find(&f.control, &format!("design.families[{i}].control"))?;
            let mut comparisons = Vec::new();
            for (j, a) in f.arms.iter().enumerate() {
                let arm = find(&a.setting, &format!("design.families[{i}].arms[{j}].setting"))?;
                if arm == control || comparisons.iter().any(|c: &Comparison| c.arm == arm) {
                    return Err(Error::bad_input(format!(
                        "{origin}: field `design.families[{i}].arms[{j}]`: the control or an arm named twice"
                    )));
                }
                if !arms_of[control].contains(&arm) {
                    arms_of[control].push(arm);
                }
                comparisons.push(Comparison {
                    arm,
                    reference: control,
                    test: a.test.unwrap_or(f.test),
                    ordering: false,
                });
            }
            if let Some(o) = &f.ordering {
                let best = find(&o.best, &format!("design.families[{i}].ordering.best"))?;
                let runner_up = find(&o.runner_up, &format!("design.families[{i}].ordering.runner_up"))?;
                if best == runner_up {
                    return Err(Error::bad_input(format!(
                        "{origin}: field `design.families[{i}].ordering`: best and runner_up are one setting"
                    )));
                }
                comparisons.push(Comparison {
                    arm: best,
                    reference: runner_up,
                    test: Test::Difference,
                    ordering: true,
                });
            }
            families.push(Family {
                spec: f.clone(),
                comparisons,
            });
        }
        let factor = arms_of
            .iter()
            .map(|a| match self.allocation {
                Allocation::SqrtK if a.len() > 1 => (a.len() as f64).sqrt(),
                _ => 1.0,
            })
            .collect();
        Ok(Resolved { families, factor })
    }
}

impl Resolved {
    /// Seeds setting `s` runs when its arms run `n`: ⌈factor·n⌉.
    pub fn seeds_of(&self, s: usize, n: usize) -> usize {
        (self.factor[s] * n as f64 - 1e-9).ceil() as usize
    }

    /// The settings the design compares (every other setting of the grid is only run).
    pub fn involved(&self, s: usize) -> bool {
        self.families
            .iter()
            .flat_map(|f| &f.comparisons)
            .any(|c| c.arm == s || c.reference == s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn settings() -> Vec<Vec<(String, Value)>> {
        ["none", "input", "hidden1", "hidden2"]
            .iter()
            .map(|d| vec![("dropout_at".to_string(), json!(d))])
            .collect()
    }

    fn design(families: Value) -> Design {
        serde_json::from_value(json!({
            "metric": "auc", "pairing": "seed", "allocation": "sqrt-k",
            "seeds": { "first": 201, "n0": 10, "step": 10, "n_max": 30, "spending": "obrien-fleming" },
            "families": families
        }))
        .unwrap()
    }

    #[test]
    fn a_control_of_k_arms_runs_sqrt_k_times_their_seeds() {
        let d = design(json!([{
            "name": "fig8", "question": "q", "delta": 30.0, "control": { "dropout_at": "none" },
            "test": "difference",
            "arms": [ { "setting": { "dropout_at": "input" } }, { "setting": { "dropout_at": "hidden1" } },
                      { "setting": { "dropout_at": "hidden2" }, "test": "margin" } ],
            "ordering": { "best": { "dropout_at": "input" }, "runner_up": { "dropout_at": "hidden2" } }
        }]));
        d.validate("g").unwrap();
        let r = d.resolve(&settings(), "g").unwrap();
        assert_eq!(r.factor, vec![3f64.sqrt(), 1.0, 1.0, 1.0]);
        assert_eq!(r.seeds_of(0, 10), 18); // ⌈17.32⌉
        assert_eq!(r.seeds_of(1, 10), 10);
        let c = &r.families[0].comparisons;
        assert_eq!(c.len(), 4);
        assert_eq!(
            (c[2].test, c[3].arm, c[3].reference, c[3].ordering),
            (Test::Margin, 1, 3, true)
        );
    }

    #[test]
    fn bad_designs_name_the_field() {
        let d = design(
            json!([{ "name": "f", "question": "q", "delta": -1.0, "control": { "dropout_at": "none" },
            "test": "margin", "arms": [ { "setting": { "dropout_at": "input" } } ] }]),
        );
        let e = d.validate("g.json").unwrap_err().to_string();
        assert!(e.contains("design.families[0].delta") && e.contains("-1"), "{e}");
        let d = design(
            json!([{ "name": "f", "question": "q", "delta": 1.0, "control": { "dropout_at": "none" },
            "test": "margin", "arms": [ { "setting": { "dropout_at": "visible" } } ] }]),
        );
        let e = d.resolve(&settings(), "g.json").unwrap_err().to_string();
        assert!(
            e.contains("design.families[0].arms[0].setting") && e.contains("0 settings"),
            "{e}"
        );
        let d = design(
            json!([{ "name": "f", "question": "q", "delta": 1.0, "control": { "dropout_at": "none" },
            "test": "margin", "arms": [ { "setting": { "dropout_at": "none" } } ] }]),
        );
        assert!(d.resolve(&settings(), "g").is_err(), "the control as its own arm");
    }
}
