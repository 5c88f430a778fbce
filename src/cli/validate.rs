//! `psoc validate`: the model's values of the quantities the PCMOS literature published,
//! each judged PASS, FAIL, CALIBRATED or NOT MODELLED (`docs/VALIDATION.md`).

use psoc::error::{Error, Result};
use psoc::report::{pretty_json, write_atomic};
use psoc::validate::{PublishedFile, Report};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The file of published quantities (`psoc-published/1`).
    #[arg(long, default_value = "docs/validation/published.json")]
    pub published: PathBuf,
    /// The directory the entries' hardware and network paths are relative to.
    #[arg(long, default_value = ".")]
    pub root: PathBuf,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Rewrite the generated block of this Markdown file (e.g. docs/VALIDATION.md) in place.
    #[arg(long, value_name = "FILE")]
    pub update_doc: Option<PathBuf>,
    /// Exit 0 when the block of this Markdown file is what the report gives, 3 when it is out
    /// of date (for a test or CI).
    #[arg(long, value_name = "FILE", conflicts_with = "update_doc")]
    pub check_doc: Option<PathBuf>,
}

/// Judge every entry; print the report; exit 3 when an entry that is evidence failed.
pub fn run(a: &Args) -> Result<()> {
    let file = PublishedFile::load(&a.published)?;
    let report = Report::measure(file, &a.root)?;
    if a.json {
        println!("{}", pretty_json(&report.json())?);
    } else {
        print!("{}", report.text());
    }
    for doc in [&a.update_doc, &a.check_doc].into_iter().flatten() {
        let old = std::fs::read_to_string(doc).map_err(|e| Error::io_read(doc, e))?;
        let new = report.splice_into(&old, &doc.display().to_string())?;
        if a.update_doc.is_some() {
            if new != old {
                write_atomic(doc, new.as_bytes())?;
            }
            eprintln!(
                "{}: generated block {}",
                doc.display(),
                if new == old {
                    "already current"
                } else {
                    "rewritten"
                }
            );
        } else if new != old {
            return Err(Error {
                field: None,
                kind: psoc::error::ErrorKind::TestFailed,
                message: format!(
                    "{}: the generated block is out of date; run `psoc validate --update-doc {}`",
                    doc.display(),
                    doc.display()
                ),
            });
        }
    }
    report.outcome()
}
