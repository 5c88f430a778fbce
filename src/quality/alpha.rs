//! A family-wise significance level α: the probability of calling at least one difference (or
//! one failed test) when there is none, in (0, 0.5]. The battery, the sweep's decisions and the
//! exploration signature all take one; it is checked once, where it is made.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The valid range of α, as error messages print it. Above ½ a test would reject a true null
/// more often than not, which no caller means.
pub const ALPHA_RANGE: &str = "(0, 0.5]";

/// A significance level in (0, 0.5] (dimensionless). Serialised as the plain number.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct Alpha(f64);

impl Alpha {
    /// `a` if it lies in (0, 0.5] (NaN refused), else an error naming `field`.
    pub fn in_field(field: &str, a: f64) -> Result<Alpha> {
        if !(a > 0.0 && a <= 0.5) {
            return Err(Error::out_of_range(field, a, ALPHA_RANGE));
        }
        Ok(Alpha(a))
    }

    /// `a` if it lies in (0, 0.5], else an error naming the field `alpha`.
    pub fn new(a: f64) -> Result<Alpha> {
        Alpha::in_field("alpha", a)
    }

    /// A level known when the code is written (a default); out of range fails the build.
    pub const fn constant(a: f64) -> Alpha {
        assert!(a > 0.0 && a <= 0.5, "alpha out of (0, 0.5]");
        Alpha(a)
    }

    /// The level.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl TryFrom<f64> for Alpha {
    type Error = Error;
    fn try_from(a: f64) -> Result<Alpha> {
        Alpha::new(a)
    }
}

impl From<Alpha> for f64 {
    fn from(a: Alpha) -> f64 {
        a.0
    }
}

impl FromStr for Alpha {
    type Err = Error;
    /// A decimal number in (0, 0.5] (what the command line's `--alpha` takes).
    fn from_str(s: &str) -> Result<Alpha> {
        let a: f64 = s
            .trim()
            .parse()
            .map_err(|_| Error::field("alpha", s, &format!("a number in {ALPHA_RANGE}")))?;
        Alpha::new(a)
    }
}

impl fmt::Display for Alpha {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

/// The level a plan is made for: a design's or a decision's family-wise α, or the α that
/// seeds are sized at, in (0, 0.5) (dimensionless). ½ itself is left out: a one-sided test at
/// ½ has a critical value of 0, so power and seeds are degenerate there. Serialised as the
/// plain number; a bad number in a file is refused where it is read.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct PlanAlpha(f64);

/// The valid range of a [`PlanAlpha`], as error messages print it.
pub const PLAN_ALPHA_RANGE: &str = "(0, 0.5)";

impl PlanAlpha {
    /// `a` if it lies in (0, 0.5) (NaN refused), else an error naming `field`.
    pub fn in_field(field: &str, a: f64) -> Result<PlanAlpha> {
        if !(a > 0.0 && a < 0.5) {
            return Err(Error::out_of_range(field, a, PLAN_ALPHA_RANGE));
        }
        Ok(PlanAlpha(a))
    }

    /// A level known when the code is written (a default); out of range fails the build.
    pub const fn constant(a: f64) -> PlanAlpha {
        assert!(a > 0.0 && a < 0.5, "alpha out of (0, 0.5)");
        PlanAlpha(a)
    }

    /// The level.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl TryFrom<f64> for PlanAlpha {
    type Error = String;
    /// In a file, the field's path is the reader's to name (`design.alpha: value … is out of
    /// range; valid: (0, 0.5)`).
    fn try_from(a: f64) -> std::result::Result<PlanAlpha, String> {
        if !(a > 0.0 && a < 0.5) {
            return Err(format!("value {a} is out of range; valid: {PLAN_ALPHA_RANGE}"));
        }
        Ok(PlanAlpha(a))
    }
}

impl From<PlanAlpha> for f64 {
    fn from(a: PlanAlpha) -> f64 {
        a.0
    }
}

impl FromStr for PlanAlpha {
    type Err = Error;
    /// A decimal number in (0, 0.5) (what `psoc sweep power --alpha` takes).
    fn from_str(s: &str) -> Result<PlanAlpha> {
        let a: f64 = s
            .trim()
            .parse()
            .map_err(|_| Error::field("alpha", s, &format!("a number in {PLAN_ALPHA_RANGE}")))?;
        PlanAlpha::in_field("alpha", a)
    }
}

impl fmt::Display for PlanAlpha {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

/// The level the battery runs its family at, in (0, 1) (dimensionless): wider than [`Alpha`],
/// since the Python binding hands the battery any level in (0, 1); the command line and the
/// studies hand it an [`Alpha`].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Level(f64);

impl Level {
    /// `a` if it lies in (0, 1) (NaN refused), else an error naming the field `alpha`.
    pub fn new(a: f64) -> Result<Level> {
        if !(a > 0.0 && a < 1.0) {
            return Err(Error::out_of_range("alpha", a, "(0, 1)"));
        }
        Ok(Level(a))
    }

    /// The level.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl From<Alpha> for Level {
    fn from(a: Alpha) -> Level {
        Level(a.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_is_checked_once() {
        assert_eq!(Alpha::new(0.05).unwrap().get(), 0.05);
        assert!(Alpha::new(0.5).is_ok());
        for bad in [0.0, 0.6, f64::NAN] {
            assert!(Alpha::new(bad).unwrap_err().message.contains("(0, 0.5]"));
        }
        assert!("0.01".parse::<Alpha>().is_ok());
        assert!(serde_json::from_str::<Alpha>("0.7").is_err());
    }

    #[test]
    fn plan_alpha_leaves_out_a_half_and_level_takes_up_to_one() {
        assert_eq!(PlanAlpha::in_field("design.alpha", 0.05).unwrap().get(), 0.05);
        for bad in [0.0, 0.5, f64::NAN] {
            let e = PlanAlpha::in_field("design.alpha", bad).unwrap_err();
            assert!(
                e.message.contains("field `design.alpha`") && e.message.contains("(0, 0.5)"),
                "{e}"
            );
        }
        let e = serde_json::from_str::<PlanAlpha>("0.5").unwrap_err().to_string();
        assert!(e.contains("value 0.5 is out of range; valid: (0, 0.5)"), "{e}");
        assert_eq!(serde_json::to_string(&PlanAlpha::constant(0.05)).unwrap(), "0.05");
        assert!("0.5".parse::<PlanAlpha>().is_err() && "0.1".parse::<PlanAlpha>().is_ok());
        assert_eq!(Level::new(0.7).unwrap().get(), 0.7);
        assert!(Level::new(1.0).unwrap_err().message.contains("(0, 1)"));
        assert_eq!(Level::from(Alpha::constant(0.01)).get(), 0.01);
    }
}
