//! A small built-in continuous-control task that needs no MuJoCo: a point mass on a plane,
//! pushed by a bounded force towards the origin.
//!
//! State: position `q` (m) and velocity `v` (m/s) in 2-D. An action `a ∈ [−1, 1]²` is a
//! force per unit mass (m/s²), clipped to its bounds; with step `dt` the dynamics are
//! semi-implicit Euler, `v ← v + a·dt`, `q ← q + v·dt`. The reward of a step is
//! `−‖q‖ − 0.1·‖a‖²` after the step (distance in m, dimensionless weight). Episodes start
//! at `q ~ U(±1)²`, `v = 0`, never terminate, and are truncated after `max_episode_steps`.
//!
//! It is the crate's quick learning check: a random policy earns about −40 over 50 steps,
//! one that drives the mass to the origin and holds it there about −12. Observations are
//! `[q, v]` (4 values).

use super::task::{Env, EpisodeClock, Info, Step, check_action, check_state, uniform};
use crate::error::{Error, Result};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Parameters of [`PointMass`].
#[derive(Debug, Clone, PartialEq)]
pub struct PointMassParams {
    /// Duration of one step, s. Default 0.1.
    pub dt: f64,
    /// Steps after which an episode is truncated. Default 50.
    pub max_episode_steps: usize,
    /// Half-width of the uniform initial position, m. Default 1.
    pub init_range_m: f64,
    /// Seed of the reset-noise stream. Default 0.
    pub seed: u64,
}

impl Default for PointMassParams {
    fn default() -> Self {
        PointMassParams {
            dt: 0.1,
            max_episode_steps: 50,
            init_range_m: 1.0,
            seed: 0,
        }
    }
}

/// The point-mass task (see the module docs).
#[derive(Debug, Clone)]
pub struct PointMass {
    params: PointMassParams,
    q: [f64; 2],
    v: [f64; 2],
    low: [f64; 2],
    high: [f64; 2],
    rng: Xoshiro256PlusPlus,
    clock: EpisodeClock,
}

/// The task's name, as `--env` spells it.
pub const NAME: &str = "PointMass";

impl PointMass {
    /// A point mass with these parameters (validated: `dt` and the range positive and finite,
    /// at least one step per episode).
    pub fn new(params: PointMassParams) -> Result<PointMass> {
        if !(params.dt.is_finite() && params.dt > 0.0) {
            return Err(Error::out_of_range(
                "PointMass.dt",
                params.dt,
                "a finite number > 0 (s)",
            ));
        }
        if !(params.init_range_m.is_finite() && params.init_range_m >= 0.0) {
            return Err(Error::out_of_range(
                "PointMass.init_range_m",
                params.init_range_m,
                "a finite number >= 0 (m)",
            ));
        }
        if params.max_episode_steps == 0 {
            return Err(Error::out_of_range("PointMass.max_episode_steps", 0, ">= 1"));
        }
        Ok(PointMass {
            rng: Xoshiro256PlusPlus::seed_from_u64(params.seed),
            clock: EpisodeClock::new(params.max_episode_steps),
            params,
            q: [0.0; 2],
            v: [0.0; 2],
            low: [-1.0; 2],
            high: [1.0; 2],
        })
    }

    fn obs(&self) -> Vec<f64> {
        vec![self.q[0], self.q[1], self.v[0], self.v[1]]
    }
}

impl Env for PointMass {
    fn name(&self) -> &'static str {
        NAME
    }

    fn obs_dim(&self) -> usize {
        4
    }

    fn action_dim(&self) -> usize {
        2
    }

    fn action_bounds(&self) -> (&[f64], &[f64]) {
        (&self.low, &self.high)
    }

    fn dt(&self) -> f64 {
        self.params.dt
    }

    fn max_episode_steps(&self) -> usize {
        self.clock.max_steps()
    }

    fn reset(&mut self, seed: Option<u64>) -> (Vec<f64>, Info) {
        if let Some(s) = seed {
            self.rng = Xoshiro256PlusPlus::seed_from_u64(s);
        }
        let r = self.params.init_range_m;
        for q in &mut self.q {
            *q = uniform(&mut self.rng, -r, r);
        }
        self.v = [0.0; 2];
        self.clock.start();
        (self.obs(), Info::default())
    }

    fn reset_to(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(Vec<f64>, Info)> {
        check_state(NAME, qpos, qvel, 2, 2)?;
        self.q.copy_from_slice(qpos);
        self.v.copy_from_slice(qvel);
        self.clock.start();
        Ok((self.obs(), Info::default()))
    }

    fn step(&mut self, action: &[f64]) -> Result<Step> {
        check_action(NAME, action, 2)?;
        self.clock.check_running(NAME)?;
        let mut ctrl = 0.0;
        for i in 0..2 {
            let a = action[i].clamp(self.low[i], self.high[i]);
            ctrl += a * a;
            self.v[i] += a * self.params.dt;
            self.q[i] += self.v[i] * self.params.dt;
        }
        let dist = self.q[0].hypot(self.q[1]);
        let truncated = self.clock.tick(false, false);
        Ok(Step {
            obs: self.obs(),
            reward: -dist - 0.1 * ctrl,
            terminated: false,
            truncated,
            info: Info::new(vec![("distance_m", dist)]),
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
    fn same_seed_same_episode_and_time_limit_truncates() {
        let mut a = PointMass::new(PointMassParams::default()).unwrap();
        let mut b = a.clone();
        assert_eq!(a.reset(Some(7)), b.reset(Some(7)));
        for t in 1..=50 {
            let sa = a.step(&[0.3, -2.0]).unwrap();
            let sb = b.step(&[0.3, -2.0]).unwrap();
            assert_eq!(sa, sb);
            assert!(!sa.terminated);
            assert_eq!(sa.truncated, t == 50, "step {t}");
        }
        assert!(
            a.step(&[0.0, 0.0]).is_err(),
            "stepping a finished episode is an error"
        );
    }

    #[test]
    fn dynamics_and_reward_follow_the_docs() {
        let mut e = PointMass::new(PointMassParams::default()).unwrap();
        e.reset_to(&[1.0, 0.0], &[0.0, 0.0]).unwrap();
        // a = (−1, 5→1 clipped): v = (−0.1, 0.1), q = (0.99, 0.01).
        let s = e.step(&[-1.0, 5.0]).unwrap();
        assert!(
            (s.obs[0] - 0.99).abs() < 1e-12 && (s.obs[1] - 0.01).abs() < 1e-12,
            "{:?}",
            s.obs
        );
        assert!((s.obs[2] + 0.1).abs() < 1e-12 && (s.obs[3] - 0.1).abs() < 1e-12);
        let want = -(0.99f64.hypot(0.01)) - 0.1 * 2.0;
        assert!((s.reward - want).abs() < 1e-12, "{} vs {want}", s.reward);
        assert!(e.step(&[f64::NAN, 0.0]).is_err());
    }
}
