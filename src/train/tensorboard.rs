//! A run's TensorBoard events (`psoc train --tensorboard`): one event file,
//! `RUN_DIR/tb/events.out.tfevents.<secs>.<host>.psoc`, with one event per epoch whose step is
//! the run's environment steps so far (`EnvSteps`) and whose scalars are made from the epoch's
//! progress row under the tags Stable-Baselines3 logs (`rollout/ep_rew_mean`,
//! `eval/mean_reward`, `time/fps`, `train/…`) and psoc's own (`psoc/acting_energy_j`, …;
//! [`scalars`] and docs/training.md list them). A value that is NaN in the row (an epoch without
//! an evaluation or without updates) is left out of that epoch's event.
//!
//! The events are a function of the progress rows: the wall time of an epoch's event is the
//! file's start time (the `<secs>` of its name) plus the row's `WallSeconds`. So a resumed run
//! rewrites the file — atomically, under its own name — from the rows its checkpoint kept, and
//! its later epochs append to it: an epoch whose event was written after the last checkpoint is
//! recomputed, never held twice, and the folder holds one event file (the readers merge every
//! file in it). The file format is `report::tfevents`.

use super::config::Algo;
use super::rows::column::*;
use crate::error::{Error, Result};
use crate::report::tfevents::{file_version_event, push_record, scalars_event};
use crate::report::write_atomic;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The folder of a run's event file.
pub const TB_DIR: &str = "tb";
const PREFIX: &str = "events.out.tfevents.";
const SUFFIX: &str = ".psoc";

/// The event file of a run in progress.
#[derive(Debug)]
pub struct Tensorboard {
    path: PathBuf,
    algo: Algo,
    header: Vec<String>,
    /// The file's start, s since the Unix epoch (its name's `<secs>`).
    start_s: u64,
    /// `EnvSteps` of the last row written (0 before the first).
    prev_env_steps: f64,
}

/// psoc's event files in `dir` (`events.out.tfevents.*.psoc`), by name.
fn event_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut v = Vec::new();
    for e in rd {
        let e = e.map_err(|e| Error::io_read(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(PREFIX) && name.ends_with(SUFFIX) {
            v.push(e.path());
        }
    }
    v.sort();
    Ok(v)
}

/// The `<secs>` of an event file's name, if it has one.
fn start_of(path: &Path) -> Option<u64> {
    let name = path.file_name()?.to_str()?;
    name.strip_prefix(PREFIX)?.split('.').next()?.parse().ok()
}

/// The host's name as it goes into a file name (anything but `[A-Za-z0-9_-]` becomes `_`).
fn host() -> String {
    let h = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let h = crate::report::safe_name(h.trim(), "");
    if h.is_empty() { "localhost".into() } else { h }
}

impl Tensorboard {
    /// The event file of the run in `dir`, whose progress table has the columns `header` and
    /// holds `rows` (a new run: none; a resumed one: those its checkpoint kept). The file is
    /// written afresh, atomically, with a `file_version` event and the rows' events; a file the
    /// folder already holds keeps its name (and start time), and any other psoc event file
    /// there is removed, so the folder holds exactly these events.
    pub fn open(dir: &Path, algo: Algo, header: &[String], rows: &[Vec<f64>]) -> Result<Tensorboard> {
        let tb = dir.join(TB_DIR);
        let existing = event_files(&tb)?;
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        let (path, start_s) = match existing.first() {
            Some(p) => (p.clone(), start_of(p).unwrap_or(now)),
            None => (tb.join(format!("{PREFIX}{now}.{}{SUFFIX}", host())), now),
        };
        for other in existing.iter().skip(1) {
            std::fs::remove_file(other).map_err(|e| Error::io_write(other, e))?;
        }
        let mut t = Tensorboard {
            path,
            algo,
            header: header.to_vec(),
            start_s,
            prev_env_steps: 0.0,
        };
        let mut bytes = Vec::new();
        push_record(&mut bytes, &file_version_event(start_s as f64));
        for r in rows {
            push_record(&mut bytes, &t.event(r));
        }
        write_atomic(&t.path, &bytes)?;
        Ok(t)
    }

    /// The event file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append the event of the progress row `row` (the table's columns, as numbers).
    pub fn push(&mut self, row: &[f64]) -> Result<()> {
        let mut rec = Vec::new();
        push_record(&mut rec, &self.event(row));
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&self.path)
            .map_err(|e| Error::io_write(&self.path, e))?;
        f.write_all(&rec).map_err(|e| Error::io_write(&self.path, e))
    }

    fn event(&mut self, row: &[f64]) -> Vec<u8> {
        let get = |name: &str| column_value(&self.header, row, name);
        let steps = get(ENV_STEPS);
        let wall = get(WALL_SECONDS);
        let tags = scalars(self.algo, &self.header, row, self.prev_env_steps);
        self.prev_env_steps = steps;
        let wall_time = self.start_s as f64 + if wall.is_finite() { wall } else { 0.0 };
        scalars_event(wall_time, steps as i64, &tags)
    }
}

fn column_value(header: &[String], row: &[f64], name: &str) -> f64 {
    header
        .iter()
        .position(|c| c == name)
        .and_then(|i| row.get(i).copied())
        .unwrap_or(f64::NAN)
}

/// The TensorBoard scalars of one progress row of `algo` (columns `header`), whose previous row
/// ended at `prev_env_steps` environment steps: each tag with its value, finite values only.
///
/// | tag | DDPG | TRPO |
/// |---|---|---|
/// | `rollout/ep_rew_mean` | `AverageEsReturn` (exploration episodes) | `AverageReturn` (sampled paths) |
/// | `rollout/ep_len_mean` | — (episodes are cut at epoch ends) | epoch's env steps / `NumTrajs` |
/// | `eval/mean_reward` | `AverageReturn` | `EvalAverageReturn` |
/// | `eval/mean_ep_length` | `EvalEnvSteps / EvalNumTrajs` | the same |
/// | `train/critic_loss`, `train/actor_loss` | `AverageQLoss`, `AveragePolicySurr` | — |
/// | `train/policy_gradient_loss`, `train/approx_kl` | — | `LossAfter`, `MeanKL` |
/// | `train/explained_variance`, `train/std` | — | `ExplainedVariance`, `AveragePolicyStd` |
/// | `time/fps` | `EnvSteps / WallSeconds` (env steps per second of the run so far) | the same |
/// | `psoc/acting_energy_j`, `psoc/acting_mask_energy_j` | the epoch's acting energy and its mask bits' part, J | the same |
/// | `psoc/mask_energy_share` | `acting_mask_energy_j / acting_energy_j` (left out when the acting energy is 0) | the same |
pub fn scalars(algo: Algo, header: &[String], row: &[f64], prev_env_steps: f64) -> Vec<(&'static str, f32)> {
    let get = |name: &str| column_value(header, row, name);
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    let steps = get(ENV_STEPS);
    let eval_len = ratio(get(EVAL_ENV_STEPS), get(EVAL_NUM_TRAJS));
    let mut v: Vec<(&'static str, f64)> = match algo {
        Algo::Ddpg => vec![
            ("rollout/ep_rew_mean", get(AVERAGE_ES_RETURN)),
            ("eval/mean_reward", get(AVERAGE_RETURN)),
            ("eval/mean_ep_length", eval_len),
            ("train/critic_loss", get(AVERAGE_Q_LOSS)),
            ("train/actor_loss", get(AVERAGE_POLICY_SURR)),
        ],
        Algo::Trpo => vec![
            ("rollout/ep_rew_mean", get(AVERAGE_RETURN)),
            (
                "rollout/ep_len_mean",
                ratio(steps - prev_env_steps, get(NUM_TRAJS)),
            ),
            ("eval/mean_reward", get(EVAL_AVERAGE_RETURN)),
            ("eval/mean_ep_length", eval_len),
            ("train/policy_gradient_loss", get(LOSS_AFTER)),
            ("train/approx_kl", get(MEAN_KL)),
            ("train/explained_variance", get(EXPLAINED_VARIANCE)),
            ("train/std", get(AVERAGE_POLICY_STD)),
        ],
    };
    let energy = get(ACTING_ENERGY_J);
    let mask = get(ACTING_MASK_ENERGY_J);
    v.extend([
        ("time/fps", ratio(steps, get(WALL_SECONDS))),
        ("psoc/acting_energy_j", energy),
        ("psoc/acting_mask_energy_j", mask),
        ("psoc/mask_energy_share", ratio(mask, energy)),
    ]);
    v.into_iter()
        .filter(|(_, x)| x.is_finite())
        .map(|(t, x)| (t, x as f32))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::tfevents::{decode, records};
    use crate::train::rows::columns;

    fn row(header: &[String], set: &[(&str, f64)]) -> Vec<f64> {
        header
            .iter()
            .map(|c| {
                set.iter()
                    .find(|(n, _)| n == c)
                    .map(|(_, v)| *v)
                    .unwrap_or(f64::NAN)
            })
            .collect()
    }

    #[test]
    fn rows_become_tagged_events_and_a_reopened_file_holds_only_the_kept_rows() {
        let h = columns(Algo::Trpo).unwrap();
        let r1 = row(
            &h,
            &[
                (ENV_STEPS, 5000.0),
                (WALL_SECONDS, 2.0),
                (AVERAGE_RETURN, -10.0),
                (NUM_TRAJS, 50.0),
                (MEAN_KL, 0.01),
                (ACTING_ENERGY_J, 0.0),
                (ACTING_MASK_ENERGY_J, 0.0),
            ],
        );
        let s = scalars(Algo::Trpo, &h, &r1, 0.0);
        assert!(s.contains(&("rollout/ep_rew_mean", -10.0)));
        assert!(s.contains(&("rollout/ep_len_mean", 100.0)));
        assert!(s.contains(&("time/fps", 2500.0)));
        assert!(s.contains(&("train/approx_kl", 0.01)));
        // NaN columns and a share of zero energy are left out.
        assert!(
            !s.iter()
                .any(|(t, _)| *t == "eval/mean_reward" || *t == "psoc/mask_energy_share")
        );
        let mut r2 = r1.clone();
        let at = |n: &str| h.iter().position(|c| c == n).unwrap();
        r2[at(ENV_STEPS)] = 10_400.0;
        r2[at(NUM_TRAJS)] = 54.0;
        r2[at(ACTING_ENERGY_J)] = 4.0;
        r2[at(ACTING_MASK_ENERGY_J)] = 1.0;
        let s2 = scalars(Algo::Trpo, &h, &r2, 5000.0);
        assert!(s2.contains(&("rollout/ep_len_mean", 100.0)));
        assert!(s2.contains(&("psoc/mask_energy_share", 0.25)));

        let d = tempfile::tempdir().unwrap();
        let mut tb = Tensorboard::open(d.path(), Algo::Trpo, &h, &[]).unwrap();
        tb.push(&r1).unwrap();
        tb.push(&r2).unwrap();
        let path = tb.path().to_path_buf();
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        assert!(
            name.starts_with("events.out.tfevents.") && name.ends_with(".psoc"),
            "{name}"
        );
        let read = |p: &Path| -> Vec<crate::report::tfevents::Event> {
            let b = std::fs::read(p).unwrap();
            records(&b).unwrap().iter().map(|r| decode(r).unwrap()).collect()
        };
        let ev = read(&path);
        assert_eq!(ev.len(), 3);
        assert!(ev[0].file_version.is_some());
        assert_eq!((ev[1].step, ev[2].step), (5000, 10_400));
        let start = start_of(&path).unwrap() as f64;
        assert_eq!(ev[2].wall_time, start + 2.0);
        // Reopened as a resumed run that kept one row: the same file, the first row's event only;
        // a second psoc event file in the folder is removed.
        let stray = d
            .path()
            .join(TB_DIR)
            .join("events.out.tfevents.9999999999.x.psoc");
        std::fs::write(&stray, b"").unwrap();
        let tb = Tensorboard::open(d.path(), Algo::Trpo, &h, std::slice::from_ref(&r1)).unwrap();
        assert_eq!(tb.path(), path);
        assert!(!stray.exists());
        let again = read(&path);
        assert_eq!(again, ev[..2].to_vec());
    }
}
