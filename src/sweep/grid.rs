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
use crate::mask::SourceSpec;
use crate::quality::PlanAlpha;
use crate::train::{TRAIN_ENVS, TrainConfig};
use serde::de::{Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;

/// One `AXIS=VALUE` of a control setting, trimmed.
pub fn axis_value(kv: &str) -> Result<(String, String)> {
    kv.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| Error::bad_input(format!("`{kv}` is not AXIS=VALUE")))
}

/// The format tag of a grid file.
pub const FORMAT: &str = "psoc-sweep/1";

pub use super::seeds::{MAX_SEEDS, SPENDING, Seeds, check_seeds, json_eq, value_text};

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
    /// Settings keys and the values each takes, in file order (the runs are their product).
    #[serde(default)]
    pub axes: Ordered,
    /// Instead of `axes`: the settings themselves, each naming the same keys in the same order.
    #[serde(default)]
    pub settings: Vec<Ordered>,
    /// Assignments to leave out.
    #[serde(default)]
    pub exclude: Vec<Ordered>,
    /// How the grid's comparisons are decided, and its seeds when they are planned by looks.
    #[serde(default)]
    pub decision: Option<Decision>,
    /// The questions as families of comparisons, paired seeds, the control's allocation, looks
    /// (`super::design`); instead of `decision`.
    #[serde(default)]
    pub design: Option<super::design::Design>,
    /// Every run also writes TensorBoard events (`psoc train --tensorboard`). An option of the
    /// grid, not a setting: it changes no result, so no run's settings hold it.
    #[serde(default)]
    pub tensorboard: bool,
}

/// A grid's decision design (`docs/sweeps.md`, "Decisions"): the primary metric, the
/// control, the equivalence margin, and the seeds, taken in looks. Fixed in the grid file
/// before any run, so that no choice is made after seeing which way it turns the answer.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Decision {
    /// The progress.csv column the metric scores. Default `AverageReturn`.
    #[serde(default = "default_column")]
    pub column: String,
    /// The primary metric (`final:K`, `auc`, `auc-half`); the verdicts come from it.
    pub metric: super::metric::Metric,
    /// The control setting, as axis values (every other setting is compared with it).
    pub control: serde_json::Map<String, Value>,
    /// The equivalence margin ±δ, in the metric's units (> 0).
    pub delta: f64,
    /// The family-wise significance level over all the grid's tests. Default 0.05.
    #[serde(default = "default_alpha")]
    pub alpha: PlanAlpha,
    /// The power the seeds were planned for (reported beside each verdict). Default 0.8.
    #[serde(default = "default_power")]
    pub power: f64,
    /// The seeds, planned by looks.
    pub seeds: Seeds,
}

fn default_column() -> String {
    crate::train::column::AVERAGE_RETURN.into()
}
fn default_alpha() -> PlanAlpha {
    PlanAlpha::constant(0.05)
}
fn default_power() -> f64 {
    0.8
}
impl Decision {
    /// The control setting as (axis, value text) pairs, as `--control` gives them.
    pub fn control_text(&self) -> Vec<(String, String)> {
        self.control
            .iter()
            .map(|(k, v)| (k.clone(), value_text(v)))
            .collect()
    }

    /// Check the ranges; errors name the field as `decision.<field>` in `origin`.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let ctx = |e: Error| e.context(origin.to_string());
        if !(self.delta.is_finite() && self.delta > 0.0) {
            return Err(ctx(Error::out_of_range(
                "decision.delta",
                self.delta,
                "> 0, finite",
            )));
        }
        if !(self.power > 0.0 && self.power < 1.0) {
            return Err(ctx(Error::out_of_range("decision.power", self.power, "(0, 1)")));
        }
        if self.control.is_empty() {
            return Err(ctx(Error::bad_input(
                "field `decision.control`: empty; name the control's axis values, e.g. {\"keep\": 1}",
            )));
        }
        check_seeds(&self.seeds, "decision").map_err(ctx)?;
        Ok(())
    }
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
    if !g.settings.is_empty() {
        if !g.axes.0.is_empty() {
            return Err(Error::bad_input(format!(
                "{origin}: fields `axes` and `settings`: give one of them, not both"
            )));
        }
        let keys = |o: &Ordered| o.0.iter().map(|(k, _)| k.clone()).collect::<Vec<_>>();
        let first = keys(&g.settings[0]);
        if first.is_empty() {
            return Err(Error::bad_input(format!("{origin}: field `settings[0]`: empty")));
        }
        if let Some(i) = g.settings.iter().position(|o| keys(o) != first) {
            return Err(Error::bad_input(format!(
                "{origin}: field `settings[{i}]`: names keys {:?}; valid: the keys of settings[0] in its order, {first:?}",
                keys(&g.settings[i])
            )));
        }
    }
    if g.decision.is_some() && g.design.is_some() {
        return Err(Error::bad_input(format!(
            "{origin}: fields `decision` and `design`: give one of them, not both"
        )));
    }
    if let Some(d) = &g.decision {
        d.validate(origin)?;
    }
    if let Some(d) = &g.design {
        d.validate(origin)?;
    }
    if g.decision.is_some() || g.design.is_some() {
        if g.axis_keys().iter().filter(|k| *k == "seed").count() > 1 {
            return Err(Error::bad_input(format!(
                "{origin}: axis `seed`: a grid with `decision` or `design` takes its seeds from its `seeds`; remove the axis"
            )));
        }
    } else if g.axes.0.is_empty() && g.settings.is_empty() {
        return Err(Error::bad_input(format!(
            "{origin}: field `axes`: no axis; give at least one, e.g. \"seed\": [1, 2, 3]"
        )));
    }
    Ok(g)
}

impl Grid {
    /// The axes the runs are the product of: the file's, and with a `decision`, the seeds
    /// it plans as a last axis `seed`. (A grid of `settings` has no product: empty.)
    pub fn effective_axes(&self) -> Ordered {
        let mut a = self.axes.clone();
        if let Some(d) = &self.decision {
            a.0.push((
                "seed".into(),
                Value::Array(d.seeds.values().into_iter().map(Value::from).collect()),
            ));
        }
        a
    }

    /// The keys of every run's assignment, in order: the axes' (or the settings'), and
    /// `seed` last for a grid with a `decision` or a `design`.
    pub fn axis_keys(&self) -> Vec<String> {
        let mut k: Vec<String> = match self.settings.first() {
            Some(s) => s.0.iter().map(|(k, _)| k.clone()).collect(),
            None => self.axes.0.iter().map(|(k, _)| k.clone()).collect(),
        };
        if self.decision.is_some() || self.design.is_some() {
            k.push("seed".into());
        }
        k
    }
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
        let positions = cfg
            .dropout_at
            .positions(cfg.actor_hidden().len())
            .map_err(|e| e.context("field `dropout_at`"))?;
        let spec = cfg.mask_spec();
        let file = match &spec {
            SourceSpec::Hw(p) => Some(p.clone()),
            SourceSpec::Trace { path: p, .. } => {
                if !p.is_file() {
                    return Err(Error::bad_input(format!(
                        "field `masks`: trace file {} does not exist",
                        p.display()
                    )));
                }
                cfg.hw.clone()
            }
            SourceSpec::Ideal => cfg.hw.clone(),
        };
        if let Some(f) = file {
            let m = self
                .models
                .entry(f.clone())
                .or_insert_with(|| HwModel::load(&f).map_err(|e| e.message));
            let m = m.as_ref().map_err(|e| Error::bad_input(e.clone()))?;
            if matches!(spec, SourceSpec::Hw(_)) && !positions.is_empty() && cfg.keep.get() < 1.0 {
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
    let all_axes = grid.effective_axes();
    let mut total: usize = 1;
    for (k, vals) in &all_axes.0 {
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
    let axes: Vec<(&String, &Vec<Value>)> = all_axes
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
    for (i, st) in grid.settings.iter().enumerate() {
        for (k, _) in &st.0 {
            if !key_exists(&defaults, k) || k == "seed" {
                return Err(Error::bad_input(format!(
                    "{origin}: settings[{i}]: `{k}` is not a settings key; valid: the keys of `psoc train --config` (dotted for nested ones), seed excluded"
                )));
            }
        }
    }
    let mut assignments: Vec<Vec<(String, Value)>> = if grid.settings.is_empty() {
        let mut digits = vec![0usize; axes.len()];
        let mut v = Vec::with_capacity(total);
        for _ in 0..total {
            v.push(
                axes.iter()
                    .zip(&digits)
                    .map(|((k, vals), &d)| ((*k).clone(), vals[d].clone()))
                    .collect(),
            );
            // Next assignment: the last axis varies fastest.
            for a in (0..axes.len()).rev() {
                digits[a] += 1;
                if digits[a] < axes[a].1.len() {
                    break;
                }
                digits[a] = 0;
            }
        }
        v
    } else {
        grid.settings.iter().map(|s| s.0.clone()).collect()
    };
    if let Some(d) = &grid.design {
        // Each setting runs its own number of seeds: the control its allocation's multiple.
        let r = d.resolve(&assignments, origin)?;
        let seeds = assignments
            .iter()
            .enumerate()
            .map(|(i, a)| (a, r.seeds_of(i, d.seeds.n_max)))
            .collect::<Vec<_>>();
        if seeds.iter().map(|(_, n)| n).sum::<usize>() > MAX_RUNS {
            return Err(Error::bad_input(format!(
                "{origin}: `design` plans more than {MAX_RUNS} runs"
            )));
        }
        assignments = seeds
            .into_iter()
            .flat_map(|(a, n)| {
                (0..n as u64).map(move |k| {
                    let mut a = a.clone();
                    a.push(("seed".into(), Value::from(d.seeds.first.wrapping_add(k))));
                    a
                })
            })
            .collect();
    }
    for assignment in assignments {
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
    if let Some(d) = &grid.decision {
        check_control(d, &out, origin)?;
    }
    Ok(out)
}

/// The decision's control must name axes and match the runs of exactly one setting.
fn check_control(d: &Decision, runs: &[PlannedRun], origin: &str) -> Result<()> {
    let mut hits: Vec<String> = Vec::new();
    for r in runs {
        let matches = d.control.iter().all(|(k, v)| {
            r.assignment
                .iter()
                .any(|(a, x)| a == k && a != "seed" && json_eq(x, v))
        });
        if matches {
            let label = assignment_text(
                &r.assignment
                    .iter()
                    .filter(|(k, _)| k != "seed")
                    .cloned()
                    .collect::<Vec<_>>(),
            );
            if !hits.contains(&label) {
                hits.push(label);
            }
        }
    }
    let spec = Value::Object(d.control.clone());
    match hits.len() {
        1 => Ok(()),
        0 => Err(Error::bad_input(format!(
            "{origin}: field `decision.control`: {spec} matches no setting; name axis values of one setting"
        ))),
        _ => Err(Error::bad_input(format!(
            "{origin}: field `decision.control`: {spec} matches {} settings ({}); name more axes",
            hits.len(),
            hits.join("; ")
        ))),
    }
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
        let got: Vec<(f64, u64)> = r.iter().map(|p| (p.config.keep.get(), p.config.seed)).collect();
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

    fn decision(seeds: &str, extra: &str) -> String {
        grid_with(
            r#"{"env": "Pendulum-v1", "dropout_at": "input"}"#,
            r#"{"keep": [0.8, 1.0]}"#,
            &format!(
                r#", "decision": {{"metric": "auc", "control": {{"keep": 1}}, "delta": 10, "seeds": {seeds}{extra}}}"#
            ),
        )
    }

    #[test]
    fn a_decision_plans_its_seeds_by_looks() {
        let r = runs(&decision(
            r#"{"first": 101, "n0": 3, "step": 2, "n_max": 6, "spending": "obrien-fleming"}"#,
            "",
        ))
        .unwrap();
        let got: Vec<(f64, u64)> = r.iter().map(|p| (p.config.keep.get(), p.config.seed)).collect();
        assert_eq!(got.len(), 12);
        assert_eq!(
            got[..6].iter().map(|x| x.1).collect::<Vec<_>>(),
            vec![101, 102, 103, 104, 105, 106]
        );
        let g = parse(
            &decision(
                r#"{"first": 101, "n0": 3, "step": 2, "n_max": 6, "spending": "pocock"}"#,
                "",
            ),
            "g",
        )
        .unwrap();
        let s = &g.decision.unwrap().seeds;
        // Looks at 3, 5, 6 seeds; ranks 0-2 in look 0, 3-4 in look 1, 5 in look 2.
        assert_eq!(s.looks(), 3);
        assert_eq!((s.n_at(0), s.n_at(1), s.n_at(2)), (3, 5, 6));
        assert_eq!(
            (0..6).map(|r| s.look_of(r)).collect::<Vec<_>>(),
            vec![0, 0, 0, 1, 1, 2]
        );
    }

    #[test]
    fn bad_decisions_name_the_field() {
        let ok = r#"{"first": 1, "n0": 3, "step": 2, "n_max": 6, "spending": "pocock"}"#;
        let cases = [
            (
                grid_with(
                    r#"{"env": "Pendulum-v1"}"#,
                    r#"{"keep": [1.0]}"#,
                    r#", "decision": {"control": {"keep": 1}, "delta": 10, "seeds": {"first": 1, "n0": 3, "n_max": 3}}"#,
                ),
                "metric",
            ),
            (
                decision(ok, "").replace(r#""delta": 10"#, r#""delta": 0"#),
                "decision.delta",
            ),
            (
                decision(ok, "").replace(r#""delta": 10"#, r#""delta": -3"#),
                "decision.delta",
            ),
            (
                decision(
                    r#"{"first": 1, "n0": 6, "step": 2, "n_max": 4, "spending": "pocock"}"#,
                    "",
                ),
                "decision.seeds.n_max",
            ),
            (
                decision(
                    r#"{"first": 1, "n0": 3, "step": 2, "n_max": 6, "spending": "haybittle"}"#,
                    "",
                ),
                "haybittle",
            ),
            (
                decision(r#"{"first": 1, "n0": 3, "step": 2, "n_max": 6}"#, ""),
                "spending",
            ),
            (
                decision(ok, "").replace(r#"{"keep": 1}"#, r#"{"keep": 0.5}"#),
                "matches no setting",
            ),
            (
                decision(ok, "").replace(r#""metric": "auc""#, r#""metric": "median""#),
                "median",
            ),
            (
                decision(ok, "").replace(r#""keep": [0.8, 1.0]"#, r#""keep": [0.8, 1.0], "seed": [1]"#),
                "axis `seed`",
            ),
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
