//! One run, one runner: a lock file per run folder, created exclusively (`O_EXCL`), holding
//! who took it. A lock whose owner is dead does not block anyone:
//!
//! * on the same host, the owner is alive while `/proc/PID` exists with the start time
//!   recorded in the lock (so a reused PID does not keep a dead lock alive);
//! * under Slurm, a lock taken by the same array task (a requeued or preempted task, perhaps
//!   on another node) belongs to the task that now runs it;
//! * a lock from another host outside Slurm is trusted: its owner cannot be checked from here.
//!
//! A stale lock is broken by renaming it away (only one contender's rename succeeds) and
//! taking a fresh one.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Name of the lock file in a run folder.
pub const LOCK_FILE: &str = "run.lock";

static BREAK_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Who holds a lock.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Owner {
    pub host: String,
    pub pid: u32,
    /// The process's start time in clock ticks since boot (`/proc/PID/stat`, field 22).
    pub start_ticks: Option<u64>,
    /// `SLURM_ARRAY_JOB_ID` and `SLURM_ARRAY_TASK_ID`, when run as an array task.
    pub slurm_task: Option<(String, String)>,
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

fn start_ticks(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which may hold spaces) start after the last ')'.
    let rest = &s[s.rfind(')')? + 2..];
    rest.split(' ').nth(19)?.parse().ok()
}

impl Owner {
    /// This process.
    pub fn me() -> Owner {
        let pid = std::process::id();
        let slurm = match (
            std::env::var("SLURM_ARRAY_JOB_ID"),
            std::env::var("SLURM_ARRAY_TASK_ID"),
        ) {
            (Ok(j), Ok(t)) => Some((j, t)),
            _ => None,
        };
        Owner {
            host: hostname(),
            pid,
            start_ticks: start_ticks(pid),
            slurm_task: slurm,
        }
    }

    /// Whether this owner may still be running.
    pub fn alive(&self) -> bool {
        let me = Owner::me();
        if self.slurm_task.is_some() && self.slurm_task == me.slurm_task {
            return self.pid == me.pid && self.host == me.host;
        }
        if self.host != me.host {
            return true;
        }
        match start_ticks(self.pid) {
            None => false,
            Some(t) => self.start_ticks.is_none_or(|s| s == t),
        }
    }
}

/// A held lock; released when dropped.
#[derive(Debug)]
pub struct RunLock {
    path: PathBuf,
}

/// The outcome of trying to lock a run.
#[derive(Debug)]
pub enum Attempt {
    Taken(RunLock),
    /// Held by a live owner.
    Busy(Owner),
}

/// Read the owner of the lock at `path`; `None` when absent. An unreadable or garbled lock
/// (which the link-into-place of [`try_lock`] never leaves) counts as dead.
pub(crate) fn owner(path: &Path) -> Option<Option<Owner>> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(serde_json::from_str(&text).ok())
}

/// Try to take the lock of the run folder `dir`.
pub(crate) fn try_lock(dir: &Path) -> Result<Attempt> {
    let path = dir.join(LOCK_FILE);
    for _ in 0..3 {
        // The lock appears with its content at once: written to a private file, then
        // hard-linked to its name, which fails if the name exists.
        let tmp = dir.join(format!(
            ".{LOCK_FILE}.new-{}-{}",
            std::process::id(),
            BREAK_COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let text = serde_json::to_string(&Owner::me()).map_err(|e| Error::internal(e.to_string()))?;
        std::fs::File::create(&tmp)
            .and_then(|mut f| f.write_all(text.as_bytes()).and_then(|_| f.sync_all()))
            .map_err(|e| Error::io_write(&tmp, e))?;
        let linked = std::fs::hard_link(&tmp, &path);
        let _ = std::fs::remove_file(&tmp);
        match linked {
            Ok(()) => return Ok(Attempt::Taken(RunLock { path })),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => match owner(&path) {
                Some(Some(o)) if o.alive() => return Ok(Attempt::Busy(o)),
                None => continue, // released meanwhile
                _ => {
                    let away = dir.join(format!(
                        ".{LOCK_FILE}.stale-{}-{}",
                        std::process::id(),
                        BREAK_COUNTER.fetch_add(1, Ordering::Relaxed)
                    ));
                    if std::fs::rename(&path, &away).is_ok() {
                        let _ = std::fs::remove_file(&away);
                    }
                }
            },
            Err(e) => return Err(Error::io_write(&path, e)),
        }
    }
    match owner(&path) {
        Some(Some(o)) => Ok(Attempt::Busy(o)),
        _ => Err(Error::internal(format!(
            "{}: could not take the lock",
            path.display()
        ))),
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_taker_and_dead_locks_are_broken() {
        let d = tempfile::tempdir().unwrap();
        let Attempt::Taken(l) = try_lock(d.path()).unwrap() else {
            panic!("free lock")
        };
        assert!(
            matches!(try_lock(d.path()).unwrap(), Attempt::Busy(_)),
            "held by this live process"
        );
        drop(l);
        assert!(!d.path().join(LOCK_FILE).exists());
        // A lock of a process that is gone: PID 2^22 + 1 is above Linux's pid_max limit.
        let dead = Owner {
            host: hostname(),
            pid: (1 << 22) + 1,
            start_ticks: Some(1),
            slurm_task: None,
        };
        std::fs::write(d.path().join(LOCK_FILE), serde_json::to_string(&dead).unwrap()).unwrap();
        assert!(matches!(try_lock(d.path()).unwrap(), Attempt::Taken(_)));
        // A garbled lock (writer killed mid-write) is dead too.
        std::fs::write(d.path().join(LOCK_FILE), b"{\"ho").unwrap();
        assert!(matches!(try_lock(d.path()).unwrap(), Attempt::Taken(_)));
        // A reused PID (this process, another start time) does not keep a lock alive.
        let reused = Owner {
            start_ticks: Some(u64::MAX),
            ..Owner::me()
        };
        std::fs::write(d.path().join(LOCK_FILE), serde_json::to_string(&reused).unwrap()).unwrap();
        assert!(matches!(try_lock(d.path()).unwrap(), Attempt::Taken(_)));
    }
}
