//! `psoc validate`: the model's values of the quantities the PCMOS literature published,
//! each judged PASS, FAIL, CALIBRATED or NOT MODELLED (`docs/VALIDATION.md`).

use psoc::error::Result;
use psoc::report::pretty_json;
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
    match a.json {
        true => println!("{}", pretty_json(&report.json())?),
        false => print!("{}", report.text()),
    }
    let docs = [(&a.update_doc, true), (&a.check_doc, false)];
    for (doc, update) in docs.into_iter().filter_map(|(d, u)| Some((d.as_ref()?, u))) {
        if let Some(line) = report.refresh_doc(doc, update)? {
            eprintln!("{line}");
        }
    }
    report.outcome()
}
