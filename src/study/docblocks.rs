//! Generated blocks in the results documents (`docs/RESULTS.md`, `docs/POWER.md`,
//! `docs/CODESIGN.md`): a table a document quotes from a grid's report is made by the report
//! itself, run on the committed (packed) grid, so the document cannot drift from the data.
//!
//! A block is
//!
//! ```text
//! <!-- psoc sweep doc: begin FILE#N [cols=I,J,…]: sweep report|power|pilot ARGS… -->
//!
//! | … the N-th Markdown table of FILE, its columns I, J, … (1-based; all by default) … |
//!
//! <!-- psoc sweep doc: end -->
//! ```
//!
//! `psoc sweep doc --update-doc DOC` runs each block's command (`psoc ARGS --out TMP`, from the
//! folder the command is started in, the repository root) and writes the table between the
//! lines; `--check-doc DOC` fails (exit 3) when a block differs from what its command makes now.

use crate::error::{Error, ErrorKind, Result};
use std::collections::HashMap;
use std::path::Path;

/// The opening of a block's first line.
pub const BEGIN: &str = "<!-- psoc sweep doc: begin ";
/// A block's last line.
pub const END: &str = "<!-- psoc sweep doc: end -->";

/// One block's specification, parsed from its first line.
#[derive(Debug, Clone, PartialEq)]
struct Spec {
    file: String,
    table: usize,
    cols: Option<Vec<usize>>,
    args: Vec<String>,
}

fn parse_spec(line: &str, origin: &str, lineno: usize) -> Result<Spec> {
    let bad = |m: &str| {
        Error::bad_input(format!(
            "{origin}: line {lineno}: {m}; valid: {BEGIN}FILE#N [cols=I,J,…]: sweep report|power|pilot ARGS… -->"
        ))
    };
    let body = line
        .strip_prefix(BEGIN)
        .and_then(|s| s.strip_suffix("-->"))
        .ok_or_else(|| bad("not a block's first line"))?;
    let (head, cmd) = body
        .split_once(": ")
        .ok_or_else(|| bad("no `: ` before the command"))?;
    let mut head = head.split_whitespace();
    let target = head.next().ok_or_else(|| bad("no FILE#N"))?;
    let (file, n) = target
        .split_once('#')
        .ok_or_else(|| bad("no `#N` after the file"))?;
    let table: usize = n
        .parse()
        .ok()
        .filter(|n| *n >= 1)
        .ok_or_else(|| bad("N is not a table number ≥ 1"))?;
    if file.is_empty() || file.contains("..") || file.starts_with('/') {
        return Err(bad(&format!("`{file}` is not a file the command writes")));
    }
    let mut cols = None;
    for h in head {
        let list = h.strip_prefix("cols=").ok_or_else(|| bad(&format!("`{h}`")))?;
        let c: Option<Vec<usize>> = list
            .split(',')
            .map(|c| c.parse().ok().filter(|c| *c >= 1))
            .collect();
        cols = Some(c.ok_or_else(|| bad(&format!("`{h}`: columns are numbers ≥ 1")))?);
    }
    let args: Vec<String> = cmd.split_whitespace().map(String::from).collect();
    let allowed = args.len() >= 3
        && args[0] == "sweep"
        && ["report", "power", "pilot"].contains(&args[1].as_str())
        && !args.iter().any(|a| a == "--out");
    if !allowed {
        return Err(bad(&format!(
            "`{cmd}`: the command is `sweep report|power|pilot DIR …` without --out"
        )));
    }
    Ok(Spec {
        file: file.into(),
        table,
        cols,
        args,
    })
}

/// The N-th Markdown table (1-based) of `text`, its columns `cols` only when given.
fn table(text: &str, n: usize, cols: &Option<Vec<usize>>, what: &str) -> Result<String> {
    let mut tables: Vec<Vec<&str>> = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        if line.starts_with('|') {
            if !inside {
                tables.push(Vec::new());
            }
            tables.last_mut().expect("pushed").push(line);
            inside = true;
        } else {
            inside = false;
        }
    }
    let t = tables
        .get(n - 1)
        .ok_or_else(|| Error::bad_input(format!("{what}: has {} tables, not {n}", tables.len())))?;
    let mut out = String::new();
    for line in t {
        let cells: Vec<&str> = line
            .trim_end()
            .trim_start_matches('|')
            .trim_end_matches('|')
            .split('|')
            .collect();
        let chosen: Vec<&str> = match cols {
            None => cells.clone(),
            Some(c) => c
                .iter()
                .map(|i| {
                    cells.get(i - 1).copied().ok_or_else(|| {
                        Error::bad_input(format!("{what}: table {n} has {} columns, not {i}", cells.len()))
                    })
                })
                .collect::<Result<_>>()?,
        };
        out.push('|');
        for c in chosen {
            out.push_str(c);
            out.push('|');
        }
        out.push('\n');
    }
    Ok(out)
}

/// Run `exe ARGS --out TMP` in `root` and return the text of every file it wrote, by name.
fn run(exe: &Path, root: &Path, args: &[String], k: usize) -> Result<HashMap<String, String>> {
    let tmp = std::env::temp_dir().join(format!("psoc-sweep-doc-{}-{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let out = std::process::Command::new(exe)
        .args(args)
        .arg("--out")
        .arg(&tmp)
        .current_dir(root)
        .output()
        .map_err(|e| Error::internal(format!("{}: cannot run: {e}", exe.display())))?;
    let mut files = HashMap::new();
    if out.status.success() {
        let mut stack = vec![tmp.clone()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).map_err(|e| Error::io_read(&d, e))? {
                let p = e.map_err(|e| Error::io_read(&d, e))?.path();
                if p.is_dir() {
                    stack.push(p);
                } else if let (Ok(rel), Ok(t)) = (p.strip_prefix(&tmp), std::fs::read_to_string(&p)) {
                    files.insert(rel.to_string_lossy().into_owned(), t);
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    if !out.status.success() {
        return Err(Error::bad_input(format!(
            "`psoc {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    Ok(files)
}

/// `doc` with every block's table made anew; `origin` names it in errors.
pub fn splice(doc: &str, origin: &str, exe: &Path, root: &Path) -> Result<String> {
    let mut out = String::new();
    let mut lines = doc.split_inclusive('\n').enumerate();
    let mut made: HashMap<Vec<String>, HashMap<String, String>> = HashMap::new();
    let mut blocks = 0;
    while let Some((i, line)) = lines.next() {
        out.push_str(line);
        if !line.starts_with(BEGIN) {
            continue;
        }
        let spec = parse_spec(line.trim_end(), origin, i + 1)?;
        let mut closed = false;
        for (_, l) in lines.by_ref() {
            if l.trim_end() == END {
                closed = true;
                break;
            }
        }
        if !closed {
            return Err(Error::bad_input(format!(
                "{origin}: line {}: the block has no `{END}`",
                i + 1
            )));
        }
        if !made.contains_key(&spec.args) {
            let files = run(exe, root, &spec.args, made.len())?;
            made.insert(spec.args.clone(), files);
        }
        let what = format!(
            "{origin}: line {}: {} of `psoc {}`",
            i + 1,
            spec.file,
            spec.args.join(" ")
        );
        let text = made[&spec.args]
            .get(&spec.file)
            .ok_or_else(|| Error::bad_input(format!("{what}: the command wrote no such file")))?;
        out.push('\n');
        out.push_str(&table(text, spec.table, &spec.cols, &what)?);
        out.push('\n');
        out.push_str(END);
        out.push('\n');
        blocks += 1;
    }
    if blocks == 0 {
        return Err(Error::bad_input(format!(
            "{origin}: no generated block (`{BEGIN}…`)"
        )));
    }
    Ok(out)
}

/// One document of `psoc sweep doc`: with `update`, its blocks rewritten in place (when they
/// changed), else checked ([`check`]); returns the line to report on it.
pub fn refresh(doc: &Path, update: bool, exe: &Path, root: &Path) -> Result<String> {
    let old = std::fs::read_to_string(doc).map_err(|e| Error::io_read(doc, e))?;
    let origin = doc.display().to_string();
    let new = splice(&old, &origin, exe, root)?;
    if !update {
        check(&old, &new, &origin)?;
        return Ok(format!("{origin}: generated blocks up to date"));
    }
    if new != old {
        crate::report::write_atomic(doc, new.as_bytes())?;
    }
    let what = if new == old { "unchanged" } else { "rewritten" };
    Ok(format!("{origin}: generated blocks {what}"))
}

/// `--check-doc`: an error of kind TestFailed naming the first line that differs.
pub fn check(doc: &str, new: &str, origin: &str) -> Result<()> {
    if doc == new {
        return Ok(());
    }
    let line = doc
        .lines()
        .zip(new.lines())
        .position(|(a, b)| a != b)
        .unwrap_or_else(|| doc.lines().count().min(new.lines().count()))
        + 1;
    Err(Error {
        kind: ErrorKind::TestFailed,
        message: format!(
            "{origin}: line {line}: a generated block differs from its grid's report; run `psoc sweep doc --update-doc {origin}`"
        ),
        field: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spec_is_parsed_and_a_table_cut_out() {
        let s = parse_spec(
            "<!-- psoc sweep doc: begin decision.md#2 cols=1,3: sweep report docs/x --control keep=1 -->",
            "d",
            1,
        )
        .unwrap();
        assert_eq!(
            (s.file.as_str(), s.table, s.cols.clone()),
            ("decision.md", 2, Some(vec![1, 3]))
        );
        assert_eq!(s.args, ["sweep", "report", "docs/x", "--control", "keep=1"]);
        for bad in [
            "<!-- psoc sweep doc: begin a.md#0: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1: train --out x -->",
            "<!-- psoc sweep doc: begin ../a.md#1: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1: sweep report x --out y -->",
            "<!-- psoc sweep doc: begin a.md#1 cols=0: sweep report x -->",
        ] {
            assert!(
                parse_spec(bad, "d", 7).unwrap_err().message.contains("d: line 7"),
                "{bad}"
            );
        }
        let md = "# t\n\n| a | b | c |\n|---|---|---|\n| 1 | 2 | 3 |\n\ntext\n\n| x |\n|---|\n| y |\n";
        assert_eq!(
            table(md, 1, &Some(vec![1, 3]), "w").unwrap(),
            "| a | c |\n|---|---|\n| 1 | 3 |\n"
        );
        assert_eq!(table(md, 2, &None, "w").unwrap(), "| x |\n|---|\n| y |\n");
        assert!(table(md, 3, &None, "w").is_err());
    }
}
