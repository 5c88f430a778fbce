//! `psoc env rollout`: replay an action sequence in a MuJoCo task from an exact state, for
//! checking the environments against Gymnasium (see `scripts/gym_reference.py`).

use std::path::PathBuf;

use clap::{Args as ClapArgs, Subcommand};

use psoc::env;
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
    pub env: psoc::env::EnvId,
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

fn rollout_cmd(a: &RolloutArgs) -> Result<()> {
    let doc = env::replay::rollout_files(&a.env.to_string(), &a.state, &a.actions)?;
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

pub fn run(args: &Args) -> Result<()> {
    match &args.cmd {
        EnvCmd::Rollout(a) => rollout_cmd(a),
    }
}
