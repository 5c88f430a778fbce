//! Running grids of runs (`docs/sweeps.md`): one grid file, its runs planned into a folder, run
//! here N at a time or as a Slurm job array; a decision or design grid runs look by look, each
//! look's tests deciding which seeds the next one wants.
//!
//! * [`grid`]: the `psoc-sweep/1` grid file and its expansion into checked runs;
//! * [`seeds`]: seeds taken in looks, and the equality of axis values that finds a setting;
//! * [`plan`]: the planned folder (`sweep.json`, `runs.csv`, one folder per run);
//! * [`lock`]: one runner per run, and dead owners' locks broken;
//! * [`exec`]: running the unfinished runs and reading each run's state;
//! * [`state`]: what the files of a run folder say: pending, running, done, failed;
//! * [`pack`]: a planned grid's folders packed into its pack, checked, and removed;
//! * [`store`]: a finished grid packed into one file, and the loading layer that reads a
//!   grid's files from its folders or its pack;
//! * [`slurm`]: the job-array script and its submission;
//! * [`metric`]: what one run scores: final, area under the curve, from its evaluated epochs;
//! * [`looks`]: a decision grid's looks: the runs wanted now, each look's tests and verdicts;
//! * [`design`]: a grid's design: families of comparisons, their tests, pairing, allocation;
//! * [`decide`]: a design grid's looks, recorded in decisions.json, and its verdict words.
//!
//! Offers the CLI `psoc sweep plan|run|status|slurm|pack|unpack`, and to the studies (`crate::study`) the
//! planned folder, each run's state and score, and the looks' records. Depends on `train` for
//! the runs themselves and on `stats` for the looks' tests and boundaries.

pub mod decide;
pub mod design;
pub mod exec;
pub mod grid;
pub mod lock;
pub mod looks;
pub mod metric;
pub mod pack;
pub mod plan;
pub mod seeds;
pub mod slurm;
pub mod state;
pub mod store;
