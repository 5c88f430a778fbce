//! The environments built in by name (`Hopper-v5`, `HalfCheetah-v5` with feature `mujoco`).

#[cfg(feature = "mujoco")]
use super::half_cheetah::{HalfCheetah, HalfCheetahParams};
#[cfg(feature = "mujoco")]
use super::hopper::{Hopper, HopperParams};
use super::pendulum::{self, Pendulum};
use super::point_mass::{self, PointMass, PointMassParams};
use super::task::Env;
use crate::error::{Error, Result};

/// The names of the environments this crate provides (with feature `mujoco`), as Gymnasium
/// spells them.
pub const ENV_NAMES: [&str; 2] = ["Hopper-v5", "HalfCheetah-v5"];

/// Build the environment called `name` (one of [`ENV_NAMES`]) with Gymnasium's defaults.
#[cfg(feature = "mujoco")]
pub fn make(name: &str) -> Result<Box<dyn Env + Send>> {
    match name {
        "Hopper-v5" => Ok(Box::new(Hopper::new(HopperParams::default())?)),
        "HalfCheetah-v5" => Ok(Box::new(HalfCheetah::new(HalfCheetahParams::default())?)),
        _ => Err(unknown_env(name)),
    }
}

/// Without the `mujoco` feature no environment can be built.
#[cfg(not(feature = "mujoco"))]
pub fn make(name: &str) -> Result<Box<dyn Env + Send>> {
    if ENV_NAMES.contains(&name) {
        Err(Error::bad_input(format!(
            "environment `{name}` needs MuJoCo, but psoc was built without the `mujoco` feature"
        )))
    } else {
        Err(unknown_env(name))
    }
}

/// Every task a run can use: the MuJoCo ones and the built-in PointMass and Pendulum-v1.
pub const TASKS: [&str; 4] = ["Hopper-v5", "HalfCheetah-v5", point_mass::NAME, pendulum::NAME];

/// Build any of [`TASKS`] with its defaults.
pub fn make_task(name: &str) -> Result<Box<dyn Env + Send>> {
    if name == point_mass::NAME {
        return Ok(Box::new(PointMass::new(PointMassParams::default())?));
    }
    if name == pendulum::NAME {
        return Ok(Box::new(Pendulum::new(0)));
    }
    make(name).map_err(|e| Error {
        kind: e.kind,
        ..Error::in_field("env", format!("{} (valid: {})", e.message, TASKS.join(", ")))
    })
}

fn unknown_env(name: &str) -> Error {
    Error::bad_input(format!(
        "unknown environment `{name}`; valid: {}",
        ENV_NAMES.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_names_are_bad_input() {
        let e = make("Walker2d-v5").err().expect("no such env");
        assert_eq!(e.exit_code(), 2);
        assert!(e.message.contains("Hopper-v5"), "{e}");
    }
}
