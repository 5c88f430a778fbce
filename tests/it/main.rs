//! The integration tests, as one test binary (one link instead of one per file: on two cores
//! the links dominated `make test`). Each module was a test file of its own; `common` holds the
//! helpers they share. Run one module with `cargo test --release --test it MODULE::`.

mod common;

mod architecture;
mod circuit;
mod coprocessor;
mod env_gymnasium;
mod env_props;
mod epp;
mod eval;
mod explore;
mod golden_run;
mod host_cli;
mod host_engine;
mod hw_cli;
mod hw_corpus;
mod masks_dieharder;
mod masks_golden;
mod masks_quality;
mod masks_trace;
mod nn_mlp;
mod pcmos_stats;
mod quality_structure;
mod studies;
mod sweep;
mod sweep_design;
mod sweep_looks;
mod sweep_pack;
mod train_compare;
mod train_hopper;
mod train_learn;
mod train_resume;
mod validate;
