//! Where a mask's bits come from, as one value: the ideal source, an architecture's
//! coprocessor, or a recorded trace. One grammar — `ideal | hw:FILE | trace:FILE` — read by one
//! parser, used by `psoc train --masks`, the grid files, the run folders' config.json and the
//! Python binding alike.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// What the grammar's errors print as the valid forms.
pub const SOURCE_GRAMMAR: &str = "ideal, hw:FILE, trace:FILE";

/// A mask source. Serialised as its description (`ideal`, `hw:FILE`, `trace:FILE`), so files
/// written before the type existed read the same.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum SourceSpec {
    /// The ideal Bernoulli source (xoshiro256++, p exact to 2^-precision_bits).
    Ideal,
    /// The coprocessor of the architecture this `psoc-hw/1` file describes.
    Hw(PathBuf),
    /// A recorded `.psmask` trace, replayed (verified before use); with `wrap`, started over
    /// when its bits run out (else running out is an error). Its description has no `wrap`:
    /// that is an option of replaying, set with [`SourceSpec::with_wrap`].
    Trace { path: PathBuf, wrap: bool },
}

impl SourceSpec {
    /// A trace source without wrap.
    pub fn trace(path: impl Into<PathBuf>) -> SourceSpec {
        SourceSpec::Trace {
            path: path.into(),
            wrap: false,
        }
    }

    /// The same source, replayed with wrap on or off; only a trace can start over.
    pub fn with_wrap(self, wrap: bool) -> Result<SourceSpec> {
        match self {
            SourceSpec::Trace { path, .. } => Ok(SourceSpec::Trace { path, wrap }),
            other if !wrap => Ok(other),
            other => Err(Error::in_field(
                "wrap",
                format!("only a trace source (trace:FILE) can start over; `{other}` is not one"),
            )),
        }
    }

    /// The ideal source?
    pub fn is_ideal(&self) -> bool {
        matches!(self, SourceSpec::Ideal)
    }

    /// The architecture file of a `hw:` source.
    pub fn hw_file(&self) -> Option<&Path> {
        match self {
            SourceSpec::Hw(p) => Some(p),
            _ => None,
        }
    }

    /// The file of a `trace:` source.
    pub fn trace_file(&self) -> Option<&Path> {
        match self {
            SourceSpec::Trace { path, .. } => Some(path),
            _ => None,
        }
    }
}

impl FromStr for SourceSpec {
    type Err = Error;
    /// `ideal`, `hw:FILE` or `trace:FILE` (a file name not empty).
    fn from_str(s: &str) -> Result<SourceSpec> {
        if s == "ideal" {
            Ok(SourceSpec::Ideal)
        } else if let Some(f) = s.strip_prefix("hw:").filter(|f| !f.is_empty()) {
            Ok(SourceSpec::Hw(f.into()))
        } else if let Some(f) = s.strip_prefix("trace:").filter(|f| !f.is_empty()) {
            Ok(SourceSpec::trace(f))
        } else {
            Err(Error::in_field(
                "masks",
                format!("`{s}` is not valid; valid: {SOURCE_GRAMMAR}"),
            ))
        }
    }
}

impl TryFrom<String> for SourceSpec {
    type Error = Error;
    fn try_from(s: String) -> Result<SourceSpec> {
        s.parse()
    }
}

impl From<SourceSpec> for String {
    fn from(s: SourceSpec) -> String {
        s.to_string()
    }
}

impl fmt::Display for SourceSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SourceSpec::Ideal => f.write_str("ideal"),
            SourceSpec::Hw(p) => write!(f, "hw:{}", p.display()),
            SourceSpec::Trace { path, .. } => write!(f, "trace:{}", path.display()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_grammar_reads_and_prints_the_same() {
        for s in ["ideal", "hw:hw-models/cmos-lfsr.json", "trace:x.psmask"] {
            let spec: SourceSpec = s.parse().unwrap();
            assert_eq!(spec.to_string(), s);
            assert_eq!(serde_json::to_string(&spec).unwrap(), format!("\"{s}\""));
        }
        assert!("ideal".parse::<SourceSpec>().unwrap().is_ideal());
        for bad in ["", "hw:", "trace:", "hardware", "Ideal"] {
            let e = bad.parse::<SourceSpec>().unwrap_err();
            assert!(e.message.contains(SOURCE_GRAMMAR), "{e}");
        }
        assert!(serde_json::from_str::<SourceSpec>("\"hardware\"").is_err());
    }

    #[test]
    fn only_a_trace_wraps() {
        let t = SourceSpec::trace("x.psmask").with_wrap(true).unwrap();
        assert_eq!(
            t,
            SourceSpec::Trace {
                path: "x.psmask".into(),
                wrap: true
            }
        );
        assert!(SourceSpec::Ideal.with_wrap(false).is_ok());
        let e = SourceSpec::Ideal.with_wrap(true).unwrap_err();
        assert!(
            e.message.contains("field `wrap`") && e.message.contains("trace"),
            "{e}"
        );
    }
}
