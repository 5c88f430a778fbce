//! A finished run's policy: `policy.json` loaded and checked against the run's `config.json`,
//! for the tools that use a trained actor outside its run (`psoc explore`, `psoc eval`).

use super::config::{Algo, TrainConfig};
use crate::error::{Error, Result};
use crate::nn::{Dropout, Mlp, MlpSpec};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// `policy.json` as [`super::run`] writes it.
#[derive(Debug, Deserialize)]
struct PolicyFile {
    algo: Algo,
    env: String,
    #[serde(default)]
    epochs: usize,
    layers: Vec<PolicyLayer>,
    dropout: Option<PolicyDropout>,
    params: Vec<f64>,
}

#[derive(Debug, Deserialize)]
struct PolicyLayer {
    n_in: usize,
    n_out: usize,
    activation: String,
}

#[derive(Debug, Deserialize)]
struct PolicyDropout {
    keep: f64,
    positions: Vec<usize>,
}

/// The float actor a run saved, with the settings it was trained under.
#[derive(Debug, Clone)]
pub struct RunPolicy {
    /// The run folder.
    pub dir: PathBuf,
    /// The run's settings (`config.json`, resolved as `psoc train` resolves it).
    pub cfg: TrainConfig,
    /// The actor (DDPG) or the mean network (TRPO), with the run's dropout configured.
    pub net: Mlp,
    /// Dropout positions (0 = input, k = hidden layer k).
    pub positions: Vec<usize>,
    /// Epochs the run had finished when it wrote `policy.json`.
    pub epochs: usize,
}

/// Load the actor of the run in `dir`: `config.json` (read as `psoc epp actor --from-run` and
/// `psoc train --config` read it) and `policy.json` (checked against it: environment,
/// algorithm, layer shapes and activations, parameter count, dropout). The network carries the
/// run's dropout when the run had one. Errors name the file, the field and the value.
pub fn load_policy(dir: &Path) -> Result<RunPolicy> {
    let cp = dir.join("config.json");
    let text = std::fs::read_to_string(&cp).map_err(|e| Error::io_read(&cp, e))?;
    let cfg = TrainConfig::resolve(Some((&text, &cp.display().to_string())), &[])?;
    let pp = dir.join("policy.json");
    let ptext = std::fs::read_to_string(&pp).map_err(|e| {
        Error::bad_input(format!(
            "{}: cannot read: {e} (a run writes its final actor there when it ends; is {} a finished run?)",
            pp.display(),
            dir.display()
        ))
    })?;
    let mut de = serde_json::Deserializer::from_str(&ptext);
    let pol: PolicyFile = serde_path_to_error::deserialize(&mut de)
        .map_err(|e| Error::bad_input(format!("{}: field `{}`: {}", pp.display(), e.path(), e.inner())))?;
    let mismatch = |field: &str, got: String, want: String| {
        Error::bad_input(format!(
            "{}: field `{field}`: value {got} does not match {}'s {want}",
            pp.display(),
            cp.display()
        ))
    };
    if cfg.env != pol.env {
        return Err(mismatch(
            "env",
            format!("`{}`", pol.env),
            format!("env `{}`", cfg.env),
        ));
    }
    if pol.algo != cfg.algo {
        return Err(mismatch(
            "algo",
            format!("{:?}", pol.algo).to_lowercase(),
            format!("algo {:?}", cfg.algo).to_lowercase(),
        ));
    }
    let env =
        crate::env::make_task(&cfg.env).map_err(|e| e.context(format!("{}: field `env`", cp.display())))?;
    let hidden = cfg.actor_hidden().to_vec();
    let positions = cfg
        .dropout_at
        .positions(hidden.len())
        .map_err(|e| e.context(format!("{}: field `dropout_at`", cp.display())))?;
    // As a run decides it (`train::run`): no positions, or keep 1, is no dropout.
    let has_dropout = !positions.is_empty() && cfg.keep.get() < 1.0;
    let spec = match cfg.algo {
        Algo::Ddpg => MlpSpec::ddpg_actor(env.obs_dim(), &hidden, env.action_dim()),
        Algo::Trpo => MlpSpec::trpo_mean(env.obs_dim(), &hidden, env.action_dim()),
    };
    let mut net = Mlp::new(&spec, 0)?;
    if pol.layers.len() != net.layers().len() {
        return Err(mismatch(
            "layers",
            format!("of {} layers", pol.layers.len()),
            format!(
                "network of {} layers (hidden sizes {hidden:?})",
                net.layers().len()
            ),
        ));
    }
    for (k, (l, s)) in pol.layers.iter().zip(net.layers()).enumerate() {
        let act = format!("{:?}", s.activation).to_lowercase();
        if l.n_in != s.n_in || l.n_out != s.n_out || l.activation != act {
            return Err(mismatch(
                &format!("layers[{k}]"),
                format!("{} → {} {}", l.n_in, l.n_out, l.activation),
                format!(
                    "layer {} → {} {act} (env `{}`, hidden sizes {hidden:?})",
                    s.n_in, s.n_out, cfg.env
                ),
            ));
        }
    }
    if pol.params.len() != net.n_params() {
        return Err(mismatch(
            "params",
            format!("of length {}", pol.params.len()),
            format!("network of {} parameters", net.n_params()),
        ));
    }
    if let Some(i) = pol.params.iter().position(|v| !v.is_finite()) {
        return Err(Error::bad_input(format!(
            "{}: field `params[{i}]`: value {} is not finite",
            pp.display(),
            pol.params[i]
        )));
    }
    net.set_params(&pol.params)?;
    let want = if has_dropout {
        format!("keep {} at {positions:?}", cfg.keep)
    } else {
        "no dropout".to_string()
    };
    match (&pol.dropout, has_dropout) {
        (Some(d), true) if d.keep == cfg.keep.get() && d.positions == positions => {}
        (None, false) => {}
        (Some(d), _) => {
            return Err(mismatch(
                "dropout",
                format!("keep {} at {:?}", d.keep, d.positions),
                want,
            ));
        }
        (None, true) => return Err(mismatch("dropout", "null".into(), want)),
    }
    if has_dropout {
        net.set_dropout(Some(Dropout::new(cfg.keep, &positions)?))?;
    }
    Ok(RunPolicy {
        dir: dir.to_path_buf(),
        cfg,
        net,
        positions,
        epochs: pol.epochs,
    })
}
