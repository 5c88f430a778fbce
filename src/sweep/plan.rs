//! A planned sweep on disk (`psoc sweep plan`):
//!
//! * `DIR/sweep.json`: the grid as written, its SHA-256, the folder relative paths resolve
//!   against, and the number of runs;
//! * `DIR/runs.csv`: index, folder, and the value of every axis;
//! * `DIR/runs/NNNN/config.json`: each run's resolved settings (`psoc train`'s format).
//!
//! Planning is idempotent: the same grid (byte for byte) into the same folder changes nothing;
//! another grid into a folder that is not empty is refused.

use super::grid::{self, PlannedRun, value_text};
use crate::error::{Error, Result};
use crate::report::files::write_atomic_with;
use crate::report::{sha256_hex, write_atomic, write_json};
use crate::train::TrainConfig;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Format tag of `sweep.json`.
pub const PLAN_FORMAT: &str = "psoc-sweep-plan/1";

/// One run of a plan.
#[derive(Debug, Clone)]
pub struct Run {
    pub index: usize,
    /// Folder relative to the sweep folder (`runs/0003`).
    pub folder: String,
    /// Axis values, in axis order.
    pub assignment: Vec<(String, Value)>,
    pub config: TrainConfig,
}

/// A plan read back from its folder.
#[derive(Debug, Clone)]
pub struct Plan {
    pub dir: PathBuf,
    pub name: String,
    /// The axis keys, in order.
    pub axes: Vec<String>,
    /// Folder that relative paths in the settings (hw:, trace:, hw) are relative to.
    pub base_dir: PathBuf,
    pub runs: Vec<Run>,
    /// The grid's decision design, when it has one (its seeds are taken in looks).
    pub decision: Option<grid::Decision>,
    /// The grid's design of families, when it has one (its seeds are taken in looks).
    pub design: Option<super::design::Design>,
    /// SHA-256 of the grid file as planned.
    pub grid_sha256: String,
    /// The grid's `tensorboard`: every run writes TensorBoard events.
    pub tensorboard: bool,
}

impl Plan {
    /// The absolute folder of run `r`.
    pub fn run_dir(&self, r: &Run) -> PathBuf {
        self.dir.join(&r.folder)
    }
}

/// The label of the setting a run belongs to: its axis values but the seed, `k=v, …`.
pub fn setting_label(assignment: &[(String, serde_json::Value)]) -> String {
    assignment
        .iter()
        .filter(|(k, _)| k != "seed")
        .map(|(k, v)| format!("{k}={}", value_text(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn folder_of(index: usize, total: usize) -> String {
    let w = total.saturating_sub(1).to_string().len().max(4);
    format!("runs/{index:0w$}")
}

/// What [`plan`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Planned {
    /// Wrote a new plan of this many runs.
    New(usize),
    /// The folder already held this very grid's plan; nothing was written.
    Unchanged(usize),
}

impl Planned {
    /// The line `psoc sweep plan` prints on the folder `out`.
    pub fn line(&self, out: &Path) -> String {
        match self {
            Planned::New(n) => format!("{}: planned {n} runs (runs.csv lists them)", out.display()),
            Planned::Unchanged(n) => format!(
                "{}: already holds this grid's plan of {n} runs; nothing changed",
                out.display()
            ),
        }
    }
}

/// Plan the grid file `grid_path` into `dir`.
pub fn plan(grid_path: &Path, dir: &Path) -> Result<Planned> {
    super::store::refuse_packed(dir, "plan a grid into")?;
    let bytes = std::fs::read(grid_path).map_err(|e| Error::io_read(grid_path, e))?;
    let text = String::from_utf8(bytes.clone())
        .map_err(|_| Error::bad_input(format!("{}: not UTF-8 text", grid_path.display())))?;
    let origin = grid_path.display().to_string();
    let g = grid::parse(&text, &origin)?;
    let runs = grid::expand(&g, &origin)?;
    let sha = sha256_hex(&bytes);
    let sweep_json = dir.join("sweep.json");
    if sweep_json.exists() {
        let old: Value = read_json(&sweep_json)?;
        if old["grid_sha256"].as_str() == Some(sha.as_str()) {
            return Ok(Planned::Unchanged(runs.len()));
        }
        return Err(Error::bad_input(format!(
            "{}: holds the plan of another grid ({}); plan into an empty folder",
            dir.display(),
            old["grid_file"].as_str().unwrap_or("?")
        )));
    }
    if dir.exists() {
        let mut entries = std::fs::read_dir(dir).map_err(|e| Error::io_read(dir, e))?;
        if entries.next().is_some() {
            return Err(Error::bad_input(format!(
                "{}: is not empty and holds no sweep.json; plan into an empty or new folder",
                dir.display()
            )));
        }
    }
    let base_dir = std::env::current_dir().map_err(|e| Error::internal(format!("current folder: {e}")))?;
    let grid_value: Value = serde_json::from_str(&text).map_err(|e| Error::internal(e.to_string()))?;
    let n = runs.len();
    // Run folders and their configs first, sweep.json last (and durably): a folder with
    // sweep.json is a complete plan. The configs skip the flush to disk (10,000 fsyncs take
    // seconds); a crash before sweep.json leaves a folder that planning refuses, not a plan.
    for r in &runs {
        let folder = dir.join(folder_of(r.index, n));
        let doc = json!({
            "program": { "name": "psoc", "version": env!("CARGO_PKG_VERSION") },
            "settings": r.config,
        });
        let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::internal(e.to_string()))? + "\n";
        write_atomic_with(&folder.join("config.json"), text.as_bytes(), false)?;
    }
    write_atomic(&dir.join("runs.csv"), &runs_csv(&g, &runs, n)?)?;
    let doc = json!({
        "format": PLAN_FORMAT,
        "name": g.name,
        "grid_file": grid_path.display().to_string(),
        "grid_sha256": sha,
        "grid": grid_value,
        "axes": g.axis_keys(),
        "base_dir": base_dir.display().to_string(),
        "runs": n,
    });
    write_json(&sweep_json, &doc)?;
    Ok(Planned::New(n))
}

fn runs_csv(g: &grid::Grid, runs: &[PlannedRun], n: usize) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let err = |e: csv::Error| Error::internal(format!("runs.csv: {e}"));
    let mut header = vec!["index".to_string(), "folder".to_string()];
    header.extend(g.axis_keys());
    w.write_record(&header).map_err(err)?;
    for r in runs {
        let mut rec = vec![r.index.to_string(), folder_of(r.index, n)];
        rec.extend(r.assignment.iter().map(|(_, v)| value_text(v)));
        w.write_record(&rec).map_err(err)?;
    }
    w.into_inner()
        .map_err(|e| Error::internal(format!("runs.csv: {e}")))
}

fn read_json(p: &Path) -> Result<Value> {
    let t = super::store::read_to_string(p)?;
    serde_json::from_str(&t).map_err(|e| Error::bad_input(format!("{}: not valid JSON: {e}", p.display())))
}

/// Make `dir` absolute and move into the folder the plan's relative paths (`hw:FILE`,
/// `trace:FILE`, `hw`) were checked against, as every command on a planned sweep must before
/// it reads or runs the plan; when that folder does not exist (a committed grid in a clone
/// elsewhere), the current folder stands for it. Returns the absolute sweep folder.
pub fn enter(dir: &Path) -> Result<PathBuf> {
    let abs = std::fs::canonicalize(dir).map_err(|e| Error::io_read(dir, e))?;
    let sj = abs.join("sweep.json");
    if !super::store::exists(&sj) {
        return Err(Error::bad_input(format!(
            "{}: holds no sweep.json; plan a grid into it first with `psoc sweep plan GRID.json --out {}`",
            dir.display(),
            dir.display()
        )));
    }
    let doc = read_json(&sj)?;
    let base = doc["base_dir"]
        .as_str()
        .ok_or_else(|| Error::bad_input(format!("{}: field `base_dir` is missing", sj.display())))?;
    // A committed grid read from a clone elsewhere: its recorded folder is not there, and the
    // clone's root (where the command is started) stands for it.
    if Path::new(base).is_dir() {
        std::env::set_current_dir(base).map_err(|e| Error::io_read(Path::new(base), e))?;
    }
    Ok(abs)
}

/// [`enter`] the grid folder `dir` and [`load`] its plan.
pub fn open(dir: &Path) -> Result<Plan> {
    load(&enter(dir)?)
}

/// Read the plan in `dir` (after [`enter`]): the runs of `runs.csv`, each with the settings
/// its folder's `config.json` holds (written at planning, so a later change of defaults does
/// not change a planned run). Every field is checked against `sweep.json`: a file that was
/// cut short or edited is an error naming it, never a panic.
pub fn load(dir: &Path) -> Result<Plan> {
    let sj = dir.join("sweep.json");
    let doc = read_json(&sj)?;
    if doc["format"].as_str() != Some(PLAN_FORMAT) {
        return Err(Error::bad_input(format!(
            "{}: field `format`: {}; valid: {PLAN_FORMAT}",
            sj.display(),
            doc["format"]
        )));
    }
    let bad = |f: &str| {
        Error::bad_input(format!(
            "{}: field `{f}` is missing or has the wrong type",
            sj.display()
        ))
    };
    let name = doc["name"].as_str().ok_or_else(|| bad("name"))?.to_string();
    let base_dir = PathBuf::from(doc["base_dir"].as_str().ok_or_else(|| bad("base_dir"))?);
    let n = doc["runs"].as_u64().ok_or_else(|| bad("runs"))? as usize;
    let axes: Vec<String> = doc["axes"]
        .as_array()
        .ok_or_else(|| bad("axes"))?
        .iter()
        .map(|v| v.as_str().map(String::from).ok_or_else(|| bad("axes")))
        .collect::<Result<_>>()?;
    let rc = dir.join("runs.csv");
    let file = super::store::read(&rc)?;
    let mut r = csv::ReaderBuilder::new().from_reader(file.as_slice());
    let csv_err = |e: csv::Error| Error::bad_input(format!("{}: {e}", rc.display()));
    let header: Vec<String> = r.headers().map_err(csv_err)?.iter().map(String::from).collect();
    let mut want = vec!["index".to_string(), "folder".to_string()];
    want.extend(axes.iter().cloned());
    if header != want {
        return Err(Error::bad_input(format!(
            "{}: header `{}` does not match the axes of sweep.json (`{}`)",
            rc.display(),
            header.join(","),
            want.join(",")
        )));
    }
    let mut runs = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(csv_err)?;
        let i = runs.len();
        if i >= n {
            return Err(Error::bad_input(format!(
                "{}: more rows than the {n} runs of sweep.json",
                rc.display()
            )));
        }
        let folder = folder_of(i, n);
        if rec.get(0) != Some(i.to_string().as_str()) || rec.get(1) != Some(folder.as_str()) {
            return Err(Error::bad_input(format!(
                "{}: row {}: expected index {i} and folder {folder}, found `{}`",
                rc.display(),
                i + 1,
                rec.iter().collect::<Vec<_>>().join(",")
            )));
        }
        let assignment = axes
            .iter()
            .zip(rec.iter().skip(2))
            .map(|(k, v)| {
                (
                    k.clone(),
                    serde_json::from_str(v).unwrap_or_else(|_| Value::String(v.to_string())),
                )
            })
            .collect();
        let cp = dir.join(&folder).join("config.json");
        let text = super::store::read_to_string(&cp)?;
        let config = TrainConfig::resolve(Some((&text, &cp.display().to_string())), &[])?;
        runs.push(Run {
            index: i,
            folder,
            assignment,
            config,
        });
    }
    if runs.len() != n {
        return Err(Error::bad_input(format!(
            "{}: {} rows, but sweep.json plans {n} runs",
            rc.display(),
            runs.len()
        )));
    }
    let decision = match doc["grid"].get("decision") {
        None | Some(Value::Null) => None,
        Some(d) => Some(
            serde_json::from_value::<grid::Decision>(d.clone())
                .map_err(|e| Error::bad_input(format!("{}: field `grid.decision`: {e}", sj.display())))?,
        ),
    };
    if let Some(d) = &decision {
        d.validate(&sj.display().to_string())?;
        if !axes.iter().any(|a| a == "seed") {
            return Err(bad("axes"));
        }
    }
    let design = match doc["grid"].get("design") {
        None | Some(Value::Null) => None,
        Some(d) => Some(
            serde_json::from_value::<super::design::Design>(d.clone())
                .map_err(|e| Error::bad_input(format!("{}: field `grid.design`: {e}", sj.display())))?,
        ),
    };
    if let Some(d) = &design {
        d.validate(&sj.display().to_string())?;
        if !axes.iter().any(|a| a == "seed") {
            return Err(bad("axes"));
        }
    }
    let grid_sha256 = doc["grid_sha256"]
        .as_str()
        .ok_or_else(|| bad("grid_sha256"))?
        .to_string();
    let tensorboard = match doc["grid"].get("tensorboard") {
        None | Some(Value::Null) => false,
        Some(Value::Bool(b)) => *b,
        Some(_) => return Err(bad("grid.tensorboard")),
    };
    Ok(Plan {
        dir: dir.to_path_buf(),
        name,
        axes,
        base_dir,
        runs,
        decision,
        design,
        grid_sha256,
        tensorboard,
    })
}
