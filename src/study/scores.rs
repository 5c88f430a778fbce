//! `scores.json`: a sweep's scores in rliable's shape, `{setting: runs × tasks}` — what
//! rliable's `get_interval_estimates(score_dict, …)` and its plots take as `score_dict`.
//!
//! A *setting* is here the runs that differ only in seed and environment; the *tasks* are the
//! grid's environments, one column per value of an `env` axis in the grid's order (one column
//! when the grid has no such axis); a *run* (row) is one seed, scored on every task. A run's
//! score is the grid's primary metric — its decision's `metric` of `column`, or the report's
//! `--metric` — else the report's final value (the mean of the column over the last K epochs).
//! A seed enters its setting's matrix only when its runs on every task are finished with a
//! finite score, so each matrix is rectangular; a setting without such a seed is left out of
//! `scores.json` (rliable cannot take an empty matrix) and listed with no seeds in
//! `scores_meta.json`, which names the tasks (the columns), the score and each row's seed.

use crate::error::{Error, Result};
use crate::report::write_json;
use crate::sweep::metric::{Metric, evaluations};
use crate::sweep::plan::{Plan, setting_label};
use crate::sweep::state::{State, state};
use serde::{Serialize, Serializer};
use std::path::Path;

/// How one run is scored.
#[derive(Debug, Clone)]
pub enum Score {
    /// A decision's primary metric of a progress.csv column.
    Metric { column: String, metric: Metric },
    /// The report's final value: the mean of the column over the last `last` epochs.
    Final { column: String, last: usize },
}

impl Score {
    /// What the score is, in words (for `scores_meta.json`).
    pub fn describe(&self) -> String {
        match self {
            Score::Metric { column, metric } => format!("{metric} of {column}"),
            Score::Final { column, last } => format!("mean of the last {last} epochs of {column}"),
        }
    }

    /// The score of the finished run in `dir` (NaN when it has none: no evaluation).
    fn of(&self, dir: &Path) -> Result<f64> {
        let column = match self {
            Score::Metric { column, .. } | Score::Final { column, .. } => column,
        };
        let col = crate::sweep::looks::run_column(dir, column)?;
        Ok(match self {
            Score::Metric { metric, .. } => metric.score(&evaluations(&col), col.len()),
            Score::Final { last, .. } => super::report::final_of(&col, *last),
        })
    }
}

/// One setting's matrix.
#[derive(Debug, Clone, Serialize)]
pub struct SettingScores {
    pub label: String,
    /// The seed of each row.
    pub seeds: Vec<u64>,
    /// Per row, the score on each task.
    #[serde(skip)]
    pub rows: Vec<Vec<f64>>,
}

/// A sweep's scores.
#[derive(Debug, Clone)]
pub struct Scores {
    /// The tasks (columns), in order.
    pub tasks: Vec<String>,
    pub score: String,
    pub settings: Vec<SettingScores>,
}

/// `{label: rows}` in plan order, settings without a row left out.
struct ScoreDict<'a>(&'a [SettingScores]);

impl Serialize for ScoreDict<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_map(
            self.0
                .iter()
                .filter(|x| !x.rows.is_empty())
                .map(|x| (&x.label, &x.rows)),
        )
    }
}

/// The scores of `plan`'s finished runs under `how`.
pub fn scores(plan: &Plan, how: &Score) -> Result<Scores> {
    let mut tasks: Vec<String> = Vec::new();
    for r in &plan.runs {
        if !tasks.iter().any(|t| r.config.env == *t) {
            tasks.push(r.config.env.to_string());
        }
    }
    // Per setting: its label and, per seed in order of appearance, the score on each task.
    let mut keys: Vec<String> = Vec::new();
    let mut cells: Vec<Vec<(u64, Vec<f64>)>> = Vec::new();
    for r in &plan.runs {
        let key: Vec<(String, serde_json::Value)> = r
            .assignment
            .iter()
            .filter(|(k, _)| k != "seed" && k != "env")
            .cloned()
            .collect();
        let label = if key.is_empty() {
            plan.name.clone()
        } else {
            setting_label(&key)
        };
        let i = match keys.iter().position(|k| *k == label) {
            Some(i) => i,
            None => {
                keys.push(label);
                cells.push(Vec::new());
                keys.len() - 1
            }
        };
        let seed = r.config.seed;
        let t = tasks
            .iter()
            .position(|e| r.config.env == *e)
            .expect("listed above");
        let dir = plan.run_dir(r);
        let v = if state(&dir) == State::Done {
            how.of(&dir)?
        } else {
            f64::NAN
        };
        let row = match cells[i].iter().position(|(s, _)| *s == seed) {
            Some(j) => j,
            None => {
                cells[i].push((seed, vec![f64::NAN; tasks.len()]));
                cells[i].len() - 1
            }
        };
        cells[i][row].1[t] = v;
    }
    let settings = keys
        .into_iter()
        .zip(cells)
        .map(|(label, rows)| {
            let full: Vec<(u64, Vec<f64>)> = rows
                .into_iter()
                .filter(|(_, r)| r.iter().all(|v| v.is_finite()))
                .collect();
            SettingScores {
                label,
                seeds: full.iter().map(|(s, _)| *s).collect(),
                rows: full.into_iter().map(|(_, r)| r).collect(),
            }
        })
        .collect();
    Ok(Scores {
        tasks,
        score: how.describe(),
        settings,
    })
}

impl Scores {
    /// The `scores.json` document: `{label: [[score per task] per run]}`.
    pub fn score_dict(&self) -> Result<serde_json::Value> {
        serde_json::to_value(ScoreDict(&self.settings)).map_err(|e| Error::internal(e.to_string()))
    }

    /// Write `scores.json` and `scores_meta.json` into `dir`, atomically; returns their names.
    pub fn write(&self, dir: &Path) -> Result<Vec<String>> {
        write_json(&dir.join("scores.json"), &ScoreDict(&self.settings))?;
        let seeds: serde_json::Map<String, serde_json::Value> = self
            .settings
            .iter()
            .map(|s| (s.label.clone(), serde_json::json!(s.seeds)))
            .collect();
        write_json(
            &dir.join("scores_meta.json"),
            &serde_json::json!({
                "format": "psoc-scores/1",
                "tasks": self.tasks,
                "score": self.score,
                "seeds": seeds,
            }),
        )?;
        Ok(vec!["scores.json".into(), "scores_meta.json".into()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::plan::Run;
    use crate::train::TrainConfig;
    use serde_json::json;

    #[test]
    fn settings_are_runs_by_tasks_with_only_complete_seeds() {
        let d = tempfile::tempdir().unwrap();
        let mut runs = Vec::new();
        // keep × env × seed; the run keep=0.5, env=Pendulum-v1, seed=2 is not finished.
        for keep in [0.5, 1.0] {
            for env in ["PointMass", "Pendulum-v1"] {
                for seed in [1u64, 2] {
                    let index = runs.len();
                    let folder = format!("runs/{index:04}");
                    let dir = d.path().join(&folder);
                    std::fs::create_dir_all(&dir).unwrap();
                    let v = keep * 100.0 + seed as f64 + if env == "PointMass" { 0.0 } else { 10.0 };
                    std::fs::write(
                        dir.join("progress.csv"),
                        format!("Epoch,AverageReturn\n0,nan\n1,{}\n2,{v}\n", v - 2.0),
                    )
                    .unwrap();
                    if !(keep == 0.5 && env == "Pendulum-v1" && seed == 2) {
                        std::fs::write(dir.join("done.json"), "{}").unwrap();
                    }
                    let config = TrainConfig::resolve(
                        None,
                        &[("keep", json!(keep)), ("env", json!(env)), ("seed", json!(seed))],
                    )
                    .unwrap();
                    runs.push(Run {
                        index,
                        folder,
                        assignment: vec![
                            ("keep".into(), json!(keep)),
                            ("env".into(), json!(env)),
                            ("seed".into(), json!(seed)),
                        ],
                        config,
                    });
                }
            }
        }
        let plan = Plan {
            dir: d.path().to_path_buf(),
            name: "g".into(),
            axes: vec!["keep".into(), "env".into(), "seed".into()],
            base_dir: d.path().to_path_buf(),
            runs,
            decision: None,
            design: None,
            grid_sha256: String::new(),
            tensorboard: false,
        };
        let how = Score::Final {
            column: "AverageReturn".into(),
            last: 2,
        };
        let s = scores(&plan, &how).unwrap();
        assert_eq!(s.tasks, ["PointMass", "Pendulum-v1"]);
        assert_eq!(s.settings[0].seeds, [1]);
        assert_eq!(s.settings[1].seeds, [1, 2]);
        // Final value over the last 2 epochs: v − 1.
        assert_eq!(
            s.score_dict().unwrap(),
            json!({ "keep=0.5": [[50.0, 60.0]], "keep=1.0": [[100.0, 110.0], [101.0, 111.0]] })
        );
        // The metric over the evaluated epochs only: auc = mean of epochs 2 and 3.
        let auc = Score::Metric {
            column: "AverageReturn".into(),
            metric: Metric::Auc,
        };
        let s = scores(&plan, &auc).unwrap();
        assert_eq!(s.settings[1].rows[1], [101.0, 111.0]);
        let names = s.write(d.path()).unwrap();
        assert_eq!(names, ["scores.json", "scores_meta.json"]);
        let text = std::fs::read_to_string(d.path().join("scores.json")).unwrap();
        // Plan order, not alphabetical: keep=0.5 first.
        assert!(text.find("keep=0.5").unwrap() < text.find("keep=1.0").unwrap());
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.path().join("scores_meta.json")).unwrap())
                .unwrap();
        assert_eq!(meta["tasks"], json!(["PointMass", "Pendulum-v1"]));
        assert_eq!(meta["score"], "auc of AverageReturn");
    }
}
