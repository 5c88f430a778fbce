//! The replay mask source: serves the bits of a recorded trace (`.psmask`, `docs/traces.md`)
//! in order.
//!
//! The whole file is verified (structure and checksums) when the source is opened, before
//! any bit is served, so a damaged trace never feeds a run. Bits are then streamed from disk
//! through a small buffer. Running out of bits is an error naming the trace and the count,
//! unless the source was opened with `wrap`, which starts the trace over.

use super::source::{MaskBits, MaskSource};
use crate::error::{Error, Result};
use crate::mask::trace::{TraceHeader, TraceReader, verify_trace};
use bitvec::prelude::*;
use std::path::{Path, PathBuf};

/// Words read from the trace at a time.
const BUF_WORDS: usize = 4096;

/// Replays a recorded trace (see the module docs).
pub struct Replay {
    reader: TraceReader,
    path: PathBuf,
    wrap: bool,
    buf: Vec<u64>,
    /// Valid bits in `buf`, and the next one to serve.
    buf_bits: usize,
    buf_pos: usize,
    /// Bits served so far (across wraps).
    served: u64,
    wraps: u64,
}

impl Replay {
    /// Open and verify `path`. With `wrap`, the trace starts over when its bits run out.
    pub fn open(path: &Path, wrap: bool) -> Result<Replay> {
        let header = verify_trace(path)?;
        if wrap && header.bit_count == 0 {
            return Err(Error::bad_input(format!(
                "{}: the trace holds no bits, so it cannot be replayed (even with --wrap)",
                path.display()
            )));
        }
        Ok(Replay {
            reader: TraceReader::open(path)?,
            path: path.to_path_buf(),
            wrap,
            buf: vec![0; BUF_WORDS],
            buf_bits: 0,
            buf_pos: 0,
            served: 0,
            wraps: 0,
        })
    }

    /// The trace's header.
    pub fn header(&self) -> &TraceHeader {
        self.reader.header()
    }

    /// Bits served so far.
    pub fn bits_served(&self) -> u64 {
        self.served
    }

    /// Times the trace has started over.
    pub fn wraps(&self) -> u64 {
        self.wraps
    }

    fn refill(&mut self) -> Result<()> {
        let mut got = self.reader.read_words(&mut self.buf)?;
        if got == 0 {
            if !self.wrap {
                return Err(Error::bad_input(format!(
                    "{}: out of mask bits: the trace holds {} bits and all have been used; record a longer trace or replay with --wrap",
                    self.path.display(),
                    self.reader.header().bit_count
                )));
            }
            self.reader.rewind()?;
            self.wraps += 1;
            got = self.reader.read_words(&mut self.buf)?;
        }
        self.buf_bits = got as usize;
        self.buf_pos = 0;
        Ok(())
    }
}

impl MaskSource for Replay {
    fn keep_p(&self) -> f64 {
        self.reader.header().keep_p
    }

    fn fill(&mut self, mask: &mut MaskBits) -> Result<()> {
        let mut at = 0;
        while at < mask.len() {
            if self.buf_pos == self.buf_bits {
                self.refill()?;
            }
            let k = (self.buf_bits - self.buf_pos).min(mask.len() - at);
            mask[at..at + k]
                .copy_from_bitslice(&self.buf.view_bits::<Lsb0>()[self.buf_pos..self.buf_pos + k]);
            self.buf_pos += k;
            self.served += k as u64;
            at += k;
        }
        Ok(())
    }
}
