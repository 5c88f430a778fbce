//! Random-number primitives every stochastic model draws from.
//!
//! * [`bernoulli`]: eight lock-step xoshiro256++ generators, their uniform words, and
//!   bit-sliced Bernoulli(p) words with p exact to 2⁻ᵏ (the ideal mask source, the fast PCMOS
//!   mode and the host's software RNG all use them);
//! * [`normal`]: an exact batched ziggurat N(0, 1) stream (the exact PCMOS mode's noise);
//! * [`seed`]: SplitMix64's mixing step, from which every derived seed is made.
//!
//! Offers the chip and the mask sources reproducible streams from a seed; depends on nothing
//! of the crate but the error type.

pub mod bernoulli;
pub mod normal;
pub mod seed;

pub use bernoulli::{BernoulliWords, UniformWords, Xoshiro256PlusPlusX8};
pub use normal::NormalStream;
