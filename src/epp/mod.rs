//! The energy-performance product (EPP) of an architecture against its software baseline
//! (docs/design.md §5, `docs/epp.md`).
//!
//! * [`actor`]: the dropout actor's forward passes on the host, architecture against baseline;
//! * [`bayesnet`]: Bayesian-network inference by sampling, one switch per distinct CPT probability;
//! * [`rnn`], [`pca`], [`hyperenc`]: the PSOC papers' other applications (a random neural
//!   network for vertex cover, Toom's probabilistic cellular automaton, hyper-encryption), each
//!   run and checked, with what they share in [`apps`];
//! * [`archs`]: the architectures a report compares and the record (config.json, resolved/)
//!   it leaves beside its results;
//! * [`synthetic_report`], [`actor_report`], [`bayesnet_report`], [`apps_report`]: each
//!   workload's report (one for the three applications), as text, JSON, CSV and SVG, written
//!   atomically; [`output`]: what they all offer the CLI (notes, text, JSON, files);
//! * [`supplies`]: one bit supply per distinct probability on the host's one time base, shared
//!   by the sampling workloads;
//! * [`points`]: a workload over architectures × points, unservable architectures noted, and
//!   Γ against flux per architecture;
//! * [`gamma`]: Γ measured from two ledgers (eq. 4) and predicted in closed form (eq. 5);
//! * [`versus`]: an architecture against its competitor (PCMOS against CMOS), whole system and
//!   coprocessor alone, side by side;
//! * [`demand`]: `psoc simulate`'s run, a steady demand of mask bits, and its report;
//! * [`synthetic`]: the synthetic workload (R requests of B bits after H host cycles), its
//!   evaluation on every architecture and the flux sweep (Figure 5's analogue).
//!
//! Offers the rooms above `evaluate`, `sweep`, their results and the reports (the CLI only
//! parses flags and prints them).

pub mod actor;
pub mod actor_report;
pub mod apps;
pub mod apps_report;
pub mod archs;
pub mod bayesnet;
pub mod bayesnet_report;
pub mod demand;
pub mod gamma;
pub mod hyperenc;
pub mod output;
pub mod pca;
pub mod points;
pub mod rnn;
pub mod supplies;
pub mod synthetic;
pub mod synthetic_report;
pub mod versus;

pub use gamma::{Eq5Terms, measured_gamma, predicted_gamma};
pub use synthetic::{
    EppResult, SweepPoint, Workload, evaluate, flux_grid, gamma_series, run_workload, sweep,
};
