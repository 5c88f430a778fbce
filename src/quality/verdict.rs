//! The outcome of one statistical test: its statistic, p-value and verdict at α (the battery's
//! family-wise verdict takes Holm's step-down from [`crate::stats::multiplicity`]).

use crate::stats::tails::Gof;
use serde::Serialize;

/// Outcome of one test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Pass,
    /// Between pass and fail: the family-wise adjusted p-value is below the weak threshold
    /// but not below α (dieharder's WEAK). Not a failure; worth more bits.
    Weak,
    Fail,
    /// Not applicable to this input (too short, p = 1, single lane, p ≠ ½ for NIST …).
    Skipped,
}

/// One test's result.
#[derive(Debug, Clone, Serialize)]
pub struct TestResult {
    /// Test name (stable; used in JSON and by scripts).
    pub name: &'static str,
    /// What `statistic` is (`chi2`, `ones`, `z`, …).
    pub statistic_name: &'static str,
    pub statistic: f64,
    /// Degrees of freedom of a χ² statistic.
    pub dof: Option<f64>,
    /// p-value under the null hypothesis (`None` when skipped).
    pub p_value: Option<f64>,
    /// The p-value after Holm's step-down adjustment over every test that ran (the verdict
    /// is judged on it; `None` when skipped).
    pub p_adjusted: Option<f64>,
    pub verdict: Verdict,
    /// One line for humans: what was measured, or why the test was skipped.
    pub note: String,
    /// Test-specific numbers for machines.
    pub detail: serde_json::Value,
}

impl TestResult {
    /// A test that ran: it passes when p ≥ α (a NaN p-value fails); the battery then judges
    /// it again on its family-wise adjusted p-value.
    #[allow(clippy::too_many_arguments)]
    pub fn ran(
        name: &'static str,
        statistic_name: &'static str,
        statistic: f64,
        dof: Option<f64>,
        p_value: f64,
        alpha: f64,
        note: String,
        detail: serde_json::Value,
    ) -> TestResult {
        TestResult {
            name,
            statistic_name,
            statistic,
            dof,
            p_value: Some(p_value),
            p_adjusted: None,
            verdict: if p_value >= alpha {
                Verdict::Pass
            } else {
                Verdict::Fail
            },
            note,
            detail,
        }
    }

    /// A test that did not apply.
    pub fn skipped(name: &'static str, reason: &str) -> TestResult {
        TestResult {
            name,
            statistic_name: "",
            statistic: f64::NAN,
            dof: None,
            p_value: None,
            p_adjusted: None,
            verdict: Verdict::Skipped,
            note: reason.to_string(),
            detail: serde_json::Value::Null,
        }
    }

    /// Judge the test on its Holm-adjusted p-value: fail below `alpha`, weak below `weak`.
    pub fn judge(&mut self, p_adjusted: f64, alpha: f64, weak: f64) {
        self.p_adjusted = Some(p_adjusted);
        self.verdict = if !(p_adjusted >= alpha) {
            Verdict::Fail
        } else if p_adjusted < weak {
            Verdict::Weak
        } else {
            Verdict::Pass
        };
    }

    /// The test result of the χ² fit `g`: test `name`, statistic `chi2` with its dof, verdict
    /// at `alpha`, a line for humans and details for machines.
    pub(crate) fn of_gof(
        g: &Gof,
        name: &'static str,
        alpha: f64,
        note: String,
        detail: serde_json::Value,
    ) -> Self {
        TestResult::ran(name, "chi2", g.chi2, Some(g.dof), g.p_value, alpha, note, detail)
    }

    /// True unless the test ran and failed.
    pub fn passed(&self) -> bool {
        self.verdict != Verdict::Fail
    }
}
