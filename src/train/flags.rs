//! The command-line names of a run's settings: one table that says, for every key of
//! `config.json`'s `settings`, the flag that sets it and how the flag's text becomes the key's
//! JSON value. `psoc train` builds its flags from this table and turns their values into the
//! overrides of [`super::config::TrainConfig::resolve`], so a setting added to `TrainConfig`
//! needs one row here (a test fails until it has one) and nothing in the CLI.

/// How a flag's text becomes a setting's JSON value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlagValue {
    /// A string, as given.
    Text,
    /// A file path (a string in JSON).
    Path,
    /// A non-negative integer.
    Count,
    /// A real number.
    Number,
    /// No value: present means `true`.
    Switch,
    /// `true` or `false`.
    Bool,
    /// `on` (true) or `off` (false).
    OnOff,
    /// Comma-separated non-negative integers (layer widths), a JSON array.
    Widths,
    /// Comma-separated seeds: one run per seed, each with its own `seed`.
    Seeds,
}

/// One flag of `psoc train` and the settings it sets.
#[derive(Debug, Clone, Copy)]
pub struct SettingFlag {
    /// The long flag without its dashes (`batch-size`).
    pub flag: &'static str,
    /// The dotted settings keys it sets (`ddpg.batch_size`); more than one when a value is
    /// shared by both algorithms (the discount).
    pub keys: &'static [&'static str],
    pub value: FlagValue,
    /// What the setting means, for `--help` (the keys are appended in brackets).
    pub help: &'static str,
}

const fn f(
    flag: &'static str,
    keys: &'static [&'static str],
    value: FlagValue,
    help: &'static str,
) -> SettingFlag {
    SettingFlag {
        flag,
        keys,
        value,
        help,
    }
}

use FlagValue::*;

/// Every setting's flag, in the order `--help` lists them. The defaults and their sources are
/// the structs' (`TrainConfig`, `DdpgParams`, `TrpoParams`, `Evaluation`); `docs/training.md`
/// tabulates them.
pub const SETTING_FLAGS: &[SettingFlag] = &[
    f("algo", &["algo"], Text, "ddpg | trpo"),
    f(
        "env",
        &["env"],
        Text,
        "Hopper-v5 | HalfCheetah-v5 | PointMass | Pendulum-v1",
    ),
    f(
        "seed",
        &["seed"],
        Seeds,
        "Seed, or a comma list of seeds (one run each)",
    ),
    f(
        "epochs",
        &["epochs"],
        Count,
        "Epochs (DDPG: epoch_length steps; TRPO: iterations)",
    ),
    f("keep", &["keep"], Number, "Keep probability of dropout (0, 1]"),
    f(
        "dropout-at",
        &["dropout_at"],
        Text,
        "none | input | hidden1 | hidden2, comma-separated",
    ),
    f("masks", &["masks"], Text, "ideal | hw:FILE | trace:FILE"),
    f(
        "host",
        &["host"],
        Text,
        "fixed | float (default fixed with hw: masks)",
    ),
    f(
        "hw",
        &["hw"],
        Path,
        "Architecture whose host section runs a fixed-point actor with non-hw masks",
    ),
    f(
        "per-episode-masks",
        &["per_episode_masks"],
        Switch,
        "One mask per episode instead of one per step",
    ),
    f(
        "requantize-every",
        &["requantize_every"],
        Count,
        "Re-quantize the host actor every N DDPG updates (0 = epoch starts)",
    ),
    f(
        "checkpoint-every",
        &["checkpoint_every"],
        Count,
        "Checkpoint every N epochs",
    ),
    f(
        "policy-hidden-sizes",
        &["ddpg.policy_hidden_sizes"],
        Widths,
        "DDPG actor hidden sizes, e.g. 32,32",
    ),
    f(
        "qf-hidden-sizes",
        &["ddpg.qf_hidden_sizes"],
        Widths,
        "DDPG critic hidden sizes",
    ),
    f("batch-size", &["ddpg.batch_size"], Count, "DDPG minibatch size"),
    f(
        "epoch-length",
        &["ddpg.epoch_length"],
        Count,
        "DDPG environment steps per epoch",
    ),
    f(
        "min-pool-size",
        &["ddpg.min_pool_size"],
        Count,
        "DDPG replay size before learning starts",
    ),
    f(
        "replay-pool-size",
        &["ddpg.replay_pool_size"],
        Count,
        "DDPG replay capacity",
    ),
    f(
        "discount",
        &["ddpg.discount", "trpo.discount"],
        Number,
        "Discount γ of DDPG and TRPO",
    ),
    f(
        "soft-target-tau",
        &["ddpg.soft_target_tau"],
        Number,
        "DDPG target-network rate τ",
    ),
    f(
        "qf-learning-rate",
        &["ddpg.qf_learning_rate"],
        Number,
        "DDPG critic Adam step",
    ),
    f(
        "policy-learning-rate",
        &["ddpg.policy_learning_rate"],
        Number,
        "DDPG actor Adam step",
    ),
    f(
        "qf-weight-decay",
        &["ddpg.qf_weight_decay"],
        Number,
        "DDPG critic L2 weight decay",
    ),
    f(
        "policy-weight-decay",
        &["ddpg.policy_weight_decay"],
        Number,
        "DDPG actor L2 weight decay",
    ),
    f(
        "n-updates-per-sample",
        &["ddpg.n_updates_per_sample"],
        Count,
        "DDPG updates per environment step",
    ),
    f(
        "scale-reward",
        &["ddpg.scale_reward"],
        Number,
        "DDPG reward scale",
    ),
    f(
        "grad-clip-norm",
        &["ddpg.grad_clip_norm"],
        Number,
        "DDPG gradient-norm clip (0 = none)",
    ),
    f(
        "ou",
        &["ddpg.ou_noise"],
        OnOff,
        "DDPG exploration noise: on | off",
    ),
    f("ou-theta", &["ddpg.ou.theta"], Number, "Ornstein–Uhlenbeck θ"),
    f("ou-sigma", &["ddpg.ou.sigma"], Number, "Ornstein–Uhlenbeck σ"),
    f("ou-mu", &["ddpg.ou.mu"], Number, "Ornstein–Uhlenbeck μ"),
    f("ou-dt", &["ddpg.ou.dt"], Number, "Ornstein–Uhlenbeck time step"),
    f(
        "eval-samples",
        &["ddpg.eval_samples"],
        Count,
        "Evaluation steps per epoch (0 = none)",
    ),
    f(
        "eval-every",
        &["evaluation.every"],
        Count,
        "Evaluate after every k-th epoch (0 = none of these)",
    ),
    f(
        "eval-last",
        &["evaluation.last"],
        Count,
        "Also evaluate after each of the last m epochs",
    ),
    f(
        "eval-episodes",
        &["evaluation.episodes"],
        Count,
        "Whole episodes per evaluation (0 = until --eval-steps)",
    ),
    f(
        "eval-steps",
        &["evaluation.steps"],
        Count,
        "Whole episodes until at least this many steps per evaluation",
    ),
    f(
        "trpo-hidden-sizes",
        &["trpo.hidden_sizes"],
        Widths,
        "TRPO mean-network hidden sizes",
    ),
    f(
        "trpo-batch-size",
        &["trpo.batch_size"],
        Count,
        "TRPO steps per iteration",
    ),
    f("gae-lambda", &["trpo.gae_lambda"], Number, "GAE λ"),
    f("step-size", &["trpo.step_size"], Number, "Max mean KL δ"),
    f(
        "cg-iters",
        &["trpo.cg_iters"],
        Count,
        "Conjugate-gradient iterations",
    ),
    f("reg-coeff", &["trpo.reg_coeff"], Number, "CG damping"),
    f(
        "backtrack-ratio",
        &["trpo.backtrack_ratio"],
        Number,
        "Line-search shrink factor",
    ),
    f(
        "max-backtracks",
        &["trpo.max_backtracks"],
        Count,
        "Line-search steps at most",
    ),
    f(
        "init-std",
        &["trpo.init_std"],
        Number,
        "Initial policy standard deviation",
    ),
    f(
        "center-adv",
        &["trpo.center_adv"],
        Bool,
        "true | false: centre the advantages",
    ),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::config::TrainConfig;
    use serde_json::Value;
    use std::collections::BTreeMap;

    fn leaves(v: &Value, prefix: &str, out: &mut BTreeMap<String, Value>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(x, &p, out);
                }
            }
            _ => {
                out.insert(prefix.to_string(), v.clone());
            }
        }
    }

    /// Every key of the settings has exactly one flag, every flag's keys exist, and the
    /// flag's kind of value fits the key's default (a count is an integer, a switch a bool…).
    #[test]
    fn every_setting_has_one_flag_of_its_type() {
        let mut keys = BTreeMap::new();
        leaves(
            &serde_json::to_value(TrainConfig::default()).unwrap(),
            "",
            &mut keys,
        );
        let mut covered: BTreeMap<&str, &str> = BTreeMap::new();
        for fl in SETTING_FLAGS {
            for k in fl.keys {
                assert!(covered.insert(k, fl.flag).is_none(), "{k} has two flags");
                let d = keys
                    .get(*k)
                    .unwrap_or_else(|| panic!("--{}: no setting `{k}`", fl.flag));
                let fits = match fl.value {
                    Text | Path => d.is_string() || d.is_null(),
                    Count | Seeds => d.is_u64() || d.is_null(),
                    Number => d.is_f64(),
                    Switch | Bool | OnOff => d.is_boolean(),
                    Widths => d.as_array().is_some_and(|a| a.iter().all(Value::is_u64)),
                };
                assert!(fits, "--{}: {:?} does not fit `{k}` = {d}", fl.flag, fl.value);
            }
        }
        let missing: Vec<&String> = keys
            .keys()
            .filter(|k| !covered.contains_key(k.as_str()))
            .collect();
        assert!(missing.is_empty(), "settings without a flag: {missing:?}");
        let mut names: Vec<&str> = SETTING_FLAGS.iter().map(|f| f.flag).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), SETTING_FLAGS.len(), "a flag name is used twice");
    }
}
