//! The state of a run folder, as its files tell it: `done.json` (finished), `failed.json` (the
//! error that stopped it), a live `run.lock` (running), else pending — with the epochs its
//! progress.csv holds (kept by its checkpoint). Read by the runner, the looks of a decision
//! grid, the report and the Slurm script alike.

use super::lock;
use serde::Serialize;
use std::path::Path;

/// Marker of a finished run.
pub const DONE_FILE: &str = "done.json";
/// Marker of a failed run (its error).
pub const FAILED_FILE: &str = "failed.json";

/// What the files of a run folder say.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "state", rename_all = "lowercase")]
pub enum State {
    Pending,
    Running { host: String, pid: u32 },
    Done,
    Failed { error: String },
}

impl State {
    /// `pending`, `running`, `done` or `failed`.
    pub fn name(&self) -> &'static str {
        match self {
            State::Pending => "pending",
            State::Running { .. } => "running",
            State::Done => "done",
            State::Failed { .. } => "failed",
        }
    }
}

/// A run folder's progress.csv, read through the store (folder or pack): its header and its
/// rows of numbers, one per epoch.
#[derive(Debug, Clone)]
pub struct RunTable {
    /// The file, as errors name it.
    pub path: std::path::PathBuf,
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl RunTable {
    /// The progress.csv of the run folder `dir`.
    pub fn read(dir: &Path) -> crate::error::Result<RunTable> {
        let path = dir.join("progress.csv");
        let (header, rows) = crate::train::progress::parse(super::store::read(&path)?.as_slice(), &path)?;
        Ok(RunTable { path, header, rows })
    }

    /// The column `name`, one value per epoch; `None` when the file has no such column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.header.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The column `name`; a missing one is an error naming the file and the columns there are.
    pub fn require(&self, name: &str) -> crate::error::Result<Vec<f64>> {
        self.column(name).ok_or_else(|| {
            crate::error::Error::bad_input(format!(
                "{}: no column `{name}`; valid: {}",
                self.path.display(),
                self.header.join(", ")
            ))
        })
    }
}

/// Epochs in a run folder's progress.csv (0 when it has none).
pub fn epochs_done(dir: &Path) -> usize {
    super::store::read_to_string(&dir.join("progress.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// The state of the run in folder `dir`.
pub fn state(dir: &Path) -> State {
    if super::store::exists(&dir.join(DONE_FILE)) {
        return State::Done;
    }
    if let Some(Some(o)) = lock::owner(&dir.join(lock::LOCK_FILE))
        && o.alive()
    {
        return State::Running {
            host: o.host,
            pid: o.pid,
        };
    }
    if let Ok(t) = super::store::read_to_string(&dir.join(FAILED_FILE)) {
        let error = serde_json::from_str::<serde_json::Value>(&t)
            .ok()
            .and_then(|v| v["error"].as_str().map(String::from))
            .unwrap_or_else(|| "(unreadable failed.json)".into());
        return State::Failed { error };
    }
    State::Pending
}
