//! The outcome of one statistical test: its statistic, p-value and verdict at α, and Holm's
//! step-down adjustment that makes the battery's verdict family-wise.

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

    /// True unless the test ran and failed.
    pub fn passed(&self) -> bool {
        self.verdict != Verdict::Fail
    }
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
}
