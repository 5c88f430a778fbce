//! `progress.csv`: rllab's column names plus ours, one row per epoch, rewritten atomically
//! after every epoch (the file is small), so a kill never leaves a half-written row.

use crate::error::{Error, Result};
use crate::report::write_atomic;
use std::path::{Path, PathBuf};

/// Columns whose values depend on the wall clock (excluded from reproducibility checks).
pub const WALL_CLOCK_COLUMNS: [&str; 1] = ["WallSeconds"];

/// The progress table of a run.
#[derive(Debug, Clone)]
pub struct Progress {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Progress {
    /// A new, empty table at `path` with these columns.
    pub fn new(path: &Path, header: &[&str]) -> Progress {
        Progress {
            path: path.to_path_buf(),
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Reopen a table for a resumed run, keeping its first `keep_rows` rows (those the
    /// checkpoint covers; later ones are recomputed). Its header must be this run's columns.
    pub fn reopen(path: &Path, header: &[&str], keep_rows: usize) -> Result<Progress> {
        let (found, mut rows) = read(path)?;
        check_header(path, &found, header)?;
        if rows.len() < keep_rows {
            return Err(Error::bad_input(format!(
                "{}: holds {} rows but the checkpoint covers {keep_rows} epochs",
                path.display(),
                rows.len()
            )));
        }
        rows.truncate(keep_rows);
        Ok(Progress {
            path: path.to_path_buf(),
            header: header.iter().map(|s| s.to_string()).collect(),
            rows,
        })
    }

    /// Append a row (values in header order) and rewrite the file.
    pub fn push(&mut self, values: &[f64]) -> Result<()> {
        debug_assert_eq!(values.len(), self.header.len());
        self.rows.push(values.to_vec());
        self.write()
    }

    /// Write the file.
    pub fn write(&self) -> Result<()> {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        let io = |e: csv::Error| Error::internal(format!("{}: {e}", self.path.display()));
        w.write_record(&self.header).map_err(io)?;
        for r in &self.rows {
            w.write_record(r.iter().map(|v| fmt_value(*v))).map_err(io)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| Error::internal(format!("{}: {e}", self.path.display())))?;
        write_atomic(&self.path, &bytes)
    }

    /// The value in column `name` of the last row (NaN if none).
    pub fn last_value(&self, name: &str) -> f64 {
        let Some(i) = self.header.iter().position(|h| h == name) else {
            return f64::NAN;
        };
        self.rows.last().map_or(f64::NAN, |r| r[i])
    }

    /// Rows written.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether no row was written.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

/// Shortest text that parses back to the same f64 (Rust's `{}` is round-trip exact); NaN
/// as `nan` (what rllab's CSV logger writes for an empty statistic).
pub fn fmt_value(v: f64) -> String {
    if v.is_nan() { "nan".into() } else { format!("{v}") }
}

/// An error unless `found` is exactly `want`, naming the file and the first column that differs.
fn check_header(path: &Path, found: &[String], want: &[&str]) -> Result<()> {
    for i in 0..found.len().max(want.len()) {
        let (f, w) = (found.get(i).map(String::as_str), want.get(i).copied());
        if f != w {
            return Err(Error::bad_input(format!(
                "{}: column {} of the header is `{}`, but this run's column {} is `{}`",
                path.display(),
                i + 1,
                f.unwrap_or("(missing)"),
                i + 1,
                w.unwrap_or("(none)")
            )));
        }
    }
    Ok(())
}

/// Parse a progress.csv into its header and rows of numbers. Every row must have one value per
/// column and every value must be a number (`nan` allowed).
pub fn read(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io_read(path, e))?;
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(file);
    let bad = |e: csv::Error| Error::bad_input(format!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().map_err(bad)?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(bad)?;
        if rec.len() != header.len() {
            return Err(Error::bad_input(format!(
                "{}: row {} has {} values; header has {}",
                path.display(),
                i + 1,
                rec.len(),
                header.len()
            )));
        }
        let row = rec
            .iter()
            .enumerate()
            .map(|(j, x)| {
                x.parse::<f64>().map_err(|e| {
                    Error::bad_input(format!(
                        "{}: row {}, column `{}`: `{x}`: {e}",
                        path.display(),
                        i + 1,
                        header[j]
                    ))
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push(row);
    }
    Ok((header, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_header_that_does_not_match_names_the_file_and_the_column() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("progress.csv");
        let mut t = Progress::new(&p, &["Epoch", "AverageReturn", "EnvSteps"]);
        t.push(&[0.0, f64::NAN, 1000.0]).unwrap();
        t.push(&[1.0, 12.5, 2000.0]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "Epoch,AverageReturn,EnvSteps\n0,nan,1000\n1,12.5,2000\n"
        );
        let r = Progress::reopen(&p, &["Epoch", "AverageReturn", "EnvSteps"], 1).unwrap();
        assert_eq!(r.len(), 1);
        let e = Progress::reopen(&p, &["Epoch", "MaxReturn", "EnvSteps"], 1).unwrap_err();
        assert!(
            e.message.contains("progress.csv")
                && e.message.contains("column 2")
                && e.message.contains("AverageReturn"),
            "{e}"
        );
        let e = Progress::reopen(&p, &["Epoch", "AverageReturn", "EnvSteps", "X"], 1).unwrap_err();
        assert!(
            e.message.contains("column 4") && e.message.contains("(missing)"),
            "{e}"
        );
        let e = Progress::reopen(&p, &["Epoch", "AverageReturn", "EnvSteps"], 3).unwrap_err();
        assert!(e.message.contains("holds 2 rows"), "{e}");
        std::fs::write(&p, "Epoch,AverageReturn\n0,abc\n").unwrap();
        let e = read(&p).unwrap_err();
        assert!(
            e.message.contains("AverageReturn") && e.message.contains("abc"),
            "{e}"
        );
    }
}
