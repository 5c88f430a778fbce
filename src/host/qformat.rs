//! The host's fixed-point (Q) number format: words of `word_bits` bits with `frac_bits`
//! fraction bits (value = word / 2^frac_bits), an accumulator of `acc_bits` bits holding
//! products at 2·`frac_bits` fraction bits, a rounding mode for narrowing, and saturation or
//! wrap-around on overflow. See `docs/host.md` for the format and its error analysis.

use crate::error::{Error, Result};
use crate::hw::{FixedPointParams, Rounding};

/// A validated Q format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QFormat {
    /// Word width W, bits, in [8, 32].
    pub word_bits: u32,
    /// Fraction bits F of a word, in [0, W − 1].
    pub frac_bits: u32,
    /// Accumulator width A, bits, in [W, 64].
    pub acc_bits: u32,
    /// Rounding when a value loses fraction bits (float → word, accumulator → word).
    pub rounding: Rounding,
    /// Clamp to the range on overflow (true) or wrap modulo 2^bits (false).
    pub saturate: bool,
}

/// Result of fitting a value into a width: the value and whether it overflowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fit {
    pub value: i64,
    pub overflowed: bool,
}

impl QFormat {
    /// The format of a hardware file's `host.fixed_point` section (ranges re-checked).
    pub fn from_params(p: &FixedPointParams) -> Result<QFormat> {
        QFormat::new(p.word_bits, p.frac_bits, p.acc_bits, p.rounding, p.saturate)
    }

    /// A format from its parts; ranges as in `docs/hw-models.md`.
    pub fn new(
        word_bits: u32,
        frac_bits: u32,
        acc_bits: u32,
        rounding: Rounding,
        saturate: bool,
    ) -> Result<QFormat> {
        if !(8..=32).contains(&word_bits) {
            return Err(Error::out_of_range(
                "host.fixed_point.word_bits",
                word_bits,
                "[8, 32]",
            ));
        }
        if frac_bits >= word_bits {
            return Err(Error::out_of_range(
                "host.fixed_point.frac_bits",
                frac_bits,
                &format!("[0, {}]", word_bits - 1),
            ));
        }
        if !(word_bits..=64).contains(&acc_bits) {
            return Err(Error::out_of_range(
                "host.fixed_point.acc_bits",
                acc_bits,
                &format!("[{word_bits}, 64]"),
            ));
        }
        Ok(QFormat {
            word_bits,
            frac_bits,
            acc_bits,
            rounding,
            saturate,
        })
    }

    /// Largest word, 2^(W−1) − 1.
    pub fn word_max(&self) -> i64 {
        (1i64 << (self.word_bits - 1)) - 1
    }

    /// Smallest word, −2^(W−1).
    pub fn word_min(&self) -> i64 {
        -(1i64 << (self.word_bits - 1))
    }

    /// Largest accumulator value, 2^(A−1) − 1.
    pub fn acc_max(&self) -> i128 {
        (1i128 << (self.acc_bits - 1)) - 1
    }

    /// One least significant bit of a word, as a real number: 2^−F.
    #[inline]
    pub fn lsb(&self) -> f64 {
        pow2(-(self.frac_bits as i32))
    }

    /// Largest error of one rounding to word precision, in units of the value:
    /// ½ LSB for nearest-even, 1 LSB for truncation (toward −∞).
    pub fn rounding_error(&self) -> f64 {
        match self.rounding {
            Rounding::NearestEven => 0.5 * self.lsb(),
            Rounding::Truncate => self.lsb(),
        }
    }

    /// The real value of word `q`.
    #[inline]
    pub fn to_f64(&self, q: i64) -> f64 {
        q as f64 * self.lsb()
    }

    /// Quantize a real number to a word (rounding, then saturate or wrap). NaN becomes 0 and
    /// counts as an overflow.
    #[inline]
    pub fn quantize(&self, x: f64) -> Fit {
        if x.is_nan() {
            return Fit {
                value: 0,
                overflowed: true,
            };
        }
        let scaled = x * pow2(self.frac_bits as i32);
        let r = match self.rounding {
            Rounding::NearestEven => scaled.round_ties_even(),
            Rounding::Truncate => scaled.floor(),
        };
        // Anything beyond ±2^62 overflows every word width; clamp before converting.
        let r = r.clamp(-POW2_62, POW2_62);
        fit_bits64(r as i64, self.word_bits, self.saturate)
    }

    /// Fit an integer into a word (saturate or wrap).
    #[inline]
    pub fn fit_word(&self, v: i128) -> Fit {
        fit_bits(v, self.word_bits, self.saturate)
    }

    /// Fit an integer into the accumulator (saturate or wrap).
    #[inline]
    pub fn fit_acc(&self, v: i128) -> Fit {
        fit_bits(v, self.acc_bits, self.saturate)
    }

    /// Narrow an accumulator value at 2F fraction bits to a word at F fraction bits: drop F
    /// bits with the rounding mode, then fit the word.
    #[inline]
    pub fn narrow(&self, acc: i64) -> Fit {
        self.narrow_by(acc, self.frac_bits)
    }

    /// Narrow an accumulator value to a word by dropping `shift` fraction bits with the
    /// rounding mode, then fitting the word (per-layer formats: shift = F_in + F_w − F_out).
    #[inline]
    pub fn narrow_by(&self, acc: i64, shift: u32) -> Fit {
        fit_bits64(
            shift_round64(acc, shift, self.rounding),
            self.word_bits,
            self.saturate,
        )
    }
}

const POW2_62: f64 = 4_611_686_018_427_387_904.0;

/// 2^e exactly, for e in [−1022, 1023] (built from the exponent bits; no libm call).
#[inline]
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

/// [`shift_round`] on i64 (the accumulator path; cannot overflow: the result is smaller).
#[inline]
fn shift_round64(v: i64, sh: u32, mode: Rounding) -> i64 {
    if sh == 0 {
        return v;
    }
    let floor = v >> sh;
    match mode {
        Rounding::Truncate => floor,
        Rounding::NearestEven => {
            // Branch-free: the comparison is data-dependent and mispredicts half the time.
            let rem = v & ((1i64 << sh) - 1);
            let half = 1i64 << (sh - 1);
            floor + ((rem > half) as i64 | ((rem == half) as i64 & floor & 1))
        }
    }
}

/// [`fit_bits`] on i64, for widths up to 63 bits (word widths).
#[inline]
fn fit_bits64(v: i64, bits: u32, saturate: bool) -> Fit {
    let max = (1i64 << (bits - 1)) - 1;
    let min = -(1i64 << (bits - 1));
    let value = if saturate {
        v.clamp(min, max)
    } else {
        // Keep the low `bits` bits, sign-extended.
        (v << (64 - bits)) >> (64 - bits)
    };
    Fit {
        value,
        overflowed: v < min || v > max,
    }
}

/// `v / 2^sh` rounded by `mode` (exact integer arithmetic).
#[inline]
pub(crate) fn shift_round(v: i128, sh: u32, mode: Rounding) -> i128 {
    if sh == 0 {
        return v;
    }
    let floor = v >> sh;
    match mode {
        Rounding::Truncate => floor,
        Rounding::NearestEven => {
            let rem = v - (floor << sh);
            let half = 1i128 << (sh - 1);
            if rem > half || (rem == half && floor & 1 == 1) {
                floor + 1
            } else {
                floor
            }
        }
    }
}

/// Fit `v` into a signed `bits`-bit integer: clamp when `saturate`, else keep the low bits
/// (two's-complement wrap-around).
#[inline]
fn fit_bits(v: i128, bits: u32, saturate: bool) -> Fit {
    let max = (1i128 << (bits - 1)) - 1;
    let min = -(1i128 << (bits - 1));
    if v >= min && v <= max {
        return Fit {
            value: v as i64,
            overflowed: false,
        };
    }
    let value = if saturate {
        if v > max { max } else { min }
    } else {
        let m = 1i128 << bits;
        let r = v.rem_euclid(m);
        if r > max { r - m } else { r }
    };
    Fit {
        value: value as i64,
        overflowed: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_modes() {
        use Rounding::*;
        assert_eq!(shift_round(5, 1, NearestEven), 2); // 2.5 → 2
        assert_eq!(shift_round(7, 1, NearestEven), 4); // 3.5 → 4
        assert_eq!(shift_round(-5, 1, NearestEven), -2); // −2.5 → −2
        assert_eq!(shift_round(-7, 2, NearestEven), -2); // −1.75 → −2
        assert_eq!(shift_round(-5, 1, Truncate), -3); // floor(−2.5)
        assert_eq!(shift_round(5, 1, Truncate), 2);
        assert_eq!(shift_round(9, 0, Truncate), 9);
    }

    #[test]
    fn i64_paths_agree_with_i128_paths() {
        for v in [
            -1025i64,
            -1024,
            -513,
            -512,
            -511,
            -1,
            0,
            1,
            511,
            512,
            513,
            1536,
            1 << 40,
            -(1 << 40) - 3,
        ] {
            for mode in [Rounding::NearestEven, Rounding::Truncate] {
                assert_eq!(
                    shift_round64(v, 10, mode) as i128,
                    shift_round(v as i128, 10, mode),
                    "{v} {mode:?}"
                );
            }
            for sat in [true, false] {
                assert_eq!(fit_bits64(v, 16, sat), fit_bits(v as i128, 16, sat), "{v} {sat}");
            }
        }
        assert_eq!(pow2(-10), 1.0 / 1024.0);
        assert_eq!(pow2(31), 2147483648.0);
    }

    #[test]
    fn saturate_and_wrap() {
        assert_eq!(
            fit_bits(127, 8, true),
            Fit {
                value: 127,
                overflowed: false
            }
        );
        assert_eq!(
            fit_bits(128, 8, true),
            Fit {
                value: 127,
                overflowed: true
            }
        );
        assert_eq!(
            fit_bits(-129, 8, true),
            Fit {
                value: -128,
                overflowed: true
            }
        );
        assert_eq!(
            fit_bits(128, 8, false),
            Fit {
                value: -128,
                overflowed: true
            }
        );
        assert_eq!(
            fit_bits(300, 8, false),
            Fit {
                value: 44,
                overflowed: true
            }
        );
        assert_eq!(
            fit_bits(-129, 8, false),
            Fit {
                value: 127,
                overflowed: true
            }
        );
    }

    #[test]
    fn quantize_rounds_and_counts_overflow() {
        let q = QFormat::new(16, 10, 32, Rounding::NearestEven, true).unwrap();
        assert_eq!(q.quantize(1.0).value, 1024);
        assert_eq!(q.quantize(0.5 / 1024.0).value, 0); // tie → even
        assert_eq!(q.quantize(1.5 / 1024.0).value, 2);
        assert_eq!(
            q.quantize(100.0),
            Fit {
                value: 32767,
                overflowed: true
            }
        );
        assert_eq!(
            q.quantize(f64::NEG_INFINITY),
            Fit {
                value: -32768,
                overflowed: true
            }
        );
        assert!(q.quantize(f64::NAN).overflowed);
        let t = QFormat::new(16, 10, 32, Rounding::Truncate, false).unwrap();
        assert_eq!(t.quantize(-0.1 / 1024.0).value, -1);
        assert_eq!(
            t.quantize(32.0),
            Fit {
                value: -32768,
                overflowed: true
            }
        );
        assert!(QFormat::new(16, 16, 32, Rounding::Truncate, true).is_err());
        assert!(QFormat::new(16, 10, 15, Rounding::Truncate, true).is_err());
        assert!(QFormat::new(33, 10, 40, Rounding::Truncate, true).is_err());
    }
}
