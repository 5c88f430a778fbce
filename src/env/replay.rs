//! `psoc env rollout`'s job: an action sequence replayed in a task from an exact state, both
//! read from JSON files, for checking the environments against Gymnasium
//! (`scripts/gym_reference.py`). Errors name the file and the JSON path.

use super::task::{Step, check_action, rollout};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::Path;

/// The starting state of a rollout: generalized positions and velocities (lengths nq, nv).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    pub qpos: Vec<f64>,
    pub qvel: Vec<f64>,
}

/// What `psoc env rollout` writes: the task and every step taken.
#[derive(Debug, Serialize)]
pub struct Rollout {
    pub env: &'static str,
    pub steps: Vec<Step>,
}

/// Start the MuJoCo task `env` (Gymnasium's defaults) from exactly the state in `state` (no
/// reset noise), apply the actions in `actions` in order (every one checked before the first
/// step, so a bad file fails whole), stopping after the first terminated or truncated step.
pub fn rollout_files(env: &str, state: &Path, actions: &Path) -> Result<Rollout> {
    let mut e = super::registry::make(env)?;
    let st: State = read_json(state)?;
    let acts: Vec<Vec<f64>> = read_json(actions)?;
    for (i, act) in acts.iter().enumerate() {
        check_action(e.name(), act, e.action_dim())
            .map_err(|err| err.context(format!("`[{i}]`")).in_file(actions))?;
    }
    e.reset_to(&st.qpos, &st.qvel).map_err(|err| err.in_file(state))?;
    let steps = rollout(e.as_mut(), &acts)?;
    Ok(Rollout { env: e.name(), steps })
}

/// [`rollout_files`], the rollout written as JSON (one line) into `out`; returns the line to
/// report.
pub fn rollout_to_file(env: &str, state: &Path, actions: &Path, out: &Path) -> Result<String> {
    let doc = rollout_files(env, state, actions)?;
    let mut text =
        serde_json::to_string(&doc).map_err(|e| Error::internal(format!("serialising the rollout: {e}")))?;
    text.push('\n');
    crate::report::write_atomic(out, text.as_bytes())?;
    Ok(format!(
        "{}: {} steps of {} written",
        out.display(),
        doc.steps.len(),
        doc.env
    ))
}

/// A JSON file as `T`; errors name the file and the JSON path.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = fs::read_to_string(path).map_err(|e| Error::io_read(path, e))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let at = e.path().to_string();
        Error::bad_input(format!("`{at}`: {}", e.inner())).in_file(path)
    })
}
