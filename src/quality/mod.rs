//! The statistical quality battery for mask bitstreams (`psoc masks analyze`, `docs/quality.md`).
//!
//! * [`battery`]: runs the applicable tests on a stream and gives the [`Report`];
//! * [`sequence`]: tests that fit a Bernoulli(p) source at any p (exact binomial, blocked χ²,
//!   pairs, run lengths, autocorrelation);
//! * [`lanes`]: tests of multi-lane structure (cross-lane correlation, per-lane bias);
//! * [`nist`]: the NIST SP 800-22 tests that assume p = ½;
//! * [`stats`]: the distributions behind the p-values; [`verdict`]: one test's outcome;
//!   [`bits`]: the bit-counting kernels the tests share.
//!
//! Offers the CLI [`analyze`] and its report. Depends only on the error type: the battery
//! judges bits, wherever they came from.

pub mod battery;
pub mod bits;
pub mod lanes;
pub mod nist;
pub mod sequence;
pub mod stats;
pub mod verdict;

pub use battery::{BERNOULLI_TESTS, MAX_BITS, NIST_TESTS, Report, analyze};
pub use bits::{Bits, and_popcount, popcount};
pub use verdict::{TestResult, Verdict};
