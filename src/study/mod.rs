//! Studies over finished grids (`psoc sweep report|power|pilot`, `psoc train --compare`): what
//! the runs of a grid say, read from its folder and put into Markdown, CSV, JSON and figures.
//!
//! * [`output`]: what every study shares: its Markdown, CSV, JSON and figures, written side by side;
//! * [`report`]: settings, curves with 95% bands, final values, Welch and Holm, energy;
//! * [`scores`]: `scores.json`, every setting's runs × tasks scores in rliable's shape;
//! * [`verdicts`]: the decision report: every metric, IQM and probability of improvement with
//!   bootstrap intervals, TOST, and each comparison's verdict;
//! * [`design_report`]: a design grid's report by family, with its dose-response and pooled
//!   summaries;
//! * [`design_power`]: a design's seeds planned on a pilot, Holm against Dunnett;
//! * [`power`]: seeds per arm for a decision at δ, and the power of the seeds a grid has;
//! * [`pilot`]: candidate evaluation protocols and metrics replayed on finished grids;
//! * [`recorded`]: what a setting's runs were, read back from a finished run's config.json;
//! * [`pareto`]: the reward–energy front of a report's settings (the actor workload's Γ);
//! * [`tolerance`]: the battery's and learning's verdicts per non-ideality level;
//! * [`compare`]: `psoc train compare`: settings named by run folders or by a grid's axis
//!   values, possibly from several grids, against the first or in pairs;
//! * [`grid_report`]: `psoc sweep report`'s whole job: reports per facet, decisions, studies, scores;
//! * [`docblocks`]: the generated blocks of the results documents, made by the reports of the
//!   committed grids (`psoc sweep doc --check-doc`).
//!
//! Offers the CLI and `demo` the report, the decisions and the co-design studies. Depends on
//! `sweep` for the planned folders and their looks, on `stats` for every number it infers, on
//! `train` for the runs' rows, on `epp` for the actor workload's Γ and on `quality` for the
//! battery.

pub mod compare;
pub mod design_power;
pub mod design_report;
pub mod docblocks;
pub mod grid_report;
pub mod output;
pub mod pareto;
pub mod pilot;
pub mod power;
pub mod recorded;
pub mod report;
pub mod scores;
pub mod tolerance;
pub mod verdicts;
