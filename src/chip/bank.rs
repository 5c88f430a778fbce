//! The interface between a bank of bit-producing lanes and the cycle-level coprocessor.
//!
//! A [`LaneBank`] models L hardware lanes that each produce one bit per coprocessor cycle
//! (PCMOS switches, or LFSR + comparator lanes). It reports the physical events of the
//! cycles it ran ([`LaneEvents`]); the coprocessor prices them into the ledger. Banks know
//! nothing of FIFOs, buses or energy.

/// Physical events of a batch of lane cycles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LaneEvents {
    /// Switch / lane evaluations (lanes × cycles).
    pub evaluations: u64,
    /// Output 0→1 transitions summed over lanes (prices a static-activity switch).
    pub rising_transitions: u64,
    /// LFSR single-bit steps (LFSR lanes only).
    pub lfsr_steps: u64,
    /// Comparator operations (LFSR lanes only).
    pub comparisons: u64,
}

impl std::ops::AddAssign for LaneEvents {
    fn add_assign(&mut self, o: Self) {
        self.evaluations += o.evaluations;
        self.rising_transitions += o.rising_transitions;
        self.lfsr_steps += o.lfsr_steps;
        self.comparisons += o.comparisons;
    }
}

/// A bank of `lanes()` lanes, each emitting one bit per coprocessor cycle.
pub trait LaneBank: Send {
    /// Number of lanes L (bits per cycle).
    fn lanes(&self) -> usize;

    /// Run `words.len() * 64 / L` cycles and write their bits into `words`, cycle-major and
    /// LSB first: bit `t·L + i` of the buffer (bit k lives in `words[k / 64]` at position
    /// `k % 64`) is lane i's output at cycle t. `words.len() * 64` must be a multiple of L.
    fn fill_words(&mut self, words: &mut [u64]) -> LaneEvents;
}

/// OR the low `len` (≤ 64) bits of `bits` into the bit stream `out` at bit position `pos`.
/// The bits above `len` in `bits` must be 0.
#[inline]
pub(crate) fn or_bits(out: &mut [u64], pos: usize, bits: u64, len: u32) {
    debug_assert!(len <= 64 && (len == 64 || bits >> len == 0));
    let (q, r) = (pos / 64, (pos % 64) as u32);
    out[q] |= bits << r;
    if r != 0 && r + len > 64 {
        out[q + 1] |= bits >> (64 - r);
    }
}

/// Read `len` (≤ 64) bits of the stream `words` starting at bit position `pos`; the stream
/// must hold bits `pos .. pos + len`.
#[inline]
pub(crate) fn read_bits(words: &[u64], pos: usize, len: u32) -> u64 {
    debug_assert!((1..=64).contains(&len));
    let (q, r) = (pos / 64, (pos % 64) as u32);
    let mut v = words[q] >> r;
    if r != 0 && r + len > 64 {
        v |= words[q + 1] << (64 - r);
    }
    if len < 64 { v & ((1u64 << len) - 1) } else { v }
}

/// Counts each lane's output 0→1 transitions across calls. Before the first cycle every
/// lane's output is 0 (the node is discharged at power-up), so a first output of 1 counts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct TransitionCounter {
    lanes: usize,
    /// Bit i: lane i's output at the last cycle seen.
    prev: Vec<u64>,
}

impl TransitionCounter {
    pub(crate) fn new(lanes: usize) -> Self {
        TransitionCounter {
            lanes,
            prev: vec![0; lanes.div_ceil(64)],
        }
    }

    /// Count the rising transitions in the first `cycles` cycles of `words` (cycle-major),
    /// continuing from the previous call, and remember the last cycle's outputs.
    pub(crate) fn count(&mut self, words: &[u64], cycles: usize) -> u64 {
        let l = self.lanes;
        let n = cycles * l;
        if n == 0 {
            return 0;
        }
        let bit = |k: usize| words[k / 64] >> (k % 64) & 1;
        let prev_of = |k: usize, prev: &[u64]| {
            if k < l {
                prev[k / 64] >> (k % 64) & 1
            } else {
                bit(k - l)
            }
        };
        let mut rising = 0u64;
        // Words whose previous-cycle bits all lie inside the buffer are done 64 at a time.
        let w0 = l.div_ceil(64);
        let full = n / 64;
        let head_end = n.min(64 * w0);
        for k in 0..head_end {
            rising += bit(k) & !prev_of(k, &self.prev) & 1;
        }
        for w in w0..full {
            let prev = read_bits(words, 64 * w - l, 64);
            rising += (words[w] & !prev).count_ones() as u64;
        }
        for k in head_end.max(64 * full)..n {
            rising += bit(k) & !prev_of(k, &self.prev) & 1;
        }
        let last = (cycles - 1) * l;
        for (g, p) in self.prev.iter_mut().enumerate() {
            let len = (l - 64 * g).min(64) as u32;
            *p = read_bits(words, last + 64 * g, len);
        }
        rising
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: count rising transitions bit by bit over a list of per-cycle lane outputs.
    fn reference(cycles: &[Vec<bool>], lanes: usize) -> u64 {
        let mut prev = vec![false; lanes];
        let mut n = 0;
        for c in cycles {
            for i in 0..lanes {
                n += (c[i] && !prev[i]) as u64;
                prev[i] = c[i];
            }
        }
        n
    }

    #[test]
    fn transition_counter_matches_reference_across_calls() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        for lanes in [1usize, 3, 8, 24, 32, 64, 65, 100, 128, 200] {
            let mut counter = TransitionCounter::new(lanes);
            let mut all_cycles = Vec::new();
            let mut total = 0;
            for call in 0..6 {
                // A buffer of whole cycles, sometimes with unused bits at the end.
                let cycles = 1 + (call * 7 + lanes) % 13;
                let words_len = (cycles * lanes).div_ceil(64) + (call % 2);
                let mut words: Vec<u64> = (0..words_len).map(|_| rng.next_u64()).collect();
                let n = cycles * lanes;
                // Zero bits beyond the cycles (banks leave them zero).
                for k in n..words_len * 64 {
                    words[k / 64] &= !(1u64 << (k % 64));
                }
                for t in 0..cycles {
                    all_cycles.push(
                        (0..lanes)
                            .map(|i| {
                                let k = t * lanes + i;
                                words[k / 64] >> (k % 64) & 1 == 1
                            })
                            .collect::<Vec<_>>(),
                    );
                }
                total += counter.count(&words, cycles);
            }
            assert_eq!(total, reference(&all_cycles, lanes), "lanes {lanes}");
        }
    }

    #[test]
    fn bit_helpers_round_trip() {
        let mut out = vec![0u64; 4];
        or_bits(&mut out, 60, 0b1011, 4);
        or_bits(&mut out, 100, u64::MAX, 64);
        assert_eq!(read_bits(&out, 60, 4), 0b1011);
        assert_eq!(read_bits(&out, 100, 64), u64::MAX);
        assert_eq!(read_bits(&out, 64, 36), 0);
        assert_eq!(read_bits(&out, 99, 3), 0b110);
    }
}
