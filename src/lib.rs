//! psoc — a hardware-oriented simulator of a probabilistic system-on-a-chip (PSOC): arrays of
//! PCMOS probabilistic switches serving dropout-mask bitstreams to a fixed-point MLP host.
//!
//! The modules are rooms for the layers of the design. Dependencies run one way, down the order
//! written in `docs/architecture.md` (kept by `tests/it/architecture.rs`); start there for the map
//! of the rooms and the flow of data.

pub mod chip;
pub mod circuit;
pub mod demo;
pub mod env;
pub mod epp;
pub mod error;
pub mod explore;
pub mod host;
pub mod hw;
pub mod mask;
pub mod nn;
pub mod physics;
pub mod quality;
pub mod report;
pub mod rl;
pub mod rng;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod train;
pub mod validate;

pub use error::{Error, ErrorKind, Result};
