//! Lan–DeMets α-spending functions α(t): how much of a test's type-I error a group-sequential
//! design may have spent by information fraction t (Lan & DeMets, "Discrete sequential boundaries
//! for clinical trials", Biometrika 70(3), 1983). [`super::boundaries`] turns them into each
//! look's nominal level.

use serde::{Deserialize, Serialize};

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
