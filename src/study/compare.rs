//! `psoc train compare`: the report of settings named by their runs, which may come from several
//! grids — run folders, or a grid's finished runs selected by axis values
//! (`GRID@AXIS=VALUE[@AXIS=VALUE…]`, or `GRID@` for all, packed or not) — with Welch against the first setting, or,
//! with pairs, each second setting against the first of its pair.

use super::report::{self, Report, Setting};
use crate::error::{Error, Result};
use crate::sweep::grid::{json_eq, value_text};
use crate::sweep::plan;
use crate::sweep::state::{State, state};
use std::path::{Path, PathBuf};

/// The finished runs `src` names, and how many of its selected runs are not finished: a grid's
/// runs as `GRID@AXIS=VALUE[@AXIS=VALUE…]` (in plan order; `GRID@` for all of them), else a
/// folder holding progress.csv or run folders that do.
pub fn runs_of(src: &str) -> Result<(Vec<PathBuf>, usize)> {
    let Some((grid, filters)) = src.split_once('@') else {
        let dir = PathBuf::from(src);
        let found = crate::train::folders::run_folders(&dir)?;
        if found.is_empty() {
            return Err(Error::bad_input(format!(
                "{}: holds no progress.csv",
                dir.display()
            )));
        }
        return Ok((found, 0));
    };
    let mut want: Vec<(&str, &str)> = Vec::new();
    for f in filters
        .split('@')
        .filter(|f| !filters.is_empty() || !f.is_empty())
    {
        let kv = f.split_once('=').filter(|(k, _)| !k.is_empty()).ok_or_else(|| {
            Error::bad_input(format!(
                "`{src}`: `{f}` is not AXIS=VALUE; valid: GRID@AXIS=VALUE[@AXIS=VALUE…]"
            ))
        })?;
        want.push(kv);
    }
    let abs = std::fs::canonicalize(grid).map_err(|e| Error::io_read(Path::new(grid), e))?;
    let p = plan::load(&abs)?;
    for (k, _) in &want {
        if !p.axes.iter().any(|a| a == k) {
            return Err(Error::bad_input(format!(
                "`{src}`: `{k}` is not an axis of {}; valid: {}",
                p.name,
                p.axes.join(", ")
            )));
        }
    }
    let (mut runs, mut unfinished) = (Vec::new(), 0);
    for r in &p.runs {
        let hit = want.iter().all(|(k, v)| {
            let w = serde_json::from_str(v).unwrap_or_else(|_| serde_json::Value::String(v.to_string()));
            r.assignment
                .iter()
                .any(|(a, x)| a == k && (json_eq(x, &w) || value_text(x) == *v))
        });
        if !hit {
            continue;
        }
        let dir = p.run_dir(r);
        if state(&dir) == State::Done {
            runs.push(dir);
        } else {
            unfinished += 1;
        }
    }
    if runs.is_empty() {
        return Err(Error::bad_input(format!(
            "`{src}`: no finished run of {} matches",
            p.name
        )));
    }
    Ok((runs, unfinished))
}

/// The settings of `specs`, each `LABEL=SRC[,SRC…]` ([`runs_of`]).
pub fn settings(specs: &[String]) -> Result<Vec<Setting>> {
    specs
        .iter()
        .map(|c| {
            let (label, srcs) = c.split_once('=').ok_or_else(|| {
                Error::bad_input(format!(
                    "setting `{c}`: expected LABEL=DIR[,DIR…] or LABEL=GRID@AXIS=VALUE"
                ))
            })?;
            let mut s = Setting {
                label: label.to_string(),
                runs: Vec::new(),
                unfinished: 0,
            };
            for src in srcs.split(',') {
                let (runs, open) = runs_of(src).map_err(|e| e.context(label))?;
                s.runs.extend(runs);
                s.unfinished += open;
            }
            Ok(s)
        })
        .collect()
}

/// The report of `settings`: Welch (and Holm) against the first; with `pairs`, the settings
/// taken two at a time, each pair's second against its first, one test per pair.
pub fn compare(settings: &[Setting], column: &str, last: usize, pairs: bool) -> Result<Report> {
    if !pairs {
        return report::analyze(settings, Some(0), column, last);
    }
    if !settings.len().is_multiple_of(2) {
        return Err(Error::bad_input(format!(
            "pairs: {} settings are not pairs (control, arm)",
            settings.len()
        )));
    }
    let mut all: Option<Report> = None;
    for pair in settings.chunks(2) {
        let r = report::analyze(pair, Some(0), column, last)?;
        match &mut all {
            None => all = Some(r),
            Some(a) => {
                a.rows.extend(r.rows);
                a.curves.extend(r.curves);
            }
        }
    }
    let mut all = all.ok_or_else(|| Error::bad_input("no setting to compare"))?;
    all.control = None;
    all.pairs = true;
    Ok(all)
}

/// `psoc train compare`: the settings `specs` (each `LABEL=SRC[,SRC…]`, [`settings`]) compared
/// on `column` ([`compare`]); the table goes to `say`, the learning curves (mean, 95% band over
/// seeds) to `svg`, and with `out` the report's files (report.md|csv|json, the curves) into
/// that folder.
pub fn compare_runs(
    specs: &[String],
    column: &str,
    last: usize,
    pairs: bool,
    svg: Option<&Path>,
    out: Option<&Path>,
    say: &mut dyn FnMut(&str),
) -> Result<()> {
    use super::output::Study as _;
    let r = compare(&settings(specs)?, column, last, pairs)?;
    say(&r.markdown());
    if let Some(p) = svg {
        let y = format!("{column} (mean, 95% band over seeds)");
        let text = report::curves_svg(&r.curves, column, &y, false)?;
        crate::report::write_atomic(p, text.as_bytes())?;
    }
    if let Some(o) = out {
        std::fs::create_dir_all(o).map_err(|e| Error::io_write(o, e))?;
        let files = r.write(o, column)?.join(", ");
        say(&format!("\nwritten to {} ({files})\n", o.display()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_grid_selector_is_named() {
        for bad in ["x@keep", "x@=1", "no/such/grid@keep=1"] {
            let e = runs_of(bad).unwrap_err();
            assert!(e.message.contains(bad.split('@').next().unwrap()), "{bad}: {e}");
        }
        let d = tempfile::tempdir().unwrap();
        let s = |n: &str| Setting {
            label: n.into(),
            runs: vec![d.path().into()],
            unfinished: 0,
        };
        assert!(compare(&[s("a"), s("b"), s("c")], "AverageReturn", 10, true).is_err());
    }
}
