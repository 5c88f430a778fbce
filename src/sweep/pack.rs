//! `psoc sweep pack`: a planned grid's files gathered from its folders into its pack
//! ([`super::store`], `psoc-pack/1`), checked to come back byte for byte, and removed.

use super::plan::Plan;
use super::state::{DONE_FILE, State, state};
use super::store::{Files, GRID_FILES, PACK_FILE, RUN_FILES, allowed, compress, encode, forget, open};
use crate::error::{Error, Result};
use crate::report::files::write_atomic;
use std::collections::{BTreeMap, BTreeSet};

/// Which policies a pack keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Policies {
    /// Every policy.json in the run folders.
    All,
    /// The store's rule (`scripts/run-store.py`): per setting the finished run with the smallest
    /// seed.
    First,
}

impl std::str::FromStr for Policies {
    type Err = Error;

    /// `all` or `first`.
    fn from_str(s: &str) -> Result<Policies> {
        match s {
            "all" => Ok(Policies::All),
            "first" => Ok(Policies::First),
            _ => Err(Error::in_field(
                "policies",
                format!("value {s:?}; valid: all, first"),
            )),
        }
    }
}

/// What [`pack`] did.
#[derive(Debug)]
pub struct Packed {
    pub files: usize,
    pub runs: usize,
    pub bytes_in: u64,
    pub bytes_out: u64,
    /// Files of the run folders a pack does not hold, left in place, by name.
    pub left: BTreeMap<String, usize>,
}

impl Packed {
    /// The line `psoc sweep pack` prints on the grid in `dir`.
    pub fn summary(&self, dir: &std::path::Path, keep_folders: bool) -> String {
        let left: Vec<String> = self.left.iter().map(|(k, n)| format!("{k} ×{n}")).collect();
        format!(
            "{}: packed {} files of {} runs ({} bytes) into {} ({} bytes){}{}",
            dir.display(),
            self.files,
            self.runs,
            self.bytes_in,
            super::store::PACK_FILE,
            self.bytes_out,
            if keep_folders {
                "; the folders are kept"
            } else {
                "; the packed files are removed"
            },
            if left.is_empty() {
                String::new()
            } else {
                format!("; left in the run folders: {}", left.join(", "))
            }
        )
    }
}

/// The files of a planned grid in `dir` that a pack holds: its grid files, and of each run in
/// `plan` those of [`RUN_FILES`] present (policies as `policies` says).
fn gather(plan: &Plan, policies: Policies) -> Result<(Files, BTreeMap<String, usize>)> {
    let dir = &plan.dir;
    let mut files = Files::new();
    for g in GRID_FILES {
        let p = dir.join(g);
        if p.is_file() {
            files.insert(g.into(), std::fs::read(&p).map_err(|e| Error::io_read(&p, e))?);
        }
    }
    let first: BTreeSet<usize> = match policies {
        Policies::All => plan.runs.iter().map(|r| r.index).collect(),
        Policies::First => {
            let mut best: BTreeMap<String, (f64, usize)> = BTreeMap::new();
            for r in &plan.runs {
                let rd = plan.run_dir(r);
                if !rd.join(DONE_FILE).is_file() || !rd.join("policy.json").is_file() {
                    continue;
                }
                let setting: Vec<String> = r
                    .assignment
                    .iter()
                    .filter(|(k, _)| k != "seed")
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect();
                let seed = r
                    .assignment
                    .iter()
                    .find(|(k, _)| k == "seed")
                    .and_then(|(_, v)| v.as_f64())
                    .unwrap_or(0.0);
                let e = best.entry(setting.join(",")).or_insert((seed, r.index));
                if seed < e.0 {
                    *e = (seed, r.index);
                }
            }
            best.values().map(|(_, i)| *i).collect()
        }
    };
    let mut left = BTreeMap::new();
    for r in &plan.runs {
        let rd = plan.run_dir(r);
        if matches!(state(&rd), State::Running { .. }) {
            return Err(Error::bad_input(format!(
                "{}: run {} is running (its run.lock has a live owner); pack the grid when no run is running",
                dir.display(),
                r.index
            )));
        }
        let Ok(rdir) = std::fs::read_dir(&rd) else {
            continue;
        };
        for e in rdir {
            let e = e.map_err(|e| Error::io_read(&rd, e))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let keep = RUN_FILES.contains(&name.as_str())
                && e.path().is_file()
                && (name != "policy.json" || first.contains(&r.index));
            if keep {
                let p = e.path();
                files.insert(
                    format!("{}/{name}", r.folder),
                    std::fs::read(&p).map_err(|e| Error::io_read(&p, e))?,
                );
            } else {
                *left.entry(name).or_insert(0) += 1;
            }
        }
    }
    Ok((files, left))
}

/// Pack the planned grid `plan` (loaded from its folder) into `DIR/pack.zst`, check that the
/// pack gives every file back byte for byte, and unless `keep_folders` remove the packed files
/// (and the run folders left empty).
pub fn pack(plan: &Plan, policies: Policies, keep_folders: bool) -> Result<Packed> {
    let dir = &plan.dir;
    let target = dir.join(PACK_FILE);
    if target.exists() {
        return Err(Error::bad_input(format!(
            "{}: the grid is packed already; `psoc sweep unpack {}` gives its folders back",
            target.display(),
            dir.display()
        )));
    }
    for r in &plan.runs {
        if !r.folder.starts_with("runs/") || !allowed(&format!("{}/config.json", r.folder)) {
            return Err(Error::bad_input(format!(
                "{}: run folder `{}` is not runs/NNNN",
                dir.display(),
                r.folder
            )));
        }
    }
    let (files, left) = gather(plan, policies)?;
    let payload = encode(&plan.name, &files)?;
    let packed = compress(&payload)?;
    write_atomic(&target, &packed)?;
    let (_, back) = open(&target)?;
    if back != files {
        let _ = std::fs::remove_file(&target);
        return Err(Error::internal(format!(
            "{}: the pack did not give the files back byte for byte; removed",
            target.display()
        )));
    }
    if !keep_folders {
        for rel in files.keys() {
            let p = dir.join(rel);
            std::fs::remove_file(&p).map_err(|e| Error::io_write(&p, e))?;
        }
        for r in &plan.runs {
            let _ = std::fs::remove_dir(plan.run_dir(r)); // only when empty
        }
        let _ = std::fs::remove_dir(dir.join("runs"));
    }
    forget(&target);
    Ok(Packed {
        files: files.len(),
        runs: plan.runs.len(),
        bytes_in: files.values().map(|b| b.len() as u64).sum(),
        bytes_out: packed.len() as u64,
        left,
    })
}
