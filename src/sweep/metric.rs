//! What one run scores: a number computed from the evaluations of its learning curve.
//!
//! A run's progress.csv holds one row per epoch; the metric's column (DDPG's `AverageReturn`,
//! TRPO's `EvalAverageReturn`) is finite in the epochs that ended with an evaluation and NaN
//! in the others (`TrainConfig::evaluation`). Every metric is computed from the evaluated
//! epochs only, so the same definition serves rllab's protocol (every epoch evaluated) and
//! a cheaper one (every k-th epoch and the last m):
//!
//! * `final:K` — the mean of the last K evaluations (the final performance; K = 10 with
//!   every epoch evaluated is what the reports used so far);
//! * `auc` — the mean of all evaluations (the area under the learning curve, per evaluation);
//! * `auc-half` — the mean of the evaluations in the second half of the run's epochs
//!   (epochs > epochs/2): late learning, averaged over more points than `final`.
//!
//! `docs/POWER.md` measures their spread across seeds on the committed runs.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A per-run metric of a learning curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Metric {
    /// The mean of the last K evaluations.
    Final(usize),
    /// The mean of all evaluations.
    Auc,
    /// The mean of the evaluations after the first half of the epochs.
    AucHalf,
}

/// The largest K of `final:K` (a guard against a typo).
pub const MAX_FINAL: usize = 1_000_000;

impl Metric {
    /// Parse `final:K`, `auc` or `auc-half`.
    pub fn parse(s: &str) -> Result<Metric> {
        let bad = || {
            Error::bad_input(format!(
                "metric `{s}` is not valid; valid: final:K (K in 1..={MAX_FINAL}), auc, auc-half"
            ))
        };
        match s {
            "auc" => Ok(Metric::Auc),
            "auc-half" => Ok(Metric::AucHalf),
            _ => {
                let k: usize = s
                    .strip_prefix("final:")
                    .ok_or_else(bad)?
                    .parse()
                    .map_err(|_| bad())?;
                if k == 0 || k > MAX_FINAL {
                    return Err(bad());
                }
                Ok(Metric::Final(k))
            }
        }
    }

    /// The run's score from its evaluations, as (epoch from 1, value) pairs in epoch order
    /// (only finite values), in a run of `epochs` epochs. NaN when the metric has no
    /// evaluation to use (a `final:K` with fewer than K evaluations uses those it has).
    pub fn score(&self, evals: &[(usize, f64)], epochs: usize) -> f64 {
        let pick: &[(usize, f64)] = match self {
            Metric::Final(k) => &evals[evals.len().saturating_sub(*k)..],
            Metric::Auc => evals,
            Metric::AucHalf => {
                let from = evals.partition_point(|(e, _)| *e <= epochs / 2);
                &evals[from..]
            }
        };
        if pick.is_empty() {
            return f64::NAN;
        }
        pick.iter().map(|(_, v)| v).sum::<f64>() / pick.len() as f64
    }

    /// How many evaluations the score averages.
    pub fn count(&self, evals: &[(usize, f64)], epochs: usize) -> usize {
        match self {
            Metric::Final(k) => evals.len().min(*k),
            Metric::Auc => evals.len(),
            Metric::AucHalf => evals.len() - evals.partition_point(|(e, _)| *e <= epochs / 2),
        }
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Metric::Final(k) => write!(f, "final:{k}"),
            Metric::Auc => f.write_str("auc"),
            Metric::AucHalf => f.write_str("auc-half"),
        }
    }
}

impl std::str::FromStr for Metric {
    type Err = Error;
    /// As [`Metric::parse`]; what the command line's `--metric` takes.
    fn from_str(s: &str) -> Result<Metric> {
        Metric::parse(s)
    }
}

impl TryFrom<String> for Metric {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Metric, String> {
        Metric::parse(&s).map_err(|e| e.message)
    }
}

impl From<Metric> for String {
    fn from(m: Metric) -> String {
        m.to_string()
    }
}

/// The evaluated epochs of a column: (epoch from 1, value) for each finite value.
pub fn evaluations(column: &[f64]) -> Vec<(usize, f64)> {
    column
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(i, v)| (i + 1, *v))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_use_only_evaluated_epochs() {
        // Epochs 1..=10, evaluated at 2, 4, 6, 8, 10 (every 2nd) with values 10, 20, …, 50.
        let col: Vec<f64> = (1..=10)
            .map(|e| if e % 2 == 0 { e as f64 * 5.0 } else { f64::NAN })
            .collect();
        let ev = evaluations(&col);
        assert_eq!(ev, vec![(2, 10.0), (4, 20.0), (6, 30.0), (8, 40.0), (10, 50.0)]);
        assert_eq!(Metric::Final(2).score(&ev, 10), 45.0);
        assert_eq!(Metric::Final(9).score(&ev, 10), 30.0);
        assert_eq!(Metric::Auc.score(&ev, 10), 30.0);
        // Second half: epochs 6, 8, 10.
        assert_eq!(Metric::AucHalf.score(&ev, 10), 40.0);
        assert_eq!(Metric::AucHalf.count(&ev, 10), 3);
        assert!(Metric::Auc.score(&[], 10).is_nan());
    }

    #[test]
    fn parse_names_the_valid_forms() {
        assert_eq!(Metric::parse("final:10").unwrap(), Metric::Final(10));
        assert_eq!(Metric::parse("auc-half").unwrap(), Metric::AucHalf);
        for bad in ["final:0", "final:x", "mean", "final:"] {
            let e = Metric::parse(bad).unwrap_err();
            assert!(e.message.contains(bad) && e.message.contains("auc-half"), "{e}");
            assert_eq!(e.exit_code(), 2);
        }
        let m: Metric = serde_json::from_str("\"auc\"").unwrap();
        assert_eq!(serde_json::to_string(&m).unwrap(), "\"auc\"");
    }
}
