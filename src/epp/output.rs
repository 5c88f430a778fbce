//! What every workload's report offers its client, alike for the six workloads: the notes on
//! architectures it could not measure, the text and JSON reports, and its files.

use crate::error::Result;
use std::path::Path;

/// A workload's report, as `psoc epp` shows and writes it.
pub trait WorkloadReport {
    /// One line per architecture that could not serve the workload (a finding, not an error).
    fn notes(&self) -> &[String] {
        &[]
    }
    /// The report as tables.
    fn text(&self) -> String;
    /// The report as JSON.
    fn json(&self) -> serde_json::Value;
    /// Write the report's files into `out`; returns their names, for the user.
    fn write(&self, out: &Path) -> Result<String>;
}

/// The report as its client shows it: JSON, or the tables and, when its files were written
/// into `out` (they are in either case), a line naming them.
pub fn shown(r: &dyn WorkloadReport, json: bool, out: Option<&Path>) -> Result<String> {
    let mut s = match json {
        true => crate::report::pretty_json(&r.json())? + "\n",
        false => r.text(),
    };
    if let Some(out) = out {
        let names = r.write(out)?;
        if !json {
            s += &format!("\nwritten: {}/{names}\n", out.display());
        }
    }
    Ok(s)
}
