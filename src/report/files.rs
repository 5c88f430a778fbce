//! Result files: atomic writes (temporary file, flush, rename), JSON, SHA-256 identities.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of concurrent writers in one process.
static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Write `bytes` to `path` atomically: into a temporary file in the same directory, flushed
/// to disk, then renamed over `path`, so a reader never sees a half-written file. The parent
/// directory is created if missing.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, bytes, true)
}

/// A fresh temporary path in `path`'s folder (created if missing), unique within the process
/// and across processes, hidden (`.NAME.tmp-PID-N`).
fn temp_beside(path: &Path) -> Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| Error::io_write(&dir, e))?;
    let name = path
        .file_name()
        .ok_or_else(|| Error::bad_input(format!("{}: not a file path", path.display())))?
        .to_string_lossy()
        .into_owned();
    Ok(dir.join(format!(
        ".{name}.tmp-{}-{}",
        std::process::id(),
        TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

/// [`write_atomic`] without the flush to disk (`durable` false): the file still appears whole
/// or not at all to readers, but a power loss may lose it. For many small files whose set is
/// committed by one durable file written after them (a sweep's plan).
pub fn write_atomic_with(path: &Path, bytes: &[u8], durable: bool) -> Result<()> {
    let tmp = temp_beside(path)?;
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if durable {
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io_write(path, e));
    }
    Ok(())
}

/// A file written in pieces that appears at its path only when complete: it is written to a
/// temporary file in the same folder and renamed over the path by [`AtomicFile::commit`]. If
/// dropped without a commit (an error on the way), the temporary file is removed.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: std::fs::File,
    committed: bool,
}

impl AtomicFile {
    /// Start writing the file that will replace `path` (its folder is created if missing).
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let tmp = temp_beside(path)?;
        let file = std::fs::File::create(&tmp).map_err(|e| Error::io_write(&tmp, e))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            file,
            committed: false,
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A buffered writer into the temporary file (flush it before [`AtomicFile::commit`]).
    pub fn writer(&self) -> Result<std::io::BufWriter<std::fs::File>> {
        let f = self.file.try_clone().map_err(|e| Error::io_write(&self.tmp, e))?;
        Ok(std::io::BufWriter::with_capacity(1 << 16, f))
    }

    /// Flush to disk and rename over the final path.
    pub fn commit(mut self) -> Result<()> {
        self.file.sync_all().map_err(|e| Error::io_write(&self.path, e))?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| Error::io_write(&self.path, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// `value` as pretty JSON, for a terminal (no final newline).
pub fn pretty_json<T: serde::Serialize>(value: &T) -> Result<String> {
    serde_json::to_string_pretty(value).map_err(|e| Error::internal(format!("cannot serialise JSON: {e}")))
}

/// Serialise `value` as pretty JSON (with a final newline) and write it atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut s = serde_json::to_string_pretty(value)
        .map_err(|e| Error::internal(format!("{}: cannot serialise JSON: {e}", path.display())))?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}

/// `name` made safe for a file or job name: every character but ASCII letters, digits, `-`, `_`
/// and those in `also` becomes `_`.
pub fn safe_name(name: &str, also: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || also.contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Hex SHA-256 of bytes (identifies the hardware file a result came from).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_file() {
        let dir = std::env::temp_dir().join(format!("psoc-report-test-{}", std::process::id()));
        let p = dir.join("x.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        // No temporary file is left behind.
        let n = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(n, 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
