//! psoc — a hardware-oriented simulator of a probabilistic system-on-a-chip (PSOC): arrays of
//! PCMOS probabilistic switches serving dropout-mask bitstreams to a fixed-point MLP host.
//!
//! The modules are rooms for the layers of the design. Dependencies run one way, down this
//! list (written once, in `docs/architecture.md`, and kept by `tests/architecture.rs`):
//! `cli` → `train` → `rl` → `epp` → `host` → `nn` → `env` → `quality` → `mask` → `chip` → `hw`
//! → `rng` → `physics`, with `report` and `error` leaves that anyone may use.

pub mod chip;
pub mod cli;
pub mod env;
pub mod epp;
pub mod error;
pub mod host;
pub mod hw;
pub mod mask;
pub mod nn;
pub mod physics;
pub mod quality;
pub mod report;
pub mod rl;
pub mod rng;
pub mod train;

pub use error::{Error, ErrorKind, Result};
