//! The ideal mask source: independent Bernoulli(p) bits from xoshiro256++.
//!
//! Bits come from [`crate::rng::bernoulli::BernoulliWords`] (bit-sliced: one uniform word per bit
//! of the quantized p per 64 mask bits, eight lock-step generators). p is quantized to
//! `precision_bits` bits (default 16, up to 32): every bit is 1 with probability exactly
//! p_q = round(p·2^k)/2^k, which [`MaskSource::keep_p`] reports. p = 1 is the constant
//! all-ones source (no dropout).
//!
//! # Streams
//!
//! One seed gives a family of independent streams, placed by jumps of the xoshiro256++
//! generator `G = Xoshiro256PlusPlus::seed_from_u64(seed)` (SplitMix64 seeding):
//!
//! * stream (run r, index s) starts its eight lock-step generators at
//!   G advanced by r·2^192 + (8·s + j)·2^128 steps, j = 0 … 7;
//! * so every generator owns a disjoint stretch of 2^128 outputs for r < 2^63, s < 2^61;
//! * stream (0, 0) is exactly `BernoulliWords::new(p, k, seed)`.
//!
//! Give each run, lane or sample that needs its own bits its own index: its bits then do not
//! depend on how many threads fill the others, or in which order. Within one stream the
//! output is a single bitstream: `fill(a); fill(b)` gives the same bits as one `fill` of
//! `a.len() + b.len()` bits, so the split into masks and batches never changes the bits.

use super::source::{MaskBits, MaskSource};
use crate::error::{Error, Result};
use crate::hw::KeepP;
use crate::rng::bernoulli::{
    BernoulliWords, DEFAULT_PRECISION_BITS, MAX_PRECISION_BITS, Xoshiro256PlusPlusX8,
};
use bitvec::domain::Domain;
use bitvec::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Words generated at a time when a fill does not land on word boundaries.
const BUF_WORDS: usize = 64;

/// Largest stream index: 8·s + 7 must fit below 2^64 jumps of 2^128.
pub const MAX_STREAM_INDEX: u64 = (1 << 61) - 1;
/// Largest run index (r·2^192 must stay below the period 2^256 − 1).
pub const MAX_RUN: u64 = (1 << 63) - 1;

/// Which of a seed's independent streams a source draws from (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StreamId {
    /// Run index r, range [0, 2^63).
    pub run: u64,
    /// Stream index s within the run (lane, sample, worker …), range [0, 2^61).
    pub index: u64,
}

/// Ideal Bernoulli(p) mask bits (see the module docs).
#[derive(Debug, Clone)]
pub struct Ideal {
    /// `None` for p = 1 (every bit kept).
    words: Option<BernoulliWords>,
    keep_p: f64,
    precision_bits: u32,
    buf: [u64; BUF_WORDS],
    /// Next unread bit of `buf`.
    buf_pos: usize,
    /// Valid bits in `buf`.
    buf_len: usize,
}

impl Ideal {
    /// Stream (0, 0) of `seed` at keep probability `keep_p` exact to 2⁻¹⁶.
    pub fn new(keep_p: KeepP, seed: u64) -> Result<Ideal> {
        Ideal::with_stream(keep_p, DEFAULT_PRECISION_BITS, seed, StreamId::default())
    }

    /// A source at `keep_p`, quantized to `precision_bits` in [1, 32], drawing from stream
    /// `stream` of `seed`.
    pub fn with_stream(keep_p: KeepP, precision_bits: u32, seed: u64, stream: StreamId) -> Result<Ideal> {
        if !(1..=MAX_PRECISION_BITS).contains(&precision_bits) {
            return Err(Error::out_of_range(
                "precision_bits",
                precision_bits,
                &format!("[1, {MAX_PRECISION_BITS}]"),
            ));
        }
        if stream.index > MAX_STREAM_INDEX {
            return Err(Error::out_of_range(
                "stream.index",
                stream.index,
                &format!("[0, {MAX_STREAM_INDEX}]"),
            ));
        }
        if stream.run > MAX_RUN {
            return Err(Error::out_of_range(
                "stream.run",
                stream.run,
                &format!("[0, {MAX_RUN}]"),
            ));
        }
        let keep_p = keep_p.get();
        let scale = (1u64 << precision_bits) as f64;
        let constant_one = (keep_p * scale).round() >= scale;
        let (words, keep_q) = if constant_one {
            (None, 1.0)
        } else {
            let g = BernoulliWords::with_rng(keep_p, precision_bits, stream_rng(seed, stream))
                .map_err(|e| e.context("ideal mask source"))?;
            let q = g.quantized_p();
            (Some(g), q)
        };
        Ok(Ideal {
            words,
            keep_p: keep_q,
            precision_bits,
            buf: [0; BUF_WORDS],
            buf_pos: 0,
            buf_len: 0,
        })
    }

    /// Quantization of p, bits.
    pub fn precision_bits(&self) -> u32 {
        self.precision_bits
    }

    /// Overwrite `out` with the next 64·`out.len()` bits of the stream (fast path for callers
    /// that hold raw words). Bits already buffered by an unaligned [`MaskSource::fill`] come
    /// first, so the stream stays one bitstream.
    pub fn fill_words(&mut self, out: &mut [u64]) {
        if self.buf_pos == self.buf_len {
            self.gen_words(out);
        } else {
            let bits = out.view_bits_mut::<Lsb0>();
            self.fill_general(bits);
        }
    }

    fn gen_words(&mut self, out: &mut [u64]) {
        match &mut self.words {
            Some(g) => g.fill(out),
            None => out.fill(u64::MAX),
        }
    }

    fn refill(&mut self) {
        let mut b = [0u64; BUF_WORDS];
        self.gen_words(&mut b);
        self.buf = b;
        self.buf_pos = 0;
        self.buf_len = BUF_WORDS * 64;
    }

    /// Copy bits out of the buffer into `mask`, refilling as needed.
    fn fill_general(&mut self, mask: &mut MaskBits) {
        let mut at = 0;
        while at < mask.len() {
            if self.buf_pos == self.buf_len {
                self.refill();
            }
            let k = (self.buf_len - self.buf_pos).min(mask.len() - at);
            mask[at..at + k]
                .copy_from_bitslice(&self.buf.view_bits::<Lsb0>()[self.buf_pos..self.buf_pos + k]);
            self.buf_pos += k;
            at += k;
        }
    }
}

/// The lock-step generators of stream `stream` of `seed` (see the module docs).
fn stream_rng(seed: u64, stream: StreamId) -> Xoshiro256PlusPlusX8 {
    let mut g = Xoshiro256PlusPlus::seed_from_u64(seed);
    if stream != StreamId::default() {
        // Distance r·2^192 + 8·s·2^128 as a little-endian 256-bit integer.
        g.jump_n(&[0, 0, stream.index << 3, stream.run | (stream.index >> 61)]);
    }
    let bytes = g.state();
    let mut st = [0u64; 4];
    for (j, w) in st.iter_mut().enumerate() {
        *w = u64::from_le_bytes(bytes[8 * j..8 * j + 8].try_into().expect("8 bytes"));
    }
    Xoshiro256PlusPlusX8::from_state(st)
}

impl MaskSource for Ideal {
    fn keep_p(&self) -> f64 {
        self.keep_p
    }

    fn fill(&mut self, mask: &mut MaskBits) -> Result<()> {
        // Serve buffered bits first (they precede anything generated now).
        if self.buf_pos < self.buf_len {
            let k = (self.buf_len - self.buf_pos).min(mask.len());
            self.fill_general(&mut mask[..k]);
            let rest = &mut mask[k..];
            if rest.is_empty() {
                return Ok(());
            }
            return self.fill(rest);
        }
        match mask.domain_mut() {
            Domain::Region {
                head: None,
                body,
                tail,
            } => {
                // Word-aligned start: generate straight into the destination words.
                self.gen_words(body);
                if let Some(mut t) = tail {
                    self.refill();
                    let n = t.tail().into_inner() as usize;
                    t.store_value(self.buf[0]);
                    self.buf_pos = n;
                }
            }
            _ => self.fill_general(mask),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mask::source::MaskVec;

    fn bits_of(src: &mut Ideal, n: usize) -> MaskVec {
        let mut v = MaskVec::repeat(false, n);
        src.fill(&mut v).unwrap();
        v
    }

    #[test]
    fn stream_zero_is_bernoulli_words() {
        let mut a = Ideal::new(KeepP::new(0.8).unwrap(), 42).unwrap();
        let mut b = BernoulliWords::new(0.8, 16, 42).unwrap();
        let mut w = vec![0u64; 50];
        b.fill(&mut w);
        let v = bits_of(&mut a, 50 * 64);
        assert_eq!(v.as_raw_slice(), &w[..]);
        assert_eq!(a.keep_p(), 52429.0 / 65536.0);
    }

    #[test]
    fn split_into_masks_does_not_change_bits() {
        let mut whole = Ideal::new(KeepP::new(0.7).unwrap(), 3).unwrap();
        let all = bits_of(&mut whole, 20_000);
        let mut parts = Ideal::new(KeepP::new(0.7).unwrap(), 3).unwrap();
        let mut got = MaskVec::new();
        // Uneven pieces, including empty, sub-word, unaligned and multi-buffer ones.
        for len in [1usize, 63, 64, 0, 5, 130, 4096, 7, 64 * 70 + 3, 1] {
            got.extend_from_bitslice(&bits_of(&mut parts, len));
        }
        let rest = 20_000 - got.len();
        got.extend_from_bitslice(&bits_of(&mut parts, rest));
        assert_eq!(got, all);
        // A destination that starts mid-word takes the same bits too.
        let mut off = Ideal::new(KeepP::new(0.7).unwrap(), 3).unwrap();
        let mut v = MaskVec::repeat(false, 20_003);
        off.fill(&mut v[3..]).unwrap();
        assert_eq!(&v[3..], &all[..]);
    }

    #[test]
    fn fill_words_interleaves_with_fill() {
        let mut a = Ideal::new(KeepP::new(0.5).unwrap(), 9).unwrap();
        let all = bits_of(&mut a, 64 * 10 + 5);
        let mut b = Ideal::new(KeepP::new(0.5).unwrap(), 9).unwrap();
        let first = bits_of(&mut b, 5);
        let mut w = [0u64; 10];
        b.fill_words(&mut w);
        assert_eq!(&all[..5], &first[..]);
        assert_eq!(&all[5..], w.view_bits::<Lsb0>());
    }

    #[test]
    fn streams_are_distinct_and_reproducible() {
        let id = |run, index| StreamId { run, index };
        let get = |s| {
            let mut g = Ideal::with_stream(KeepP::new(0.8).unwrap(), 16, 11, s).unwrap();
            bits_of(&mut g, 4096)
        };
        let base = get(id(0, 0));
        assert_eq!(base, get(id(0, 0)));
        for s in [id(0, 1), id(0, 2), id(1, 0), id(1, 1), id(0, MAX_STREAM_INDEX)] {
            let b = get(s);
            assert_eq!(b, get(s), "{s:?} reproducible");
            assert_ne!(b, base, "{s:?} differs from stream 0");
        }
        // Stream (0, 1) starts where stream (0, 0)'s ninth generator would: 8 jumps on.
        let mut g = Xoshiro256PlusPlus::seed_from_u64(11);
        for _ in 0..8 {
            g.jump();
        }
        let mut want = g.state();
        let got = {
            let mut h = Xoshiro256PlusPlus::seed_from_u64(11);
            h.jump_n(&[0, 0, 8, 0]);
            h.state()
        };
        assert_eq!(got, want);
        want[0] ^= 1;
        assert_ne!(got, want);
    }

    #[test]
    fn same_bits_whatever_the_threads() {
        // Per-sample streams filled by 1 thread and by 4 threads give identical masks.
        let fill = |s: u64| {
            let mut g =
                Ideal::with_stream(KeepP::new(0.8).unwrap(), 16, 5, StreamId { run: 2, index: s }).unwrap();
            bits_of(&mut g, 1000)
        };
        let serial: Vec<MaskVec> = (0..16).map(fill).collect();
        let mut par: Vec<MaskVec> = vec![MaskVec::new(); 16];
        std::thread::scope(|sc| {
            for (t, chunk) in par.chunks_mut(4).enumerate() {
                sc.spawn(move || {
                    for (i, m) in chunk.iter_mut().enumerate() {
                        *m = fill((4 * t + i) as u64);
                    }
                });
            }
        });
        assert_eq!(serial, par);
    }

    #[test]
    fn keep_one_and_bad_inputs() {
        // A keep p outside (0, 1] cannot be made: `KeepP` refuses it.
        let mut one = Ideal::new(KeepP::ONE, 0).unwrap();
        assert_eq!(one.keep_p(), 1.0);
        assert!(bits_of(&mut one, 1000).all());
        assert!(Ideal::with_stream(KeepP::new(0.5).unwrap(), 33, 0, StreamId::default()).is_err());
        assert!(
            Ideal::with_stream(
                KeepP::new(0.5).unwrap(),
                16,
                0,
                StreamId {
                    run: 0,
                    index: 1 << 61
                }
            )
            .is_err()
        );
        // 2^-20 is below half a quantum at 16 bits but representable at 32 bits.
        assert!(Ideal::new(KeepP::new(2f64.powi(-20)).unwrap(), 0).is_err());
        let g = Ideal::with_stream(KeepP::new(2f64.powi(-20)).unwrap(), 32, 0, StreamId::default()).unwrap();
        assert_eq!(g.keep_p(), 2f64.powi(-20));
    }
}
