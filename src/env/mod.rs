//! Reinforcement-learning environments: the [`Env`] trait, and (feature `mujoco`) Gymnasium's
//! Hopper-v5 and HalfCheetah-v5 replicated step for step on MuJoCo 3.17.0.
//!
//! The semantics follow Gymnasium 1.4.0's `MujocoEnv`, `HopperEnv` / `HalfCheetahEnv` (v5) and
//! the `TimeLimit` wrapper that `gymnasium.make` adds:
//! - reset: `mj_resetData`, set `qpos`/`qvel`, `mj_forward`;
//! - step: write the action into `ctrl` unclipped (MuJoCo clamps it to the control range
//!   itself), `mj_step` `frame_skip` times, then `mj_rnePostConstraint`; the reward and health
//!   checks read the state after the step; the control cost uses the raw, unclipped action;
//! - the episode is truncated once it has run `max_episode_steps` steps.
//!
//! What differs from Gymnasium, on purpose: the reset noise comes from our own seeded
//! xoshiro256++ stream (same distributions, different numbers); a wrong-length or non-finite
//! action is an error rather than a step; a MuJoCo warning during a step (bad qpos/qvel/qacc,
//! which make MuJoCo silently reset its state, or a full contact/constraint buffer) ends the
//! episode as truncated, with the reason in [`Step::warning`] and on stderr, and the
//! observation of the last good state instead of the silently reset one.
//!
//! All quantities are in MuJoCo's units for these models: metres, radians, seconds (`dt`,
//! `x_velocity` in m/s); rewards are dimensionless.
//!
//! * [`task`]: the [`Env`] trait, steps, infos and the argument checks every task shares;
//! * [`hopper`], [`half_cheetah`] (feature `mujoco`): the Gymnasium v5 tasks, over the shared
//!   MuJoCo core and its safe simulation wrapper [`sim`];
//! * [`point_mass`], [`pendulum`]: small built-in tasks (no MuJoCo) for the learning tests;
//! * [`registry`]: the tasks by name; [`id`]: a task's name, checked once ([`EnvId`]);
//! * [`replay`]: `psoc env rollout`'s replay of an action file from a state file.
//!
//! Offers the learners an environment by name. Depends only on the error type.

#[cfg(feature = "mujoco")]
mod core;
#[cfg(feature = "mujoco")]
pub mod half_cheetah;
#[cfg(feature = "mujoco")]
pub mod hopper;
pub mod id;
pub mod pendulum;
pub mod point_mass;
pub mod registry;
pub mod replay;
#[cfg(feature = "mujoco")]
pub mod sim;
pub mod task;

#[cfg(feature = "mujoco")]
pub use half_cheetah::{HalfCheetah, HalfCheetahParams};
#[cfg(feature = "mujoco")]
pub use hopper::{Hopper, HopperParams};
pub use id::EnvId;
pub use registry::{ENV_NAMES, TASKS, make, make_task};
pub use task::{DEFAULT_MAX_EPISODE_STEPS, Env, Info, SimWarning, Step, check_action, rollout};
