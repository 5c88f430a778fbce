//! Command-line front ends of the binary `psoc` (not part of the library, so the library and
//! the Python extension built on it do not compile clap): each submodule holds one
//! subcommand's arguments (clap) and the function that turns them into calls of the library;
//! `main.rs` only dispatches.

pub mod characterize;
pub mod demo;
pub mod env;
pub mod epp;
pub mod eval;
pub mod explore;
pub mod host;
pub mod hw;
pub mod masks;
pub mod simulate;
pub mod sweep;
pub mod train;
pub mod validate;
