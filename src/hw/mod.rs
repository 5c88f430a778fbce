//! The hardware format: `psoc-hw/1` parameter files (`hw-models/*.json`, `docs/hw-models.md`).
//!
//! Plain, documented parameter structs in SI base units, kept apart from the models that use
//! them (gem5 style), and their validation: serde for shape (unknown keys, wrong types and
//! missing fields name the JSON path), then range and cross-field rules.
//!
//! Offers the rooms above the parameter structs ([`HwModel`] and its sections), the embedded
//! default model and [`check_keep_p`]. Depends only on [`crate::physics`] and the error type.

pub mod model;

pub use model::*;
