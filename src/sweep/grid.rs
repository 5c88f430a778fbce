//! The grid file, `psoc-sweep/1` (`docs/sweeps.md`): a base of training settings, axes whose
//! product gives the runs, and exclusions.
//!
//! ```json
//! { "format": "psoc-sweep/1", "name": "fig7-ddpg",
//!   "base": { "algo": "ddpg", "env": "Hopper-v5", "epochs": 100, "dropout_at": "input" },
//!   "axes": { "keep": [0.5, 0.6, 0.7, 0.8, 0.9, 1.0], "seed": [1, 2, 3, 4, 5] },
//!   "exclude": [ { "keep": 1.0, "masks": "hw:hw-models/pcmos-sa1100.json" } ] }
//! ```
//!
//! `base` takes what `psoc train --config` takes. An axis key is a settings key, dotted for
//! nested ones (`ddpg.batch_size`). The runs are the product of the axes over `base`, the first
//! axis varying slowest, less the assignments an `exclude` entry matches: an entry matches a
//! run when every key it names has that value in the run's resolved settings. Every error is
//! found here, before anything runs, and names the key and the value.

use crate::error::{Error, Result};
use crate::hw::HwModel;
use crate::train::{MaskSpec, TRAIN_ENVS, TrainConfig};
use serde::de::{Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;

/// The format tag of a grid file.
pub const FORMAT: &str = "psoc-sweep/1";

/// Most runs a grid may expand to: a guard against a typo that multiplies axes into millions.
pub const MAX_RUNS: usize = 1_000_000;

/// A JSON object with its keys in the order of the file (axis order decides run order).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Ordered(pub Vec<(String, Value)>);

impl<'de> Deserialize<'de> for Ordered {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Ordered;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> std::result::Result<Ordered, A::Error> {
                let mut v = Vec::new();
                while let Some((k, val)) = m.next_entry::<String, Value>()? {
                    if v.iter().any(|(x, _): &(String, Value)| *x == k) {
                        return Err(serde::de::Error::custom(format!("key `{k}` appears twice")));
                    }
                    v.push((k, val));
                }
                Ok(Ordered(v))
            }
        }
        d.deserialize_map(V)
    }
}

/// A grid file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Must be [`FORMAT`].
    pub format: String,
    /// Name of the sweep (used in reports and Slurm job names).
    pub name: String,
    /// Settings every run starts from (a `psoc train --config` object).
    #[serde(default)]
    pub base: serde_json::Map<String, Value>,
    /// Settings keys and the values each takes, in file order.
    pub axes: Ordered,
    /// Assignments to leave out.
    #[serde(default)]
    pub exclude: Vec<Ordered>,
}

/// One run of a grid.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// 0-based index in the product order (after exclusions).
    pub index: usize,
    /// The run's axis values, in axis order.
    pub assignment: Vec<(String, Value)>,
    /// Its resolved settings.
    pub config: TrainConfig,
}

/// Parse and check a grid file's text (`origin` names it in errors).
pub fn parse(text: &str, origin: &str) -> Result<Grid> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let g: Grid = serde_path_to_error::deserialize(de)
        .map_err(|e| Error::bad_input(format!("{origin}: field `{}`: {}", e.path(), e.inner())))?;
    if g.format != FORMAT {
        return Err(Error::bad_input(format!(
            "{origin}: field `format`: `{}` is not supported; valid: {FORMAT}",
            g.format
        )));
    }
    if g.name.trim().is_empty() || g.name.chars().any(|c| c.is_control() || c == '/') {
        return Err(Error::bad_input(format!(
            "{origin}: field `name`: `{}` is not valid; valid: a non-empty name without `/` or control characters",
            g.name
        )));
    }
    if g.axes.0.is_empty() {
        return Err(Error::bad_input(format!(
            "{origin}: field `axes`: no axis; give at least one, e.g. \"seed\": [1, 2, 3]"
        )));
    }
    Ok(g)
}

/// Whether `path` (dotted) names a settings key.
fn key_exists(defaults: &Value, path: &str) -> bool {
    let mut cur = defaults;
    for p in path.split('.') {
        match cur.get(p) {
            Some(v) => cur = v,
            None => return false,
        }
    }
    true
}

/// The value at dotted `path` of a settings object.
fn value_at<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |cur, p| cur.get(p))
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

fn assignment_text(a: &[(String, Value)]) -> String {
    a.iter()
        .map(|(k, v)| format!("{k}={}", value_text(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks that need files or other settings, cached per architecture file: the environment
/// exists, the dropout positions fit the network, a `hw:` file loads and can serve the keep
/// probability, a `trace:` file exists.
struct Preflight {
    models: BTreeMap<std::path::PathBuf, std::result::Result<HwModel, String>>,
}

impl Preflight {
    fn check(&mut self, cfg: &TrainConfig) -> Result<()> {
        if !TRAIN_ENVS.contains(&cfg.env.as_str()) {
            return Err(Error::bad_input(format!(
                "field `env`: `{}` is not valid; valid: {}",
                cfg.env,
                TRAIN_ENVS.join(", ")
            )));
        }
        let positions = crate::nn::parse_positions(&cfg.dropout_at, cfg.actor_hidden().len())
            .map_err(|e| e.context("field `dropout_at`"))?;
        let spec = cfg.mask_spec();
        let file = match &spec {
            MaskSpec::Hw(p) => Some(p.clone()),
            MaskSpec::Trace(p) => {
                if !p.is_file() {
                    return Err(Error::bad_input(format!(
                        "field `masks`: trace file {} does not exist",
                        p.display()
                    )));
                }
                cfg.hw.clone()
            }
            MaskSpec::Ideal => cfg.hw.clone(),
        };
        if let Some(f) = file {
            let m = self
                .models
                .entry(f.clone())
                .or_insert_with(|| HwModel::load(&f).map_err(|e| e.message));
            let m = m.as_ref().map_err(|e| Error::bad_input(e.clone()))?;
            if matches!(spec, MaskSpec::Hw(_)) && !positions.is_empty() && cfg.keep < 1.0 {
                crate::chip::resolve_keep_p(m, Some(cfg.keep)).map_err(|e| {
                    e.context(format!(
                        "field `keep` {} with architecture `{}` ({})",
                        cfg.keep,
                        m.name,
                        f.display()
                    ))
                })?;
            }
        }
        Ok(())
    }
}

/// The runs of `grid`, every one checked, in product order less the exclusions.
pub fn expand(grid: &Grid, origin: &str) -> Result<Vec<PlannedRun>> {
    let defaults =
        serde_json::to_value(TrainConfig::default()).map_err(|e| Error::internal(e.to_string()))?;
    let base_text = serde_json::to_string(&Value::Object(grid.base.clone()))
        .map_err(|e| Error::internal(e.to_string()))?;
    let base_origin = format!("{origin}: `base`");
    // The base alone must resolve (unknown keys, types, ranges).
    TrainConfig::resolve(Some((&base_text, &base_origin)), &[])?;
    let mut total: usize = 1;
    for (k, vals) in &grid.axes.0 {
        if !key_exists(&defaults, k) {
            return Err(Error::bad_input(format!(
                "{origin}: axis `{k}`: not a settings key; valid: the keys of `psoc train --config` (dotted for nested ones, e.g. ddpg.batch_size)"
            )));
        }
        let Value::Array(vals) = vals else {
            return Err(Error::bad_input(format!(
                "{origin}: axis `{k}`: {vals} is not a list of values"
            )));
        };
        if vals.is_empty() {
            return Err(Error::bad_input(format!(
                "{origin}: axis `{k}`: empty; give at least one value"
            )));
        }
        total = total.saturating_mul(vals.len());
    }
    if total > MAX_RUNS {
        return Err(Error::bad_input(format!(
            "{origin}: `axes` expand to {total} runs; valid: at most {MAX_RUNS}"
        )));
    }
    for (i, ex) in grid.exclude.iter().enumerate() {
        if ex.0.is_empty() {
            return Err(Error::bad_input(format!(
                "{origin}: exclude[{i}]: empty; it would exclude every run"
            )));
        }
        for (k, _) in &ex.0 {
            if !key_exists(&defaults, k) {
                return Err(Error::bad_input(format!(
                    "{origin}: exclude[{i}]: `{k}` is not a settings key"
                )));
            }
        }
    }
    let axes: Vec<(&String, &Vec<Value>)> = grid
        .axes
        .0
        .iter()
        .map(|(k, v)| (k, v.as_array().expect("checked above")))
        .collect();
    let mut pre = Preflight {
        models: BTreeMap::new(),
    };
    let mut out = Vec::new();
    let mut seen: BTreeMap<String, Vec<(String, Value)>> = BTreeMap::new();
    let mut ex_used = vec![false; grid.exclude.len()];
    let mut digits = vec![0usize; axes.len()];
    for _ in 0..total {
        let assignment: Vec<(String, Value)> = axes
            .iter()
            .zip(&digits)
            .map(|((k, vals), &d)| ((*k).clone(), vals[d].clone()))
            .collect();
        // Next assignment: the last axis varies fastest.
        for a in (0..axes.len()).rev() {
            digits[a] += 1;
            if digits[a] < axes[a].1.len() {
                break;
            }
            digits[a] = 0;
        }
        let ctx = |e: Error| e.context(format!("{origin}: run {}", assignment_text(&assignment)));
        let ov: Vec<(&str, Value)> = assignment.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        let cfg = TrainConfig::resolve(Some((&base_text, &base_origin)), &ov).map_err(ctx)?;
        let resolved = serde_json::to_value(&cfg).map_err(|e| Error::internal(e.to_string()))?;
        let mut excluded = false;
        for (i, ex) in grid.exclude.iter().enumerate() {
            if ex
                .0
                .iter()
                .all(|(k, v)| value_at(&resolved, k).is_some_and(|r| json_eq(r, v)))
            {
                ex_used[i] = true;
                excluded = true;
            }
        }
        if excluded {
            continue;
        }
        pre.check(&cfg).map_err(ctx)?;
        let key = resolved.to_string();
        if let Some(other) = seen.get(&key) {
            return Err(Error::bad_input(format!(
                "{origin}: runs {} and {} have the same settings; make the axes differ or exclude one",
                assignment_text(other),
                assignment_text(&assignment)
            )));
        }
        seen.insert(key, assignment.clone());
        out.push(PlannedRun {
            index: out.len(),
            assignment,
            config: cfg,
        });
    }
    if let Some(i) = ex_used.iter().position(|u| !u) {
        return Err(Error::bad_input(format!(
            "{origin}: exclude[{i}] ({}) matches no run; remove it or fix its values",
            assignment_text(&grid.exclude[i].0)
        )));
    }
    if out.is_empty() {
        return Err(Error::bad_input(format!("{origin}: every run is excluded")));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_with(base: &str, axes: &str, extra: &str) -> String {
        format!(r#"{{"format": "psoc-sweep/1", "name": "t", "base": {base}, "axes": {axes}{extra}}}"#)
    }

    fn grid(axes: &str, extra: &str) -> String {
        grid_with(r#"{"env": "Pendulum-v1", "epochs": 2}"#, axes, extra)
    }

    fn runs(text: &str) -> Result<Vec<PlannedRun>> {
        expand(&parse(text, "g.json")?, "g.json")
    }

    #[test]
    fn product_in_axis_order_less_exclusions() {
        let r = runs(&grid_with(
            r#"{"env": "Pendulum-v1", "dropout_at": "input"}"#,
            r#"{"keep": [0.5, 0.8, 1.0], "seed": [1, 2]}"#,
            r#", "exclude": [{"keep": 1, "seed": 2}]"#,
        ))
        .unwrap();
        let got: Vec<(f64, u64)> = r.iter().map(|p| (p.config.keep, p.config.seed)).collect();
        assert_eq!(got, vec![(0.5, 1), (0.5, 2), (0.8, 1), (0.8, 2), (1.0, 1)]);
        assert_eq!(r[4].index, 4);
    }

    #[test]
    fn errors_name_the_key_and_the_value() {
        let cases = [
            (grid(r#"{"kep": [0.5]}"#, ""), "axis `kep`"),
            (grid(r#"{"keep": []}"#, ""), "axis `keep`: empty"),
            (grid(r#"{"keep": [0.5, 1.5]}"#, ""), "keep=1.5"),
            (grid(r#"{"ddpg.batch_size": [0]}"#, ""), "ddpg.batch_size=0"),
            (grid(r#"{"seed": [1, 1]}"#, ""), "same settings"),
            (
                grid(r#"{"seed": [1]}"#, r#", "exclude": [{"seed": 7}]"#),
                "exclude[0]",
            ),
            (grid(r#"{"env": ["Walker"]}"#, ""), "Walker"),
            (grid(r#"{"seed": [1]}"#, r#", "extra": 1"#), "extra"),
            (grid(r#"{"masks": ["hw:/nonexistent.json"]}"#, ""), "nonexistent"),
        ];
        for (text, want) in cases {
            let Err(e) = runs(&text) else {
                panic!("{text} should fail")
            };
            assert_eq!(e.exit_code(), 2, "{e}");
            assert!(e.message.contains(want), "`{want}` not in: {e}");
        }
    }

    #[test]
    fn a_pcmos_architecture_that_cannot_serve_keep_is_refused_at_plan_time() {
        let hw = concat!(env!("CARGO_MANIFEST_DIR"), "/hw-models/pcmos-sa1100.json");
        let text = grid_with(
            r#"{"env": "Pendulum-v1", "dropout_at": "input"}"#,
            &format!(r#"{{"keep": [0.8, 0.5], "masks": ["hw:{hw}"]}}"#),
            "",
        );
        let e = runs(&text).expect_err("PCMOS cannot reach p = 0.5");
        assert!(e.message.contains("keep=0.5"), "{e}");
    }
}
