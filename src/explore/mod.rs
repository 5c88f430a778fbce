//! The exploration signature of a mask source on a trained policy (`psoc explore`,
//! `docs/EXPLORATION.md`).
//!
//! Dropout in the actor explores: on the acting path the masked action differs from the
//! clean one. For a trained policy (a run's `policy.json`) and a mask source this module
//! measures that perturbation, Δa_t = clip(μ_mask(s_t)) − clip(μ_clean(s_t)), along one path of
//! states, and compares sources with ideal masks.
//!
//! * [`path`]: the run's actor, the clean policy's path of states, and Δa along it;
//! * [`signature`]: the signature of a column of Δa (moments, pooled within-episode
//!   autocorrelation), and rllab's OU noise beside it;
//! * [`compare`]: the paired swap test against ideal masks and the sign-flip test of the mask
//!   noise (their resampling and Holm from `crate::stats`);
//! * [`lanes`]: where a hardware source's lanes can reach Δa across steps;
//! * [`measure`]: one measurement over the sources, every stream seeded from one seed;
//! * [`report`]: the table, `explore.md`, `explore.csv` and `explore.json`.
//!
//! Offers the CLI `psoc explore`. Depends on `train` for the run's policy, its acting path and
//! its mask sources, on `stats` for the tests' pieces, on `rl` for OU noise.

pub mod compare;
pub mod lanes;
pub mod measure;
pub mod path;
pub mod report;
pub mod signature;

pub use measure::{
    DEFAULT_ALPHA, DEFAULT_PERMUTATIONS, DEFAULT_STEPS, Exploration, FORMAT, MAX_PERMUTATIONS, MAX_STEPS,
    MIN_PERMUTATIONS, MIN_STEPS, Settings, explore,
};
pub use report::{csv, markdown, markdown_table, write};
