//! The settings of a training run: one struct, serialisable, with rllab's defaults.
//!
//! Settings are resolved in three layers: the defaults below, then a `--config FILE.json`
//! (any subset of the same keys, nested as in `config.json`), then command-line flags. The
//! merge works on JSON values and the result is deserialised once, so an unknown key or a
//! wrong type names its JSON path (`ddpg.batch_size`) and the file it came from.

use crate::env::EnvId;
use crate::error::{Error, Result};
use crate::hw::KeepP;
use crate::mask::SourceSpec;
use crate::nn::DropoutAt;
use crate::rl::ddpg::DdpgParams;
use crate::rl::trpo::TrpoParams;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::PathBuf;

/// The learning algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    Ddpg,
    Trpo,
}

/// Where the actor runs when acting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HostKind {
    /// The quantized copy on the fixed-point host MLP (`crate::host::FixedMlp`), accounted.
    Fixed,
    /// The learner's float network.
    Float,
}

/// Every setting of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// `ddpg` or `trpo`. Default ddpg.
    pub algo: Algo,
    /// Environment: `Hopper-v5`, `HalfCheetah-v5` (feature `mujoco`) or `PointMass`.
    pub env: EnvId,
    /// Seed of everything random in the run. Default 0.
    pub seed: u64,
    /// Epochs (DDPG: `ddpg.epoch_length` steps each; TRPO: iterations). Default 100.
    pub epochs: usize,
    /// Keep probability of dropout, (0, 1]. Default 1 (no dropout).
    pub keep: KeepP,
    /// Dropout positions: `none` or a comma list of `input`, `hidden1`, `hidden2`, ….
    pub dropout_at: DropoutAt,
    /// Mask source: `ideal`, `hw:FILE` (the coprocessor of an architecture) or
    /// `trace:FILE` (a recorded `.psmask` trace). Default ideal.
    pub masks: SourceSpec,
    /// Acting path: `fixed` or `float`. Default: fixed with `hw:` masks, float otherwise.
    pub host: Option<HostKind>,
    /// Architecture file whose host section runs the fixed-point actor when the masks are
    /// not `hw:` (default: the built-in model). Ignored with `hw:` masks (their file is used).
    pub hw: Option<PathBuf>,
    /// One mask per episode instead of a fresh mask per acting step. Default false.
    pub per_episode_masks: bool,
    /// Re-quantize the host's actor after every this many learner updates (DDPG) and at
    /// every iteration (TRPO); 0 = only at epoch ends. Default 1000 (once per DDPG epoch).
    pub requantize_every: usize,
    /// Write a checkpoint every this many epochs (≥ 1). Default 1.
    pub checkpoint_every: usize,
    /// DDPG hyper-parameters.
    pub ddpg: DdpgParams,
    /// TRPO hyper-parameters.
    pub trpo: TrpoParams,
    /// When the learned policy is evaluated, and on how many steps or episodes.
    pub evaluation: Evaluation,
}

/// The evaluation protocol: which epochs end with an evaluation of the learned policy
/// (deterministic: no exploration noise, dropout off, the float network), and its size.
///
/// The defaults are rllab's protocol, under which the paper's curves were drawn: DDPG
/// evaluates after every epoch on whole paths until at least `ddpg.eval_samples` (10,000)
/// steps; TRPO does not evaluate (its `AverageReturn` is the sampled paths', with dropout on).
/// A cheaper protocol evaluates fewer epochs (`every`, `last`) or fewer episodes (`episodes`):
/// `docs/POWER.md` chose one on the committed runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Evaluation {
    /// Evaluate after epochs k, 2k, 3k, … (counted from 1); 0 = none of these. Default 1.
    pub every: usize,
    /// Also evaluate after each of the last m epochs of the run. Default 0.
    pub last: usize,
    /// Exactly this many whole episodes per evaluation (0 = whole episodes until `steps`).
    /// Default 0.
    pub episodes: usize,
    /// Whole episodes until at least this many steps (0 = no evaluation). Default: DDPG
    /// `ddpg.eval_samples` (rllab's name, 10,000), TRPO 0. Ignored when `episodes` > 0.
    pub steps: Option<usize>,
}

impl Default for Evaluation {
    fn default() -> Self {
        Evaluation {
            every: 1,
            last: 0,
            episodes: 0,
            steps: None,
        }
    }
}

/// Largest `evaluation.episodes` and `evaluation.steps` (a guard against a typo that makes
/// one evaluation outlast the run by orders of magnitude).
pub const MAX_EVAL: usize = 100_000_000;

/// What one evaluation takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvalSize {
    /// No evaluation.
    None,
    /// Exactly this many whole episodes.
    Episodes(usize),
    /// Whole episodes until at least this many steps.
    MinSteps(usize),
}

impl Evaluation {
    /// Whether the epoch numbered `epoch` (from 1) of a run of `epochs` ends with an
    /// evaluation.
    pub fn evaluates(&self, epoch: usize, epochs: usize) -> bool {
        (self.every > 0 && epoch.is_multiple_of(self.every)) || epoch + self.last > epochs
    }

    /// Check ranges; errors name the field as `evaluation.<field>`.
    pub fn validate(&self) -> Result<()> {
        if self.episodes > MAX_EVAL {
            return Err(Error::out_of_range(
                "evaluation.episodes",
                self.episodes,
                &format!("[0, {MAX_EVAL}]"),
            ));
        }
        if let Some(s) = self.steps.filter(|&s| s > MAX_EVAL) {
            return Err(Error::out_of_range(
                "evaluation.steps",
                s,
                &format!("[0, {MAX_EVAL}]"),
            ));
        }
        Ok(())
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            algo: Algo::Ddpg,
            env: EnvId::HOPPER,
            seed: 0,
            epochs: 100,
            keep: KeepP::ONE,
            dropout_at: DropoutAt::NONE,
            masks: SourceSpec::Ideal,
            host: None,
            hw: None,
            per_episode_masks: false,
            requantize_every: 1000,
            checkpoint_every: 1,
            ddpg: DdpgParams::default(),
            trpo: TrpoParams::default(),
            evaluation: Evaluation::default(),
        }
    }
}

impl TrainConfig {
    /// Resolve from defaults, an optional config file's JSON text (named `origin` in
    /// errors) and overrides as (JSON path, value) pairs.
    pub fn resolve(file: Option<(&str, &str)>, overrides: &[(&str, Value)]) -> Result<TrainConfig> {
        let mut v =
            serde_json::to_value(TrainConfig::default()).map_err(|e| Error::internal(e.to_string()))?;
        let mut origin = "defaults".to_string();
        if let Some((text, name)) = file {
            let f: Value = serde_json::from_str(text)
                .map_err(|e| Error::bad_input(format!("{name}: not valid JSON: {e}")))?;
            // A config.json written by `psoc train` nests the settings under "settings".
            let f = match f {
                Value::Object(mut m) if m.contains_key("settings") && m.contains_key("program") => {
                    m.remove("settings").unwrap()
                }
                other => other,
            };
            merge(&mut v, f);
            origin = name.to_string();
        }
        for (path, val) in overrides {
            set_path(&mut v, path, val.clone());
        }
        let cfg: TrainConfig = serde_path_to_error::deserialize(v).map_err(|e| {
            Error::bad_input(format!(
                "{origin} (or command-line flags): field `{}`: {}",
                e.path(),
                e.inner()
            ))
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Check the settings that the parameter structs do not check themselves.
    pub fn validate(&self) -> Result<()> {
        if self.epochs > 1_000_000 {
            return Err(Error::out_of_range("epochs", self.epochs, "[0, 1000000]"));
        }
        if self.checkpoint_every == 0 {
            return Err(Error::out_of_range("checkpoint_every", 0, ">= 1"));
        }
        self.evaluation.validate()?;
        self.ddpg.validate()?;
        self.trpo.validate()
    }

    /// Mask source setting.
    pub fn mask_spec(&self) -> SourceSpec {
        self.masks.clone()
    }

    /// The acting path after defaults: fixed with hardware masks, float otherwise.
    pub fn host_kind(&self) -> HostKind {
        self.host.unwrap_or(match self.mask_spec() {
            SourceSpec::Hw(_) => HostKind::Fixed,
            _ => HostKind::Float,
        })
    }

    /// `evaluation.steps` after the algorithm's default (DDPG `ddpg.eval_samples`, TRPO 0).
    pub fn eval_steps(&self) -> usize {
        self.evaluation.steps.unwrap_or(match self.algo {
            Algo::Ddpg => self.ddpg.eval_samples,
            Algo::Trpo => 0,
        })
    }

    /// What one evaluation takes, after the algorithm's default.
    pub fn eval_size(&self) -> EvalSize {
        let e = &self.evaluation;
        let steps = self.eval_steps();
        if e.episodes > 0 {
            EvalSize::Episodes(e.episodes)
        } else if steps > 0 {
            EvalSize::MinSteps(steps)
        } else {
            EvalSize::None
        }
    }

    /// What the evaluation after the epoch numbered `epoch` (from 1) takes.
    pub fn eval_at(&self, epoch: usize) -> EvalSize {
        if self.evaluation.evaluates(epoch, self.epochs) {
            self.eval_size()
        } else {
            EvalSize::None
        }
    }

    /// Hidden widths of the acting network.
    pub fn actor_hidden(&self) -> &[usize] {
        match self.algo {
            Algo::Ddpg => &self.ddpg.policy_hidden_sizes,
            Algo::Trpo => &self.trpo.hidden_sizes,
        }
    }
}

fn merge(dst: &mut Value, src: Value) {
    match (dst, src) {
        (Value::Object(d), Value::Object(s)) => {
            for (k, v) in s {
                match d.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(slot, v),
                    _ => {
                        d.insert(k, v);
                    }
                }
            }
        }
        (d, s) => *d = s,
    }
}

fn set_path(v: &mut Value, path: &str, val: Value) {
    let mut cur = v;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, p) in parts.iter().enumerate() {
        if !cur.is_object() {
            *cur = Value::Object(Default::default());
        }
        let m = cur.as_object_mut().unwrap();
        if i + 1 == parts.len() {
            m.insert((*p).to_string(), val);
            return;
        }
        cur = m
            .entry((*p).to_string())
            .or_insert(Value::Object(Default::default()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn layers_merge_and_errors_name_the_path() {
        let c = TrainConfig::resolve(
            Some((r#"{"seed": 3, "ddpg": {"batch_size": 64}}"#, "c.json")),
            &[("ddpg.discount", json!(0.9))],
        )
        .unwrap();
        assert_eq!(
            (c.seed, c.ddpg.batch_size, c.ddpg.discount, c.ddpg.epoch_length),
            (3, 64, 0.9, 1000)
        );
        let e = TrainConfig::resolve(Some((r#"{"ddpg": {"batch_sise": 64}}"#, "c.json")), &[]).unwrap_err();
        assert!(
            e.message.contains("c.json") && e.message.contains("batch_sise"),
            "{e}"
        );
        let e = TrainConfig::resolve(None, &[("ddpg.discount", json!(1.5))]).unwrap_err();
        assert!(
            e.message.contains("ddpg.discount") && e.message.contains("1.5"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
        let e = TrainConfig::resolve(None, &[("masks", json!("hardware"))]).unwrap_err();
        assert!(e.message.contains("hw:FILE"), "{e}");
        let c = TrainConfig::resolve(None, &[("masks", json!("hw:x.json"))]).unwrap();
        assert_eq!(c.host_kind(), HostKind::Fixed);
        assert_eq!(TrainConfig::default().host_kind(), HostKind::Float);
    }
}
