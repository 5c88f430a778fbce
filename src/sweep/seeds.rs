//! Seeds taken in looks, as a `decision` or a `design` plans them: the `seeds` block, its
//! ranges, and the equality of axis values that finds a setting.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Seeds taken in looks: n0 per setting first, then `step` more per setting still undecided,
/// up to `n_max`. The seeds are first, first + 1, …, first + n_max − 1 (the grid has no
/// `seed` axis of its own); a look k (from 0) holds n0 + k·step of them (n_max at most).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Seeds {
    /// The first seed.
    pub first: u64,
    /// Seeds per setting at the first look (≥ 2).
    pub n0: usize,
    /// Seeds added per look (≥ 1; ignored when n0 = n_max).
    #[serde(default = "default_step")]
    pub step: usize,
    /// Seeds per setting at most (≥ n0).
    pub n_max: usize,
    /// The α-spending function of the looks: `obrien-fleming` or `pocock` (Lan–DeMets).
    /// Required when n0 < n_max.
    #[serde(default)]
    pub spending: Option<String>,
}

/// The α-spending functions a grid may name (Lan–DeMets; `stats::spending::Spending`).
pub const SPENDING: [&str; 2] = ["obrien-fleming", "pocock"];

/// Most seeds a decision may plan per setting.
pub const MAX_SEEDS: usize = 10_000;

fn default_step() -> usize {
    1
}

impl Seeds {
    /// The number of looks.
    pub fn looks(&self) -> usize {
        if self.n_max <= self.n0 {
            1
        } else {
            1 + (self.n_max - self.n0).div_ceil(self.step.max(1))
        }
    }

    /// Seeds per setting at look `k` (from 0).
    pub fn n_at(&self, k: usize) -> usize {
        (self.n0 + k * self.step).min(self.n_max)
    }

    /// The look (from 0) whose seeds include the seed of rank `r` (0 = `first`).
    pub fn look_of(&self, r: usize) -> usize {
        if r < self.n0 {
            0
        } else {
            1 + (r - self.n0) / self.step.max(1)
        }
    }

    /// The seeds, in order.
    pub fn values(&self) -> Vec<u64> {
        (0..self.n_max as u64)
            .map(|i| self.first.wrapping_add(i))
            .collect()
    }
}

/// The ranges of a `seeds` block; errors name the field as `<block>.seeds.<field>`.
pub fn check_seeds(s: &Seeds, block: &str) -> Result<()> {
    if s.n0 < 2 || s.n0 > MAX_SEEDS {
        return Err(Error::out_of_range(
            &format!("{block}.seeds.n0"),
            s.n0,
            &format!("[2, {MAX_SEEDS}]"),
        ));
    }
    if s.n_max < s.n0 || s.n_max > MAX_SEEDS {
        return Err(Error::out_of_range(
            &format!("{block}.seeds.n_max"),
            s.n_max,
            &format!("[n0 = {}, {MAX_SEEDS}]", s.n0),
        ));
    }
    if s.n_max > s.n0 {
        if s.step == 0 {
            return Err(Error::out_of_range(&format!("{block}.seeds.step"), 0, ">= 1"));
        }
        match &s.spending {
            None => {
                return Err(Error::bad_input(format!(
                    "field `{block}.seeds.spending`: missing; with n0 < n_max the looks need an α-spending function; valid: obrien-fleming, pocock"
                )));
            }
            Some(f) if !SPENDING.contains(&f.as_str()) => {
                return Err(Error::bad_input(format!(
                    "field `{block}.seeds.spending`: `{f}` is not known; valid: {}",
                    SPENDING.join(", ")
                )));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// JSON equality with numbers compared as numbers (`1` equals `1.0`).
pub fn json_eq(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| json_eq(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| json_eq(v, w)))
        }
        _ => a == b,
    }
}

/// An axis value as text: strings bare, everything else as compact JSON.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}
