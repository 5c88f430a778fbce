//! Gymnasium's HalfCheetah-v5: a planar two-legged "cheetah" (torso, back and front thigh,
//! shin, foot; 6 hinge actuators) rewarded for running forward (+x). It never terminates.
//!
//! Model `half_cheetah.xml` from the gymnasium 1.4.0 wheel (timestep 0.01 s, Euler), 5 physics
//! steps per environment step (dt = 0.05 s). `qpos` = (x, z, torso angle, six joint angles) in
//! m and rad, `qvel` their rates; observation = `qpos[1..]` ++ `qvel` (17 values, unclipped;
//! 18 with the x position kept).
//!
//! Reward = `forward_reward_weight`·x_velocity − `ctrl_cost_weight`·Σ action², with
//! x_velocity = (x after − x before)/dt and the raw (unclipped) action in the cost.

use std::path::PathBuf;

use super::core::{Advance, ModelNeeds, MujocoCore, VelocityNoise, env_accessors_from_core};
use super::sim::Sim;
use super::task::{Env, Info, Step, check_finite};
use crate::error::{Error, Result};

/// `half_cheetah.xml` of gymnasium 1.4.0, verified by the set-up step's checksum.
pub const HALF_CHEETAH_XML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/third_party/mujoco/model/half_cheetah.xml"
));

const NAME: &str = "HalfCheetah-v5";

/// Constructor parameters of HalfCheetah-v5, named and defaulted as in Gymnasium.
#[derive(Debug, Clone, PartialEq)]
pub struct HalfCheetahParams {
    /// MJCF model file; `None` (default) = the bundled gymnasium 1.4.0 `half_cheetah.xml`.
    pub xml_file: Option<PathBuf>,
    /// Physics steps per environment step (default 5). Must be ≥ 1.
    pub frame_skip: usize,
    /// Weight of the forward velocity (m/s) in the reward (default 1.0).
    pub forward_reward_weight: f64,
    /// Weight of Σ action² in the control cost (default 0.1).
    pub ctrl_cost_weight: f64,
    /// Scale of the reset noise (default 0.1): `qpos` gets U[−scale, scale), `qvel` gets
    /// scale·N(0, 1). Must be ≥ 0.
    pub reset_noise_scale: f64,
    /// Leave the x position out of the observation (default true).
    pub exclude_current_positions_from_observation: bool,
    /// Time limit in steps (default 1000, `gymnasium.make`'s). Must be ≥ 1.
    pub max_episode_steps: usize,
}

impl Default for HalfCheetahParams {
    fn default() -> Self {
        HalfCheetahParams {
            xml_file: None,
            frame_skip: 5,
            forward_reward_weight: 1.0,
            ctrl_cost_weight: 0.1,
            reset_noise_scale: 0.1,
            exclude_current_positions_from_observation: true,
            max_episode_steps: super::task::DEFAULT_MAX_EPISODE_STEPS,
        }
    }
}

impl HalfCheetahParams {
    /// Check every field; errors name the field, the value and the valid range.
    pub fn validate(&self) -> Result<()> {
        if self.frame_skip == 0 {
            return Err(Error::out_of_range(&format!("{NAME}.frame_skip"), 0, ">= 1"));
        }
        if self.max_episode_steps == 0 {
            return Err(Error::out_of_range(
                &format!("{NAME}.max_episode_steps"),
                0,
                ">= 1",
            ));
        }
        check_finite(NAME, "forward_reward_weight", self.forward_reward_weight)?;
        check_finite(NAME, "ctrl_cost_weight", self.ctrl_cost_weight)?;
        if !(self.reset_noise_scale.is_finite() && self.reset_noise_scale >= 0.0) {
            return Err(Error::out_of_range(
                &format!("{NAME}.reset_noise_scale"),
                self.reset_noise_scale,
                "a finite number >= 0",
            ));
        }
        Ok(())
    }
}

/// HalfCheetah-v5 with one MuJoCo state and its own reset-noise stream.
#[derive(Debug)]
pub struct HalfCheetah {
    params: HalfCheetahParams,
    core: MujocoCore,
}

impl HalfCheetah {
    /// Build the environment. The reset-noise stream starts seeded with 0 (reseed it with
    /// `reset(Some(seed))`). No episode runs until `reset` or `reset_to`.
    pub fn new(params: HalfCheetahParams) -> Result<HalfCheetah> {
        params.validate()?;
        let needs = ModelNeeds {
            name: NAME,
            builtin_label: "half_cheetah.xml (gymnasium 1.4.0)",
            builtin_xml: HALF_CHEETAH_XML,
            min_nq: 1,
            body: "a half cheetah",
        };
        let core = MujocoCore::new(
            &needs,
            params.xml_file.as_deref(),
            params.frame_skip,
            params.max_episode_steps,
            params.exclude_current_positions_from_observation,
        )?;
        Ok(HalfCheetah { params, core })
    }

    /// The parameters this environment was built with.
    pub fn params(&self) -> &HalfCheetahParams {
        &self.params
    }

    /// The simulator (for inspection and benchmarks).
    pub fn sim(&self) -> &Sim {
        &self.core.sim
    }

    fn observation(&self) -> Vec<f64> {
        let (qpos, qvel) = (self.core.observed_qpos(), self.core.sim.qvel());
        let mut obs = Vec::with_capacity(qpos.len() + qvel.len());
        obs.extend_from_slice(qpos);
        obs.extend_from_slice(qvel);
        obs
    }

    fn reset_info(&self) -> Info {
        Info::new(vec![("x_position", self.core.sim.qpos()[0])])
    }
}

impl Env for HalfCheetah {
    env_accessors_from_core!();

    fn name(&self) -> &'static str {
        NAME
    }

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f64>, Info) {
        // Gymnasium draws all qpos noise U[−scale, scale), then all qvel noise scale·N(0, 1).
        self.core
            .reset_noisy(seed, self.params.reset_noise_scale, VelocityNoise::Normal);
        (self.observation(), self.reset_info())
    }

    fn reset_to(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(Vec<f64>, Info)> {
        self.core.reset_to(NAME, qpos, qvel)?;
        Ok((self.observation(), self.reset_info()))
    }

    fn step(&mut self, action: &[f64]) -> Result<Step> {
        let Advance {
            x_after,
            x_velocity,
            warning,
        } = self.core.advance(NAME, action)?;
        let obs = self.observation();
        let p = &self.params;
        let forward_reward = p.forward_reward_weight * x_velocity;
        let ctrl_cost = p.ctrl_cost_weight * action.iter().map(|a| a * a).sum::<f64>();
        let reward = forward_reward - ctrl_cost;
        let info = Info::new(vec![
            ("x_position", x_after),
            ("x_velocity", x_velocity),
            ("reward_forward", forward_reward),
            ("reward_ctrl", -ctrl_cost),
        ]);
        let truncated = self.core.clock.tick(false, warning.is_some());
        Ok(Step {
            obs,
            reward,
            terminated: false,
            truncated,
            info,
            warning,
        })
    }
}
