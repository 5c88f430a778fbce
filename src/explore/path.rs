//! The states a source is measured on, and its perturbations of the actions there.
//!
//! # The states
//!
//! The clean policy (the float network, dropout off, no exploration noise) is rolled out for N
//! steps on the run's environment, the first reset seeded, later resets continuing the reset
//! stream as a run's do; an episode that ends (terminal or time limit) is followed by a reset.
//! Every source is measured on these same states, so differences between sources are the
//! masks' alone.
//!
//! # The perturbation
//!
//! At each state the source gives a fresh mask (its own stream, one mask per step, in step
//! order, as acting takes them), and the masked action is computed by the acting path itself
//! ([`Acting`] on the float host: [`crate::nn::Mlp::forward`] with the given mask, kept units
//! scaled by 1/keep). Both actions are clipped to [−1, 1] as acting clips (a no-op for DDPG's

use crate::error::{Error, Result};
use crate::mask::MaskSource;
use crate::nn::{Masks, Tape};
use crate::rl::ddpg::scale_action;
use crate::train::acting::{Acting, MaskPlan};
use crate::train::config::HostKind;
pub use crate::train::policy::{RunPolicy, load_policy};
use std::path::Path;

/// The actor of the run in `dir` ([`load_policy`]), which must have dropout: without it there
/// are no masks to measure.
pub fn load_run(dir: &Path) -> Result<RunPolicy> {
    let pol = load_policy(dir)?;
    if pol.positions.is_empty() || pol.cfg.keep.get() >= 1.0 {
        return Err(Error::bad_input(format!(
            "{}: fields `keep` = {} and `dropout_at` = `{}`: the run's actor has no dropout, so there are no \
             masks to measure; valid: keep in (0, 1) with dropout_at naming input or hidden layers",
            dir.join("config.json").display(),
            pol.cfg.keep,
            pol.cfg.dropout_at
        )));
    }
    Ok(pol)
}
/// The clean policy's path: the states every source is measured on.
#[derive(Debug, Clone)]
pub struct StatePath {
    /// Observations, N × obs_dim, row-major.
    pub obs: Vec<f64>,
    /// Clean actions clip(μ_clean(s_t)), N × action_dim, row-major.
    pub clean: Vec<f64>,
    /// Episodes as step ranges [start, end) covering 0 … N (the last may be cut by N).
    pub episodes: Vec<(usize, usize)>,
    /// Undiscounted returns of the episodes that ended inside the path.
    pub returns: Vec<f64>,
    pub obs_dim: usize,
    pub action_dim: usize,
}

impl StatePath {
    /// Steps N.
    pub fn len(&self) -> usize {
        self.obs.len() / self.obs_dim.max(1)
    }

    /// Whether the path has no steps.
    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }
}

fn check_finite(what: &str, t: usize, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::internal(format!(
            "{what} at step {t} is not finite: {v:?}"
        )))
    }
}

/// Roll out the clean policy (dropout off, no noise) for `steps` steps from reset seed
/// `seed` (see the module docs).
pub fn clean_path(policy: &RunPolicy, steps: usize, seed: u64) -> Result<StatePath> {
    let mut env = crate::env::make_task(&policy.cfg.env)?;
    let (od, ad) = (env.obs_dim(), env.action_dim());
    let (lo, hi) = {
        let (l, h) = env.action_bounds();
        (l.to_vec(), h.to_vec())
    };
    let mut tape = Tape::new();
    let mut a = vec![0.0; ad];
    let mut a_env = vec![0.0; ad];
    let mut path = StatePath {
        obs: Vec::with_capacity(steps * od),
        clean: Vec::with_capacity(steps * ad),
        episodes: Vec::new(),
        returns: Vec::new(),
        obs_dim: od,
        action_dim: ad,
    };
    let (mut obs, _) = env.reset(Some(seed));
    let (mut start, mut ret) = (0, 0.0);
    for t in 0..steps {
        policy.net.forward(&obs, &[], 1, Masks::Off, &mut tape)?;
        for (c, &m) in a.iter_mut().zip(tape.output()) {
            *c = m.clamp(-1.0, 1.0);
        }
        check_finite("clean action", t, &a)?;
        path.obs.extend_from_slice(&obs);
        path.clean.extend_from_slice(&a);
        scale_action(&a, &lo, &hi, &mut a_env);
        let s = env.step(&a_env)?;
        ret += s.reward;
        if s.terminated || s.truncated {
            path.episodes.push((start, t + 1));
            path.returns.push(ret);
            (start, ret) = (t + 1, 0.0);
            obs = env.reset(None).0;
        } else {
            obs = s.obs;
        }
    }
    if start < steps {
        path.episodes.push((start, steps));
    }
    Ok(path)
}

/// One column of N values per action dimension.
pub type Columns = Vec<Vec<f64>>;

/// Δa along `path` with masks from `source` (one fresh mask per step, in step order, the
/// acting path on the float host): one column of N values per action dimension, and the
/// source back (to continue a trace).
pub fn deltas(
    policy: &RunPolicy,
    plan: &MaskPlan,
    path: &StatePath,
    source: Box<dyn MaskSource>,
) -> Result<(Columns, Box<dyn MaskSource>)> {
    let mut cfg = policy.cfg.clone();
    cfg.host = Some(HostKind::Float);
    cfg.per_episode_masks = false;
    let mut acting = Acting::new(&cfg, &plan.model, &policy.net, Some(source), None, 0)?;
    let (od, ad) = (path.obs_dim, path.action_dim);
    let n = path.len();
    let mut cols = vec![Vec::with_capacity(n); ad];
    let mut out = vec![0.0; ad];
    let mut ep = path.episodes.iter().peekable();
    for t in 0..n {
        if ep.peek().is_some_and(|&&(s, _)| s == t) {
            acting.begin_episode();
            ep.next();
        }
        acting.act(&policy.net, &path.obs[t * od..(t + 1) * od], &mut out)?;
        check_finite("masked action", t, &out)?;
        for (d, col) in cols.iter_mut().enumerate() {
            col.push(out[d].clamp(-1.0, 1.0) - path.clean[t * ad + d]);
        }
    }
    let src = acting
        .into_parts()
        .0
        .ok_or_else(|| Error::internal("deltas: the acting path lost its mask source"))?;
    Ok((cols, src))
}
