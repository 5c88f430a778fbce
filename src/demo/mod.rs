//! The demonstration: the main job on the embedded defaults (`psoc demo`, run by `make run`).
//!
//! * [`story`]: the EPP of the dropout actor for the shipped architectures, the Γ-versus-flux
//!   curve, and a short DDPG run with hardware against ideal masks, as one report.md.
//!
//! Offers the CLI one call; uses `sweep` (its report code), `train` and `epp`.

pub mod story;

pub use story::{DemoConfig, SHIPPED_HW, run};
