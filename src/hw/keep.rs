//! The keep probability of a dropout mask: the probability that a mask bit is 1 (the unit is
//! kept), in (0, 1]. Checked once where it is made, so a room above never checks it again.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The field name a bad keep p is reported under (the CLI maps it to `--keep`).
pub const KEEP_FIELD: &str = "keep";

/// A keep probability p in (0, 1] (dimensionless); p = 1 is no dropout. Serialised as the
/// plain number, so files written before the type existed read the same.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct KeepP(f64);

impl KeepP {
    /// No dropout: every unit kept.
    pub const ONE: KeepP = KeepP(1.0);

    /// A keep p known when the code is written (a default); out of range fails the build.
    pub const fn constant(p: f64) -> KeepP {
        assert!(p > 0.0 && p <= 1.0, "keep p out of (0, 1]");
        KeepP(p)
    }

    /// `p` if it lies in (0, 1] (NaN refused), else an error naming `field`.
    pub fn in_field(field: &str, p: f64) -> Result<KeepP> {
        if !(p > 0.0 && p <= 1.0) {
            return Err(Error::out_of_range(field, p, "(0, 1]"));
        }
        Ok(KeepP(p))
    }

    /// `p` if it lies in (0, 1], else an error naming the field `keep`.
    pub fn new(p: f64) -> Result<KeepP> {
        KeepP::in_field(KEEP_FIELD, p)
    }

    /// The probability.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl TryFrom<f64> for KeepP {
    type Error = Error;
    fn try_from(p: f64) -> Result<KeepP> {
        KeepP::new(p)
    }
}

impl From<KeepP> for f64 {
    fn from(k: KeepP) -> f64 {
        k.0
    }
}

impl FromStr for KeepP {
    type Err = Error;
    /// A decimal number in (0, 1] (what the command line's `--keep` takes).
    fn from_str(s: &str) -> Result<KeepP> {
        let p: f64 = s
            .trim()
            .parse()
            .map_err(|_| Error::field(KEEP_FIELD, s, "a number in (0, 1]"))?;
        KeepP::new(p)
    }
}

impl fmt::Display for KeepP {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_is_checked_once_and_reads_as_a_number() {
        assert_eq!(KeepP::new(0.8).unwrap().get(), 0.8);
        assert_eq!("1".parse::<KeepP>().unwrap(), KeepP::ONE);
        for bad in [0.0, -0.1, 1.5, f64::NAN] {
            let e = KeepP::new(bad).unwrap_err();
            assert!(
                e.message.contains("field `keep`") && e.message.contains("(0, 1]"),
                "{e}"
            );
        }
        assert!("x".parse::<KeepP>().unwrap_err().message.contains("field `keep`"));
        let k: KeepP = serde_json::from_str("0.25").unwrap();
        assert_eq!(serde_json::to_string(&k).unwrap(), "0.25");
        assert!(serde_json::from_str::<KeepP>("2.0").is_err());
    }
}
