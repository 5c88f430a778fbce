//! The energy-performance product (EPP) of an architecture against its software baseline
//! (docs/design.md §5, `docs/epp.md`).
//!
//! * [`actor`]: the dropout actor's forward passes on the host, architecture against baseline;
//! * [`bayesnet`]: Bayesian-network inference by sampling, one switch per distinct CPT probability;
//! * [`gamma`]: Γ measured from two ledgers (eq. 4) and predicted in closed form (eq. 5);
//! * [`synthetic`]: the synthetic workload (R requests of B bits after H host cycles), its
//!   evaluation on every architecture and the flux sweep (Figure 5's analogue).
//!
//! Offers the rooms above (the CLI) `evaluate`, `sweep` and their results.

pub mod actor;
pub mod bayesnet;
pub mod gamma;
pub mod synthetic;

pub use gamma::{Eq5Terms, measured_gamma, predicted_gamma};
pub use synthetic::{
    EppResult, SweepPoint, Workload, evaluate, flux_grid, gamma_series, run_workload, sweep,
};
