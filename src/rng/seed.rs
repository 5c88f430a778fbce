//! Seed derivation: SplitMix64's output function (Steele, Lea and Flood, "Fast splittable
//! pseudorandom number generators", OOPSLA 2014), the one mixing step every model uses to turn
//! a run's seed and a few indices (epoch, stream, item, supply) into unrelated seeds.
//!
//! Each caller keeps its own composition of these steps: changing one would change every
//! stream it seeds, and with them every committed result drawn from it.

/// SplitMix64's Weyl increment, ⌊2⁶⁴/φ⌋ (odd).
pub const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's finaliser (variant 13 of Stafford's mixers): a bijection of `u64` in which every
/// input bit affects every output bit.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One SplitMix64 output from state `z`: the finaliser of `z + γ`.
pub fn splitmix64(z: u64) -> u64 {
    mix64(z.wrapping_add(GOLDEN_GAMMA))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn splitmix64_is_the_reference_generator() {
        // rand_xoshiro's SplitMix64 advances its state by γ and outputs mix64(state): the n-th
        // output from seed s is splitmix64(s + (n − 1)·γ).
        for seed in [0u64, 1, 42, u64::MAX] {
            let mut g = rand_xoshiro::SplitMix64::seed_from_u64(seed);
            let mut state = seed;
            for _ in 0..4 {
                assert_eq!(g.next_u64(), splitmix64(state));
                state = state.wrapping_add(GOLDEN_GAMMA);
            }
        }
    }

    #[test]
    fn mix64_is_a_bijection_on_a_sample_and_fixes_zero() {
        assert_eq!(mix64(0), 0);
        let outs: std::collections::BTreeSet<u64> = (0..10_000u64).map(mix64).collect();
        assert_eq!(outs.len(), 10_000);
    }
}
