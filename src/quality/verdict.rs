//! The outcome of one statistical test: its statistic, p-value and verdict at α.

use serde::Serialize;

/// Outcome of one test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Pass,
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
    pub verdict: Verdict,
    /// One line for humans: what was measured, or why the test was skipped.
    pub note: String,
    /// Test-specific numbers for machines.
    pub detail: serde_json::Value,
}

impl TestResult {
    /// A test that ran: it passes when p ≥ α (a NaN p-value fails).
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
            verdict: Verdict::Skipped,
            note: reason.to_string(),
            detail: serde_json::Value::Null,
        }
    }

    /// True unless the test ran and failed.
    pub fn passed(&self) -> bool {
        self.verdict != Verdict::Fail
    }
}
