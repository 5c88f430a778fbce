//! Simulated null distributions for the tests whose law under Bernoulli(p) has no closed form
//! here (binary rank and linear-complexity class probabilities, the spectral test's peak
//! count at p ≠ ½ and its variance at every p).
//!
//! Each is computed once per (test, p) in a process and cached: `SIM_*` matrices, blocks or
//! spectra of i.i.d. Bernoulli(p) bits (p quantized to 2⁻³², far finer than any test can see)
//! from `rng::BernoulliWords` seeded by a fixed function of the test and of p's bits. So the
//! same p always gives the same null, bit for bit, on every machine and thread count, and a
//! report that used one is reproducible. Sizes and seeds are in `docs/quality.md`.

use crate::rng::bernoulli::BernoulliWords;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// Matrices simulated for the rank null.
pub const SIM_MATRICES: usize = 200_000;
/// Blocks simulated for the linear-complexity null.
pub const SIM_LC_BLOCKS: usize = 100_000;
/// Spectra (blocks of 2^14 bits) simulated for the spectral null.
pub const SIM_SPECTRA: usize = 10_000;

/// Which null.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NullKind {
    /// P(rank 32), P(rank 31), P(rank ≤ 30).
    Rank,
    /// The seven class probabilities of NIST's linear-complexity statistic.
    LinearComplexity,
    /// Mean and variance of the count of spectral moduli below the threshold, per block.
    Spectral,
}

impl NullKind {
    fn tag(self) -> u64 {
        match self {
            NullKind::Rank => 0x7261_6e6b,
            NullKind::LinearComplexity => 0x6c63_6c63,
            NullKind::Spectral => 0x6466_7466,
        }
    }
}

/// Simulated null statistics by (kind, seed).
type NullCache = Mutex<HashMap<(NullKind, u64), Vec<f64>>>;

fn cache() -> &'static NullCache {
    static C: OnceLock<NullCache> = OnceLock::new();
    C.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The seed of the simulation of `kind` at `p`.
pub fn seed_of(kind: NullKind, p: f64) -> u64 {
    crate::rng::seed::mix64(p.to_bits() ^ kind.tag().rotate_left(32))
}

/// The simulated null of `kind` at keep probability `p` in (0, 1), cached: computed once by
/// `simulate` from a Bernoulli(p) source seeded by [`seed_of`] (the tests that own the
/// statistics supply the simulation; this module owns the seeding and the cache).
pub fn simulated(kind: NullKind, p: f64, simulate: impl FnOnce(&mut BernoulliWords) -> Vec<f64>) -> Vec<f64> {
    let key = (kind, p.to_bits());
    if let Some(v) = cache().lock().expect("null cache").get(&key) {
        return v.clone();
    }
    // p ∈ (0, 1) away from the ends is checked by the battery; 32-bit quantization keeps p
    // within 2⁻³³.
    let mut src =
        BernoulliWords::new(p, 32, seed_of(kind, p)).expect("keep p in (0, 1) quantizes to 32 bits");
    let v = simulate(&mut src);
    cache().lock().expect("null cache").insert(key, v.clone());
    v
}
