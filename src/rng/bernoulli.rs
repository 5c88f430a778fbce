//! Fast bit-sliced generators of Bernoulli(p) bits packed in `u64` words.
//!
//! # How a Bernoulli(p) word is made
//!
//! The keep probability is quantized to `k` bits, p_q = m / 2^k with m = round(p·2^k). Write
//! m = m'·2^z with m' odd; then m' has k' = k − z significant bits b_0 (= 1) … b_{k'−1}.
//! Each output word starts at r = 0 and takes one fresh uniform word u per bit of m', from
//! the least significant upward: `r = if b_j { r | u } else { r & u }`. By induction every
//! bit of r is 1 with probability (b_0·2^0 + … + b_j·2^j) / 2^{j+1} after step j, so after
//! the last step with probability exactly m'/2^{k'} = p_q, independently across the 64 bit
//! positions and across words. A word costs k' uniform words: p = ½ one, p = 0.8 at 2⁻¹⁶
//! precision (m = 52429, odd) sixteen.
//!
//! # Where the uniform words come from
//!
//! [`UniformWords`] runs [`STREAMS`] = 8 independent xoshiro256++ generators in lock-step,
//! their states kept in plain arrays so that the compiler vectorises one step of all eight
//! (SSE2 on any x86-64; AVX2 / AVX-512 are used when the CPU has them, chosen at run time —
//! the bits are the same on every path because only integer operations are involved).
//!
//! Seeding, from one `u64` seed: stream 0's state is four outputs of SplitMix64 started at
//! `seed` (exactly the state `rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed)` has);
//! stream s is stream 0 advanced by s jumps of 2^128 steps (the `jump()` of the xoshiro
//! reference), so the eight streams never overlap in any feasible run.
//!
//! Output order: words are produced in blocks of 8; word 8·b + s of the output is made from
//! stream s's draws of block b. A call may end inside a block: the rest of the block is kept
//! and served first by the next call, so the output does not depend on how it is split into
//! calls (`fill(a); fill(b)` gives the same words as one `fill` of `a.len() + b.len()`).

use crate::error::{Error, Result};
use rand::Rng;
use rand::SeedableRng;
use rand_xoshiro::SplitMix64;

/// Number of xoshiro256++ streams advanced in lock-step.
pub const STREAMS: usize = 8;

/// Default quantization of p, bits (p exact to 2⁻¹⁶).
pub const DEFAULT_PRECISION_BITS: u32 = 16;

/// Largest supported quantization of p, bits.
pub const MAX_PRECISION_BITS: u32 = 32;

/// The xoshiro256 `jump()` polynomial: advances a state by 2^128 steps.
const JUMP: [u64; 4] = [
    0x180e_c6d3_3cfd_0aba,
    0xd5a6_1266_f0c9_392c,
    0xa958_2618_e03f_c9aa,
    0x39ab_dc45_29b1_661c,
];

/// One step of a scalar xoshiro256++ state; returns the output word.
#[inline(always)]
fn xoshiro_step(s: &mut [u64; 4]) -> u64 {
    let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
    let t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s[3].rotate_left(45);
    out
}

/// Advance a scalar xoshiro256++ state by 2^128 steps.
fn xoshiro_jump(s: &mut [u64; 4]) {
    let mut acc = [0u64; 4];
    for word in JUMP {
        for b in 0..64 {
            if word >> b & 1 == 1 {
                for (a, x) in acc.iter_mut().zip(s.iter()) {
                    *a ^= *x;
                }
            }
            xoshiro_step(s);
        }
    }
    *s = acc;
}

/// The states of [`STREAMS`] xoshiro256++ generators, stored transposed (`s[j][stream]`) so
/// one step of all streams is a handful of vector instructions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Xoshiro256PlusPlusX8 {
    s: [[u64; STREAMS]; 4],
}

impl Xoshiro256PlusPlusX8 {
    /// Seed the streams from one `u64` as documented in the module docs.
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut sm = SplitMix64::seed_from_u64(seed);
        let mut st = [0u64; 4];
        for w in st.iter_mut() {
            *w = sm.next_u64();
        }
        // SplitMix64 never yields four zero words in a row from one seed in practice, but an
        // all-zero xoshiro state would emit zeros forever; guard it explicitly.
        if st == [0; 4] {
            st[0] = 0x9e37_79b9_7f4a_7c15;
        }
        let mut s = [[0u64; STREAMS]; 4];
        for lane in 0..STREAMS {
            for j in 0..4 {
                s[j][lane] = st[j];
            }
            xoshiro_jump(&mut st);
        }
        Xoshiro256PlusPlusX8 { s }
    }

    /// Start stream 0 at the xoshiro256++ state `st` (four state words, as
    /// `rand_xoshiro::Xoshiro256PlusPlus::state()` gives them little-endian); stream s is `st`
    /// advanced by s jumps of 2^128 steps. Lets a caller place the streams at a jumped
    /// position (`mask::ideal` does, for independent streams per run / lane / sample).
    pub fn from_state(mut st: [u64; 4]) -> Self {
        if st == [0; 4] {
            st[0] = 0x9e37_79b9_7f4a_7c15;
        }
        let mut s = [[0u64; STREAMS]; 4];
        for lane in 0..STREAMS {
            for j in 0..4 {
                s[j][lane] = st[j];
            }
            xoshiro_jump(&mut st);
        }
        Xoshiro256PlusPlusX8 { s }
    }

    /// Advance all streams by one step; element s of the result is stream s's output.
    #[inline(always)]
    pub fn next_block(&mut self) -> [u64; STREAMS] {
        let [s0, s1, s2, s3] = &mut self.s;
        let mut out = [0u64; STREAMS];
        for l in 0..STREAMS {
            out[l] = s0[l].wrapping_add(s3[l]).rotate_left(23).wrapping_add(s0[l]);
            let t = s1[l] << 17;
            s2[l] ^= s0[l];
            s3[l] ^= s1[l];
            s1[l] ^= s2[l];
            s0[l] ^= s3[l];
            s2[l] ^= t;
            s3[l] = s3[l].rotate_left(45);
        }
        out
    }
}

/// The AND/OR recipe that turns uniform words into Bernoulli(p_q) words: `ors[j]` is bit j
/// (from the least significant set bit of m upward) of m; `ors[0]` is always true.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Recipe {
    /// Number of uniform words per output word (k').
    steps: u32,
    /// Bit j of m' (bit 0 is 1).
    mask: u32,
}

/// Make `blocks` blocks of output words following `recipe`; `out.len()` must be
/// `blocks * STREAMS`.
#[inline(always)]
fn kernel(rng: &mut Xoshiro256PlusPlusX8, recipe: Recipe, out: &mut [u64]) {
    for chunk in out.chunks_exact_mut(STREAMS) {
        let mut r = rng.next_block();
        let mut bits = recipe.mask >> 1;
        for _ in 1..recipe.steps {
            let u = rng.next_block();
            if bits & 1 == 1 {
                for l in 0..STREAMS {
                    r[l] |= u[l];
                }
            } else {
                for l in 0..STREAMS {
                    r[l] &= u[l];
                }
            }
            bits >>= 1;
        }
        chunk.copy_from_slice(&r);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
fn kernel_avx512(rng: &mut Xoshiro256PlusPlusX8, recipe: Recipe, out: &mut [u64]) {
    kernel(rng, recipe, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn kernel_avx2(rng: &mut Xoshiro256PlusPlusX8, recipe: Recipe, out: &mut [u64]) {
    kernel(rng, recipe, out)
}

/// Run the kernel on the widest vector unit this CPU has. All paths give identical bits.
fn run_kernel(rng: &mut Xoshiro256PlusPlusX8, recipe: Recipe, out: &mut [u64]) {
    debug_assert!(out.len().is_multiple_of(STREAMS));
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512vl") {
            // SAFETY: the CPU has just been checked to support the enabled features.
            return unsafe { kernel_avx512(rng, recipe, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: as above.
            return unsafe { kernel_avx2(rng, recipe, out) };
        }
    }
    kernel(rng, recipe, out)
}

/// The words of one block not yet handed out, so that output is independent of call sizes.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Pending {
    block: [u64; STREAMS],
    /// Index of the first unused word of `block`; `STREAMS` when empty.
    next: usize,
}

impl Pending {
    fn empty() -> Self {
        Pending {
            block: [0; STREAMS],
            next: STREAMS,
        }
    }
}

/// Fill `out` with words of `recipe`, serving `pending` first and keeping the rest of a
/// partly used block in it. Allocation-free.
fn fill_with(rng: &mut Xoshiro256PlusPlusX8, recipe: Recipe, pending: &mut Pending, out: &mut [u64]) {
    let take = (STREAMS - pending.next).min(out.len());
    out[..take].copy_from_slice(&pending.block[pending.next..pending.next + take]);
    pending.next += take;
    let rest = &mut out[take..];
    let full = rest.len() / STREAMS * STREAMS;
    let (body, tail) = rest.split_at_mut(full);
    run_kernel(rng, recipe, body);
    if !tail.is_empty() {
        run_kernel(rng, recipe, &mut pending.block);
        tail.copy_from_slice(&pending.block[..tail.len()]);
        pending.next = tail.len();
    }
}

/// Uniform random words (every bit 1 with probability ½), from [`STREAMS`] lock-step
/// xoshiro256++ streams seeded as in the module docs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UniformWords {
    rng: Xoshiro256PlusPlusX8,
    pending: Pending,
}

impl UniformWords {
    /// A generator seeded from `seed` (see the module docs for the seeding).
    pub fn new(seed: u64) -> Self {
        UniformWords {
            rng: Xoshiro256PlusPlusX8::seed_from_u64(seed),
            pending: Pending::empty(),
        }
    }

    /// Overwrite `out` with the next uniform words of the stream.
    pub fn fill(&mut self, out: &mut [u64]) {
        fill_with(
            &mut self.rng,
            Recipe { steps: 1, mask: 1 },
            &mut self.pending,
            out,
        );
    }
}

/// Bernoulli(p_q) bits packed in `u64` words, p_q = round(p·2^k)/2^k (see the module docs).
///
/// Every bit of the output is independently 1 with probability exactly [`Self::quantized_p`]
/// (given ideal uniform words). The hot path ([`Self::fill`]) allocates nothing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BernoulliWords {
    rng: Xoshiro256PlusPlusX8,
    pending: Pending,
    recipe: Recipe,
    precision_bits: u32,
    /// m = p_q · 2^precision_bits.
    numerator: u64,
}

impl BernoulliWords {
    /// A generator of Bernoulli(p) words with p quantized to `precision_bits` bits
    /// (1..=32, [`DEFAULT_PRECISION_BITS`] = 16 is the usual choice), seeded from `seed`.
    ///
    /// Errors (bad input) when `precision_bits` is outside 1..=32, when p is not finite,
    /// or when the quantized p is 0 or 1 (p within 2^-(k+1) of 0 or 1).
    pub fn new(p: f64, precision_bits: u32, seed: u64) -> Result<Self> {
        let (numerator, recipe) = quantize(p, precision_bits)?;
        Ok(BernoulliWords {
            rng: Xoshiro256PlusPlusX8::seed_from_u64(seed),
            pending: Pending::empty(),
            recipe,
            precision_bits,
            numerator,
        })
    }

    /// Like [`Self::new`], but drawing from the given lock-step streams (placed by the
    /// caller, e.g. at a jumped position) instead of seeding them.
    pub fn with_rng(p: f64, precision_bits: u32, rng: Xoshiro256PlusPlusX8) -> Result<Self> {
        let (numerator, recipe) = quantize(p, precision_bits)?;
        Ok(BernoulliWords {
            rng,
            pending: Pending::empty(),
            recipe,
            precision_bits,
            numerator,
        })
    }

    /// The probability every bit actually has: round(p·2^k)/2^k.
    pub fn quantized_p(&self) -> f64 {
        self.numerator as f64 / (1u64 << self.precision_bits) as f64
    }

    /// Quantization of p, bits.
    pub fn precision_bits(&self) -> u32 {
        self.precision_bits
    }

    /// Uniform words consumed per output word (the significant bits of the quantized p).
    pub fn words_per_word(&self) -> u32 {
        self.recipe.steps
    }

    /// Overwrite `out` with the next Bernoulli words of the stream.
    pub fn fill(&mut self, out: &mut [u64]) {
        fill_with(&mut self.rng, self.recipe, &mut self.pending, out);
    }
}

/// Quantize p to `k` bits: the numerator m = round(p·2^k) and the AND/OR recipe of m.
fn quantize(p: f64, k: u32) -> Result<(u64, Recipe)> {
    if !(1..=MAX_PRECISION_BITS).contains(&k) {
        return Err(Error::out_of_range(
            "precision_bits",
            k,
            &format!("[1, {MAX_PRECISION_BITS}]"),
        ));
    }
    let scale = (1u64 << k) as f64;
    if !p.is_finite() {
        return Err(Error::out_of_range("p", p, "(0, 1)"));
    }
    let m_f = (p * scale).round();
    if !(m_f >= 1.0 && m_f < scale) {
        return Err(Error::bad_input(format!(
            "Bernoulli probability p = {p} quantized to {k} bits is {}, outside (0, 1); valid: p in [{}, {})",
            m_f.clamp(0.0, scale) / scale,
            0.5 / scale,
            1.0 - 0.5 / scale
        )));
    }
    let m = m_f as u64;
    let z = m.trailing_zeros();
    let m_odd = m >> z;
    Ok((
        m,
        Recipe {
            steps: k - z,
            mask: m_odd as u32,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn streams_match_rand_xoshiro_with_jumps() {
        // The lock-step streams must be exactly rand_xoshiro's generator and its jumps.
        let seed = 0x0123_4567_89ab_cdef;
        let mut x8 = Xoshiro256PlusPlusX8::seed_from_u64(seed);
        let mut refs: Vec<Xoshiro256PlusPlus> = Vec::new();
        let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
        for _ in 0..STREAMS {
            refs.push(r.clone());
            r.jump();
        }
        for _ in 0..100 {
            let b = x8.next_block();
            for (l, rr) in refs.iter_mut().enumerate() {
                assert_eq!(b[l], rr.next_u64(), "stream {l}");
            }
        }
    }

    #[test]
    fn vector_paths_give_identical_bits() {
        // The run-time dispatch must not change the stream: compare the portable kernel with
        // each vector path this CPU has, for p = 0.8 at 2⁻¹⁶ and p = ½.
        for p in [0.8, 0.5] {
            let (_, recipe) = quantize(p, 16).unwrap();
            let base = Xoshiro256PlusPlusX8::seed_from_u64(17);
            let mut want = vec![0u64; 64];
            kernel(&mut base.clone(), recipe, &mut want);
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    let mut got = vec![0u64; 64];
                    // SAFETY: feature checked just above.
                    unsafe { kernel_avx2(&mut base.clone(), recipe, &mut got) };
                    assert_eq!(got, want, "avx2, p = {p}");
                }
                if std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                {
                    let mut got = vec![0u64; 64];
                    // SAFETY: features checked just above.
                    unsafe { kernel_avx512(&mut base.clone(), recipe, &mut got) };
                    assert_eq!(got, want, "avx512, p = {p}");
                }
            }
        }
    }

    #[test]
    fn quantization_and_recipe() {
        let (m, r) = quantize(0.8, 16).unwrap();
        assert_eq!(m, 52429);
        assert_eq!(r.steps, 16);
        let (m, r) = quantize(0.5, 16).unwrap();
        assert_eq!((m, r.steps, r.mask), (32768, 1, 1));
        let (m, r) = quantize(0.75, 16).unwrap();
        assert_eq!((m, r.steps, r.mask), (49152, 2, 3));
        assert!(quantize(0.0, 16).is_err());
        assert!(quantize(1.0, 16).is_err());
        assert!(quantize(1.0 - 2f64.powi(-18), 16).is_err());
        assert!(quantize(2f64.powi(-18), 16).is_err());
        assert!(quantize(f64::NAN, 16).is_err());
        assert!(quantize(0.5, 0).is_err());
        assert!(quantize(0.5, 33).is_err());
        assert!(quantize(0.5, 32).is_ok());
        let e = quantize(1.0, 16).unwrap_err();
        assert!(e.message.contains("p = 1"), "{}", e.message);
    }

    #[test]
    fn output_is_independent_of_call_split() {
        let mut a = BernoulliWords::new(0.8, 16, 7).unwrap();
        let mut whole = vec![0u64; 103];
        a.fill(&mut whole);
        let mut b = BernoulliWords::new(0.8, 16, 7).unwrap();
        let mut parts = vec![0u64; 103];
        let mut at = 0;
        for len in [1usize, 3, 8, 0, 13, 2, 40, 36] {
            b.fill(&mut parts[at..at + len]);
            at += len;
        }
        assert_eq!(at, 103);
        assert_eq!(whole, parts);
    }

    #[test]
    fn half_is_uniform_words() {
        let mut a = BernoulliWords::new(0.5, 16, 99).unwrap();
        let mut u = UniformWords::new(99);
        let (mut x, mut y) = (vec![0u64; 37], vec![0u64; 37]);
        a.fill(&mut x);
        u.fill(&mut y);
        assert_eq!(x, y);
        assert_eq!(a.words_per_word(), 1);
    }

    #[test]
    fn recipe_matches_scalar_reference() {
        // Word 8b+s is the AND/OR combination of stream s's draws in block b, LSB first.
        let p = 0.3;
        let (_, recipe) = quantize(p, 12).unwrap();
        let mut g = BernoulliWords::new(p, 12, 5).unwrap();
        let mut out = vec![0u64; 16];
        g.fill(&mut out);
        let mut refs = Vec::new();
        let mut r = Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..STREAMS {
            refs.push(r.clone());
            r.jump();
        }
        for (w, &word) in out.iter().enumerate() {
            let rr = &mut refs[w % STREAMS];
            let mut acc = 0u64;
            for j in 0..recipe.steps {
                let u = rr.next_u64();
                acc = if recipe.mask >> j & 1 == 1 {
                    acc | u
                } else {
                    acc & u
                };
            }
            assert_eq!(word, acc, "word {w}");
        }
    }
}
