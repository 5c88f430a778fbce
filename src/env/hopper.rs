//! Gymnasium's Hopper-v5: a one-legged planar robot (torso, thigh, leg, foot; 3 hinge
//! actuators) rewarded for hopping forward (+x) while staying upright.
//!
//! Model `hopper.xml` from the gymnasium 1.4.0 wheel (timestep 0.002 s, RK4), 4 physics steps
//! per environment step (dt = 0.008 s). `qpos` = (x, z, torso angle, thigh, leg, foot joint
//! angles) in m and rad, `qvel` their rates; observation = `qpos[1..]` ++ `clip(qvel, ±10)`
//! (11 values; 12 with the x position kept).
//!
//! Reward = `forward_reward_weight`·x_velocity + `healthy_reward`·[healthy]
//! − `ctrl_cost_weight`·Σ action², with x_velocity = (x after − x before)/dt and the raw
//! (unclipped) action in the cost. Healthy, checked on the state after the step: every element
//! of `qpos[2..]` ++ `qvel` (velocities *unclipped*) strictly inside `healthy_state_range`,
//! z strictly inside `healthy_z_range`, the torso angle strictly inside `healthy_angle_range`.
//! An unhealthy state terminates the episode when `terminate_when_unhealthy`.

use std::path::PathBuf;

use super::core::{Advance, ModelNeeds, MujocoCore, VelocityNoise, env_accessors_from_core};
use super::sim::Sim;
use super::task::{Env, Info, Step, check_finite, check_range};
use crate::error::{Error, Result};

/// `hopper.xml` of gymnasium 1.4.0, verified by the set-up step's checksum.
pub const HOPPER_XML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/third_party/mujoco/model/hopper.xml"
));

const NAME: &str = "Hopper-v5";

/// Constructor parameters of Hopper-v5, named and defaulted as in Gymnasium.
#[derive(Debug, Clone, PartialEq)]
pub struct HopperParams {
    /// MJCF model file; `None` (default) = the bundled gymnasium 1.4.0 `hopper.xml`.
    pub xml_file: Option<PathBuf>,
    /// Physics steps per environment step (default 4). Must be ≥ 1.
    pub frame_skip: usize,
    /// Weight of the forward velocity (m/s) in the reward (default 1.0).
    pub forward_reward_weight: f64,
    /// Weight of Σ action² in the control cost (default 1e-3).
    pub ctrl_cost_weight: f64,
    /// Reward for every step that ends healthy (default 1.0).
    pub healthy_reward: f64,
    /// End the episode (terminated) when unhealthy (default true).
    pub terminate_when_unhealthy: bool,
    /// Open interval for every element of `qpos[2..]` ++ `qvel` (default (−100, 100)).
    pub healthy_state_range: (f64, f64),
    /// Open interval for the torso height z in m (default (0.7, +∞)).
    pub healthy_z_range: (f64, f64),
    /// Open interval for the torso angle in rad (default (−0.2, 0.2)).
    pub healthy_angle_range: (f64, f64),
    /// Half-width of the uniform reset noise on `qpos` and `qvel` (default 5e-3). Must be ≥ 0.
    pub reset_noise_scale: f64,
    /// Leave the x position out of the observation (default true).
    pub exclude_current_positions_from_observation: bool,
    /// Time limit in steps (default 1000, `gymnasium.make`'s). Must be ≥ 1.
    pub max_episode_steps: usize,
}

impl Default for HopperParams {
    fn default() -> Self {
        HopperParams {
            xml_file: None,
            frame_skip: 4,
            forward_reward_weight: 1.0,
            ctrl_cost_weight: 1e-3,
            healthy_reward: 1.0,
            terminate_when_unhealthy: true,
            healthy_state_range: (-100.0, 100.0),
            healthy_z_range: (0.7, f64::INFINITY),
            healthy_angle_range: (-0.2, 0.2),
            reset_noise_scale: 5e-3,
            exclude_current_positions_from_observation: true,
            max_episode_steps: super::task::DEFAULT_MAX_EPISODE_STEPS,
        }
    }
}

impl HopperParams {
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
        check_finite(NAME, "healthy_reward", self.healthy_reward)?;
        check_range(NAME, "healthy_state_range", self.healthy_state_range)?;
        check_range(NAME, "healthy_z_range", self.healthy_z_range)?;
        check_range(NAME, "healthy_angle_range", self.healthy_angle_range)?;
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

/// Hopper-v5 with one MuJoCo state and its own reset-noise stream.
#[derive(Debug)]
pub struct Hopper {
    params: HopperParams,
    core: MujocoCore,
}

impl Hopper {
    /// Build the environment. The reset-noise stream starts seeded with 0 (reseed it with
    /// `reset(Some(seed))`). No episode runs until `reset` or `reset_to`.
    pub fn new(params: HopperParams) -> Result<Hopper> {
        params.validate()?;
        let needs = ModelNeeds {
            name: NAME,
            builtin_label: "hopper.xml (gymnasium 1.4.0)",
            builtin_xml: HOPPER_XML,
            // The health check reads qpos[1] (z) and qpos[2] (angle).
            min_nq: 3,
            body: "a hopper",
        };
        let core = MujocoCore::new(
            &needs,
            params.xml_file.as_deref(),
            params.frame_skip,
            params.max_episode_steps,
            params.exclude_current_positions_from_observation,
        )?;
        Ok(Hopper { params, core })
    }

    /// The parameters this environment was built with.
    pub fn params(&self) -> &HopperParams {
        &self.params
    }

    /// The simulator (for inspection and benchmarks).
    pub fn sim(&self) -> &Sim {
        &self.core.sim
    }

    /// Whether the current state is healthy (strict inequalities, unclipped velocities).
    pub fn is_healthy(&self) -> bool {
        let p = &self.params;
        let (qpos, qvel) = (self.core.sim.qpos(), self.core.sim.qvel());
        let (z, angle) = (qpos[1], qpos[2]);
        let inside = |r: (f64, f64), x: f64| r.0 < x && x < r.1;
        qpos[2..]
            .iter()
            .chain(qvel)
            .all(|&s| inside(p.healthy_state_range, s))
            && inside(p.healthy_z_range, z)
            && inside(p.healthy_angle_range, angle)
    }

    fn observation(&self) -> Vec<f64> {
        let (qpos, qvel) = (self.core.observed_qpos(), self.core.sim.qvel());
        let mut obs = Vec::with_capacity(qpos.len() + qvel.len());
        obs.extend_from_slice(qpos);
        obs.extend(qvel.iter().map(|v| v.clamp(-10.0, 10.0)));
        obs
    }

    fn z_distance_from_origin(&self) -> f64 {
        self.core.sim.qpos()[1] - self.core.sim.init_qpos()[1]
    }

    fn reset_info(&self) -> Info {
        Info::new(vec![
            ("x_position", self.core.sim.qpos()[0]),
            ("z_distance_from_origin", self.z_distance_from_origin()),
        ])
    }
}

impl Env for Hopper {
    env_accessors_from_core!();

    fn name(&self) -> &'static str {
        NAME
    }

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f64>, Info) {
        // Gymnasium draws all qpos noise, then all qvel noise, each U[−scale, scale).
        self.core
            .reset_noisy(seed, self.params.reset_noise_scale, VelocityNoise::Uniform);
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
        let healthy = self.is_healthy();
        let forward_reward = p.forward_reward_weight * x_velocity;
        // Python's `bool * float`: 0.0·w when unhealthy (−0.0 for a negative weight).
        let healthy_reward = f64::from(u8::from(healthy)) * p.healthy_reward;
        let ctrl_cost = p.ctrl_cost_weight * action.iter().map(|a| a * a).sum::<f64>();
        let reward = (forward_reward + healthy_reward) - ctrl_cost;
        let terminated = !healthy && p.terminate_when_unhealthy;
        let info = Info::new(vec![
            ("x_position", x_after),
            ("z_distance_from_origin", self.z_distance_from_origin()),
            ("x_velocity", x_velocity),
            ("reward_forward", forward_reward),
            ("reward_ctrl", -ctrl_cost),
            ("reward_survive", healthy_reward),
        ]);
        let truncated = self.core.clock.tick(terminated, warning.is_some());
        Ok(Step {
            obs,
            reward,
            terminated,
            truncated,
            info,
            warning,
        })
    }
}
