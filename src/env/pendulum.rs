//! Gymnasium's `Pendulum-v1`, a second built-in task that needs no MuJoCo: swing a pendulum
//! up and hold it upright with a bounded torque.
//!
//! State: angle θ (rad, 0 = upright) and angular velocity θ̇ (rad/s). Action: torque
//! u ∈ [−2, 2] N·m (clipped). With g = 10 m/s², m = 1 kg, l = 1 m, dt = 0.05 s:
//! `θ̇ ← clip(θ̇ + (3g/(2l)·sin θ + 3/(m l²)·u)·dt, ±8)`, `θ ← θ + θ̇·dt`. Reward before the
//! step: `−(norm(θ)² + 0.1·θ̇² + 0.001·u²)` with norm(θ) the angle wrapped to [−π, π).
//! Observation `[cos θ, sin θ, θ̇]`. Episodes start at θ ~ U(±π), θ̇ ~ U(±1), never
//! terminate and are truncated after 200 steps. As in Gymnasium, except that the reset
//! noise comes from our seeded xoshiro256++ stream.

use super::task::{Env, EpisodeClock, Info, Step, check_action, check_state, uniform};
use crate::error::Result;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// The task's name, as `--env` spells it.
pub const NAME: &str = "Pendulum-v1";

/// The pendulum (see the module docs).
#[derive(Debug, Clone)]
pub struct Pendulum {
    th: f64,
    thdot: f64,
    q: [f64; 1],
    v: [f64; 1],
    low: [f64; 1],
    high: [f64; 1],
    rng: Xoshiro256PlusPlus,
    clock: EpisodeClock,
}

impl Pendulum {
    /// A pendulum with Gymnasium's defaults; `seed` seeds the reset noise.
    pub fn new(seed: u64) -> Pendulum {
        Pendulum {
            th: 0.0,
            thdot: 0.0,
            q: [0.0],
            v: [0.0],
            low: [-2.0],
            high: [2.0],
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            clock: EpisodeClock::new(200),
        }
    }

    fn obs(&mut self) -> Vec<f64> {
        self.q = [self.th];
        self.v = [self.thdot];
        vec![self.th.cos(), self.th.sin(), self.thdot]
    }
}

fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Env for Pendulum {
    fn name(&self) -> &'static str {
        NAME
    }

    fn obs_dim(&self) -> usize {
        3
    }

    fn action_dim(&self) -> usize {
        1
    }

    fn action_bounds(&self) -> (&[f64], &[f64]) {
        (&self.low, &self.high)
    }

    fn dt(&self) -> f64 {
        0.05
    }

    fn max_episode_steps(&self) -> usize {
        self.clock.max_steps()
    }

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f64>, Info) {
        if let Some(s) = seed {
            self.rng = Xoshiro256PlusPlus::seed_from_u64(s);
        }
        self.th = uniform(&mut self.rng, -PI, PI);
        self.thdot = uniform(&mut self.rng, -1.0, 1.0);
        self.clock.start();
        (self.obs(), Info::default())
    }

    fn reset_to(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(Vec<f64>, Info)> {
        check_state(NAME, qpos, qvel, 1, 1)?;
        self.th = qpos[0];
        self.thdot = qvel[0];
        self.clock.start();
        Ok((self.obs(), Info::default()))
    }

    fn step(&mut self, action: &[f64]) -> Result<Step> {
        check_action(NAME, action, 1)?;
        self.clock.check_running(NAME)?;
        let u = action[0].clamp(-2.0, 2.0);
        let cost = angle_normalize(self.th).powi(2) + 0.1 * self.thdot * self.thdot + 0.001 * u * u;
        let (g, m, l, dt) = (10.0, 1.0, 1.0, 0.05);
        self.thdot = (self.thdot + (3.0 * g / (2.0 * l) * self.th.sin() + 3.0 / (m * l * l) * u) * dt)
            .clamp(-8.0, 8.0);
        self.th += self.thdot * dt;
        let truncated = self.clock.tick(false, false);
        Ok(Step {
            obs: self.obs(),
            reward: -cost,
            terminated: false,
            truncated,
            info: Info::default(),
            warning: None,
        })
    }

    fn qpos(&self) -> &[f64] {
        &self.q
    }

    fn qvel(&self) -> &[f64] {
        &self.v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_the_gymnasium_formulas() {
        let mut p = Pendulum::new(0);
        p.reset_to(&[0.5], &[1.0]).unwrap();
        let s = p.step(&[3.0]).unwrap(); // clipped to 2
        let thdot: f64 = 1.0 + (15.0 * 0.5f64.sin() + 3.0 * 2.0) * 0.05;
        let th = 0.5 + thdot * 0.05;
        assert!((s.obs[2] - thdot).abs() < 1e-12 && (s.obs[0] - th.cos()).abs() < 1e-12);
        assert!((s.reward + (0.25 + 0.1 + 0.004)).abs() < 1e-12, "{}", s.reward);
        assert!((angle_normalize(3.5 * PI) + 0.5 * PI).abs() < 1e-12);
        let mut q = Pendulum::new(0);
        q.reset(Some(3));
        for t in 1..=200 {
            assert_eq!(q.step(&[0.0]).unwrap().truncated, t == 200);
        }
    }
}
