//! The host's tanh unit: piecewise-linear interpolation of a table of tanh values at evenly
//! spaced breakpoints, odd symmetry for negative inputs, a constant beyond the last
//! breakpoint. All integer arithmetic on words of the host's [`QFormat`].
//!
//! Segment width. The `tanh_segments` S segments cover [0, R] with R = S·h, and h is a power
//! of two number of LSBs, h = 2^s·2^−F, so that the segment index is a shift and the position
//! inside a segment is the low s bits (what a hardware unit does). The table and the output
//! may carry another number of fraction bits than the input (per-layer formats, `auto` mode);
//! the bound below is then in output units, h in input units. s is chosen to minimise the
//! error bound below; `docs/host.md` tabulates the result for the shipped formats.
//!
//! Error bound (derivation in `docs/host.md`). For an input word x (exact):
//! * inside [0, R]: |unit(x) − tanh(x)| ≤ h²/8 · max|tanh''| + e_table + e_round, where
//!   max|tanh''| = 4/(3√3) (at x = atanh(1/√3)), e_table is the largest table rounding error
//!   (≤ ½ LSB, computed exactly) and e_round the rounding of the interpolation product
//!   (½ LSB nearest-even, 1 LSB truncate);
//! * beyond R (when words reach it): |unit(x) − tanh(x)| ≤ (1 − tanh R) + |table[S] − tanh R|.
//!
//! [`TanhUnit::max_error_bound`] is the larger of the two; [`TanhUnit::measured_max_error`]
//! evaluates the unit on every input word (exhaustive up to 2^22 words) and a test checks it
//! never exceeds the bound.

use super::qformat::{QFormat, shift_round};
use crate::error::{Error, Result};

/// max |tanh''(x)| = 4/(3√3), reached at x = atanh(1/√3) ≈ 0.658.
pub const TANH_SECOND_DERIVATIVE_MAX: f64 = 0.769_800_358_919_501_2;

/// A piecewise-linear tanh unit from input words of one Q format to output words of another
/// of the same width (the same format in `fixed` mode).
#[derive(Debug, Clone, PartialEq)]
pub struct TanhUnit {
    /// Format of the input words.
    fmt: QFormat,
    /// Format of the output words (and of the table).
    out: QFormat,
    segments: u32,
    /// Segment width is 2^shift LSBs.
    shift: u32,
    /// tanh at the S + 1 breakpoints, words.
    table: Vec<i64>,
    bound: f64,
}

impl TanhUnit {
    /// A unit of `segments` segments in [2, 4096] for format `fmt` (input and output), with
    /// the segment width that minimises the error bound.
    pub fn new(fmt: QFormat, segments: u32) -> Result<TanhUnit> {
        TanhUnit::between(fmt, fmt, segments)
    }

    /// A unit from input format `fmt` to output format `out` (same word width), `segments` in
    /// [2, 4096], with the segment width that minimises the error bound.
    pub fn between(fmt: QFormat, out: QFormat, segments: u32) -> Result<TanhUnit> {
        if !(2..=4096).contains(&segments) {
            return Err(Error::out_of_range(
                "host.fixed_point.tanh_segments",
                segments,
                "[2, 4096]",
            ));
        }
        let mut best: Option<TanhUnit> = None;
        for shift in 0..fmt.word_bits {
            let u = TanhUnit::with_shift_between(fmt, out, segments, shift);
            if best.as_ref().is_none_or(|b| u.bound < b.bound) {
                best = Some(u);
            }
        }
        Ok(best.expect("word_bits ≥ 8, so at least one width was tried"))
    }

    /// A unit with segment width 2^`shift` LSBs (for tests and the docs' table).
    pub fn with_shift(fmt: QFormat, segments: u32, shift: u32) -> TanhUnit {
        TanhUnit::with_shift_between(fmt, fmt, segments, shift)
    }

    fn with_shift_between(fmt: QFormat, out: QFormat, segments: u32, shift: u32) -> TanhUnit {
        let h = fmt.lsb() * (shift as f64).exp2();
        let table: Vec<i64> = (0..=segments)
            .map(|j| {
                // Table entries are computed offline: always round to nearest, saturate.
                let y = (j as f64 * h).tanh() * (out.frac_bits as f64).exp2();
                (y.round_ties_even() as i64).min(out.word_max())
            })
            .collect();
        let e_table = table
            .iter()
            .enumerate()
            .map(|(j, &t)| (out.to_f64(t) - (j as f64 * h).tanh()).abs())
            .fold(0.0, f64::max);
        let interp = h * h / 8.0 * TANH_SECOND_DERIVATIVE_MAX
            + e_table
            + if shift == 0 { 0.0 } else { out.rounding_error() };
        let r = segments as f64 * h;
        let last_word_reaches_tail = (segments as u128) << shift <= fmt.word_max() as u128;
        let tail = if last_word_reaches_tail {
            (1.0 - r.tanh()) + (out.to_f64(table[segments as usize]) - r.tanh()).abs()
        } else {
            0.0
        };
        TanhUnit {
            fmt,
            out,
            segments,
            shift,
            table,
            bound: interp.max(tail),
        }
    }

    /// Segment width h, in input units.
    pub fn segment_width(&self) -> f64 {
        self.fmt.lsb() * (self.shift as f64).exp2()
    }

    /// Upper end R of the interpolated range, in input units.
    pub fn range(&self) -> f64 {
        self.segments as f64 * self.segment_width()
    }

    /// Number of segments S.
    pub fn segments(&self) -> u32 {
        self.segments
    }

    /// The guaranteed maximum |unit(x) − tanh(x)| over every input word (see module docs).
    pub fn max_error_bound(&self) -> f64 {
        self.bound
    }

    /// tanh of word `q`, as a word.
    #[inline]
    pub fn eval(&self, q: i64) -> i64 {
        let a = q.unsigned_abs();
        let j = a >> self.shift;
        let y = if j >= self.segments as u64 {
            self.table[self.segments as usize]
        } else {
            let j = j as usize;
            let frac = (a & ((1u64 << self.shift) - 1)) as i128;
            let d = (self.table[j + 1] - self.table[j]) as i128;
            self.table[j] + shift_round(d * frac, self.shift, self.out.rounding) as i64
        };
        if q < 0 { -y } else { y }
    }

    /// The largest |unit(x) − tanh(x)| over input words x ≥ 0 (odd symmetry covers x < 0):
    /// every word up to the end of the table and the largest word when there are at most
    /// 2^22 of them, else an even stride through them plus every word of the first segments.
    pub fn measured_max_error(&self) -> f64 {
        let top = self.fmt.word_max();
        let end = (((self.segments as i64) << self.shift) + 1).min(top);
        let stride = (end / (1 << 22)).max(1);
        let mut worst = 0.0f64;
        let mut check = |q: i64| {
            let e = (self.out.to_f64(self.eval(q)) - self.fmt.to_f64(q).tanh()).abs();
            worst = worst.max(e);
        };
        let mut q = 0;
        while q <= end {
            check(q);
            q += stride;
        }
        if stride > 1 {
            for q in 0..(1i64 << 22).min(end) {
                check(q);
            }
        }
        check(top);
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hw::Rounding;

    #[test]
    fn odd_monotone_and_saturating() {
        let f = QFormat::new(16, 10, 32, Rounding::NearestEven, true).unwrap();
        let t = TanhUnit::new(f, 64).unwrap();
        assert_eq!(t.eval(0), 0);
        let mut prev = t.eval(f.word_min());
        for q in f.word_min()..=f.word_max() {
            let y = t.eval(q);
            if q > f.word_min() {
                assert_eq!(y, -t.eval(-q), "not odd at {q}");
            }
            assert!(y >= prev, "not monotone at {q}");
            prev = y;
        }
        assert!(t.eval(f.word_max()) <= 1024);
    }
}
