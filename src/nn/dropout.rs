//! Dropout positions and keep probability of a float or fixed-point MLP.
//!
//! A *position* names an activation vector: `input` is the observation entering the first
//! layer, `hidden1` the output of the first hidden layer, …, `hiddenN` the output of the last
//! hidden layer (the input of the output layer). Position index k is the input of layer k, so
//! `input` = 0 and `hiddenK` = K. Masks are inverted dropout: a kept unit is scaled by 1/p and
//! a dropped one is zeroed, so the expected activation equals the dropout-off activation.
//!
//! Mask layout, shared by the float MLP, the host engine and stored TRPO masks: each sample
//! owns [`Dropout::bits_per_sample`] consecutive bits, the positions in increasing order, each
//! position's units in order; a batch is samples row-major (as [`crate::mask::MaskSource::fill_batch`]).

use crate::error::{Error, Result};
use crate::hw::KeepP;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Where dropout acts and with what keep probability.
#[derive(Debug, Clone, PartialEq)]
pub struct Dropout {
    /// Keep probability p; kept units are scaled by 1/p.
    pub keep: KeepP,
    /// Position indices (0 = `input`, k = `hiddenk`), strictly increasing.
    positions: Vec<usize>,
}

impl Dropout {
    /// Dropout at `positions` (any order, no duplicates) with keep probability `keep`.
    pub fn new(keep: KeepP, positions: &[usize]) -> Result<Dropout> {
        let mut p = positions.to_vec();
        p.sort_unstable();
        if p.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::bad_input(format!(
                "dropout positions {positions:?}: a position is repeated"
            )));
        }
        Ok(Dropout { keep, positions: p })
    }

    /// The position indices, increasing.
    pub fn positions(&self) -> &[usize] {
        &self.positions
    }

    /// Mask bits one sample needs, given the width of every position (`widths[k]` = units at
    /// position k).
    pub fn bits_per_sample(&self, widths: &[usize]) -> usize {
        self.positions.iter().map(|&k| widths[k]).sum()
    }

    /// Check that every position exists in a network with `n_hidden` hidden layers.
    pub fn check_fits(&self, n_hidden: usize) -> Result<()> {
        match self.positions.iter().find(|&&k| k > n_hidden) {
            Some(&k) => Err(Error::bad_input(format!(
                "dropout position `{}` does not exist: the network has {n_hidden} hidden layer(s); valid: {}",
                position_name(k),
                valid_names(n_hidden)
            ))),
            None => Ok(()),
        }
    }
}

/// The name of position index `k` (`input`, `hidden1`, …).
pub fn position_name(k: usize) -> String {
    if k == 0 {
        "input".to_string()
    } else {
        format!("hidden{k}")
    }
}

fn valid_names(n_hidden: usize) -> String {
    let mut v = vec!["input".to_string()];
    v.extend((1..=n_hidden).map(position_name));
    v.join(", ")
}

/// Parse a comma-separated list such as `input,hidden2` for a network with `n_hidden` hidden
/// layers; the empty string or `none` gives no positions. Increasing order.
pub fn parse_positions(text: &str, n_hidden: usize) -> Result<Vec<usize>> {
    text.parse::<DropoutAt>()?.positions(n_hidden)
}

/// Where a run drops units, before the network's depth is known: `none` or a comma list of
/// `input`, `hidden1`, `hidden2`, … (no position twice). Serialised as that list, in
/// increasing order (`none` when empty).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct DropoutAt(Vec<usize>);

impl DropoutAt {
    /// No dropout.
    pub const NONE: DropoutAt = DropoutAt(Vec::new());

    /// No position?
    pub fn is_none(&self) -> bool {
        self.0.is_empty()
    }

    /// The position indices for a network with `n_hidden` hidden layers, increasing; an error
    /// naming the field `dropout_at` for a position the network does not have.
    pub fn positions(&self, n_hidden: usize) -> Result<Vec<usize>> {
        match self.0.iter().find(|&&k| k > n_hidden) {
            Some(&k) => Err(Error::in_field(
                "dropout_at",
                format!(
                    "`{}` is not a position of a network with {n_hidden} hidden layer(s); valid: {}",
                    position_name(k),
                    valid_names(n_hidden)
                ),
            )),
            None => Ok(self.0.clone()),
        }
    }
}

impl FromStr for DropoutAt {
    type Err = Error;
    fn from_str(text: &str) -> Result<DropoutAt> {
        let t = text.trim();
        if t.is_empty() || t == "none" {
            return Ok(DropoutAt::NONE);
        }
        let mut out = Vec::new();
        for part in t.split(',') {
            let name = part.trim();
            let k = if name == "input" {
                Some(0)
            } else {
                name.strip_prefix("hidden")
                    .and_then(|d| d.parse::<usize>().ok())
                    .filter(|&k| k >= 1)
            };
            match k {
                Some(k) if out.contains(&k) => {
                    return Err(Error::in_field(
                        "dropout_at",
                        format!("position `{name}` is given twice"),
                    ));
                }
                Some(k) => out.push(k),
                None => {
                    return Err(Error::in_field(
                        "dropout_at",
                        format!(
                            "`{name}` is not a position; valid: none, or a comma list of input, hidden1, hidden2, …"
                        ),
                    ));
                }
            }
        }
        out.sort_unstable();
        Ok(DropoutAt(out))
    }
}

impl TryFrom<String> for DropoutAt {
    type Error = Error;
    fn try_from(s: String) -> Result<DropoutAt> {
        s.parse()
    }
}

impl From<DropoutAt> for String {
    fn from(d: DropoutAt) -> String {
        d.to_string()
    }
}

impl fmt::Display for DropoutAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("none");
        }
        let names: Vec<String> = self.0.iter().map(|&k| position_name(k)).collect();
        f.write_str(&names.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_names_and_rejects_unknown_ones() {
        assert_eq!(parse_positions("input", 2).unwrap(), vec![0]);
        assert_eq!(parse_positions("hidden2, input", 2).unwrap(), vec![0, 2]);
        assert_eq!(parse_positions("none", 2).unwrap(), Vec::<usize>::new());
        assert!(
            parse_positions("hidden3", 2)
                .unwrap_err()
                .message
                .contains("hidden1, hidden2")
        );
        assert!(parse_positions("hidden0", 2).is_err());
        assert!(parse_positions("input,input", 2).is_err());
        assert!(parse_positions("visible", 2).is_err());
        let d: DropoutAt = "hidden1, input".parse().unwrap();
        assert_eq!(d.to_string(), "input,hidden1");
        assert_eq!("none".parse::<DropoutAt>().unwrap().to_string(), "none");
        assert_eq!(serde_json::to_string(&d).unwrap(), "\"input,hidden1\"");
    }

    #[test]
    fn positions_and_fit_are_checked() {
        let keep = KeepP::new(0.8).unwrap();
        assert!(Dropout::new(keep, &[1, 1]).is_err());
        let d = Dropout::new(keep, &[2, 0]).unwrap();
        assert_eq!(d.positions(), &[0, 2]);
        assert_eq!(d.bits_per_sample(&[17, 32, 32]), 49);
        assert!(d.check_fits(2).is_ok());
        assert!(d.check_fits(1).is_err());
    }
}
