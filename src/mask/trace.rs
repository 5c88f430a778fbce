//! Mask trace files (`.psmask`): a recorded mask bitstream with the facts needed to trust it.
//!
//! The format is specified byte by byte in `docs/traces.md`. In short, all integers little
//! endian:
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 8 | magic `PSOCMASK` |
//! | 8 | 2 | format version (1) |
//! | 10 | 2 | flags (0; reserved) |
//! | 12 | 4 | header body length H, bytes (≤ [`MAX_HEADER_BYTES`]) |
//! | 16 | H | header body: architecture hash (32 B, SHA-256 of the hardware file, zero for `--ideal`), keep p (f64), seed (u64), lanes (u32), bit count (u64), name (u16 length + UTF-8), creation parameters (u32 length + JSON) |
//! | 16+H | 4 | CRC-32 of bytes 0 .. 16+H (the header alone, so a damaged header is caught before the payload is read) |
//! | 20+H | ⌈bits/8⌉ | payload: bit k in byte k/8 at position k mod 8 (LSB first); padding bits are 0 |
//! | … | 4 | CRC-32 of every byte before it |
//!
//! Bits are cycle-major: bit `t·L + i` is lane i's output at cycle t (as produced by a
//! [`crate::chip::bank::LaneBank`]). Readers stream the payload; they allocate only the header
//! body, and only after checking its length against the file's size and the format's limit.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The eight bytes every trace starts with.
pub const MAGIC: [u8; 8] = *b"PSOCMASK";
/// The format version this code reads and writes.
pub const VERSION: u16 = 1;
/// Largest header body accepted, bytes (names and creation parameters are short).
pub const MAX_HEADER_BYTES: u32 = 64 * 1024;
/// Largest architecture name, bytes.
pub const MAX_NAME_BYTES: usize = 255;
/// Largest lane count a trace may declare (the hardware files' limit).
pub const MAX_LANES: u32 = crate::hw::MAX_LANES;
/// Largest bit count a trace may declare (2⁴⁰ bits = 128 GiB of payload).
pub const MAX_BITS: u64 = 1 << 40;

/// Makes temporary file names unique within the process (with the process id, across).
static TMP_COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Bytes before the header body: magic, version, flags, header length.
const PREAMBLE_BYTES: u64 = 16;
/// Fixed-size part of the header body: hash 32, keep p 8, seed 8, lanes 4, bits 8,
/// name length 2, params length 4.
const FIXED_BODY_BYTES: usize = 32 + 8 + 8 + 4 + 8 + 2 + 4;

/// What a trace says about where its bits came from.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceHeader {
    /// Name of the architecture that produced the bits (`ideal` for the ideal source).
    pub arch_name: String,
    /// SHA-256 of the hardware parameter file's text; all zero for the ideal source.
    pub arch_hash: [u8; 32],
    /// Keep probability the source was set to produce (after its quantisation), in (0, 1].
    pub keep_p: f64,
    /// Seed of the source.
    pub seed: u64,
    /// Lanes L: bits per cycle, bit `t·L + i` is lane i at cycle t. Range [1, 4096].
    pub lanes: u32,
    /// Number of mask bits in the payload; a multiple of `lanes`. Range [0, 2⁴⁰].
    pub bit_count: u64,
    /// Creation parameters as a JSON object (source kind, precision, clock, …).
    pub params_json: String,
}

impl TraceHeader {
    fn check(&self) -> Result<()> {
        if self.arch_name.len() > MAX_NAME_BYTES {
            return Err(Error::out_of_range(
                "header.arch_name (bytes)",
                self.arch_name.len(),
                &format!("[0, {MAX_NAME_BYTES}]"),
            ));
        }
        if !(self.keep_p > 0.0 && self.keep_p <= 1.0) {
            return Err(Error::out_of_range("header.keep_p", self.keep_p, "(0, 1]"));
        }
        if !(1..=MAX_LANES).contains(&self.lanes) {
            return Err(Error::out_of_range(
                "header.lanes",
                self.lanes,
                &format!("[1, {MAX_LANES}]"),
            ));
        }
        if self.bit_count > MAX_BITS {
            return Err(Error::out_of_range(
                "header.bit_count",
                self.bit_count,
                &format!("[0, 2^40 = {MAX_BITS}]"),
            ));
        }
        if !self.bit_count.is_multiple_of(u64::from(self.lanes)) {
            return Err(Error::bad_input(format!(
                "field `header.bit_count`: value {} is not a multiple of lanes = {}",
                self.bit_count, self.lanes
            )));
        }
        Ok(())
    }

    /// The header body's bytes (everything between the preamble and the header CRC).
    fn body_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(FIXED_BODY_BYTES + self.arch_name.len() + self.params_json.len());
        b.extend_from_slice(&self.arch_hash);
        b.extend_from_slice(&self.keep_p.to_le_bytes());
        b.extend_from_slice(&self.seed.to_le_bytes());
        b.extend_from_slice(&self.lanes.to_le_bytes());
        b.extend_from_slice(&self.bit_count.to_le_bytes());
        b.extend_from_slice(&(self.arch_name.len() as u16).to_le_bytes());
        b.extend_from_slice(self.arch_name.as_bytes());
        b.extend_from_slice(&(self.params_json.len() as u32).to_le_bytes());
        b.extend_from_slice(self.params_json.as_bytes());
        b
    }

    /// Parse a header body; `origin` names the file in messages.
    fn parse_body(body: &[u8], origin: &str) -> Result<TraceHeader> {
        let bad = |what: String| Error::bad_input(format!("{origin}: corrupt trace header: {what}"));
        if body.len() < FIXED_BODY_BYTES {
            return Err(bad(format!(
                "header body is {} bytes, shorter than its fixed part ({FIXED_BODY_BYTES} bytes)",
                body.len()
            )));
        }
        let u64_at = |o: usize| u64::from_le_bytes(body[o..o + 8].try_into().unwrap());
        let mut arch_hash = [0u8; 32];
        arch_hash.copy_from_slice(&body[0..32]);
        let keep_p = f64::from_bits(u64_at(32));
        let seed = u64_at(40);
        let lanes = u32::from_le_bytes(body[48..52].try_into().unwrap());
        let bit_count = u64_at(52);
        let name_len = u16::from_le_bytes(body[60..62].try_into().unwrap()) as usize;
        let rest = &body[62..];
        if name_len > MAX_NAME_BYTES || name_len + 4 > rest.len() {
            return Err(bad(format!(
                "name length {name_len} does not fit the header body ({} bytes left; limit {MAX_NAME_BYTES})",
                rest.len().saturating_sub(4)
            )));
        }
        let arch_name = std::str::from_utf8(&rest[..name_len])
            .map_err(|_| bad("architecture name is not UTF-8".into()))?
            .to_string();
        let rest = &rest[name_len..];
        let params_len = u32::from_le_bytes(rest[0..4].try_into().unwrap()) as usize;
        let rest = &rest[4..];
        if params_len != rest.len() {
            return Err(bad(format!(
                "creation-parameter length {params_len} disagrees with the {} bytes left in the header body",
                rest.len()
            )));
        }
        let params_json = std::str::from_utf8(rest)
            .map_err(|_| bad("creation parameters are not UTF-8".into()))?
            .to_string();
        let h = TraceHeader {
            arch_name,
            arch_hash,
            keep_p,
            seed,
            lanes,
            bit_count,
            params_json,
        };
        h.check()
            .map_err(|e| e.context(format!("{origin}: trace header")))?;
        Ok(h)
    }

    /// Bytes of payload for `bit_count` bits.
    pub fn payload_bytes(&self) -> u64 {
        self.bit_count.div_ceil(8)
    }

    /// The architecture hash as lowercase hex.
    pub fn arch_hash_hex(&self) -> String {
        self.arch_hash.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// SHA-256 of a hardware file's text, the `arch_hash` of traces recorded from it.
pub fn arch_hash_of(text: &str) -> [u8; 32] {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes()).into()
}

/// Writes a trace to a temporary file next to its destination and renames it into place on
/// [`TraceWriter::finish`], so a reader never sees a half-written trace.
pub struct TraceWriter {
    /// `None` once finished.
    out: Option<BufWriter<File>>,
    tmp: PathBuf,
    dest: PathBuf,
    crc: crc32fast::Hasher,
    expected_bits: u64,
    written_bits: u64,
    /// Bits not yet written (fewer than 8), LSB first.
    pending: u64,
    pending_bits: u32,
}

impl TraceWriter {
    /// Start writing `header` (its `bit_count` is the number of bits that must follow).
    pub fn create(dest: &Path, header: &TraceHeader) -> Result<TraceWriter> {
        header.check().map_err(|e| e.context("trace to write"))?;
        let body = header.body_bytes();
        if body.len() > MAX_HEADER_BYTES as usize {
            return Err(Error::bad_input(format!(
                "trace header would be {} bytes (creation parameters too long); limit {MAX_HEADER_BYTES}",
                body.len()
            )));
        }
        let file_name = dest
            .file_name()
            .ok_or_else(|| Error::bad_input(format!("{}: not a file path", dest.display())))?;
        let tmp = dest.with_file_name(format!(
            ".{}.tmp{}-{}",
            file_name.to_string_lossy(),
            std::process::id(),
            TMP_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
        ));
        let f = File::create(&tmp).map_err(|e| Error::io_write(&tmp, e))?;
        let mut w = TraceWriter {
            out: Some(BufWriter::with_capacity(1 << 16, f)),
            tmp,
            dest: dest.to_path_buf(),
            crc: crc32fast::Hasher::new(),
            expected_bits: header.bit_count,
            written_bits: 0,
            pending: 0,
            pending_bits: 0,
        };
        let mut pre = Vec::with_capacity(PREAMBLE_BYTES as usize + body.len());
        pre.extend_from_slice(&MAGIC);
        pre.extend_from_slice(&VERSION.to_le_bytes());
        pre.extend_from_slice(&0u16.to_le_bytes());
        pre.extend_from_slice(&(body.len() as u32).to_le_bytes());
        pre.extend_from_slice(&body);
        let header_crc = crc32fast::hash(&pre);
        pre.extend_from_slice(&header_crc.to_le_bytes());
        w.put(&pre)?;
        Ok(w)
    }

    fn put(&mut self, bytes: &[u8]) -> Result<()> {
        self.crc.update(bytes);
        let out = self.out.as_mut().expect("writer used after finish");
        out.write_all(bytes).map_err(|e| Error::io_write(&self.tmp, e))
    }

    /// Append the first `n_bits` bits of `words` (LSB first) to the payload.
    pub fn write_bits(&mut self, words: &[u64], n_bits: u64) -> Result<()> {
        let n_bits = n_bits.min(words.len() as u64 * 64);
        if self.written_bits + n_bits > self.expected_bits {
            return Err(Error::internal(format!(
                "trace writer: {} bits offered beyond the {} the header declares",
                self.written_bits + n_bits - self.expected_bits,
                self.expected_bits
            )));
        }
        self.written_bits += n_bits;
        let mut buf = Vec::with_capacity(8 * words.len().min(8192));
        let mut left = n_bits;
        for &w in words {
            if left == 0 {
                break;
            }
            let take = left.min(64) as u32;
            let w = if take == 64 { w } else { w & ((1u64 << take) - 1) };
            left -= u64::from(take);
            if self.pending_bits == 0 && take == 64 {
                buf.extend_from_slice(&w.to_le_bytes());
            } else {
                // Merge with the pending partial byte: emit whole bytes, keep the rest.
                let total = self.pending_bits + take;
                let lo = self.pending | (w << self.pending_bits);
                let hi = if self.pending_bits == 0 {
                    0
                } else {
                    w >> (64 - self.pending_bits)
                };
                let combined = (u128::from(hi) << 64) | u128::from(lo);
                let whole = total / 8;
                for i in 0..whole {
                    buf.push((combined >> (8 * i)) as u8);
                }
                self.pending = (combined >> (8 * whole)) as u64 & ((1u64 << (total % 8)) - 1);
                self.pending_bits = total % 8;
            }
            if buf.len() >= 65536 {
                let b = std::mem::take(&mut buf);
                self.put(&b)?;
                buf = b;
                buf.clear();
            }
        }
        self.put(&buf)
    }

    /// Write the checksum and move the file into place. Fails if fewer bits were written than
    /// the header declares.
    pub fn finish(mut self) -> Result<()> {
        if self.written_bits != self.expected_bits {
            let _ = std::fs::remove_file(&self.tmp);
            return Err(Error::internal(format!(
                "trace writer: {} bits written, header declares {}",
                self.written_bits, self.expected_bits
            )));
        }
        if self.pending_bits > 0 {
            let b = [self.pending as u8];
            self.put(&b)?;
        }
        let crc = self.crc.clone().finalize();
        let mut out = self.out.take().expect("finish called once");
        out.write_all(&crc.to_le_bytes())
            .map_err(|e| Error::io_write(&self.tmp, e))?;
        let f = out
            .into_inner()
            .map_err(|e| Error::io_write(&self.tmp, e.into_error()))?;
        f.sync_all().map_err(|e| Error::io_write(&self.tmp, e))?;
        drop(f);
        std::fs::rename(&self.tmp, &self.dest).map_err(|e| Error::io_write(&self.dest, e))
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        // A writer dropped before `finish` leaves no half-written file behind. (After a
        // successful finish the temp file has been renamed away.)
        if self.out.is_some() {
            self.out = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Write a whole trace at once: `header.bit_count` bits from `words`.
pub fn write_trace(dest: &Path, header: &TraceHeader, words: &[u64]) -> Result<()> {
    if (words.len() as u64) * 64 < header.bit_count {
        return Err(Error::internal(format!(
            "write_trace: {} words hold fewer than the {} bits declared",
            words.len(),
            header.bit_count
        )));
    }
    let mut w = TraceWriter::create(dest, header)?;
    w.write_bits(words, header.bit_count)?;
    w.finish()
}

/// Streams the payload of a trace file, checking its structure up front and its checksum at
/// the end of the payload.
pub struct TraceReader {
    input: BufReader<File>,
    path: PathBuf,
    header: TraceHeader,
    /// File offset of the first payload byte.
    payload_offset: u64,
    crc_at_payload: crc32fast::Hasher,
    crc: crc32fast::Hasher,
    bits_read: u64,
    /// Payload bytes of the current read.
    scratch: Vec<u8>,
}

impl TraceReader {
    /// Open a trace and validate its preamble, header, header checksum and size.
    pub fn open(path: &Path) -> Result<TraceReader> {
        let origin = path.display().to_string();
        let f = File::open(path).map_err(|e| Error::io_read(path, e))?;
        let file_len = f.metadata().map_err(|e| Error::io_read(path, e))?.len();
        let mut input = BufReader::with_capacity(1 << 16, f);
        let min_len = PREAMBLE_BYTES + FIXED_BODY_BYTES as u64 + 8;
        if file_len < PREAMBLE_BYTES {
            return Err(Error::bad_input(format!(
                "{origin}: truncated: {file_len} bytes is too short for a psoc mask trace (at least {min_len})"
            )));
        }
        let mut pre = [0u8; PREAMBLE_BYTES as usize];
        input.read_exact(&mut pre).map_err(|e| Error::io_read(path, e))?;
        if pre[0..8] != MAGIC {
            return Err(Error::bad_input(format!(
                "{origin}: not a psoc mask trace (bad magic {:02x?}, expected \"PSOCMASK\")",
                &pre[0..8]
            )));
        }
        let version = u16::from_le_bytes([pre[8], pre[9]]);
        if version != VERSION {
            return Err(Error::bad_input(format!(
                "{origin}: unsupported trace format version {version}; this psoc reads version {VERSION}"
            )));
        }
        let flags = u16::from_le_bytes([pre[10], pre[11]]);
        if flags != 0 {
            return Err(Error::bad_input(format!(
                "{origin}: corrupt trace header: flags = {flags:#06x}, version {VERSION} defines none (must be 0)"
            )));
        }
        let header_len = u32::from_le_bytes(pre[12..16].try_into().unwrap());
        if header_len > MAX_HEADER_BYTES || (header_len as usize) < FIXED_BODY_BYTES {
            return Err(Error::bad_input(format!(
                "{origin}: corrupt trace header: header length {header_len} is out of range; valid: [{FIXED_BODY_BYTES}, {MAX_HEADER_BYTES}]"
            )));
        }
        // Check the length against the file before allocating it.
        if PREAMBLE_BYTES + u64::from(header_len) + 8 > file_len {
            return Err(Error::bad_input(format!(
                "{origin}: truncated: header length {header_len} needs at least {} bytes, file has {file_len}",
                PREAMBLE_BYTES + u64::from(header_len) + 8
            )));
        }
        let mut body = vec![0u8; header_len as usize];
        input.read_exact(&mut body).map_err(|e| Error::io_read(path, e))?;
        let mut crc_buf = [0u8; 4];
        input
            .read_exact(&mut crc_buf)
            .map_err(|e| Error::io_read(path, e))?;
        let mut crc = crc32fast::Hasher::new();
        crc.update(&pre);
        crc.update(&body);
        let header_crc = crc.clone().finalize();
        let stored = u32::from_le_bytes(crc_buf);
        if header_crc != stored {
            return Err(Error::bad_input(format!(
                "{origin}: corrupt trace header: header checksum mismatch (stored CRC-32 {stored:08x}, computed {header_crc:08x})"
            )));
        }
        crc.update(&crc_buf);
        let header = TraceHeader::parse_body(&body, &origin)?;
        let payload_offset = PREAMBLE_BYTES + u64::from(header_len) + 4;
        let expected = payload_offset + header.payload_bytes() + 4;
        if file_len < expected {
            return Err(Error::bad_input(format!(
                "{origin}: truncated: header declares {} bits ({} payload bytes + 4-byte checksum), file ends {} bytes short",
                header.bit_count,
                header.payload_bytes(),
                expected - file_len
            )));
        }
        if file_len > expected {
            return Err(Error::bad_input(format!(
                "{origin}: oversized: {} bytes follow the checksum of the {} bits the header declares",
                file_len - expected,
                header.bit_count
            )));
        }
        Ok(TraceReader {
            input,
            path: path.to_path_buf(),
            header,
            payload_offset,
            crc_at_payload: crc.clone(),
            crc,
            bits_read: 0,
            scratch: Vec::new(),
        })
    }

    /// The validated header.
    pub fn header(&self) -> &TraceHeader {
        &self.header
    }

    /// Bits still to be read.
    pub fn bits_left(&self) -> u64 {
        self.header.bit_count - self.bits_read
    }

    /// Go back to the first payload bit.
    pub fn rewind(&mut self) -> Result<()> {
        self.input
            .seek(SeekFrom::Start(self.payload_offset))
            .map_err(|e| Error::io_read(&self.path, e))?;
        self.crc = self.crc_at_payload.clone();
        self.bits_read = 0;
        Ok(())
    }

    /// Read the next bits into `words` (LSB first, whole words; the last word of the payload is
    /// zero-padded). Returns the number of valid bits written, 0 at the end of the payload.
    /// When the last payload byte is read the checksum is verified; a mismatch is an error.
    pub fn read_words(&mut self, words: &mut [u64]) -> Result<u64> {
        let left = self.bits_left();
        if left == 0 || words.is_empty() {
            return Ok(0);
        }
        let n_bits = left.min(words.len() as u64 * 64);
        let n_bytes = n_bits.div_ceil(8) as usize;
        // One read and one checksum update per call (the CRC is fastest on long runs); the
        // scratch buffer is sized by the caller's buffer, never by the header.
        self.scratch.clear();
        self.scratch.resize(n_bytes, 0);
        self.input
            .read_exact(&mut self.scratch)
            .map_err(|e| Error::io_read(&self.path, e))?;
        self.crc.update(&self.scratch);
        for (w, chunk) in words.iter_mut().zip(self.scratch.chunks(8)) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            *w = u64::from_le_bytes(b);
        }
        self.bits_read += n_bits;
        if self.bits_left() == 0 {
            self.finish_checks(words, n_bits)?;
        }
        Ok(n_bits)
    }

    fn finish_checks(&mut self, words: &[u64], n_bits: u64) -> Result<()> {
        let origin = self.path.display();
        let mut buf = [0u8; 4];
        self.input
            .read_exact(&mut buf)
            .map_err(|e| Error::io_read(&self.path, e))?;
        let stored = u32::from_le_bytes(buf);
        let computed = self.crc.clone().finalize();
        if stored != computed {
            return Err(Error::bad_input(format!(
                "{origin}: corrupt trace: checksum mismatch (stored CRC-32 {stored:08x}, computed {computed:08x}); the payload or the checksum is damaged"
            )));
        }
        // Padding bits of the last byte must be zero: a non-zero pad means damage the CRC
        // cannot have missed, but check anyway so the payload is canonical.
        let rem = (n_bits % 64) as u32;
        if rem != 0 {
            let last = words[(n_bits / 64) as usize];
            if last >> rem != 0 {
                return Err(Error::bad_input(format!(
                    "{origin}: corrupt trace: padding bits after bit {} are not zero",
                    self.header.bit_count
                )));
            }
        }
        Ok(())
    }
}

/// Read a whole trace into memory: its header and its bits as u64 words (LSB first).
/// The allocation is sized from the bit count only after [`TraceReader::open`] has checked it
/// against the file's size.
pub fn read_trace(path: &Path) -> Result<(TraceHeader, Vec<u64>)> {
    let mut r = TraceReader::open(path)?;
    let n_words = r.header.bit_count.div_ceil(64);
    let n_words = usize::try_from(n_words)
        .map_err(|_| Error::bad_input(format!("{}: trace too large for this machine", path.display())))?;
    let mut words = vec![0u64; n_words];
    let mut at = 0usize;
    while at < n_words {
        let end = (at + 8192).min(n_words);
        let got = r.read_words(&mut words[at..end])?;
        if got == 0 {
            break;
        }
        at = end;
    }
    if n_words == 0 {
        // An empty payload still has a checksum to verify.
        r.finish_checks(&[], 0)?;
    }
    Ok((r.header.clone(), words))
}

/// Check a trace end to end (structure and checksum) without keeping its bits.
pub fn verify_trace(path: &Path) -> Result<TraceHeader> {
    let mut r = TraceReader::open(path)?;
    if r.header.bit_count == 0 {
        r.finish_checks(&[], 0)?;
    }
    let mut buf = vec![0u64; 8192];
    while r.read_words(&mut buf)? > 0 {}
    Ok(r.header.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(bits: u64, lanes: u32) -> TraceHeader {
        TraceHeader {
            arch_name: "ideal".into(),
            arch_hash: [0; 32],
            keep_p: 0.8,
            seed: 7,
            lanes,
            bit_count: bits,
            params_json: r#"{"source":"ideal"}"#.into(),
        }
    }

    #[test]
    fn round_trip_odd_lengths() {
        let dir = tempfile::tempdir().unwrap();
        for bits in [0u64, 1, 7, 8, 9, 63, 64, 65, 1000, 4096 + 3] {
            let words: Vec<u64> = (0..bits.div_ceil(64) + 1)
                .map(|i| 0x9e37_79b9_7f4a_7c15u64.wrapping_mul(i + 1))
                .collect();
            let p = dir.path().join(format!("t{bits}.psmask"));
            write_trace(&p, &header(bits, 1), &words).unwrap();
            let (h, back) = read_trace(&p).unwrap();
            assert_eq!(h.bit_count, bits);
            for k in 0..bits {
                let a = words[(k / 64) as usize] >> (k % 64) & 1;
                let b = back[(k / 64) as usize] >> (k % 64) & 1;
                assert_eq!(a, b, "bit {k} of {bits}");
            }
            let size = std::fs::metadata(&p).unwrap().len();
            assert_eq!(
                size,
                16 + (FIXED_BODY_BYTES + 5 + 18) as u64 + 4 + bits.div_ceil(8) + 4
            );
        }
    }

    #[test]
    fn streaming_writer_matches_one_shot() {
        let dir = tempfile::tempdir().unwrap();
        let words: Vec<u64> = (0..40u64)
            .map(|i| i.wrapping_mul(0x2545_f491_4f6c_dd1d))
            .collect();
        let bits = 40 * 64 - 5;
        let a = dir.path().join("a.psmask");
        write_trace(&a, &header(bits, 1), &words).unwrap();
        // Feed the same bits in uneven pieces: 3 bits, then 100, then the rest.
        let b = dir.path().join("b.psmask");
        let mut w = TraceWriter::create(&b, &header(bits, 1)).unwrap();
        let get = |k: u64| words[(k / 64) as usize] >> (k % 64) & 1;
        let mut at = 0u64;
        for len in [3u64, 100, bits - 103] {
            let mut chunk = vec![0u64; len.div_ceil(64) as usize];
            for j in 0..len {
                chunk[(j / 64) as usize] |= get(at + j) << (j % 64);
            }
            w.write_bits(&chunk, len).unwrap();
            at += len;
        }
        w.finish().unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    }

    #[test]
    fn refuses_bad_headers_on_write() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.psmask");
        let mut h = header(10, 3);
        assert!(
            write_trace(&p, &h, &[0]).is_err(),
            "10 bits is not a multiple of 3 lanes"
        );
        h.lanes = 0;
        assert!(write_trace(&p, &h, &[0]).is_err());
        let mut h = header(10, 1);
        h.keep_p = 0.0;
        assert!(write_trace(&p, &h, &[0]).is_err());
        assert!(!p.exists());
    }
}
