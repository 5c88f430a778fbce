//! The two clocks of a PSOC on one time base: the ratio f_c / f_h of the coprocessor and host
//! clocks kept as an exact fraction of integers, so that cycle counts never drift.

use crate::error::{Error, Result};
use serde::Serialize;

/// Greatest common divisor.
pub(crate) fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// An `f64` as m·2^e with m odd (x finite, > 0).
fn dyadic(x: f64) -> (u64, i32) {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), exp - 1075)
    };
    let tz = m.trailing_zeros();
    (m >> tz, e + tz as i32)
}

/// The ratio f_c / f_h of the coprocessor and host clocks as a fraction num/den.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ClockRatio {
    /// Numerator (coprocessor cycles per `den` host cycles).
    pub num: u64,
    /// Denominator.
    pub den: u64,
    /// True when num/den equals f_c/f_h exactly (always, unless the two clocks' binary
    /// expansions are too far apart for 64-bit terms; then the best approximation with terms
    /// below 2^32 is used — relative error below 1e-18 for realistic clocks).
    pub exact: bool,
}

impl ClockRatio {
    /// The ratio of `coproc_hz` to `host_hz` (both finite and > 0).
    pub fn new(coproc_hz: f64, host_hz: f64) -> Result<ClockRatio> {
        for (name, v) in [("mask_generator.clock_hz", coproc_hz), ("host.clock_hz", host_hz)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::out_of_range(name, v, "(0, 1e11] Hz"));
            }
        }
        let (mc, ec) = dyadic(coproc_hz);
        let (mh, eh) = dyadic(host_hz);
        let d = ec - eh;
        let (num, den) = if (0..=70).contains(&d) {
            ((mc as u128) << d, mh as u128)
        } else if (-70..0).contains(&d) {
            (mc as u128, (mh as u128) << (-d))
        } else {
            (u128::MAX, u128::MAX)
        };
        if num != u128::MAX {
            let g = gcd(num, den);
            let (n, dd) = (num / g, den / g);
            if n <= u64::MAX as u128 && dd <= u64::MAX as u128 {
                return Ok(ClockRatio {
                    num: n as u64,
                    den: dd as u64,
                    exact: true,
                });
            }
        }
        // Continued-fraction convergents of f_c/f_h with terms below 2^32.
        let x = coproc_hz / host_hz;
        let (mut p0, mut q0, mut p1, mut q1) = (0u128, 1u128, 1u128, 0u128);
        let mut r = x;
        for _ in 0..64 {
            let a = r.floor();
            let ai = a as u128;
            let p2 = ai * p1 + p0;
            let q2 = ai * q1 + q0;
            if p2 > u32::MAX as u128 || q2 > u32::MAX as u128 {
                break;
            }
            (p0, q0, p1, q1) = (p1, q1, p2, q2);
            let f = r - a;
            if f < 1e-300 {
                break;
            }
            r = 1.0 / f;
        }
        if p1 == 0 || q1 == 0 {
            return Err(Error::bad_input(format!(
                "clock ratio mask_generator.clock_hz / host.clock_hz = {x:e} cannot be represented; valid: between 2^-32 and 2^32"
            )));
        }
        Ok(ClockRatio {
            num: p1 as u64,
            den: q1 as u64,
            exact: false,
        })
    }

    /// Coprocessor cycles completed by host cycle `n`: ⌊n·num/den⌋ (saturating).
    #[inline]
    pub fn coproc_cycles_by(&self, host_cycles: u64) -> u64 {
        let v = host_cycles as u128 * self.num as u128 / self.den as u128;
        v.min(u64::MAX as u128) as u64
    }

    /// The first host cycle by which coprocessor cycle `c` has completed: ⌈c·den/num⌉.
    #[inline]
    pub fn host_cycle_of(&self, coproc_cycle: u64) -> u64 {
        let n = coproc_cycle as u128 * self.den as u128;
        let v = n.div_ceil(self.num as u128);
        v.min(u64::MAX as u128) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_ratio_reduces_and_rounds_up() {
        let r = ClockRatio::new(100e6, 206e6).unwrap();
        assert_eq!((r.num, r.den), (50, 103));
        // host_cycle_of is the inverse of coproc_cycles_by: the first n with ⌊n·num/den⌋ ≥ c.
        for c in 0..500u64 {
            let n = r.host_cycle_of(c);
            assert!(r.coproc_cycles_by(n) >= c);
            assert!(n == 0 || r.coproc_cycles_by(n - 1) < c);
        }
        assert!(ClockRatio::new(0.0, 1.0).is_err());
        assert!(ClockRatio::new(1.0, f64::NAN).is_err());
    }
}
