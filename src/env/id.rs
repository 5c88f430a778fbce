//! The name of a task a run can use, checked once where it is read.

use super::registry::TASKS;
use crate::error::{Error, Result};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// One of [`TASKS`] (`Hopper-v5`, `HalfCheetah-v5`, `PointMass`, `Pendulum-v1`), as Gymnasium
/// spells it. Serialised as that name. Whether it can be built (MuJoCo compiled in) is
/// [`super::make_task`]'s to say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EnvId(&'static str);

impl EnvId {
    /// Hopper-v5, the default task of a run.
    pub const HOPPER: EnvId = EnvId(TASKS[0]);

    /// The name.
    pub fn as_str(&self) -> &'static str {
        self.0
    }
}

impl std::ops::Deref for EnvId {
    type Target = str;
    fn deref(&self) -> &str {
        self.0
    }
}

impl FromStr for EnvId {
    type Err = Error;
    fn from_str(s: &str) -> Result<EnvId> {
        TASKS.iter().find(|t| **t == s).map(|t| EnvId(t)).ok_or_else(|| {
            Error::in_field(
                "env",
                format!("unknown environment `{s}`; valid: {}", TASKS.join(", ")),
            )
        })
    }
}

// By hand: the derive would borrow the `&'static str` from the input.
impl Serialize for EnvId {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.0)
    }
}

impl<'de> Deserialize<'de> for EnvId {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<EnvId, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

impl PartialEq<str> for EnvId {
    fn eq(&self, other: &str) -> bool {
        self.0 == other
    }
}

impl PartialEq<String> for EnvId {
    fn eq(&self, other: &String) -> bool {
        self.0 == other
    }
}

impl fmt::Display for EnvId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_read_by_name() {
        for t in TASKS {
            assert_eq!(t.parse::<EnvId>().unwrap().as_str(), t);
        }
        let e = "Walker2d-v5".parse::<EnvId>().unwrap_err();
        assert!(
            e.message.contains("field `env`") && e.message.contains("PointMass"),
            "{e}"
        );
        assert_eq!(serde_json::to_string(&EnvId::HOPPER).unwrap(), "\"Hopper-v5\"");
    }
}
