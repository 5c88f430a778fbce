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
}
