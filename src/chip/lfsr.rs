//! LFSR + comparator lanes: the conventional pseudo-random alternative to PCMOS switches.
//!
//! Each lane is a maximal-length Galois LFSR of width n ∈ {16, 32, 64}, stepped right:
//! the output bit is the register's bit 0, and `s ← (s >> 1) ^ (out ? M : 0)` with the
//! feedback mask M of the polynomial:
//!
//! | width | polynomial (taps)               | M                     |
//! |-------|---------------------------------|-----------------------|
//! | 16    | x¹⁶ + x¹⁴ + x¹³ + x¹¹ + 1       | `0xB400`              |
//! | 32    | x³² + x²² + x² + x + 1          | `0x8020_0003`         |
//! | 64    | x⁶⁴ + x⁶³ + x⁶¹ + x⁶⁰ + 1       | `0xD800_0000_0000_0000` |
//!
//! (tap k ↔ bit k − 1 of M). Writing the register as A(x) = Σ_j s_j·x^{n−1−j}, one step is
//! multiplication by x modulo C(x) = x^n + Σ_{j ∈ M} x^{n−1−j} (the reciprocal of the tap
//! polynomial); the tests check that x has order 2^n − 1 modulo C, i.e. every register
//! runs through all 2^n − 1 non-zero states.
//!
//! A mask bit takes `compare_bits` = k consecutive output bits as an integer U (first bit
//! most significant) and is 1 when U < T = round(p·2^k): probability T/2^k over a full
//! period (to within 2^-n). Lanes are leaps of one sequence: lane i starts
//! i·⌊(2^n − 1)/L⌋ steps after lane 0, so no two lanes emit the same stretch until each
//! has run that many steps (a 16-bit register with many lanes repeats soon; that is the
//! hardware's limitation, not the model's).

use crate::chip::bank::{LaneBank, LaneEvents};
use crate::chip::bank::{TransitionCounter, or_bits};
use crate::error::{Error, Result};
use crate::hw::LfsrParams;

/// Feedback mask of the maximal-length Galois LFSR of `width_bits` (16, 32 or 64).
fn feedback_mask(width_bits: u32) -> Option<u64> {
    match width_bits {
        16 => Some(0xB400),
        32 => Some(0x8020_0003),
        64 => Some(0xD800_0000_0000_0000),
        _ => None,
    }
}

/// One bit step of a Galois LFSR: returns the output bit and leaves the next state.
#[inline(always)]
pub fn step(state: &mut u64, mask: u64) -> u64 {
    let out = *state & 1;
    *state = (*state >> 1) ^ (out.wrapping_neg() & mask);
    out
}

/// The comparator threshold T = round(p·2^k); an error unless 0 < T < 2^k (a p that rounds
/// outside is [`crate::error::ErrorKind::Unservable`]: this comparator cannot make it).
pub fn threshold(p: f64, compare_bits: u32) -> Result<u64> {
    if !(1..=32).contains(&compare_bits) {
        return Err(Error::out_of_range(
            "mask_generator.lfsr.compare_bits",
            compare_bits,
            "[1, 32]",
        ));
    }
    let scale = (1u64 << compare_bits) as f64;
    let t = (p * scale).round();
    if !(p.is_finite() && t >= 1.0 && t < scale) {
        return Err(Error::unservable(format!(
            "keep_p: value {p} quantized to compare_bits = {compare_bits} is {}, outside (0, 1); valid: [{}, {})",
            if p.is_finite() {
                t.clamp(0.0, scale) / scale
            } else {
                f64::NAN
            },
            0.5 / scale,
            1.0 - 0.5 / scale
        )));
    }
    Ok(t as u64)
}

/// Arithmetic in GF(2)[x] / C(x) for the register polynomial of a width-n LFSR.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Field {
    n: u32,
    /// C(x) − x^n, as a polynomial of degree < n (bit e = coefficient of x^e).
    red: u64,
}

impl Field {
    pub(crate) fn new(width_bits: u32, mask: u64) -> Self {
        Field {
            n: width_bits,
            red: Self::reverse(width_bits, mask),
        }
    }

    /// The register ↔ polynomial map (bit j ↔ coefficient of x^{n−1−j}); an involution.
    pub(crate) fn reverse(n: u32, v: u64) -> u64 {
        v.reverse_bits() >> (64 - n)
    }

    fn times_x(&self, a: u64) -> u64 {
        let top = a >> (self.n - 1) & 1;
        let shifted = if self.n == 64 {
            a << 1
        } else {
            (a << 1) & ((1u64 << self.n) - 1)
        };
        shifted ^ (top.wrapping_neg() & self.red)
    }

    pub(crate) fn mul(&self, a: u64, b: u64) -> u64 {
        let mut r = 0;
        for i in (0..self.n).rev() {
            r = self.times_x(r);
            if b >> i & 1 == 1 {
                r ^= a;
            }
        }
        r
    }

    /// x^e mod C.
    pub(crate) fn x_pow(&self, mut e: u64) -> u64 {
        let mut base = 2u64; // x
        let mut r = 1u64;
        while e > 0 {
            if e & 1 == 1 {
                r = self.mul(r, base);
            }
            base = self.mul(base, base);
            e >>= 1;
        }
        r
    }

    /// The register state `steps` steps after `state`.
    pub(crate) fn advance(&self, state: u64, steps: u64) -> u64 {
        let a = Self::reverse(self.n, state);
        Self::reverse(self.n, self.mul(a, self.x_pow(steps)))
    }
}

/// Period of a maximal-length register of `width_bits`: 2^n − 1.
fn period(width_bits: u32) -> u64 {
    if width_bits == 64 {
        u64::MAX
    } else {
        (1u64 << width_bits) - 1
    }
}

/// L LFSR + comparator lanes, one mask bit per lane per cycle.
pub struct LfsrBank {
    states: Vec<u64>,
    mask: u64,
    compare_bits: u32,
    threshold: u64,
    /// For each low byte v of a register: its next 8 output bits (first in bit 7) …
    out_byte: Box<[u64; 256]>,
    /// … and what to XOR into `state >> 8` to step it 8 times.
    step8: Box<[u64; 256]>,
    transitions: TransitionCounter,
}

impl LfsrBank {
    /// `lanes` lanes of `params` emitting 1 with probability round(p·2^k)/2^k. Lane 0 starts
    /// at `params.seed` advanced by `start_steps` steps; lane i a further
    /// i·⌊(2^n − 1)/L⌋ steps on.
    pub fn new(params: &LfsrParams, lanes: usize, p: f64, start_steps: u64) -> Result<Self> {
        let n = params.width_bits;
        let mask = feedback_mask(n).ok_or_else(|| {
            Error::bad_input(format!(
                "field `mask_generator.lfsr.width_bits`: value {n} is not supported; valid: 16, 32, 64"
            ))
        })?;
        if !(1..=crate::hw::MAX_LANES as usize).contains(&lanes) {
            return Err(Error::out_of_range(
                "mask_generator.lanes",
                lanes,
                &format!("[1, {}]", crate::hw::MAX_LANES),
            ));
        }
        if params.seed == 0 || (n < 64 && params.seed >> n != 0) {
            return Err(Error::out_of_range(
                "mask_generator.lfsr.seed",
                params.seed,
                "a non-zero integer below 2^width_bits",
            ));
        }
        let threshold = threshold(p, params.compare_bits)?;
        let field = Field::new(n, mask);
        let per = period(n);
        let leap = field.x_pow(per / lanes as u64);
        let mut a = Field::reverse(n, field.advance(params.seed, start_steps % per));
        let mut states = Vec::with_capacity(lanes);
        for _ in 0..lanes {
            states.push(Field::reverse(n, a));
            a = field.mul(a, leap);
        }
        let mut out_byte = Box::new([0u64; 256]);
        let mut step8 = Box::new([0u64; 256]);
        for v in 0..256u64 {
            let mut s = v;
            let mut o = 0;
            for _ in 0..8 {
                o = o << 1 | step(&mut s, mask);
            }
            out_byte[v as usize] = o;
            step8[v as usize] = s;
        }
        Ok(LfsrBank {
            states,
            mask,
            compare_bits: params.compare_bits,
            threshold,
            out_byte,
            step8,
            transitions: TransitionCounter::new(lanes),
        })
    }

    /// The probability each bit is 1 over a full period: T / 2^compare_bits.
    pub fn p_one(&self) -> f64 {
        self.threshold as f64 / (1u64 << self.compare_bits) as f64
    }

    /// Lane registers (for tests and waveforms).
    pub fn states(&self) -> &[u64] {
        &self.states
    }

    /// The next k-bit comparator input of a register, stepping it k times.
    #[inline(always)]
    fn next_u(&self, s: &mut u64) -> u64 {
        let mut u = 0u64;
        for _ in 0..self.compare_bits / 8 {
            let v = (*s & 0xff) as usize;
            u = u << 8 | self.out_byte[v];
            *s = (*s >> 8) ^ self.step8[v];
        }
        for _ in 0..self.compare_bits % 8 {
            u = u << 1 | step(s, self.mask);
        }
        u
    }
}

impl LaneBank for LfsrBank {
    fn lanes(&self) -> usize {
        self.states.len()
    }

    /// Fills whole cycles; bits after the last whole cycle (a caller error) are left 0.
    fn fill_words(&mut self, words: &mut [u64]) -> LaneEvents {
        let lanes = self.states.len();
        let cycles = words.len() * 64 / lanes;
        words.fill(0);
        let mut states = std::mem::take(&mut self.states);
        for t in 0..cycles {
            for (g, group) in states.chunks_mut(64).enumerate() {
                let mut word = 0u64;
                for (j, s) in group.iter_mut().enumerate() {
                    word |= ((self.next_u(s) < self.threshold) as u64) << j;
                }
                or_bits(words, t * lanes + 64 * g, word, group.len() as u32);
            }
        }
        self.states = states;
        let evaluations = (cycles * lanes) as u64;
        LaneEvents {
            evaluations,
            rising_transitions: self.transitions.count(words, cycles),
            lfsr_steps: evaluations * self.compare_bits as u64,
            comparisons: evaluations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Prime factors of 2^n − 1 for n = 16, 32, 64.
    fn factors(n: u32) -> &'static [u64] {
        match n {
            16 => &[3, 5, 17, 257],
            32 => &[3, 5, 17, 257, 65537],
            64 => &[3, 5, 17, 257, 641, 65537, 6_700_417],
            _ => unreachable!(),
        }
    }

    #[test]
    fn polynomials_are_primitive() {
        for n in [16u32, 32, 64] {
            let f = Field::new(n, feedback_mask(n).unwrap());
            let per = period(n);
            let prod: u128 = factors(n).iter().map(|&q| q as u128).product();
            assert_eq!(prod, per as u128, "factorisation of 2^{n} − 1");
            assert_eq!(f.x_pow(per), 1, "x^(2^{n}−1) = 1");
            for &q in factors(n) {
                assert_ne!(f.x_pow(per / q), 1, "n = {n}, q = {q}");
            }
        }
    }

    #[test]
    fn step_is_multiplication_by_x() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        for n in [16u32, 32, 64] {
            let mask = feedback_mask(n).unwrap();
            let f = Field::new(n, mask);
            for _ in 0..200 {
                let s0 = rng.next_u64() >> (64 - n);
                let mut s = s0;
                step(&mut s, mask);
                assert_eq!(s, f.advance(s0, 1));
                let mut s = s0;
                for _ in 0..1000 {
                    step(&mut s, mask);
                }
                assert_eq!(s, f.advance(s0, 1000));
            }
        }
    }

    #[test]
    fn width16_has_full_period() {
        let mask = feedback_mask(16).unwrap();
        let mut s = 1u64;
        let mut n = 0u64;
        loop {
            step(&mut s, mask);
            n += 1;
            if s == 1 {
                break;
            }
            assert!(n < 1 << 16);
        }
        assert_eq!(n, 65535);
    }

    #[test]
    fn byte_tables_match_bit_steps() {
        let params = LfsrParams {
            width_bits: 32,
            compare_bits: 13,
            energy_per_step_j: 0.0,
            comparator_energy_j: 0.0,
            seed: 0xdead_beef,
        };
        let bank = LfsrBank::new(&params, 3, 0.3, 0).unwrap();
        let mut a = 0xdead_beefu64;
        let mut b = a;
        for _ in 0..500 {
            let u = bank.next_u(&mut a);
            let mut v = 0;
            for _ in 0..13 {
                v = v << 1 | step(&mut b, bank.mask);
            }
            assert_eq!((u, a), (v, b));
        }
    }

    #[test]
    fn lanes_are_leaps_and_events_exact() {
        let params = LfsrParams {
            width_bits: 16,
            compare_bits: 8,
            energy_per_step_j: 0.0,
            comparator_energy_j: 0.0,
            seed: 0xACE1,
        };
        let lanes = 5;
        let mut bank = LfsrBank::new(&params, lanes, 0.5, 7).unwrap();
        let mask = feedback_mask(16).unwrap();
        // Lane i's register = seed stepped 7 + i·⌊65535/5⌋ times, bit by bit.
        let mut s = 0xACE1u64;
        let mut stepped = 0u64;
        for i in 0..lanes as u64 {
            while stepped < 7 + i * (65535 / 5) {
                step(&mut s, mask);
                stepped += 1;
            }
            assert_eq!(bank.states()[i as usize], s, "lane {i}");
        }
        let mut words = vec![0u64; 5]; // 320 bits = 64 cycles of 5 lanes
        let ev = bank.fill_words(&mut words);
        assert_eq!(ev.evaluations, 320);
        assert_eq!(ev.lfsr_steps, 320 * 8);
        assert_eq!(ev.comparisons, 320);
        // p = ½ with 8 compare bits: the bit is the first output bit of each byte inverted
        // (U < 128 ⇔ MSB = 0); check lane 0's first bits against bit steps.
        let mut s = 0xACE1u64;
        for _ in 0..7 {
            step(&mut s, mask);
        }
        for t in 0..64 {
            let mut u = 0;
            for _ in 0..8 {
                u = u << 1 | step(&mut s, mask);
            }
            let k = t * lanes;
            assert_eq!(words[k / 64] >> (k % 64) & 1, (u < 128) as u64, "cycle {t}");
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut params = LfsrParams {
            width_bits: 32,
            compare_bits: 16,
            energy_per_step_j: 0.0,
            comparator_energy_j: 0.0,
            seed: 1,
        };
        assert!(LfsrBank::new(&params, 4, 1.0, 0).is_err());
        assert!(LfsrBank::new(&params, 4, 0.0, 0).is_err());
        assert!(LfsrBank::new(&params, 0, 0.5, 0).is_err());
        params.seed = 0;
        assert!(LfsrBank::new(&params, 4, 0.5, 0).is_err());
        params.seed = 1 << 40;
        assert!(LfsrBank::new(&params, 4, 0.5, 0).is_err());
        params.width_bits = 24;
        assert!(LfsrBank::new(&params, 4, 0.5, 0).is_err());
    }
}
