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
