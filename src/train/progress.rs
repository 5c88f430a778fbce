//! `progress.csv`: rllab's column names plus ours, one row per epoch, rewritten atomically
//! after every epoch (the file is small), so a kill never leaves a half-written row. A row is a
//! struct (`super::rows`); the file's header is its field names, both written by the csv crate.

use crate::error::{Error, Result};
use crate::report::write_atomic;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Columns whose values depend on the wall clock (excluded from reproducibility checks):
/// `super::rows::ActingStats::wall_seconds` (its test checks that every row has them).
pub const WALL_CLOCK_COLUMNS: [&str; 1] = ["WallSeconds"];

/// The progress table of a run.
#[derive(Debug, Clone)]
pub struct Progress {
    path: PathBuf,
    header: Vec<String>,
    /// Each row's fields, as the file holds them.
    rows: Vec<Vec<String>>,
}

impl Progress {
    /// A new, empty table at `path` with these columns.
    pub fn new<S: AsRef<str>>(path: &Path, header: &[S]) -> Progress {
        Progress {
            path: path.to_path_buf(),
            header: header.iter().map(|s| s.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Reopen a table for a resumed run, keeping its first `keep_rows` rows (those the
    /// checkpoint covers; later ones are recomputed). Its header must be this run's columns.
    /// The kept rows are written back as a row's values are ([`fmt_value`]), which for a
    /// file psoc wrote is the text it holds.
    pub fn reopen<S: AsRef<str>>(path: &Path, header: &[S], keep_rows: usize) -> Result<Progress> {
        let want: Vec<&str> = header.iter().map(AsRef::as_ref).collect();
        let (found, mut rows) = read(path)?;
        check_header(path, &found, &want)?;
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
            header: want.iter().map(|s| s.to_string()).collect(),
            rows: rows
                .iter()
                .map(|r| r.iter().map(|v| fmt_value(*v)).collect())
                .collect(),
        })
    }

    /// Append a row and rewrite the file. The row's header (its field names) must be the
    /// table's.
    pub fn push<R: Serialize>(&mut self, row: &R) -> Result<()> {
        let (header, values) = encode(row)?;
        if header != self.header {
            return Err(Error::internal(format!(
                "{}: a row with the columns {} in a table with the columns {}",
                self.path.display(),
                header.join(","),
                self.header.join(",")
            )));
        }
        self.rows.push(values);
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
            w.write_record(r).map_err(io)?;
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
        self.rows
            .last()
            .and_then(|r| r[i].parse().ok())
            .unwrap_or(f64::NAN)
    }

    /// The table's columns.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Every row's values as numbers: the text the file holds, parsed back (exact, since
    /// [`fmt_value`] writes the shortest round-trip text; NaN for `nan`).
    pub fn numeric_rows(&self) -> Vec<Vec<f64>> {
        self.rows.iter().map(|r| numeric(r)).collect()
    }

    /// The last row's values as numbers ([`Progress::numeric_rows`]), if there is one.
    pub fn last_numeric_row(&self) -> Option<Vec<f64>> {
        self.rows.last().map(|r| numeric(r))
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

fn numeric(row: &[String]) -> Vec<f64> {
    row.iter().map(|v| v.parse().unwrap_or(f64::NAN)).collect()
}

/// A row's header and values as the csv crate writes them: the header is the row's field
/// names (serde's renames applied; a tuple of structs gives their fields in turn), the values
/// its fields. A row without field names (a number, a list of them) is an error.
pub fn encode<R: Serialize>(row: &R) -> Result<(Vec<String>, Vec<String>)> {
    let bad = |e: &dyn std::fmt::Display| Error::internal(format!("progress row: {e}"));
    let mut w = csv::WriterBuilder::new()
        .has_headers(true)
        .from_writer(Vec::new());
    w.serialize(row).map_err(|e| bad(&e))?;
    let bytes = w.into_inner().map_err(|e| bad(&e))?;
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(bytes.as_slice());
    let header: Vec<String> = r
        .headers()
        .map_err(|e| bad(&e))?
        .iter()
        .map(String::from)
        .collect();
    let values = match r.records().next() {
        Some(rec) => rec.map_err(|e| bad(&e))?.iter().map(String::from).collect(),
        None => return Err(bad(&"the row has no field names to make a header of")),
    };
    Ok((header, values))
}

/// The column names of a row: its header as [`encode`] makes it.
pub fn header_of<R: Serialize>(row: &R) -> Result<Vec<String>> {
    Ok(encode(row)?.0)
}

/// Shortest text that parses back to the same f64 (Rust's `{}` is round-trip exact); NaN
/// as `nan` (what rllab's CSV logger writes for an empty statistic).
pub fn fmt_value(v: f64) -> String {
    if v.is_nan() { "nan".into() } else { format!("{v}") }
}

/// An `f64` field of a row as progress.csv writes it (`#[serde(serialize_with = "value")]`):
/// [`fmt_value`], since the csv crate's own float text (ryu: `3.0`, `NaN`, `1e-7`) is not the
/// file's.
pub fn value<S: serde::Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(&fmt_value(*v))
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
    parse(file, path)
}

/// [`read`] of a progress.csv's bytes from `source` (named `path` in errors).
pub fn parse(source: impl std::io::Read, path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(source);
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

    /// A row of three columns, one renamed.
    #[derive(Serialize)]
    struct Small {
        #[serde(rename = "Epoch")]
        epoch: u64,
        #[serde(rename = "AverageReturn", serialize_with = "value")]
        average_return: f64,
        #[serde(rename = "EnvSteps")]
        env_steps: u64,
    }

    #[test]
    fn a_header_that_does_not_match_names_the_file_and_the_column() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("progress.csv");
        let cols = header_of(&Small {
            epoch: 0,
            average_return: 0.0,
            env_steps: 0,
        })
        .unwrap();
        assert_eq!(cols, ["Epoch", "AverageReturn", "EnvSteps"]);
        let mut t = Progress::new(&p, &cols);
        t.push(&Small {
            epoch: 0,
            average_return: f64::NAN,
            env_steps: 1000,
        })
        .unwrap();
        t.push(&Small {
            epoch: 1,
            average_return: 12.5,
            env_steps: 2000,
        })
        .unwrap();
        assert_eq!(t.last_value("AverageReturn"), 12.5);
        assert!(t.last_value("NoSuchColumn").is_nan());
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "Epoch,AverageReturn,EnvSteps\n0,nan,1000\n1,12.5,2000\n"
        );
        let r = Progress::reopen(&p, &["Epoch", "AverageReturn", "EnvSteps"], 1).unwrap();
        assert_eq!(r.len(), 1);
        assert!(r.last_value("AverageReturn").is_nan());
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
        // A row of other columns does not go into the table.
        let mut other = Progress::new(&p, &["Epoch", "EnvSteps"]);
        let e = other
            .push(&Small {
                epoch: 2,
                average_return: 1.0,
                env_steps: 3000,
            })
            .unwrap_err();
        assert!(e.message.contains("Epoch,AverageReturn,EnvSteps"), "{e}");
        // Nor does a row without field names.
        assert!(encode(&[1.0, 2.0]).is_err());
        std::fs::write(&p, "Epoch,AverageReturn\n0,abc\n").unwrap();
        let e = read(&p).unwrap_err();
        assert!(
            e.message.contains("AverageReturn") && e.message.contains("abc"),
            "{e}"
        );
    }
}
