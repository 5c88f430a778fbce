//! `host-formats.jsonl`: what the fixed-point host did in each epoch of a `--host fixed` run,
//! one JSON object per line: the formats chosen at every requantization (and the ranges they
//! came from), the overflow counts by kind, and, per layer, the largest measured error of
//! the outputs against the float actor beside the largest derived bound, over forward passes
//! sampled at a fixed stride. Rewritten atomically after every epoch; a resumed run keeps the
//! lines of the epochs its checkpoint covers and recomputes the rest, so none is lost or
//! doubled.

use crate::error::{Error, Result};
use crate::host::{FormatChoice, LayerError, Saturations};
use crate::report::write_atomic;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The log's file name inside a run folder.
pub const HOST_LOG: &str = "host-formats.jsonl";

/// A requantization: the learner updates done when it happened and the formats chosen.
#[derive(Debug, Clone, Serialize)]
pub struct Requantization {
    pub after_updates: u64,
    pub formats: FormatChoice,
}

/// One epoch of the host.
#[derive(Debug, Clone, Serialize)]
pub struct HostEpoch {
    pub epoch: usize,
    pub forwards: u64,
    pub saturations: Saturations,
    pub requantizations: Vec<Requantization>,
    /// Forward passes whose per-layer errors were measured.
    pub error_samples: u64,
    /// Of those without an overflow: per layer, the largest measured |fixed − float| and the
    /// largest bound.
    pub layer_errors: Vec<LayerError>,
}

/// The log file of a run.
#[derive(Debug)]
pub struct HostLog {
    path: PathBuf,
    lines: Vec<String>,
}

impl HostLog {
    /// A new, empty log at `path`.
    pub fn new(path: &Path) -> HostLog {
        HostLog {
            path: path.to_path_buf(),
            lines: Vec::new(),
        }
    }

    /// Reopen the log of a resumed run, keeping the lines of epochs below `epochs` (a log
    /// that is absent is empty: a run without the fixed host writes none).
    pub fn reopen(path: &Path, epochs: usize) -> Result<HostLog> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(Error::io_read(path, e)),
        };
        let mut lines = Vec::new();
        for (i, l) in text.lines().enumerate() {
            let v: serde_json::Value = serde_json::from_str(l)
                .map_err(|e| Error::bad_input(format!("{}: line {}: {e}", path.display(), i + 1)))?;
            let epoch = v.get("epoch").and_then(|e| e.as_u64()).ok_or_else(|| {
                Error::bad_input(format!("{}: line {}: no `epoch` field", path.display(), i + 1))
            })?;
            if (epoch as usize) < epochs {
                lines.push(l.to_string());
            }
        }
        Ok(HostLog {
            path: path.to_path_buf(),
            lines,
        })
    }

    /// Append an epoch and rewrite the file.
    pub fn push(&mut self, e: &HostEpoch) -> Result<()> {
        self.lines
            .push(serde_json::to_string(e).map_err(|e| Error::internal(e.to_string()))?);
        let mut text = self.lines.join("\n");
        text.push('\n');
        write_atomic(&self.path, text.as_bytes())
    }
}
