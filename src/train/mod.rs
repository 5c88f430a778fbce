//! Runs: the driver behind `psoc train` (docs/design.md §7, `docs/training.md`).
//!
//! * [`config`]: the settings, in layers (defaults, file, flags), validated;
//! * [`run`]: one run from its settings to its folder (`config.json`, `progress.csv`,
//!   checkpoints), exact resume, divergence stop, parallel seeds;
//! * [`epoch_ddpg`], [`epoch_trpo`]: one epoch (iteration) of each algorithm;
//! * [`rows`]: the rows of `progress.csv`, one type per algorithm, whose fields make its header;
//! * [`flags`]: the command-line flag of every setting, one table the CLI builds its flags from;
//! * [`folders`]: the run folders of a multi-seed run or a comparison;
//! * [`reporter`]: the progress bar or lines a run shows its user;
//! * [`acting`]: the acting path (mask source, fixed-point or float actor, ledger);
//! * [`calibration`]: the fixed host's calibration set (`auto` formats), carried across epochs;
//! * [`hostlog`]: `host-formats.jsonl`, the host's formats, overflows and errors per epoch;
//! * [`progress`]: progress.csv, written and read with the csv crate.
//! * [`sources`]: one mask source from a `--masks` setting, with a run's constructors.
//! * [`eval`]: a finished run's policy replayed (`psoc eval`): returns and the qpos/qvel path;
//! * [`policy`]: a finished run's policy, loaded and checked against its config.json;
//! * [`variant`]: `variant.json`, the flat settings viskit reads beside progress.csv;
//! * [`tensorboard`]: the run's TensorBoard event file (`--tensorboard`), made from its rows.
//!
//! Offers the CLI runs to start, resume and compare. Depends on `rl`, `host`, `nn`, `env`,
//! `mask` and `chip`.

pub mod acting;
pub mod calibration;
pub mod config;
pub mod epoch_ddpg;
pub mod epoch_trpo;
pub mod eval;
pub mod flags;
pub mod folders;
pub mod hostlog;
pub mod policy;
pub mod progress;
pub mod reporter;
pub mod rows;
pub mod run;
pub mod sources;
pub mod tensorboard;
pub mod variant;

pub use config::{Algo, EvalSize, Evaluation, HostKind, TrainConfig};
pub use reporter::Reporter;
pub use rows::{DdpgRow, EpochRow, TrpoRow, column, columns};
pub use run::*;
