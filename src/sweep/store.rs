//! The packed form of a grid (`docs/sweeps.md`, "The results store") and the one loading layer
//! every reader of a grid goes through.
//!
//! `psoc sweep pack DIR` puts a grid's record (`sweep.json`, `runs.csv`, `looks.json`,
//! `decisions.json`) and every run's files (`config.json`, `progress.csv`, `done.json`,
//! `failed.json`, `variant.json`, `policy.json`) into one file, `DIR/pack.zst` (`psoc-pack/1`):
//! a zstd frame whose payload is a magic line, a JSON manifest line, the text files one after
//! another, and the progress tables as columns of f64 (byte planes, which compress far better
//! than their decimal text). A table is kept as columns only when its text is exactly what
//! progress.csv's writer makes of those numbers; any other file is kept as its bytes. So
//! `psoc sweep unpack DIR` gives every file back byte for byte.
//!
//! Packing a planned grid is [`super::pack`]'s. [`read`] and [`exists`] find a file in its folder or, when the folder holds none, in the pack
//! of the grid above it: the report, power, pilot, the looks and the studies read a packed grid
//! as they read folders. Running a packed grid is refused ([`refuse_packed`]).

use crate::error::{Error, Result};
use crate::train::progress::fmt_value;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::Read;
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The packed grid's file, in the grid's folder.
pub const PACK_FILE: &str = "pack.zst";
/// The format of the payload.
pub const PACK_FORMAT: &str = "psoc-pack/1";
/// A grid's own files a pack holds (when present), in the order it holds them.
pub const GRID_FILES: [&str; 4] = ["sweep.json", "runs.csv", "looks.json", "decisions.json"];
/// A run folder's files a pack holds (when present); every other file of a run folder
/// (checkpoint.bin, host-formats.jsonl, run.lock, tb/) is left where it is.
pub const RUN_FILES: [&str; 6] = [
    "config.json",
    "done.json",
    "variant.json",
    "failed.json",
    "policy.json",
    "progress.csv",
];
/// The largest payload a pack may unpack to (the largest committed grid is 20 MB).
const MAX_PAYLOAD: u64 = 1 << 30;
/// zstd's level: packing is done once per grid, reading many times.
const LEVEL: i32 = 19;
/// zstd's window (2^27 = 128 MiB, the decoder's default limit): a grid's similar files match
/// across it.
const WINDOW_LOG: u32 = 27;

/// One file of a pack's manifest.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct Entry {
    /// Relative to the grid's folder, `/`-separated.
    path: String,
    /// A file kept as its bytes: their number in the text section.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bytes: Option<u64>,
    /// A progress table kept as columns: its rows, and its columns as indices into the
    /// manifest's `columns`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rows: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    columns: Option<Vec<u64>>,
}

/// The manifest: the second line of the payload.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    /// The grid's name (sweep.json's), for the reader's messages.
    name: String,
    /// Every column name of the tables, in order of first appearance.
    columns: Vec<String>,
    files: Vec<Entry>,
}

/// A grid's files, by their path relative to its folder.
pub type Files = BTreeMap<String, Vec<u8>>;

/// Whether `rel` is a file a pack may hold: a grid file, or `runs/DIGITS/RUN_FILE`.
pub(super) fn allowed(rel: &str) -> bool {
    if GRID_FILES.contains(&rel) {
        return true;
    }
    let parts: Vec<&str> = rel.split('/').collect();
    parts.len() == 3
        && parts[0] == "runs"
        && !parts[1].is_empty()
        && parts[1].len() <= 9
        && parts[1].bytes().all(|b| b.is_ascii_digit())
        && RUN_FILES.contains(&parts[2])
}

/// The rank of a file in the pack: grid files first, then each kind of run file together
/// (similar files side by side compress better), each in folder order.
fn rank(rel: &str) -> (usize, String) {
    if let Some(i) = GRID_FILES.iter().position(|g| *g == rel) {
        return (i, String::new());
    }
    let name = rel.rsplit('/').next().unwrap_or("");
    let k = RUN_FILES
        .iter()
        .position(|r| *r == name)
        .unwrap_or(RUN_FILES.len());
    (GRID_FILES.len() + k, rel.to_string())
}

/// The numbers of a progress.csv whose text is exactly what progress.csv's writer makes of
/// them (header line, then one line per row, `,`-separated, each value [`fmt_value`]), else
/// `None` (the file is then kept as its bytes).
fn as_table(bytes: &[u8]) -> Option<(Vec<String>, Vec<Vec<f64>>)> {
    let text = std::str::from_utf8(bytes).ok()?;
    let body = text.strip_suffix('\n')?;
    let mut lines = body.split('\n');
    let header: Vec<String> = lines.next()?.split(',').map(String::from).collect();
    if header
        .iter()
        .any(|h| h.is_empty() || h.contains('"') || h.contains('\r'))
    {
        return None;
    }
    let mut rows = Vec::new();
    for line in lines {
        let row: Vec<f64> = line
            .split(',')
            .map(|c| c.parse::<f64>().ok().filter(|v| fmt_value(*v) == c))
            .collect::<Option<_>>()?;
        if row.len() != header.len() {
            return None;
        }
        rows.push(row);
    }
    let mut header_set = BTreeSet::new();
    if !header.iter().all(|h| header_set.insert(h.as_str())) {
        return None;
    }
    Some((header, rows))
}

/// The text of a table: header line, then its rows.
fn table_text(header: &[&str], rows: &[Vec<f64>]) -> Vec<u8> {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        for (j, v) in r.iter().enumerate() {
            if j > 0 {
                s.push(',');
            }
            s.push_str(&fmt_value(*v));
        }
        s.push('\n');
    }
    s.into_bytes()
}

/// The payload of a pack of `files` (paths checked by the caller).
pub(super) fn encode(name: &str, files: &Files) -> Result<Vec<u8>> {
    let mut order: Vec<&String> = files.keys().collect();
    order.sort_by_key(|p| rank(p));
    let mut columns: Vec<String> = Vec::new();
    let mut col_index: HashMap<String, usize> = HashMap::new();
    let mut entries = Vec::new();
    let mut text = Vec::new();
    // per column: the values of every table holding it, in manifest order
    let mut by_col: Vec<Vec<f64>> = Vec::new();
    for p in order {
        let bytes = &files[p];
        let table = if p.ends_with("/progress.csv") {
            as_table(bytes).filter(|(h, r)| {
                let hs: Vec<&str> = h.iter().map(String::as_str).collect();
                table_text(&hs, r) == *bytes
            })
        } else {
            None
        };
        match table {
            Some((header, rows)) => {
                let mut idx = Vec::new();
                for (j, h) in header.iter().enumerate() {
                    let c = *col_index.entry(h.clone()).or_insert_with(|| {
                        columns.push(h.clone());
                        by_col.push(Vec::new());
                        columns.len() - 1
                    });
                    by_col[c].extend(rows.iter().map(|r| r[j]));
                    idx.push(c as u64);
                }
                entries.push(Entry {
                    path: p.clone(),
                    bytes: None,
                    rows: Some(rows.len() as u64),
                    columns: Some(idx),
                });
            }
            None => {
                text.extend_from_slice(bytes);
                entries.push(Entry {
                    path: p.clone(),
                    bytes: Some(bytes.len() as u64),
                    rows: None,
                    columns: None,
                });
            }
        }
    }
    let manifest = Manifest {
        format: PACK_FORMAT.into(),
        name: name.into(),
        columns,
        files: entries,
    };
    let mut out = format!("{PACK_FORMAT}\n").into_bytes();
    out.extend(serde_json::to_vec(&manifest).map_err(|e| Error::internal(format!("pack manifest: {e}")))?);
    out.push(b'\n');
    out.extend(text);
    for vals in &by_col {
        let n = vals.len();
        let mut planes = vec![0u8; 8 * n];
        for (i, v) in vals.iter().enumerate() {
            for (b, byte) in v.to_le_bytes().iter().enumerate() {
                planes[b * n + i] = *byte;
            }
        }
        out.extend(planes);
    }
    Ok(out)
}

/// The files of a payload; `what` names the pack in errors. Every length and index is checked
/// against the bytes at hand before it is used, so a lying pack is an error naming the field.
fn decode(payload: &[u8], what: &str) -> Result<(String, Files)> {
    let bad = |m: String| Error::bad_input(format!("{what}: {m}"));
    let magic = format!("{PACK_FORMAT}\n");
    if !payload.starts_with(magic.as_bytes()) {
        let head = String::from_utf8_lossy(&payload[..payload.len().min(16)]).into_owned();
        return Err(bad(format!("not a {PACK_FORMAT} pack (it starts with {head:?})")));
    }
    let rest = &payload[magic.len()..];
    let nl = rest
        .iter()
        .position(|b| *b == b'\n')
        .ok_or_else(|| bad("the manifest line has no end".into()))?;
    let m: Manifest = serde_json::from_slice(&rest[..nl]).map_err(|e| bad(format!("the manifest: {e}")))?;
    if m.format != PACK_FORMAT {
        return Err(bad(format!(
            "field `format`: `{}`; valid: {PACK_FORMAT}",
            m.format
        )));
    }
    let mut data = &rest[nl + 1..];
    let text_len = m
        .files
        .iter()
        .filter_map(|e| e.bytes)
        .try_fold(0u64, |a, b| a.checked_add(b));
    let text_len = text_len
        .filter(|t| *t <= data.len() as u64)
        .ok_or_else(|| bad("field `files[].bytes`: the files' lengths exceed the pack".into()))?
        as usize;
    let mut text = &data[..text_len];
    data = &data[text_len..];
    // columns: how many values each holds, checked against the bytes left
    let mut per_col = vec![0u64; m.columns.len()];
    let mut seen = BTreeSet::new();
    for (i, e) in m.files.iter().enumerate() {
        let field = |f: &str, v: &dyn std::fmt::Display| bad(format!("field `files[{i}].{f}`: `{v}`"));
        if !allowed(&e.path) {
            return Err(bad(format!(
                "field `files[{i}].path`: `{}` is not a file of a grid (valid: {}, runs/NNNN/{{{}}})",
                e.path,
                GRID_FILES.join(", "),
                RUN_FILES.join(",")
            )));
        }
        if !seen.insert(e.path.as_str()) {
            return Err(field("path", &format!("{} (twice)", e.path)));
        }
        match (e.bytes, e.rows, &e.columns) {
            (Some(_), None, None) => {}
            (None, Some(r), Some(cols)) if e.path.ends_with("/progress.csv") && !cols.is_empty() => {
                let mut uniq = BTreeSet::new();
                for c in cols {
                    if *c as usize >= per_col.len() || !uniq.insert(*c) {
                        return Err(field("columns", c));
                    }
                    per_col[*c as usize] = per_col[*c as usize]
                        .checked_add(r)
                        .ok_or_else(|| field("rows", &r))?;
                }
            }
            _ => {
                return Err(field(
                    "bytes",
                    &"a file has either `bytes` or a progress table's `rows` and `columns`",
                ));
            }
        }
    }
    let cells = per_col.iter().try_fold(0u64, |a, b| a.checked_add(*b));
    cells
        .and_then(|c| c.checked_mul(8))
        .filter(|b| *b == data.len() as u64)
        .ok_or_else(|| {
            bad(format!(
                "the tables' rows and columns do not account for the {} bytes of columns the pack holds",
                data.len()
            ))
        })?;
    // each column's values, now known to be in the pack
    let mut cols: Vec<&[u8]> = Vec::with_capacity(per_col.len());
    for n in &per_col {
        let (c, d) = data.split_at(*n as usize * 8);
        cols.push(c);
        data = d;
    }
    let mut taken = vec![0usize; per_col.len()];
    let mut files = Files::new();
    for e in &m.files {
        let bytes = match (e.bytes, e.rows, &e.columns) {
            (Some(b), _, _) => {
                let (f, t) = text.split_at(b as usize);
                text = t;
                f.to_vec()
            }
            (None, Some(r), Some(cs)) => {
                let r = r as usize;
                let names: Vec<&str> = cs.iter().map(|c| m.columns[*c as usize].as_str()).collect();
                let mut rows = vec![Vec::with_capacity(cs.len()); r];
                for c in cs {
                    let c = *c as usize;
                    let n = per_col[c] as usize;
                    for (i, row) in rows.iter_mut().enumerate() {
                        let k = taken[c] + i;
                        let mut b = [0u8; 8];
                        for (p, byte) in b.iter_mut().enumerate() {
                            *byte = cols[c][p * n + k];
                        }
                        row.push(f64::from_le_bytes(b));
                    }
                    taken[c] += r;
                }
                table_text(&names, &rows)
            }
            _ => unreachable!("checked above"),
        };
        files.insert(e.path.clone(), bytes);
    }
    Ok((m.name, files))
}

/// The payload of the pack file `path`, decompressed (at most [`MAX_PAYLOAD`] bytes).
fn payload(path: &Path) -> Result<Vec<u8>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io_read(path, e))?;
    let mut d = zstd::stream::read::Decoder::new(f).map_err(|e| Error::io_read(path, e))?;
    d.window_log_max(WINDOW_LOG)
        .map_err(|e| Error::io_read(path, e))?;
    let mut out = Vec::new();
    // The `thin` zstd build has no error strings, so zstd's own word would say nothing.
    d.take(MAX_PAYLOAD + 1).read_to_end(&mut out).map_err(|_| {
        Error::bad_input(format!(
            "{}: not a zstd-compressed {PACK_FORMAT} pack, or a damaged one (its zstd frame does not decode)",
            path.display()
        ))
    })?;
    if out.len() as u64 > MAX_PAYLOAD {
        return Err(Error::bad_input(format!(
            "{}: unpacks to more than {MAX_PAYLOAD} bytes; no grid is that large",
            path.display()
        )));
    }
    Ok(out)
}

/// The grid's name and files in the pack file `path`.
pub fn open(path: &Path) -> Result<(String, Files)> {
    decode(&payload(path)?, &path.display().to_string())
}

/// The zstd frame of a payload.
pub(super) fn compress(payload: &[u8]) -> Result<Vec<u8>> {
    let err = |e: std::io::Error| Error::internal(format!("zstd: {e}"));
    let mut enc = zstd::stream::write::Encoder::new(Vec::new(), LEVEL).map_err(err)?;
    enc.include_checksum(true).map_err(err)?;
    enc.long_distance_matching(true).map_err(err)?;
    enc.window_log(WINDOW_LOG).map_err(err)?;
    enc.set_pledged_src_size(Some(payload.len() as u64))
        .map_err(err)?;
    std::io::Write::write_all(&mut enc, payload).map_err(err)?;
    enc.finish().map_err(err)
}

/// Give the folders of the packed grid in `dir` back: every file of `DIR/pack.zst` written
/// byte for byte, then the pack removed. The whole pack is read and checked first, and the
/// files are written into a temporary folder beside them and renamed into place, so a pack
/// that lies leaves nothing behind. A file already in place must equal the pack's.
/// Returns the number of files written.
pub fn unpack(dir: &Path) -> Result<usize> {
    let target = dir.join(PACK_FILE);
    if !target.is_file() {
        return Err(Error::bad_input(format!(
            "{}: holds no {PACK_FILE}; `psoc sweep pack {}` makes one",
            dir.display(),
            dir.display()
        )));
    }
    let (_, files) = open(&target)?;
    let mut todo = Vec::new();
    for (rel, bytes) in &files {
        let dest = dir.join(rel);
        match std::fs::read(&dest) {
            Ok(have) if have == *bytes => {}
            Ok(_) => {
                return Err(Error::bad_input(format!(
                    "{}: exists and differs from the file in {}; move it away first",
                    dest.display(),
                    target.display()
                )));
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => todo.push(rel),
            Err(e) => return Err(Error::io_read(&dest, e)),
        }
    }
    let tmp = dir.join(format!(".unpack-{}.tmp", std::process::id()));
    let result = (|| -> Result<()> {
        for rel in &todo {
            let p = tmp.join(rel);
            if let Some(parent) = p.parent() {
                std::fs::create_dir_all(parent).map_err(|e| Error::io_write(parent, e))?;
            }
            std::fs::write(&p, &files[rel.as_str()]).map_err(|e| Error::io_write(&p, e))?;
        }
        move_into(&tmp, dir)
    })();
    let _ = std::fs::remove_dir_all(&tmp);
    result?;
    std::fs::remove_file(&target).map_err(|e| Error::io_write(&target, e))?;
    forget(&target);
    Ok(todo.len())
}

/// Rename every entry of `from` into `to`: a whole folder where `to` has none, else entry by entry.
fn move_into(from: &Path, to: &Path) -> Result<()> {
    let Ok(rd) = std::fs::read_dir(from) else {
        return Ok(());
    };
    for e in rd {
        let e = e.map_err(|e| Error::io_read(from, e))?;
        let dest = to.join(e.file_name());
        if e.path().is_dir() && dest.is_dir() {
            move_into(&e.path(), &dest)?;
        } else {
            std::fs::rename(e.path(), &dest).map_err(|err| Error::io_write(&dest, err))?;
        }
    }
    Ok(())
}

/// Whether the grid folder `dir` is packed.
pub fn is_packed(dir: &Path) -> bool {
    dir.join(PACK_FILE).is_file()
}

/// An error when the grid in `dir` is packed: running, planning or scheduling it would write
/// run folders beside the pack.
pub fn refuse_packed(dir: &Path, what: &str) -> Result<()> {
    if is_packed(dir) {
        return Err(Error::bad_input(format!(
            "{}: the grid is packed ({PACK_FILE}); `psoc sweep unpack {}` gives its folders back, then {what} it",
            dir.display(),
            dir.display()
        )));
    }
    Ok(())
}

type Cache = HashMap<PathBuf, (Option<std::time::SystemTime>, u64, Arc<Files>)>;
static PACKS: Mutex<Option<Cache>> = Mutex::new(None);

/// The files of the pack `file`, read once per process (again when the file changes).
fn cached(file: &Path) -> Result<Arc<Files>> {
    let meta = std::fs::metadata(file).map_err(|e| Error::io_read(file, e))?;
    let stamp = (meta.modified().ok(), meta.len());
    let mut g = PACKS.lock().unwrap_or_else(|e| e.into_inner());
    let cache = g.get_or_insert_with(HashMap::new);
    if let Some((m, l, f)) = cache.get(file)
        && (*m, *l) == stamp
    {
        return Ok(f.clone());
    }
    let (_, files) = open(file)?;
    let files = Arc::new(files);
    cache.insert(file.to_path_buf(), (stamp.0, stamp.1, files.clone()));
    Ok(files)
}

pub(super) fn forget(file: &Path) {
    let mut g = PACKS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(c) = g.as_mut() {
        c.remove(file);
    }
}

/// The pack above `path` and `path` relative to its grid folder, if a folder above holds one.
fn pack_above(path: &Path) -> Option<(PathBuf, String)> {
    for anc in path.ancestors().skip(1) {
        let f = if anc.as_os_str().is_empty() {
            PathBuf::from(PACK_FILE)
        } else {
            anc.join(PACK_FILE)
        };
        if f.is_file() {
            let rel = path.strip_prefix(anc).ok()?;
            let parts: Option<Vec<&str>> = rel
                .components()
                .map(|c| match c {
                    Component::Normal(s) => s.to_str(),
                    _ => None,
                })
                .collect();
            return Some((f, parts?.join("/")));
        }
    }
    None
}

/// The bytes of the file `path` of a grid: from its folder, or when it is not there from the
/// pack of the grid above it.
pub fn read(path: &Path) -> Result<Vec<u8>> {
    match std::fs::read(path) {
        Ok(b) => Ok(b),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if let Some((file, rel)) = pack_above(path) {
                let files = cached(&file)?;
                if let Some(b) = files.get(&rel) {
                    return Ok(b.clone());
                }
            }
            Err(Error::io_read(path, e))
        }
        Err(e) => Err(Error::io_read(path, e)),
    }
}

/// [`read`] as text.
pub fn read_to_string(path: &Path) -> Result<String> {
    String::from_utf8(read(path)?)
        .map_err(|_| Error::bad_input(format!("{}: not UTF-8 text", path.display())))
}

/// Whether the file `path` of a grid exists, in its folder or in the pack above it.
pub fn exists(path: &Path) -> bool {
    if path.exists() {
        return true;
    }
    match pack_above(path) {
        Some((file, rel)) => cached(&file).map(|f| f.contains_key(&rel)).unwrap_or(false),
        None => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Files {
        let mut f = Files::new();
        f.insert("sweep.json".into(), b"{\"format\": \"psoc-sweep/1\"}\n".to_vec());
        f.insert("runs.csv".into(), b"index,folder,seed\n0,runs/0,1\n".to_vec());
        f.insert("runs/0/config.json".into(), b"{}".to_vec());
        f.insert(
            "runs/0/progress.csv".into(),
            b"Epoch,AverageReturn,x\n0,nan,1.5\n1,-0,0.1\n2,inf,-3\n".to_vec(),
        );
        f.insert("runs/3/progress.csv".into(), b"Epoch\n1e300\n".to_vec());
        f.insert(
            "runs/1/progress.csv".into(),
            b"Epoch,AverageReturn\n0,1.50\n".to_vec(),
        );
        f.insert(
            "runs/2/progress.csv".into(),
            b"AverageReturn,Epoch\n3,7\n".to_vec(),
        );
        f
    }

    #[test]
    fn a_payload_gives_its_files_back_byte_for_byte() {
        let f = sample();
        let p = encode("t", &f).unwrap();
        let (name, back) = decode(&p, "t").unwrap();
        assert_eq!(name, "t");
        assert_eq!(back, f);
        // fmt_value writes 1e300 as 1000…0 and 1.50 as 1.5: those tables are kept as bytes
        let s = String::from_utf8_lossy(&p);
        assert!(s.contains("\"path\":\"runs/1/progress.csv\",\"bytes\""), "{s}");
        assert!(s.contains("\"path\":\"runs/3/progress.csv\",\"bytes\""), "{s}");
        assert!(s.contains("\"path\":\"runs/2/progress.csv\",\"rows\":1"), "{s}");
        let z = compress(&p).unwrap();
        let mut d = zstd::stream::read::Decoder::new(z.as_slice()).unwrap();
        let mut out = Vec::new();
        d.read_to_end(&mut out).unwrap();
        assert_eq!(out, p);
    }

    #[test]
    fn a_lying_payload_is_an_error_naming_the_field() {
        let p = encode("t", &sample()).unwrap();
        let text = String::from_utf8_lossy(&p).into_owned();
        let nl = text.find('\n').unwrap();
        let end = nl + 1 + text[nl + 1..].find('\n').unwrap();
        let manifest = &text[nl + 1..end];
        let body = &p[end..];
        let with = |m: String| {
            let mut v = format!("{PACK_FORMAT}\n{m}").into_bytes();
            v.extend_from_slice(body);
            decode(&v, "x.zst").unwrap_err().message
        };
        for (from, to, needle) in [
            ("\"runs/0/config.json\"", "\"../etc/passwd\"", "files[2].path"),
            ("\"runs/0/config.json\"", "\"/etc/passwd\"", "files[2].path"),
            ("\"runs/0/config.json\"", "\"runs/0/../../x\"", "files[2].path"),
            (
                "\"runs/0/config.json\"",
                "\"runs/0/checkpoint.bin\"",
                "files[2].path",
            ),
            (
                "\"runs/0/config.json\",\"bytes\":2",
                "\"runs/0/config.json\",\"bytes\":99999999999",
                "bytes",
            ),
            ("\"rows\":3", "\"rows\":18446744073709551615", "files["),
            ("\"rows\":3", "\"rows\":4", "do not account"),
            ("\"columns\":[0,1,2]", "\"columns\":[0,1,9]", "columns"),
            ("\"columns\":[0,1,2]", "\"columns\":[0,1,1]", "columns"),
            (
                "\"format\":\"psoc-pack/1\"",
                "\"format\":\"psoc-pack/2\"",
                "field `format`",
            ),
            ("\"name\":\"t\"", "\"name\":\"t\",\"more\":1", "unknown field"),
        ] {
            assert!(manifest.contains(from), "{from} in {manifest}");
            let m = with(manifest.replacen(from, to, 1));
            assert!(m.contains(needle) && m.starts_with("x.zst"), "{from}->{to}: {m}");
        }
        assert!(
            decode(b"PK\x03\x04", "x.zst")
                .unwrap_err()
                .message
                .contains("not a psoc-pack/1")
        );
        let dup = manifest.replacen("\"runs.csv\"", "\"sweep.json\"", 1);
        assert!(with(dup).contains("twice"));
    }

    #[test]
    fn only_a_grids_files_are_allowed() {
        for ok in ["sweep.json", "runs/0000/progress.csv", "runs/12/policy.json"] {
            assert!(allowed(ok), "{ok}");
        }
        for no in [
            "",
            "/sweep.json",
            "runs/../sweep.json",
            "runs/0000/x",
            "runs/a/config.json",
            "runs/0000/tb/config.json",
            "report/report.md",
        ] {
            assert!(!allowed(no), "{no}");
        }
    }
}
