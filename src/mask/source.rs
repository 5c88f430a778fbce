//! Mask sources: the one extension point between the hardware and the learning side.
//!
//! A [`MaskSource`] fills bit-packed dropout masks, bit 1 = keep the unit, each bit 1 with the
//! source's keep probability. The learner and the host MLP ask a source for masks without
//! knowing whether the bits come from an ideal generator, the simulated coprocessor (whose
//! ledger then records what they cost) or a recorded trace.

use crate::chip::ledger::Ledger;
use crate::error::Result;
use bitvec::prelude::*;

/// Bit-packed mask storage used across the crate: u64 words, least significant bit first.
pub type MaskBits = BitSlice<u64, Lsb0>;
/// Owned bit-packed masks.
pub type MaskVec = BitVec<u64, Lsb0>;

/// A source of dropout-mask bits at a fixed keep probability.
pub trait MaskSource: Send {
    /// The keep probability this source produces (after any quantisation), in (0, 1].
    fn keep_p(&self) -> f64;

    /// Overwrite every bit of `mask` with the next mask bits of the stream.
    fn fill(&mut self, mask: &mut MaskBits) -> Result<()>;

    /// Fill a batch of masks laid out row-major in one slice: sample `s` owns bits
    /// `s·units .. (s+1)·units`. The default takes the bits from [`MaskSource::fill`] in order.
    fn fill_batch(&mut self, masks: &mut MaskBits, units: usize) -> Result<()> {
        debug_assert!(units == 0 || masks.len().is_multiple_of(units));
        self.fill(masks)
    }

    /// What the bits have cost so far, for sources that model hardware; `None` otherwise.
    fn ledger(&self) -> Option<&Ledger> {
        None
    }

    /// The host has just spent `cycles` deterministic host cycles (e.g. a forward pass) since
    /// its last request. A source that models the host's time base — the hardware source,
    /// whose coprocessor refills its FIFO meanwhile — advances it, charges the cycles to its
    /// ledger and returns `true`. Every other source ignores them and returns `false`, and the
    /// caller accounts the cycles itself.
    fn host_compute(&mut self, cycles: u64) -> Result<bool> {
        let _ = cycles;
        Ok(false)
    }
}
