//! What Hopper-v5 and HalfCheetah-v5 share — the part Gymnasium keeps in `MujocoEnv`: one
//! MuJoCo state, the episode clock, the seeded reset-noise stream, frame skipping, and the
//! forward velocity of a step. The tasks add their observation, reward and termination.

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::sim::Sim;
use super::task::{EpisodeClock, SimWarning, check_action, check_state, uniform};
use crate::error::{Error, Result};

/// The law of the velocity part of the reset noise (the position part is always uniform).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VelocityNoise {
    /// qvel0 + U[−scale, scale) (Hopper).
    Uniform,
    /// qvel0 + scale·N(0, 1) (HalfCheetah).
    Normal,
}

/// The shape a task needs of its model.
pub(crate) struct ModelNeeds {
    /// Gymnasium's name of the task, for messages.
    pub name: &'static str,
    /// Label of the built-in model file.
    pub builtin_label: &'static str,
    /// The built-in model (MJCF text).
    pub builtin_xml: &'static str,
    /// Fewest position coordinates the task reads.
    pub min_nq: usize,
    /// What the model must be, for the message ("a hopper").
    pub body: &'static str,
}

/// One step's physics: the x position (m) before and after, its velocity (m/s), and the
/// MuJoCo warning that cut the step short, if any.
pub(crate) struct Advance {
    pub x_after: f64,
    pub x_velocity: f64,
    pub warning: Option<SimWarning>,
}

/// One MuJoCo state stepped as Gymnasium's `MujocoEnv` does.
#[derive(Debug)]
pub(crate) struct MujocoCore {
    pub sim: Sim,
    rng: Xoshiro256PlusPlus,
    pub clock: EpisodeClock,
    /// Environment step, s (timestep × frame_skip).
    pub dt: f64,
    frame_skip: usize,
    /// Leading position coordinates left out of the observation (1: the x position).
    skip: usize,
    noisy_qpos: Vec<f64>,
    noisy_qvel: Vec<f64>,
}

impl MujocoCore {
    /// Load the model (the built-in one unless `xml_file`), check it has what the task reads.
    /// The reset-noise stream starts seeded with 0.
    pub fn new(
        needs: &ModelNeeds,
        xml_file: Option<&Path>,
        frame_skip: usize,
        max_episode_steps: usize,
        exclude_x: bool,
    ) -> Result<MujocoCore> {
        let sim = match xml_file {
            None => Sim::from_xml_str(needs.builtin_label, needs.builtin_xml)?,
            Some(path) => Sim::from_xml_file(path)?,
        };
        if sim.nq() < needs.min_nq || sim.nu() == 0 {
            return Err(Error::bad_input(format!(
                "{}: the model has nq = {}, nu = {}; {} needs nq >= {} and nu >= 1",
                needs.name,
                sim.nq(),
                sim.nu(),
                needs.body,
                needs.min_nq
            )));
        }
        // Gymnasium: dt = model.opt.timestep * frame_skip.
        let dt = sim.timestep_s() * frame_skip as f64;
        Ok(MujocoCore {
            clock: EpisodeClock::new(max_episode_steps),
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            noisy_qpos: vec![0.0; sim.nq()],
            noisy_qvel: vec![0.0; sim.nv()],
            skip: usize::from(exclude_x),
            frame_skip,
            sim,
            dt,
        })
    }

    /// Length of the observation: positions after the skipped ones, then every velocity.
    pub fn obs_dim(&self) -> usize {
        self.sim.nq() - self.skip + self.sim.nv()
    }

    /// The position coordinates that enter the observation.
    pub fn observed_qpos(&self) -> &[f64] {
        &self.sim.qpos()[self.skip..]
    }

    /// Start an episode from the initial state plus noise, drawn as Gymnasium does: all qpos
    /// noise U[−scale, scale) first, then all qvel noise by `velocity`.
    pub fn reset_noisy(&mut self, seed: Option<u64>, scale: f64, velocity: VelocityNoise) {
        if let Some(seed) = seed {
            self.rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        }
        for (q, &q0) in self.noisy_qpos.iter_mut().zip(self.sim.init_qpos()) {
            *q = q0 + uniform(&mut self.rng, -scale, scale);
        }
        for (v, &v0) in self.noisy_qvel.iter_mut().zip(self.sim.init_qvel()) {
            *v = match velocity {
                VelocityNoise::Uniform => v0 + uniform(&mut self.rng, -scale, scale),
                VelocityNoise::Normal => {
                    let n: f64 = self.rng.sample(StandardNormal);
                    v0 + scale * n
                }
            };
        }
        self.sim.set_state(&self.noisy_qpos, &self.noisy_qvel);
        self.clock.start();
    }

    /// Start an episode from exactly (qpos, qvel).
    pub fn reset_to(&mut self, name: &str, qpos: &[f64], qvel: &[f64]) -> Result<()> {
        check_state(name, qpos, qvel, self.sim.nq(), self.sim.nv())?;
        self.sim.set_state(qpos, qvel);
        self.clock.start();
        Ok(())
    }

    /// Apply `action` for `frame_skip` physics steps (after checking the episode runs and the
    /// action is valid) and measure the forward velocity.
    pub fn advance(&mut self, name: &str, action: &[f64]) -> Result<Advance> {
        self.clock.check_running(name)?;
        check_action(name, action, self.sim.nu())?;
        let x_before = self.sim.qpos()[0];
        let warning = self.sim.step(action, self.frame_skip).err();
        let x_after = self.sim.qpos()[0];
        if let Some(w) = &warning {
            eprintln!("psoc: {name}: step truncated by a MuJoCo warning: {w}");
        }
        Ok(Advance {
            x_after,
            x_velocity: (x_after - x_before) / self.dt,
            warning,
        })
    }
}

/// The [`super::Env`] methods every MuJoCo task answers from its `core: MujocoCore` field,
/// written once: expand inside `impl Env for Task { … }`.
macro_rules! env_accessors_from_core {
    () => {
        fn obs_dim(&self) -> usize {
            self.core.obs_dim()
        }

        fn action_dim(&self) -> usize {
            self.core.sim.nu()
        }

        fn action_bounds(&self) -> (&[f64], &[f64]) {
            (self.core.sim.ctrl_low(), self.core.sim.ctrl_high())
        }

        fn dt(&self) -> f64 {
            self.core.dt
        }

        fn max_episode_steps(&self) -> usize {
            self.core.clock.max_steps()
        }

        fn qpos(&self) -> &[f64] {
            self.core.sim.qpos()
        }

        fn qvel(&self) -> &[f64] {
            self.core.sim.qvel()
        }
    };
}
pub(crate) use env_accessors_from_core;
