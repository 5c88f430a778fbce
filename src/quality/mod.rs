//! The statistical quality battery for mask bitstreams (`psoc masks analyze`, `docs/quality.md`).
//!
//! * [`battery`]: runs the applicable tests on a stream and gives the [`Report`];
//! * [`sequence`]: tests that fit a Bernoulli(p) source at any p (exact binomial, blocked χ²,
//!   pairs, run lengths, autocorrelation);
//! * [`lanes`]: tests of multi-lane structure (cross-lane correlation, per-lane bias);
//! * [`linear`]: binary matrix rank and linear complexity (structure over GF(2), LFSRs);
//! * [`spectral`]: the DFT test (periodic structure);
//! * [`nist`]: the NIST SP 800-22 tests that assume p = ½;
//! * [`null`]: simulated null laws at p ≠ ½, seeded and cached;
//! * [`calibration`]: false-failure rates over many seeds, and detection power;
//! * [`source`]: the battery on an opened mask source: one stream, many seeds, doubling lengths;
//! * [`verdict`]: one test's outcome; [`bits`]: the bit-counting kernels the tests share.
//!
//! The distributions behind the p-values (χ² and binomial tails) and Holm's step-down are
//! [`crate::stats`]'s.
//!
//! Offers the CLI and the Python binding [`analyze`], [`analyze_trace`] and their report.
//! Depends on `stats`, `rng` (the Bernoulli words behind the simulated nulls), `mask` (a source's bits,
//! a trace's) and the error type: the battery judges bits, wherever they came from.

pub mod alpha;
pub mod battery;
pub mod bits;
pub mod calibration;
pub mod lanes;
pub mod linear;
pub mod nist;
pub mod null;
pub mod sequence;
pub mod source;
pub mod spectral;
pub mod verdict;

pub use alpha::{Alpha, Level, PlanAlpha};
pub use battery::{
    BERNOULLI_TESTS, MAX_BITS, NIST_TESTS, Report, STRUCTURE_TESTS, analyze, analyze_trace, analyze_with,
    default_weak,
};
pub use bits::{Bits, and_popcount, popcount};
pub use verdict::{TestResult, Verdict};
