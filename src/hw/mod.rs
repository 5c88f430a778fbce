//! The hardware format: `psoc-hw/1` parameter files (`hw-models/*.json`, `docs/hw-models.md`).
//!
//! Plain, documented parameter structs in SI base units, kept apart from the models that use
//! them (gem5 style), and their validation, done once when a file loads: serde for shape
//! (unknown keys, wrong types and missing fields name the JSON path), then range and
//! cross-field rules, which build the typed model. What a generator kind or a noise model
//! needs is carried by its enum variant ([`Generator`], [`NoiseSource`],
//! [`OperatingPointSpec`]), so the rooms above never check for a missing parameter.
//!
//! The optional switch law (`law`: the switching-threshold table a circuit characterisation
//! gives, of which today's p = Φ(Vdd/2σ) is the special case V_M = Vdd/2) is its own file.
//!
//! Offers the rooms above the parameter structs ([`HwModel`] and its sections), the embedded
//! default model, [`check_keep_p`] and [`check_keep_for`]. Depends only on [`crate::physics`]
//! and the error type.

pub mod keep;
pub mod law;
pub mod model;

pub use keep::KeepP;
pub use law::{LawModel, LawPoint, SwitchLaw};
pub use model::*;
