//! Generated blocks in the results documents (`docs/RESULTS.md`, `docs/POWER.md`,
//! `docs/CODESIGN.md`): a table a document quotes from a grid's report is made by the report
//! itself, run on the committed (packed) grid, so the document cannot drift from the data.
//!
//! A block is
//!
//! ```text
//! <!-- psoc sweep doc: begin FILE#N [pivot=K,…/F/V] [rows=I,J,…] [cols=I,J,…]: COMMAND -->
//!
//! | … the N-th Markdown table of FILE, as the selectors make it … |
//!
//! <!-- psoc sweep doc: end -->
//! ```
//!
//! with COMMAND `sweep report|power|pilot ARGS…` or `train compare ARGS…`. The selectors act in
//! the order written above, whatever the order on the line:
//! * `pivot=K,…/F/V`: one row per distinct value of the key columns K, … (in order of first
//!   appearance), one column per distinct value of column F, each cell column V of the row
//!   with those keys and that F (empty where there is none);
//! * `rows=I,J,…`: only those body rows (1-based, after the pivot), in that order; the header
//!   and its rule stay;
//! * `cols=I,J,…`: only those columns (1-based), in that order.
//!
//! A line `<!-- psoc sweep doc: files DIR: COMMAND -->` ties committed report files to their
//! command: every file under DIR (relative to the repository root) that the command also writes,
//! at the same path relative to its output folder, must equal what it writes now, byte for
//! byte; at least one must.
//!
//! `psoc sweep doc --update-doc DOC` runs each distinct command once (`psoc ARGS --out TMP`,
//! from the folder the command is started in, the repository root; several at a time) and
//! writes the tables between the lines and the tied files; `--check-doc DOC` fails (exit 3)
//! when a block or a tied file differs from what its command makes now.

use crate::error::{Error, ErrorKind, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The opening of a block's first line.
pub const BEGIN: &str = "<!-- psoc sweep doc: begin ";
/// The opening of a line tying report files to their command.
pub const FILES: &str = "<!-- psoc sweep doc: files ";
/// A block's last line.
pub const END: &str = "<!-- psoc sweep doc: end -->";

const VALID: &str = "<!-- psoc sweep doc: begin FILE#N [pivot=K,…/F/V] [rows=I,J,…] [cols=I,J,…]: COMMAND --> \
    or <!-- psoc sweep doc: files DIR: COMMAND -->, COMMAND `sweep report|power|pilot ARGS…` or `train compare ARGS…` without --out";

/// How a block makes its table out of the file's N-th table.
#[derive(Debug, Clone, PartialEq, Default)]
struct Select {
    /// Key columns, the column of the new columns' names, the value column (1-based).
    pivot: Option<(Vec<usize>, usize, usize)>,
    rows: Option<Vec<usize>>,
    cols: Option<Vec<usize>>,
}

/// One block's specification, parsed from its first line.
#[derive(Debug, Clone, PartialEq)]
struct Spec {
    file: String,
    table: usize,
    select: Select,
    args: Vec<String>,
}

/// A `files` line: the folder and the command.
#[derive(Debug, Clone, PartialEq)]
struct Tie {
    dir: String,
    args: Vec<String>,
}

fn numbers(list: &str) -> Option<Vec<usize>> {
    list.split(',')
        .map(|c| c.parse().ok().filter(|c| *c >= 1))
        .collect()
}

fn command(cmd: &str, bad: &dyn Fn(&str) -> Error) -> Result<Vec<String>> {
    let args: Vec<String> = cmd.split_whitespace().map(String::from).collect();
    let allowed = args.len() >= 3
        && ((args[0] == "sweep" && ["report", "power", "pilot"].contains(&args[1].as_str()))
            || (args[0] == "train" && args[1] == "compare"))
        && !args.iter().any(|a| a == "--out" || a.starts_with("--out="));
    if !allowed {
        return Err(bad(&format!(
            "`{cmd}`: the command is `sweep report|power|pilot DIR …` or `train compare …`, without --out"
        )));
    }
    Ok(args)
}

fn relative(path: &str) -> bool {
    !path.is_empty() && !path.split('/').any(|c| c == "..") && !path.starts_with('/')
}

fn parse_spec(line: &str, origin: &str, lineno: usize) -> Result<Spec> {
    let bad = |m: &str| Error::bad_input(format!("{origin}: line {lineno}: {m}; valid: {VALID}"));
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
    if !relative(file) {
        return Err(bad(&format!("`{file}` is not a file the command writes")));
    }
    let mut select = Select::default();
    for h in head {
        let (key, list) = h.split_once('=').ok_or_else(|| bad(&format!("`{h}`")))?;
        let dup = || bad(&format!("`{key}` given twice"));
        match key {
            "cols" | "rows" => {
                let v = numbers(list).ok_or_else(|| bad(&format!("`{h}`: {key} are numbers ≥ 1")))?;
                let slot = if key == "cols" {
                    &mut select.cols
                } else {
                    &mut select.rows
                };
                if slot.replace(v).is_some() {
                    return Err(dup());
                }
            }
            "pivot" => {
                let parts: Vec<&str> = list.split('/').collect();
                let p = match parts.as_slice() {
                    [k, f, v] => numbers(k)
                        .zip(numbers(f))
                        .zip(numbers(v))
                        .and_then(|((k, f), v)| (f.len() == 1 && v.len() == 1).then(|| (k, f[0], v[0]))),
                    _ => None,
                }
                .ok_or_else(|| bad(&format!("`{h}`: pivot=K,…/F/V, columns ≥ 1")))?;
                if select.pivot.replace(p).is_some() {
                    return Err(dup());
                }
            }
            _ => return Err(bad(&format!("`{h}`"))),
        }
    }
    Ok(Spec {
        file: file.into(),
        table,
        select,
        args: command(cmd, &bad)?,
    })
}

fn parse_tie(line: &str, origin: &str, lineno: usize) -> Result<Tie> {
    let bad = |m: &str| Error::bad_input(format!("{origin}: line {lineno}: {m}; valid: {VALID}"));
    let body = line
        .strip_prefix(FILES)
        .and_then(|s| s.strip_suffix("-->"))
        .ok_or_else(|| bad("not a `files` line"))?;
    let (dir, cmd) = body
        .split_once(": ")
        .ok_or_else(|| bad("no `: ` before the command"))?;
    let dir = dir.trim().trim_end_matches('/');
    if !relative(dir) || dir.contains(char::is_whitespace) {
        return Err(bad(&format!("`{dir}` is not a folder of the repository")));
    }
    Ok(Tie {
        dir: dir.into(),
        args: command(cmd, &bad)?,
    })
}

/// The cells of a table line, as written between its bars.
fn cells(line: &str) -> Vec<String> {
    let line = line.trim_end().trim_start_matches('|').trim_end_matches('|');
    // A cell's own pipe is escaped (`\|`, Markdown's way), so only a bare one ends a cell.
    let (mut out, mut cell, mut escaped) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        if c == '|' && !escaped {
            out.push(std::mem::take(&mut cell));
        } else {
            cell.push(c);
        }
        escaped = c == '\\' && !escaped;
    }
    out.push(cell);
    out
}

/// The N-th Markdown table (1-based) of `text`, as `select` makes it.
fn table(text: &str, n: usize, select: &Select, what: &str) -> Result<String> {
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
    let mut grid: Vec<Vec<String>> = t.iter().map(|l| cells(l)).collect();
    if grid.len() < 2 {
        return Err(Error::bad_input(format!(
            "{what}: table {n} has no header and rule"
        )));
    }
    let width = grid.iter().map(Vec::len).min().unwrap_or(0);
    let col = |i: usize, name: &str| {
        if i > width {
            Err(Error::bad_input(format!(
                "{what}: table {n} has {width} columns, not {i} ({name})"
            )))
        } else {
            Ok(i - 1)
        }
    };
    if let Some((keys, f, v)) = &select.pivot {
        let keys: Vec<usize> = keys.iter().map(|k| col(*k, "pivot")).collect::<Result<_>>()?;
        let (f, v) = (col(*f, "pivot")?, col(*v, "pivot")?);
        let trim = |c: &String| c.trim().to_string();
        let mut names: Vec<String> = Vec::new();
        let mut rows: Vec<(Vec<String>, HashMap<String, String>)> = Vec::new();
        for r in &grid[2..] {
            let key: Vec<String> = keys.iter().map(|&k| trim(&r[k])).collect();
            let name = trim(&r[f]);
            if !names.contains(&name) {
                names.push(name.clone());
            }
            let at = match rows.iter().position(|(k, _)| *k == key) {
                Some(i) => i,
                None => {
                    rows.push((key, HashMap::new()));
                    rows.len() - 1
                }
            };
            rows[at].1.insert(name, trim(&r[v]));
        }
        let pad = |c: &str| format!(" {c} ");
        let mut head: Vec<String> = keys.iter().map(|&k| pad(grid[0][k].trim())).collect();
        head.extend(names.iter().map(|c| pad(c)));
        let rule = vec!["---".to_string(); head.len()];
        let mut out = vec![head, rule];
        for (key, at) in rows {
            let mut r: Vec<String> = key.iter().map(|c| pad(c)).collect();
            r.extend(names.iter().map(|c| pad(at.get(c).map_or("", |s| s.as_str()))));
            out.push(r);
        }
        grid = out;
    }
    if let Some(rows) = &select.rows {
        let body = grid.len() - 2;
        let mut out = grid[..2].to_vec();
        for &r in rows {
            if r > body {
                return Err(Error::bad_input(format!(
                    "{what}: table {n} has {body} rows, not {r}"
                )));
            }
            out.push(grid[r + 1].clone());
        }
        grid = out;
    }
    if let Some(cols) = &select.cols {
        let width = grid.iter().map(Vec::len).min().unwrap_or(0);
        for &c in cols {
            if c > width {
                return Err(Error::bad_input(format!(
                    "{what}: table {n} has {width} columns, not {c}"
                )));
            }
        }
        grid = grid
            .iter()
            .map(|r| cols.iter().map(|&c| r[c - 1].clone()).collect())
            .collect();
    }
    let mut out = String::new();
    for r in grid {
        out.push('|');
        for c in r {
            out.push_str(&c);
            out.push('|');
        }
        out.push('\n');
    }
    Ok(out)
}

/// Run `exe ARGS --out TMP` in `root` and return the text of every file it wrote, by its path
/// relative to TMP (`/`-separated).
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
                    let rel: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
                    files.insert(rel.join("/"), t);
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

/// Run every command of `cmds` (distinct), several at a time, each with its own output folder.
fn run_all(
    exe: &Path,
    root: &Path,
    cmds: &[Vec<String>],
) -> Result<HashMap<Vec<String>, HashMap<String, String>>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::Mutex::new(Vec::new());
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4)
        .min(cmds.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(args) = cmds.get(k) else { break };
                    let r = run(exe, root, args, k);
                    done.lock().expect("no panic while held").push((k, r));
                }
            });
        }
    });
    let mut done = done.into_inner().expect("no panic while held");
    done.sort_by_key(|(k, _)| *k);
    let mut made = HashMap::new();
    for (k, r) in done {
        made.insert(cmds[k].clone(), r?);
    }
    Ok(made)
}

/// A report file tied to its command by a `files` line.
#[derive(Debug, Clone, PartialEq)]
pub struct TiedFile {
    /// Relative to the repository root.
    pub path: PathBuf,
    /// What the command writes now.
    pub text: String,
    /// The committed file differs from it.
    pub differs: bool,
}

/// A document made anew: its text and its tied files.
#[derive(Debug, Clone, PartialEq)]
pub struct Spliced {
    pub text: String,
    pub files: Vec<TiedFile>,
}

enum Item {
    Text(String),
    Block(usize, Spec),
    Tie(usize, Tie),
}

/// Every committed file under `dir` (relative to `root`), by its path relative to `dir`.
fn files_under(root: &Path, dir: &str) -> Result<Vec<String>> {
    let top = root.join(dir);
    let mut out = Vec::new();
    let mut stack = vec![top.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).map_err(|e| Error::io_read(&d, e))? {
            let p = e.map_err(|e| Error::io_read(&d, e))?.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(rel) = p.strip_prefix(&top) {
                let rel: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
                out.push(rel.join("/"));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// A document's lines, with its blocks and `files` lines parsed.
fn parse(doc: &str, origin: &str) -> Result<Vec<Item>> {
    let mut items = Vec::new();
    let mut lines = doc.split_inclusive('\n').enumerate();
    while let Some((i, line)) = lines.next() {
        if line.starts_with(FILES) {
            items.push(Item::Text(line.to_string()));
            items.push(Item::Tie(i + 1, parse_tie(line.trim_end(), origin, i + 1)?));
            continue;
        }
        items.push(Item::Text(line.to_string()));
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
        items.push(Item::Block(i + 1, spec));
    }
    if !items.iter().any(|it| !matches!(it, Item::Text(_))) {
        return Err(Error::bad_input(format!(
            "{origin}: no generated block (`{BEGIN}…`)"
        )));
    }
    Ok(items)
}

/// Every document of `docs` (its text and the name errors give it) with its blocks' tables made
/// anew, and the files its `files` lines tie. Each distinct command, over all the documents,
/// runs once; the studies (`--study`, the slowest) start first.
pub fn splice_all(docs: &[(String, String)], exe: &Path, root: &Path) -> Result<Vec<Spliced>> {
    let parsed: Vec<Vec<Item>> = docs
        .iter()
        .map(|(text, origin)| parse(text, origin))
        .collect::<Result<_>>()?;
    let mut cmds: Vec<Vec<String>> = Vec::new();
    for it in parsed.iter().flatten() {
        let args = match it {
            Item::Block(_, s) => &s.args,
            Item::Tie(_, t) => &t.args,
            Item::Text(_) => continue,
        };
        if !cmds.contains(args) {
            cmds.push(args.clone());
        }
    }
    cmds.sort_by_key(|c| !c.iter().any(|a| a == "--study"));
    let made = run_all(exe, root, &cmds)?;
    parsed
        .into_iter()
        .zip(docs)
        .map(|(items, (_, origin))| render(items, origin, root, &made))
        .collect()
}

/// `doc` with every block's table made anew, and the files its `files` lines tie; `origin`
/// names it in errors.
pub fn splice(doc: &str, origin: &str, exe: &Path, root: &Path) -> Result<Spliced> {
    let mut all = splice_all(&[(doc.to_string(), origin.to_string())], exe, root)?;
    Ok(all.remove(0))
}

type Made = HashMap<Vec<String>, HashMap<String, String>>;

fn render(items: Vec<Item>, origin: &str, root: &Path, made: &Made) -> Result<Spliced> {
    let mut out = String::new();
    let mut files = Vec::new();
    for it in items {
        match it {
            Item::Text(t) => out.push_str(&t),
            Item::Block(line, spec) => {
                let what = format!(
                    "{origin}: line {line}: {} of `psoc {}`",
                    spec.file,
                    spec.args.join(" ")
                );
                let text = made[&spec.args]
                    .get(&spec.file)
                    .ok_or_else(|| Error::bad_input(format!("{what}: the command wrote no such file")))?;
                out.push('\n');
                out.push_str(&table(text, spec.table, &spec.select, &what)?);
                out.push('\n');
                out.push_str(END);
                out.push('\n');
            }
            Item::Tie(line, tie) => {
                let what = format!(
                    "{origin}: line {line}: {} of `psoc {}`",
                    tie.dir,
                    tie.args.join(" ")
                );
                let written = &made[&tie.args];
                let mut n = 0;
                for rel in files_under(root, &tie.dir).map_err(|e| e.context(&what))? {
                    let Some(text) = written.get(&rel) else { continue };
                    let path = Path::new(&tie.dir).join(&rel);
                    let old = std::fs::read(root.join(&path)).map_err(|e| Error::io_read(&path, e))?;
                    files.push(TiedFile {
                        differs: old != text.as_bytes(),
                        path,
                        text: text.clone(),
                    });
                    n += 1;
                }
                if n == 0 {
                    return Err(Error::bad_input(format!(
                        "{what}: the folder holds no file the command writes"
                    )));
                }
            }
        }
    }
    Ok(Spliced { text: out, files })
}

/// `psoc sweep doc`: every document of `docs` with its blocks made anew (each command run once
/// over all of them), then per document, when its flag says update, the document and the files
/// its `files` lines tie rewritten where they changed, else checked ([`check`]). Returns one line
/// per document to report on it.
pub fn refresh_all(docs: &[(PathBuf, bool)], exe: &Path, root: &Path) -> Result<Vec<String>> {
    let texts: Vec<(String, String)> = docs
        .iter()
        .map(|(d, _)| {
            let t = std::fs::read_to_string(d).map_err(|e| Error::io_read(d, e))?;
            Ok((t, d.display().to_string()))
        })
        .collect::<Result<_>>()?;
    let made = splice_all(&texts, exe, root)?;
    let mut lines = Vec::new();
    for (((doc, update), (old, origin)), new) in docs.iter().zip(&texts).zip(&made) {
        if !*update {
            check(old, new, origin)?;
            lines.push(format!("{origin}: generated blocks up to date"));
            continue;
        }
        if new.text != *old {
            crate::report::write_atomic(doc, new.text.as_bytes())?;
        }
        let mut rewritten = 0;
        for f in new.files.iter().filter(|f| f.differs) {
            crate::report::write_atomic(&root.join(&f.path), f.text.as_bytes())?;
            rewritten += 1;
        }
        let what = if new.text == *old {
            "unchanged"
        } else {
            "rewritten"
        };
        lines.push(format!(
            "{origin}: generated blocks {what}; {} tied report files, {rewritten} rewritten",
            new.files.len()
        ));
    }
    Ok(lines)
}

/// `--check-doc`: an error of kind TestFailed naming the first line that differs, or the first
/// tied file that does.
pub fn check(doc: &str, new: &Spliced, origin: &str) -> Result<()> {
    let failed = |message: String| Error {
        kind: ErrorKind::TestFailed,
        message,
        field: None,
    };
    if doc != new.text {
        let line = doc
            .lines()
            .zip(new.text.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| doc.lines().count().min(new.text.lines().count()))
            + 1;
        return Err(failed(format!(
            "{origin}: line {line}: a generated block differs from its grid's report; run `psoc sweep doc --update-doc {origin}`"
        )));
    }
    if let Some(f) = new.files.iter().find(|f| f.differs) {
        return Err(failed(format!(
            "{origin}: {} differs from what its command writes now; run `psoc sweep doc --update-doc {origin}`",
            f.path.display()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_escaped_pipe_stays_in_its_cell() {
        let c = cells("| keep=0.9 | d = 0: 0.0174; \\|d\\| ≥ δ: 0.7123 | open |");
        assert_eq!(
            c,
            [" keep=0.9 ", " d = 0: 0.0174; \\|d\\| ≥ δ: 0.7123 ", " open "]
        );
        assert_eq!(cells("|a|b|"), ["a", "b"]);
    }

    #[test]
    fn a_spec_is_parsed_and_a_table_cut_out() {
        let s = parse_spec(
            "<!-- psoc sweep doc: begin decision.md#2 cols=1,3: sweep report docs/x --control keep=1 -->",
            "d",
            1,
        )
        .unwrap();
        assert_eq!(
            (s.file.as_str(), s.table, s.select.cols.clone()),
            ("decision.md", 2, Some(vec![1, 3]))
        );
        assert_eq!(s.args, ["sweep", "report", "docs/x", "--control", "keep=1"]);
        let s = parse_spec(
            "<!-- psoc sweep doc: begin env=a/report.md#1 rows=2 pivot=2,3/1/7: train compare a=x@k=1 -->",
            "d",
            1,
        )
        .unwrap();
        assert_eq!(
            (s.file.as_str(), s.select.rows.clone(), s.select.pivot.clone()),
            ("env=a/report.md", Some(vec![2]), Some((vec![2, 3], 1, 7)))
        );
        for bad in [
            "<!-- psoc sweep doc: begin a.md#0: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1: train --out x -->",
            "<!-- psoc sweep doc: begin a.md#1: train compare a=x --out y -->",
            "<!-- psoc sweep doc: begin ../a.md#1: sweep report x -->",
            "<!-- psoc sweep doc: begin a/../../a.md#1: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1: sweep report x --out y -->",
            "<!-- psoc sweep doc: begin a.md#1 cols=0: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1 rows=1 rows=2: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1 pivot=1/2: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1 pivot=1/2,3/4: sweep report x -->",
            "<!-- psoc sweep doc: begin a.md#1 sort=1: sweep report x -->",
        ] {
            assert!(
                parse_spec(bad, "d", 7).unwrap_err().message.contains("d: line 7"),
                "{bad}"
            );
        }
        let t = parse_tie(
            "<!-- psoc sweep doc: files docs/r/x/report/: sweep report docs/r/x -->",
            "d",
            3,
        )
        .unwrap();
        assert_eq!((t.dir.as_str(), t.args.len()), ("docs/r/x/report", 3));
        for bad in [
            "<!-- psoc sweep doc: files /abs: sweep report x -->",
            "<!-- psoc sweep doc: files a/..: sweep report x -->",
            "<!-- psoc sweep doc: files a: psoc train x -->",
        ] {
            assert!(
                parse_tie(bad, "d", 3).unwrap_err().message.contains("d: line 3"),
                "{bad}"
            );
        }
        let md = "# t\n\n| a | b | c |\n|---|---|---|\n| 1 | 2 | 3 |\n\ntext\n\n| x |\n|---|\n| y |\n";
        let cols = |c: Vec<usize>| Select {
            cols: Some(c),
            ..Select::default()
        };
        assert_eq!(
            table(md, 1, &cols(vec![1, 3]), "w").unwrap(),
            "| a | c |\n|---|---|\n| 1 | 3 |\n"
        );
        assert_eq!(
            table(md, 2, &Select::default(), "w").unwrap(),
            "| x |\n|---|\n| y |\n"
        );
        assert!(table(md, 3, &Select::default(), "w").is_err());
        assert!(table(md, 1, &cols(vec![4]), "w").is_err());
    }

    #[test]
    fn rows_and_a_pivot_are_cut_out() {
        let md = "| facet | p | m | sd |\n|---|---|---|---|\n| A | e1 | auc | 0.1 |\n| A | e1 | fin | 0.2 |\n\
                  | B | e1 | auc | 0.3 |\n| B | e5 | auc | 0.4 |\n";
        let rows = Select {
            rows: Some(vec![3, 1]),
            cols: Some(vec![1, 4]),
            ..Select::default()
        };
        assert_eq!(
            table(md, 1, &rows, "w").unwrap(),
            "| facet | sd |\n|---|---|\n| B | 0.3 |\n| A | 0.1 |\n"
        );
        let pivot = Select {
            pivot: Some((vec![2, 3], 1, 4)),
            ..Select::default()
        };
        assert_eq!(
            table(md, 1, &pivot, "w").unwrap(),
            "| p | m | A | B |\n|---|---|---|---|\n| e1 | auc | 0.1 | 0.3 |\n| e1 | fin | 0.2 |  |\n| e5 | auc |  | 0.4 |\n"
        );
        let both = Select {
            pivot: Some((vec![2, 3], 1, 4)),
            rows: Some(vec![3]),
            cols: Some(vec![1, 4]),
        };
        assert_eq!(
            table(md, 1, &both, "w").unwrap(),
            "| p | B |\n|---|---|\n| e5 | 0.4 |\n"
        );
        let too_far = Select {
            rows: Some(vec![5]),
            ..Select::default()
        };
        assert!(
            table(md, 1, &too_far, "w")
                .unwrap_err()
                .message
                .contains("4 rows")
        );
    }
}
