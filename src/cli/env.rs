//! `psoc env rollout`: replay an action sequence in a MuJoCo task from an exact state, for
//! checking the environments against Gymnasium (see `scripts/gym_reference.py`).

use std::fs;
use std::path::{Path, PathBuf};

use clap::{Args as ClapArgs, Subcommand};
use serde::{Deserialize, Serialize};

use psoc::env::{self, Step};
use psoc::error::{Error, Result};

/// Run the MuJoCo environments (Hopper-v5, HalfCheetah-v5).
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: EnvCmd,
}

#[derive(Debug, Subcommand)]
pub enum EnvCmd {
    /// Start from exactly STATE (no reset noise), apply ACTIONS in order, stop after the first
    /// terminated or truncated step, and write every step as JSON:
    /// `{"env": ..., "steps": [{"obs", "reward", "terminated", "truncated", "info"}]}`.
    Rollout(RolloutArgs),
}

#[derive(Debug, ClapArgs)]
pub struct RolloutArgs {
    /// Environment name: Hopper-v5 or HalfCheetah-v5 (Gymnasium defaults).
    #[arg(long)]
    pub env: String,
    /// JSON file `{"qpos": [...], "qvel": [...]}` with the starting state (lengths nq, nv).
    #[arg(long)]
    pub state: PathBuf,
    /// JSON file holding an array of actions, each an array of `action_dim` numbers. Values
    /// outside the control range are allowed (MuJoCo clamps them; the cost uses them raw).
    #[arg(long)]
    pub actions: PathBuf,
    /// Output JSON file (written atomically).
    #[arg(long)]
    pub out: PathBuf,
}

/// The starting state of a rollout.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    pub qpos: Vec<f64>,
    pub qvel: Vec<f64>,
}

/// What `psoc env rollout` writes.
#[derive(Debug, Serialize)]
pub struct Rollout<'a> {
    pub env: &'a str,
    pub steps: Vec<Step>,
}

pub fn run(args: &Args) -> Result<()> {
    match &args.cmd {
        EnvCmd::Rollout(a) => rollout_cmd(a),
    }
}

fn rollout_cmd(a: &RolloutArgs) -> Result<()> {
    let mut env = env::make(&a.env)?;
    let state: State = read_json(&a.state)?;
    let actions: Vec<Vec<f64>> = read_json(&a.actions)?;
    // Check every action before stepping, so a bad file fails whole instead of half-run.
    for (i, act) in actions.iter().enumerate() {
        env::check_action(env.name(), act, env.action_dim())
            .map_err(|e| e.context(format!("`[{i}]`")).in_file(&a.actions))?;
    }
    env.reset_to(&state.qpos, &state.qvel)
        .map_err(|e| e.in_file(&a.state))?;
    let steps = env::rollout(env.as_mut(), &actions)?;
    let doc = Rollout {
        env: env.name(),
        steps,
    };
    let mut text =
        serde_json::to_string(&doc).map_err(|e| Error::internal(format!("serialising the rollout: {e}")))?;
    text.push('\n');
    psoc::report::write_atomic(&a.out, text.as_bytes())?;
    eprintln!(
        "{}: {} steps of {} written",
        a.out.display(),
        doc.steps.len(),
        doc.env
    );
    Ok(())
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = fs::read_to_string(path).map_err(|e| Error::io_read(path, e))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let at = e.path().to_string();
        Error::bad_input(format!("`{at}`: {}", e.inner())).in_file(path)
    })
}
