//! The environment interface: the [`Env`] trait, a step's outcome and infos, the episode
//! clock and the checks of actions, states and parameters that every task shares.

use std::fmt;

use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::error::{Error, Result};

/// Gymnasium's default time limit of both tasks, in environment steps.
pub const DEFAULT_MAX_EPISODE_STEPS: usize = 1000;

/// Named scalar values that come with an observation, in Gymnasium's key order
/// (e.g. `x_position` in m, `x_velocity` in m/s, `reward_forward`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Info {
    entries: Vec<(&'static str, f64)>,
}

impl Info {
    /// An info dictionary with the given entries, in order.
    pub fn new(entries: Vec<(&'static str, f64)>) -> Self {
        Info { entries }
    }

    /// The value under `key`, if present.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.entries.iter().find(|(k, _)| *k == key).map(|&(_, v)| v)
    }

    /// All entries in Gymnasium's order.
    pub fn entries(&self) -> &[(&'static str, f64)] {
        &self.entries
    }

    /// The keys in Gymnasium's order.
    pub fn keys(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.entries.iter().map(|&(k, _)| k)
    }
}

/// Serialized as a JSON object in Gymnasium's key order.
impl Serialize for Info {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.entries.len()))?;
        for (k, v) in &self.entries {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// Why the simulator could not carry out a step faithfully.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimWarning {
    /// MuJoCo's warning name (`mjWARN_BADQACC`, …) or `nonfinite_observation`.
    pub kind: &'static str,
    /// Which of the `frame_skip` physics steps (0-based) raised it.
    pub substep: usize,
    /// A human-readable explanation.
    pub message: String,
}

impl fmt::Display for SimWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at physics substep {}: {}",
            self.kind, self.substep, self.message
        )
    }
}

/// The outcome of one environment step. Serialized as `psoc env rollout` writes it:
/// `{"obs", "reward", "terminated", "truncated", "info"}`, plus `"warning"` when set.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Step {
    /// The observation after the step.
    pub obs: Vec<f64>,
    /// The reward of the step (dimensionless).
    pub reward: f64,
    /// The episode ended in a terminal state (Hopper fell); do not bootstrap.
    pub terminated: bool,
    /// The episode was cut short: the time limit, or a simulator warning (see `warning`).
    pub truncated: bool,
    /// Gymnasium's step info (same keys, same order).
    pub info: Info,
    /// Set when a MuJoCo warning ended the episode; `truncated` is then true and `obs` is the
    /// observation of the last state before the failing physics substep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warning: Option<SimWarning>,
}

/// An episodic environment with continuous observations and actions.
///
/// The life cycle is Gymnasium's: [`reset`](Env::reset) (or [`reset_to`](Env::reset_to)) starts
/// an episode, [`step`](Env::step) advances it until a step reports `terminated` or
/// `truncated`; stepping a finished (or never started) episode is an error.
pub trait Env {
    /// Gymnasium's name of the task, e.g. `Hopper-v5`.
    fn name(&self) -> &'static str;

    /// Length of an observation vector.
    fn obs_dim(&self) -> usize;

    /// Length of an action vector.
    fn action_dim(&self) -> usize;

    /// Per-element bounds `(low, high)` of observations; ±∞ for these tasks.
    fn obs_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (
            vec![f64::NEG_INFINITY; self.obs_dim()],
            vec![f64::INFINITY; self.obs_dim()],
        )
    }

    /// Per-element bounds `(low, high)` of the control range of the actuators. Actions outside
    /// it are accepted and clamped by MuJoCo; the control cost uses the unclamped value.
    fn action_bounds(&self) -> (&[f64], &[f64]);

    /// Duration of one environment step in seconds (timestep × frame_skip).
    fn dt(&self) -> f64;

    /// Steps after which an episode is truncated.
    fn max_episode_steps(&self) -> usize;

    /// Start an episode from the model's initial state plus reset noise. `Some(seed)` reseeds
    /// the noise stream first (same seed → bit-identical episode); `None` continues it.
    fn reset(&mut self, seed: Option<u64>) -> (Vec<f64>, Info);

    /// Start an episode from exactly this state, without noise (`mj_resetData`, set `qpos`
    /// and `qvel`, `mj_forward`). Errors on wrong lengths or non-finite values.
    fn reset_to(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(Vec<f64>, Info)>;

    /// Apply `action` for one environment step. Errors (without stepping) on a wrong length,
    /// a NaN/Inf element, or when no episode is running.
    fn step(&mut self, action: &[f64]) -> Result<Step>;

    /// Generalized positions of the current state (`qpos`, length `nq`).
    fn qpos(&self) -> &[f64];

    /// Generalized velocities of the current state (`qvel`, length `nv`).
    fn qvel(&self) -> &[f64];
}

/// Check an action before it reaches the simulator: right length, every element finite.
pub fn check_action(env_name: &str, action: &[f64], expected_len: usize) -> Result<()> {
    if action.len() != expected_len {
        return Err(Error::bad_input(format!(
            "{env_name}: action has {} elements; expected {expected_len}",
            action.len()
        )));
    }
    if let Some((i, v)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::bad_input(format!(
            "{env_name}: action[{i}] is {v}; every element must be finite"
        )));
    }
    Ok(())
}

/// Gymnasium's `TimeLimit` and `OrderEnforcing` wrappers in one: counts the steps of the
/// running episode, truncates at the limit, and refuses steps outside an episode.
#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
#[derive(Debug, Clone)]
pub(crate) struct EpisodeClock {
    max_steps: usize,
    elapsed: usize,
    running: bool,
}

#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
impl EpisodeClock {
    pub(crate) fn new(max_steps: usize) -> Self {
        EpisodeClock {
            max_steps,
            elapsed: 0,
            running: false,
        }
    }

    pub(crate) fn max_steps(&self) -> usize {
        self.max_steps
    }

    /// A new episode starts (after a reset).
    pub(crate) fn start(&mut self) {
        self.elapsed = 0;
        self.running = true;
    }

    /// Error unless an episode is running.
    pub(crate) fn check_running(&self, env_name: &str) -> Result<()> {
        if self.running {
            Ok(())
        } else if self.elapsed == 0 {
            Err(Error::bad_input(format!(
                "{env_name}: step before reset; call reset or reset_to first"
            )))
        } else {
            Err(Error::bad_input(format!(
                "{env_name}: step after the episode ended (after step {}); call reset or reset_to",
                self.elapsed
            )))
        }
    }

    /// Count one step; returns whether the time limit truncates it. The episode stops
    /// running when the step is terminal or truncated for any reason.
    pub(crate) fn tick(&mut self, terminated: bool, warned: bool) -> bool {
        self.elapsed += 1;
        let truncated = self.elapsed >= self.max_steps || warned;
        if terminated || truncated {
            self.running = false;
        }
        truncated
    }
}

/// A uniform draw on `[low, high)` computed as NumPy's `Generator.uniform` does,
/// `low + (high − low)·u`, with `u` the top 53 bits of one 64-bit output scaled to `[0, 1)`.
#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
pub(crate) fn uniform<R: rand::Rng + ?Sized>(rng: &mut R, low: f64, high: f64) -> f64 {
    let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    low + (high - low) * u
}

/// Check a state given to `reset_to`: lengths `nq`/`nv`, every element finite.
#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
pub(crate) fn check_state(env_name: &str, qpos: &[f64], qvel: &[f64], nq: usize, nv: usize) -> Result<()> {
    for (what, v, n) in [("qpos", qpos, nq), ("qvel", qvel, nv)] {
        if v.len() != n {
            return Err(Error::bad_input(format!(
                "{env_name}: `{what}` has {} elements; expected {n}",
                v.len()
            )));
        }
        if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(Error::bad_input(format!(
                "{env_name}: `{what}[{i}]` is {x}; must be finite"
            )));
        }
    }
    Ok(())
}

/// Check that a parameter is finite, naming it in the error.
#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
pub(crate) fn check_finite(env_name: &str, field: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::out_of_range(
            &format!("{env_name}.{field}"),
            v,
            "a finite number",
        ))
    }
}

/// Check that a range parameter `(low, high)` is ordered and not NaN (±∞ ends are allowed).
#[cfg_attr(not(feature = "mujoco"), allow(dead_code))]
pub(crate) fn check_range(env_name: &str, field: &str, r: (f64, f64)) -> Result<()> {
    if r.0 <= r.1 {
        Ok(())
    } else {
        Err(Error::out_of_range(
            &format!("{env_name}.{field}"),
            format!("({}, {})", r.0, r.1),
            "low <= high, neither NaN",
        ))
    }
}

/// Apply `actions` in order to a running episode until a step ends it.
pub fn rollout(env: &mut dyn Env, actions: &[Vec<f64>]) -> Result<Vec<Step>> {
    let mut steps = Vec::new();
    for act in actions {
        let step = env.step(act)?;
        let done = step.terminated || step.truncated;
        steps.push(step);
        if done {
            break;
        }
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_of_wrong_length_or_non_finite_are_rejected() {
        assert!(check_action("T", &[0.0, 1.0, -1.0], 3).is_ok());
        let e = check_action("T", &[0.0, 1.0], 3).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(
            e.message.contains("2 elements") && e.message.contains("expected 3"),
            "{e}"
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = check_action("T", &[0.0, bad, 0.0], 3).unwrap_err();
            assert!(e.message.contains("action[1]"), "{e}");
        }
    }

    #[test]
    fn info_keeps_order_and_finds_keys() {
        let info = Info::new(vec![("x_position", 1.5), ("x_velocity", -2.0)]);
        assert_eq!(info.keys().collect::<Vec<_>>(), ["x_position", "x_velocity"]);
        assert_eq!(info.get("x_velocity"), Some(-2.0));
        assert_eq!(info.get("z"), None);
    }

    #[test]
    fn episode_clock_truncates_at_the_limit_and_refuses_finished_episodes() {
        let mut clock = EpisodeClock::new(3);
        assert!(clock.check_running("T").is_err(), "no step before reset");
        clock.start();
        assert!(!clock.tick(false, false));
        assert!(!clock.tick(false, false));
        assert!(clock.check_running("T").is_ok());
        assert!(clock.tick(false, false), "third step of a 3-step limit truncates");
        let e = clock.check_running("T").unwrap_err();
        assert!(e.message.contains("after step 3"), "{e}");
        clock.start();
        assert!(!clock.tick(true, false));
        assert!(
            clock.check_running("T").is_err(),
            "a terminal step ends the episode"
        );
        clock.start();
        assert!(clock.tick(false, true), "a simulator warning truncates");
    }

    #[test]
    fn uniform_stays_in_its_half_open_interval() {
        use rand::SeedableRng;
        // Extreme outputs of the generator map to the ends of [low, high).
        struct Fixed(u64);
        impl rand::TryRng for Fixed {
            type Error = std::convert::Infallible;
            fn try_next_u32(&mut self) -> std::result::Result<u32, Self::Error> {
                Ok(self.0 as u32)
            }
            fn try_next_u64(&mut self) -> std::result::Result<u64, Self::Error> {
                Ok(self.0)
            }
            fn try_fill_bytes(&mut self, _: &mut [u8]) -> std::result::Result<(), Self::Error> {
                Ok(())
            }
        }
        assert_eq!(uniform(&mut Fixed(0), -0.5, 0.5), -0.5);
        let top = uniform(&mut Fixed(u64::MAX), -0.5, 0.5);
        assert!(top < 0.5 && top > 0.5 - 1e-15, "{top}");
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        assert!(
            (0..10_000)
                .map(|_| uniform(&mut rng, 2.0, 3.0))
                .all(|x| (2.0..3.0).contains(&x))
        );
    }

    #[test]
    fn parameter_checks_name_the_field() {
        assert!(check_finite("T", "w", 1.0).is_ok());
        let e = check_finite("T", "w", f64::NAN).unwrap_err();
        assert!(e.message.contains("T.w") && e.message.contains("NaN"), "{e}");
        assert!(check_range("T", "r", (0.7, f64::INFINITY)).is_ok());
        assert!(check_range("T", "r", (0.2, 0.2)).is_ok());
        for bad in [(1.0, 0.0), (f64::NAN, 1.0), (0.0, f64::NAN)] {
            let e = check_range("T", "r", bad).unwrap_err();
            assert!(e.message.contains("T.r"), "{e}");
        }
        assert!(check_state("T", &[0.0; 2], &[0.0; 1], 2, 1).is_ok());
        let e = check_state("T", &[0.0; 2], &[f64::INFINITY], 2, 1).unwrap_err();
        assert!(e.message.contains("qvel[0]"), "{e}");
    }
}
