//! `variant.json`: a run's settings as rllab's viskit reads them beside `progress.csv` — one flat
//! object of dotted keys (`ddpg.batch_size`, viskit's `flatten_dict` form), the run's name
//! `exp_name`, and, when the run runs on one, the architecture's name and the SHA-256 of its file
//! (`architecture.name`, `architecture.sha256`; config.json keeps the text). viskit splits a folder
//! of runs on the keys whose values differ, so every key holds one JSON type across runs: a
//! setting left to its default (`null` in config.json) is written resolved (`host`,
//! `evaluation.steps`) or, having no value of its own, left out (`hw` without a file: the
//! built-in architecture, which `architecture.*` names when it is used).

use super::config::TrainConfig;
use crate::error::{Error, Result};
use crate::mask::SourceSpec;
use serde_json::{Map, Value};

/// The file's name in a run folder.
pub const VARIANT: &str = "variant.json";

/// The architecture a run runs on: its `name` field and the SHA-256 of its file's text.
#[derive(Debug, Clone, Copy)]
pub struct Architecture<'a> {
    pub name: &'a str,
    pub sha256: &'a str,
}

/// Whether the run's acting path uses its architecture: hardware masks, or the fixed-point host
/// (whose section of the file, or of the built-in model, runs the actor).
pub fn uses_architecture(cfg: &TrainConfig) -> bool {
    matches!(cfg.mask_spec(), SourceSpec::Hw(_)) || cfg.host_kind() == super::config::HostKind::Fixed
}

fn flatten(prefix: &str, v: &Value, out: &mut Map<String, Value>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}

/// The variant of a run of `cfg` named `exp_name`; `arch` when [`uses_architecture`].
pub fn variant(cfg: &TrainConfig, exp_name: &str, arch: Option<Architecture>) -> Result<Value> {
    let settings = serde_json::to_value(cfg).map_err(|e| Error::internal(e.to_string()))?;
    let mut flat = Map::new();
    flatten("", &settings, &mut flat);
    flat.insert(
        "host".into(),
        serde_json::to_value(cfg.host_kind()).map_err(|e| Error::internal(e.to_string()))?,
    );
    flat.insert("evaluation.steps".into(), Value::from(cfg.eval_steps()));
    flat.retain(|_, v| !v.is_null());
    flat.insert("exp_name".into(), Value::from(exp_name));
    if let Some(a) = arch {
        flat.insert("architecture.name".into(), Value::from(a.name));
        flat.insert("architecture.sha256".into(), Value::from(a.sha256));
    }
    Ok(Value::Object(flat))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_flat_resolved_and_named() {
        let cfg = TrainConfig::resolve(
            None,
            &[
                ("seed", serde_json::json!(7)),
                ("algo", serde_json::json!("trpo")),
            ],
        )
        .unwrap();
        let v = variant(&cfg, "seed-7", None).unwrap();
        let m = v.as_object().unwrap();
        assert_eq!(m["exp_name"], "seed-7");
        assert_eq!(m["seed"], 7);
        assert_eq!(m["trpo.batch_size"], 5000);
        assert_eq!(m["ddpg.ou.theta"], 0.15);
        // Defaults written resolved, a missing file left out, no nested object, no null.
        assert_eq!(m["host"], "float");
        assert_eq!(m["evaluation.steps"], 0);
        assert!(!m.contains_key("hw") && !m.contains_key("architecture.name"));
        assert!(m.values().all(|x| !x.is_object() && !x.is_null()));
        assert!(!uses_architecture(&cfg));
        let hw = TrainConfig::resolve(None, &[("masks", serde_json::json!("hw:x.json"))]).unwrap();
        assert!(uses_architecture(&hw));
        let a = Architecture {
            name: "pcmos-x",
            sha256: "ab",
        };
        let v = variant(&hw, "sweep_0003", Some(a)).unwrap();
        assert_eq!(v["host"], "fixed");
        assert_eq!(v["evaluation.steps"], 10000);
        assert_eq!(v["architecture.name"], "pcmos-x");
        assert_eq!(v["architecture.sha256"], "ab");
    }
}
