//! `psoc env rollout`: replay an action sequence in a MuJoCo task from an exact state, for
//! checking the environments against Gymnasium (see `scripts/gym_reference.py`).

use std::path::PathBuf;

use clap::{Args as ClapArgs, Subcommand};

use psoc::env;
use psoc::error::Result;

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

pub fn run(cmd: &EnvCmd) -> Result<()> {
    let EnvCmd::Rollout(a) = cmd;
    let line = env::replay::rollout_to_file(&a.env.to_string(), &a.state, &a.actions, &a.out)?;
    eprintln!("{line}");
    Ok(())
}
