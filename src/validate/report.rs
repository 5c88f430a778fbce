//! Every entry of a published-quantities file judged, and the report's renderings: a text
//! table, JSON, and the Markdown block `docs/VALIDATION.md` keeps between its markers.

use super::compute::Context;
use super::published::{Bound, Entry, PublishedFile, Role};
use super::verdict::{Judgement, Verdict, judge};
use crate::error::{Error, ErrorKind, Result};
use crate::report::{eng_sig, render_table};
use serde::Serialize;
use std::path::Path;

/// The line that opens the generated block of `docs/VALIDATION.md`.
pub const BLOCK_BEGIN: &str =
    "<!-- psoc validate: begin (generated; edit docs/validation/published.json) -->";
/// The line that closes it.
pub const BLOCK_END: &str = "<!-- psoc validate: end -->";

/// One entry and what the model says of it.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub entry: Entry,
    /// The model's value, in the entry's unit (`None`: not modelled).
    pub model_value: Option<f64>,
    pub judgement: Judgement,
}

/// The whole file judged.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The file as read (its sources, for the citations).
    pub file: PublishedFile,
    pub rows: Vec<Row>,
}

impl Report {
    /// Compute every entry of `file`; the hardware and network files its computations name
    /// are read relative to `root`. An entry whose computation fails is an error naming it.
    pub fn measure(file: PublishedFile, root: &Path) -> Result<Report> {
        let mut ctx = Context::new(root);
        let mut rows = Vec::with_capacity(file.entries.len());
        for e in &file.entries {
            let model_value = match &e.compute {
                Some(c) => Some(
                    c.evaluate(&mut ctx)
                        .map_err(|err| err.context(format!("entry `{}`", e.id)))?,
                ),
                None => None,
            };
            let judgement = judge(e.role, e.value, model_value, e.tolerance.as_ref());
            rows.push(Row {
                entry: e.clone(),
                model_value,
                judgement,
            });
        }
        Ok(Report { file, rows })
    }

    /// How many entries have `verdict`.
    pub fn count(&self, verdict: Verdict) -> usize {
        self.rows
            .iter()
            .filter(|r| r.judgement.verdict == verdict)
            .count()
    }

    /// `Err` (exit code 3) when an entry that is evidence failed, naming them.
    pub fn outcome(&self) -> Result<()> {
        let failed: Vec<&str> = self
            .rows
            .iter()
            .filter(|r| r.judgement.fails_run)
            .map(|r| r.entry.id.as_str())
            .collect();
        if failed.is_empty() {
            Ok(())
        } else {
            Err(Error {
                field: None,
                kind: ErrorKind::TestFailed,
                message: format!(
                    "validate: {} of {} entries that are evidence failed: {}",
                    failed.len(),
                    self.rows
                        .iter()
                        .filter(|r| r.entry.role == Role::Evidence)
                        .count(),
                    failed.join(", ")
                ),
            })
        }
    }

    /// One line per entry: id, published value, model value, deviation, tolerance, verdict.
    pub fn text(&self) -> String {
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                vec![
                    r.entry.id.clone(),
                    value(r.entry.value, &r.entry.unit),
                    r.model_value.map_or("—".into(), |v| value(v, &r.entry.unit)),
                    deviation(r),
                    tolerance(&r.entry),
                    verdict_label(r),
                ]
            })
            .collect();
        let mut s = render_table(
            &["entry", "published", "model", "deviation", "tolerance", "verdict"],
            &rows,
        );
        s.push_str(&format!("\n{}\n", self.summary()));
        s
    }

    /// `N PASS, N FAIL, N CALIBRATED, N NOT MODELLED (of N entries)`.
    pub fn summary(&self) -> String {
        format!(
            "{} PASS, {} FAIL ({} of them identities), {} CALIBRATED, {} NOT MODELLED (of {} entries)",
            self.count(Verdict::Pass),
            self.count(Verdict::Fail),
            self.rows
                .iter()
                .filter(|r| r.judgement.verdict == Verdict::Fail && r.entry.role == Role::Identity)
                .count(),
            self.count(Verdict::Calibrated),
            self.count(Verdict::NotModelled),
            self.rows.len()
        )
    }

    /// The report as JSON: per entry the entry as written, `model_value` and the judgement.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "format": "psoc-validate/1",
            "summary": {
                "pass": self.count(Verdict::Pass),
                "fail": self.count(Verdict::Fail),
                "calibrated": self.count(Verdict::Calibrated),
                "not_modelled": self.count(Verdict::NotModelled),
                "entries": self.rows.len(),
            },
            "sources": self.file.sources,
            "rows": self.rows,
        })
    }

    /// The Markdown block of `docs/VALIDATION.md` (between [`BLOCK_BEGIN`] and [`BLOCK_END`],
    /// both included): the summary table, then each entry with its citation, how its number
    /// was obtained, the computation's result and the tolerance's reason.
    pub fn markdown(&self) -> String {
        let mut s = format!("{BLOCK_BEGIN}\n\n**{}.**\n\n", self.summary());
        s.push_str("| entry | quantity | published | model | deviation | tolerance | verdict |\n");
        s.push_str("|---|---|---|---|---|---|---|\n");
        for r in &self.rows {
            s.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} | **{}** |\n",
                r.entry.id,
                cell(&r.entry.quantity),
                value(r.entry.value, &r.entry.unit),
                r.model_value.map_or("—".into(), |v| value(v, &r.entry.unit)),
                deviation(r),
                tolerance(&r.entry),
                verdict_label(r),
            ));
        }
        for r in &self.rows {
            let e = &r.entry;
            s.push_str(&format!("\n### `{}`: {}\n\n", e.id, e.quantity));
            s.push_str(&format!(
                "- **Published**: {}; {}.\n",
                value(e.value, &e.unit),
                e.conditions
            ));
            if let Some(src) = self.file.sources.get(&e.source) {
                let year = src.year.map_or(String::new(), |y| format!(", {y}"));
                s.push_str(&format!(
                    "- **Source**: {}, \"{}\", {}{year} — {}; read: {}.\n",
                    src.authors,
                    src.title,
                    src.venue,
                    e.obtained.location,
                    access(src.access)
                ));
            }
            s.push_str(&format!("- **Obtained**: {}.", how(e.obtained.how)));
            if let Some(q) = &e.obtained.quote {
                s.push_str(&format!(" \"{}\"", q));
            }
            s.push('\n');
            if let Some(d) = &e.obtained.derivation {
                s.push_str(&format!("- **Derivation**: {d}\n"));
            }
            match (&e.compute, &e.not_modelled) {
                (Some(c), _) => s.push_str(&format!(
                    "- **Model**: {} from `{}`.\n",
                    r.model_value.map_or("—".into(), |v| value(v, &e.unit)),
                    serde_json::to_string(c).unwrap_or_default()
                )),
                (None, Some(why)) => s.push_str(&format!("- **Not modelled**: {why}\n")),
                (None, None) => {}
            }
            if let Some(t) = &e.tolerance {
                s.push_str(&format!("- **Tolerance** {}: {}\n", tolerance(e), t.reason));
            }
            s.push_str(&format!(
                "- **Role**: {}. **Verdict: {}.**\n",
                role(e.role),
                verdict_label(r)
            ));
            if let Some(n) = &e.note {
                s.push_str(&format!("- **Note**: {n}\n"));
            }
        }
        s.push_str(&format!("\n{BLOCK_END}\n"));
        s
    }

    /// `doc` with the block between its markers replaced by [`Report::markdown`]; an error
    /// when the markers are missing or out of order.
    pub fn splice_into(&self, doc: &str, origin: &str) -> Result<String> {
        let (Some(a), Some(b)) = (doc.find(BLOCK_BEGIN), doc.find(BLOCK_END)) else {
            return Err(Error::bad_input(format!(
                "{origin}: no generated block; valid: a file with the lines {BLOCK_BEGIN:?} and {BLOCK_END:?}"
            )));
        };
        if b < a {
            return Err(Error::bad_input(format!(
                "{origin}: the block's end marker comes before its begin marker"
            )));
        }
        let after = &doc[b + BLOCK_END.len()..];
        let after = after.strip_prefix('\n').unwrap_or(after);
        Ok(format!("{}{}{}", &doc[..a], self.markdown(), after))
    }

    /// The Markdown file `doc`'s block: with `update` rewritten in place (when it changed),
    /// returning the line to report; else checked, an error of kind TestFailed when it is out
    /// of date.
    pub fn refresh_doc(&self, doc: &Path, update: bool) -> Result<Option<String>> {
        let old = std::fs::read_to_string(doc).map_err(|e| Error::io_read(doc, e))?;
        let new = self.splice_into(&old, &doc.display().to_string())?;
        if !update && new != old {
            return Err(Error {
                field: None,
                kind: ErrorKind::TestFailed,
                message: format!(
                    "{}: the generated block is out of date; run `psoc validate --update-doc {}`",
                    doc.display(),
                    doc.display()
                ),
            });
        }
        if !update {
            return Ok(None);
        }
        if new != old {
            crate::report::write_atomic(doc, new.as_bytes())?;
        }
        let what = if new == old {
            "already current"
        } else {
            "rewritten"
        };
        Ok(Some(format!("{}: generated block {what}", doc.display())))
    }
}

/// `v` in engineering notation (4 significant digits) with the entry's unit (`1`: none).
fn value(v: f64, unit: &str) -> String {
    eng_sig(v, if unit == "1" { "" } else { unit }, 4)
        .trim()
        .to_string()
}

fn deviation(r: &Row) -> String {
    r.judgement
        .relative_deviation
        .map_or("—".into(), |d| format!("{:+.1} %", 100.0 * d))
}

fn tolerance(e: &Entry) -> String {
    match &e.tolerance {
        Some(t) => {
            let sign = match t.bound {
                None => "±",
                Some(Bound::AtLeast) => "≥ published −",
                Some(Bound::AtMost) => "≤ published +",
            };
            match (t.relative, t.absolute) {
                (Some(r), _) => format!("{sign}{} %", percent(r)),
                (None, Some(a)) => format!("{sign}{}", value(a, &e.unit)),
                _ => "—".into(),
            }
        }
        None => "—".into(),
    }
}

/// A fraction as a percentage without float noise: 0.06 → "6", 0.015 → "1.5".
fn percent(r: f64) -> String {
    let s = format!("{:.3}", 100.0 * r);
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn verdict_label(r: &Row) -> String {
    let v = r.judgement.verdict.label();
    match (r.judgement.verdict, r.entry.role) {
        (Verdict::Pass | Verdict::Fail, Role::Identity) => format!("{v} (identity)"),
        (Verdict::Calibrated, _) => match r.judgement.within_tolerance {
            Some(true) => format!("{v} (fits)"),
            Some(false) => format!("{v} (off)"),
            None => v.to_string(),
        },
        _ => v.to_string(),
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn how(h: super::published::How) -> &'static str {
    use super::published::How;
    match h {
        How::Text => "read from the text",
        How::Table => "read from a table",
        How::Figure => "digitised from a figure",
        How::Derived => "derived",
    }
}

fn access(a: super::published::Access) -> &'static str {
    use super::published::Access;
    match a {
        Access::FullText => "the full text",
        Access::AbstractOnly => "the abstract only",
        Access::Secondary => "as quoted by another text",
    }
}

fn role(r: Role) -> &'static str {
    match r {
        Role::Evidence => "evidence (the model was not fitted to it)",
        Role::Calibrated => "calibrated (the model was fitted to it; no evidence)",
        Role::Identity => "an identity of the model (never fails the run)",
    }
}
