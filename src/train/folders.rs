//! The folders of runs on disk: a multi-seed run is a folder of `seed-S` run folders, and a
//! comparison names a run folder or a folder of them.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The folder of seed `seed` of a run of `seeds` seeds written to `out`: `out` itself for one
/// seed, `out/seed-S` for several.
pub fn seed_folder(out: &Path, seed: u64, seeds: usize) -> PathBuf {
    if seeds > 1 {
        out.join(format!("seed-{seed}"))
    } else {
        out.to_path_buf()
    }
}

/// The `seed-S` sub-folders of `dir` that hold a run (a `config.json`), sorted; empty when
/// `dir` is not a multi-seed folder.
pub fn seed_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io_read(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.join("config.json").exists()
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("seed-"))
        })
        .collect();
    subs.sort();
    Ok(subs)
}

/// The runs `dir` names: itself when it holds a `progress.csv`, else its sub-folders that do,
/// sorted (possibly none).
pub fn run_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    if dir.join("progress.csv").exists() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io_read(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("progress.csv").exists())
        .collect();
    found.sort();
    Ok(found)
}

/// The runs `psoc train` starts: the settings resolved from the defaults, the file `config`
/// (its text and a name for errors) and the overrides, once per seed of `seeds` (each in its
/// `seed-S/` folder of `out` when there are several) or once at the resolved seed in `out`.
pub fn seed_runs(
    config: Option<(&str, &str)>,
    overrides: &[(&str, serde_json::Value)],
    seeds: Option<&[u64]>,
    out: &Path,
) -> Result<Vec<(super::config::TrainConfig, PathBuf)>> {
    use super::config::TrainConfig;
    let seed_list = match seeds {
        Some(s) => s.to_vec(),
        None => vec![TrainConfig::resolve(config, overrides)?.seed],
    };
    let mut runs = Vec::new();
    for &s in &seed_list {
        let mut ov = overrides.to_vec();
        ov.push(("seed", serde_json::json!(s)));
        let cfg = TrainConfig::resolve(config, &ov)?;
        runs.push((cfg, seed_folder(out, s, seed_list.len())));
    }
    Ok(runs)
}

/// What `psoc train` is asked: new runs into `out` (one per seed of `seeds`, else one) with the
/// settings of the defaults, the file `config` and the `overrides`; or, with `resume`, the run
/// in that folder (or each `seed-S` run of it) continued from its last checkpoint.
#[derive(Debug, Clone, Default)]
pub struct Launch {
    pub resume: Option<PathBuf>,
    pub out: Option<PathBuf>,
    pub config: Option<PathBuf>,
    pub overrides: Vec<(&'static str, serde_json::Value)>,
    pub seeds: Option<Vec<u64>>,
    /// Runs at a time, when there are several.
    pub jobs: usize,
    /// Plain lines instead of progress bars.
    pub plain: bool,
    pub outputs: super::run::Outputs,
}

/// The runs a [`Launch`] ran: each one's folder and how it ended.
#[derive(Debug)]
pub struct Launched {
    pub runs: Vec<(PathBuf, Result<super::run::RunSummary>)>,
    /// Several runs side by side: one's failure did not stop the others.
    pub several: bool,
}

impl Launched {
    /// Hand each finished run's line to `ok` and, of several runs, each failure to `bad`; the
    /// error of one run is returned as it is, of several as one summary.
    pub fn finish(self, ok: &mut dyn FnMut(&str), bad: &mut dyn FnMut(&Error)) -> Result<()> {
        let mut first_err = None;
        for (dir, r) in self.runs {
            match r {
                Ok(s) => ok(&s.line(&dir)),
                Err(e) if !self.several => return Err(e),
                Err(e) => {
                    bad(&e);
                    first_err.get_or_insert(e);
                }
            }
        }
        match first_err {
            Some(e) => Err(Error {
                field: None,
                kind: e.kind,
                message: "one or more runs failed (see above)".into(),
            }),
            None => Ok(()),
        }
    }
}

/// Run what `l` asks: one run here, with its own progress; several `l.jobs` at a time.
pub fn launch(l: &Launch) -> Result<Launched> {
    use super::run::{resume_with, run_many, start_with};
    use super::{Reporter, TrainConfig};
    let one = |dir: PathBuf, s| {
        Ok(Launched {
            runs: vec![(dir, s)],
            several: false,
        })
    };
    let runs: Vec<(TrainConfig, PathBuf, bool)> = match (&l.resume, &l.out) {
        (Some(dir), _) => {
            // A multi-seed folder holds seed-S sub-folders.
            let subs = seed_folders(dir)?;
            if dir.join("config.json").exists() || subs.is_empty() {
                return one(
                    dir.clone(),
                    resume_with(dir, &Reporter::auto("", l.plain), &l.outputs),
                );
            }
            subs.into_iter()
                .map(|p| (TrainConfig::default(), p, true))
                .collect()
        }
        (None, None) => return Err(Error::in_field("out", "required unless a run is resumed")),
        (None, Some(out)) => {
            let text = match &l.config {
                Some(p) => Some((
                    std::fs::read_to_string(p).map_err(|e| Error::io_read(p, e))?,
                    p.display().to_string(),
                )),
                None => None,
            };
            let config = text.as_ref().map(|(t, n)| (t.as_str(), n.as_str()));
            let mut runs: Vec<(TrainConfig, PathBuf, bool)> =
                seed_runs(config, &l.overrides, l.seeds.as_deref(), out)?
                    .into_iter()
                    .map(|(c, d)| (c, d, false))
                    .collect();
            if runs.len() == 1 {
                let (cfg, dir, _) = runs.remove(0);
                let s = start_with(&cfg, &dir, &Reporter::auto("", l.plain), &l.outputs);
                return one(dir, s);
            }
            runs
        }
    };
    let dirs: Vec<PathBuf> = runs.iter().map(|r| r.1.clone()).collect();
    let results = run_many(runs, l.jobs, l.plain, &l.outputs);
    Ok(Launched {
        runs: dirs.into_iter().zip(results).collect(),
        several: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_are_found_sorted_and_only_where_a_run_is() {
        let d = tempfile::tempdir().unwrap();
        for (name, file) in [
            ("seed-2", "config.json"),
            ("seed-10", "config.json"),
            ("seed-3", "x"),
            ("other", "config.json"),
        ] {
            std::fs::create_dir_all(d.path().join(name)).unwrap();
            std::fs::write(d.path().join(name).join(file), "{}").unwrap();
        }
        let subs = seed_folders(d.path()).unwrap();
        let names: Vec<String> = subs
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into())
            .collect();
        assert_eq!(names, ["seed-10", "seed-2"]);
        assert!(run_folders(d.path()).unwrap().is_empty());
        std::fs::write(d.path().join("seed-2/progress.csv"), "").unwrap();
        assert_eq!(run_folders(d.path()).unwrap(), vec![d.path().join("seed-2")]);
        assert_eq!(seed_folder(d.path(), 4, 1), d.path());
        assert_eq!(seed_folder(d.path(), 4, 2), d.path().join("seed-4"));
        assert!(seed_folders(&d.path().join("missing")).is_err());
    }
}
