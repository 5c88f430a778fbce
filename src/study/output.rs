//! What every study over a sweep's report shares (the report itself, the decisions, the
//! reward–energy front, the tolerance table): a Markdown text, a CSV table, its JSON, and
//! figures, written side by side into the report's folder.

use crate::error::Result;
use crate::report::{write_atomic, write_json};
use serde::Serialize;
use std::path::Path;

/// A study of a sweep, as `sweep report` writes it.
pub trait Study: Serialize + Sized {
    /// The stem of its files: `STEM.md`, `STEM.csv`, `STEM.json`.
    fn stem(&self) -> &'static str;
    /// What follows the grid's title in the Markdown heading (`: decisions`); by default
    /// nothing, as for the report itself.
    fn heading(&self) -> &'static str {
        ""
    }
    /// The study as Markdown, without its heading.
    fn markdown(&self) -> String;
    /// The study's table as CSV, with a header row.
    fn csv(&self) -> String;
    /// Its figures as (file name, SVG text), titled `title`; by default none.
    fn figures(&self, title: &str) -> Result<Vec<(String, String)>> {
        let _ = title;
        Ok(Vec::new())
    }

    /// Write `STEM.md` (headed `# TITLE…`), `STEM.csv`, `STEM.json` and the figures into
    /// `dir`, each atomically; returns the file names in that order.
    fn write(&self, dir: &Path, title: &str) -> Result<Vec<String>> {
        let stem = self.stem();
        let md = format!("# {title}{}\n\n{}", self.heading(), self.markdown());
        write_atomic(&dir.join(format!("{stem}.md")), md.as_bytes())?;
        write_atomic(&dir.join(format!("{stem}.csv")), self.csv().as_bytes())?;
        write_json(&dir.join(format!("{stem}.json")), self)?;
        let mut names = vec![
            format!("{stem}.md"),
            format!("{stem}.csv"),
            format!("{stem}.json"),
        ];
        for (name, svg) in self.figures(title)? {
            write_atomic(&dir.join(&name), svg.as_bytes())?;
            names.push(name);
        }
        Ok(names)
    }
}
