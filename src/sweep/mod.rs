//! Experiment sweeps (`docs/sweeps.md`): one grid file, its runs planned into a folder, run
//! here N at a time or as a Slurm job array, and one report with confidence intervals.
//!
//! * [`grid`]: the `psoc-sweep/1` grid file and its expansion into checked runs;
//! * [`seeds`]: seeds taken in looks, and the equality of axis values that finds a setting;
//! * [`plan`]: the planned folder (`sweep.json`, `runs.csv`, one folder per run);
//! * [`lock`]: one runner per run, and dead owners' locks broken;
//! * [`exec`]: running the unfinished runs and reading each run's state;
//! * [`state`]: what the files of a run folder say: pending, running, done, failed;
//! * [`slurm`]: the job-array script and its submission;
//! * [`report`]: settings, curves with 95% bands, final values, Welch and Holm, energy;
//! * [`scores`]: `scores.json`, every setting's runs × tasks scores in rliable's shape;
//! * [`grid_report`]: `psoc sweep report`'s whole job: reports per facet, decisions, studies, scores;
//! * [`looks`]: a decision grid's looks: the runs wanted now, each look's tests and verdicts;
//! * [`design`]: a grid's design: families of comparisons, their tests, pairing, allocation;
//! * [`decide`]: a design grid's looks, recorded in decisions.json, and its verdict words;
//! * [`overlap`]: the difference of two arms paired on their shared seeds;
//! * [`design_report`]: the report by family, with its dose-response and pooled summaries;
//! * [`design_power`]: a design's seeds planned on a pilot, Holm against Dunnett;
//! * [`meta`]: the dose-response line and the random-effects pool over a non-ideality's levels;
//! * [`metric`]: what one run scores: final, area under the curve, from its evaluated epochs;
//! * [`pilot`]: candidate evaluation protocols and metrics replayed on finished grids;
//! * [`stats`]: Student-t intervals, Welch's test, Holm's correction, detectable differences;
//! * [`sequential`]: group-sequential seeds: α-spending boundaries, Holm across a family of them;
//! * [`power`]: seeds per arm for a decision at δ, and the power of the seeds a grid has;
//! * [`recorded`]: what a setting's runs were, read back from a finished run's config.json;
//! * [`pareto`]: the reward–energy front of a report's settings (issue 14, study 1);
//! * [`verdicts`]: the decision report: every metric, IQM and probability of improvement with
//!   bootstrap intervals, TOST, and each comparison's verdict;
//! * [`tolerance`]: the battery's and learning's verdicts per non-ideality level (studies 2, 4).
//!
//! Offers the CLI `psoc sweep plan|run|status|slurm|report`, and the report code behind
//! `psoc train --compare`. Depends on `train` for the runs themselves, on `epp` for the actor
//! workload's Γ and on `quality` for the battery.

pub mod decide;
pub mod design;
pub mod design_power;
pub mod design_report;
pub mod exec;
pub mod grid;
pub mod grid_report;
pub mod lock;
pub mod looks;
pub mod meta;
pub mod metric;
pub mod overlap;
pub mod pareto;
pub mod pilot;
pub mod plan;
pub mod power;
pub mod recorded;
pub mod report;
pub mod scores;
pub mod seeds;
pub mod sequential;
pub mod slurm;
pub mod state;
pub mod stats;
pub mod study;
pub mod tolerance;
pub mod verdicts;
