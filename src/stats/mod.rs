//! Statistical inference, with no I/O: numbers in, numbers out. The distributions and tails
//! the bit battery needs, the comparisons of per-seed scores a sweep reports and decides on,
//! their multiplicity corrections, power and sample size, and the summaries across levels.
//!
//! * [`tails`]: χ² tails, exact binomial tails, the Clopper–Pearson interval, χ² goodness of fit;
//! * [`compare`]: means with Student-t intervals, Welch's test, detectable differences, TOST;
//! * [`overlap`]: the difference of two arms paired on their shared seeds;
//! * [`rliable`]: the interquartile mean and the probability of improvement, with
//!   stratified-bootstrap intervals;
//! * [`power`]: the noncentral t, power and seeds per arm (superiority, equivalence);
//! * [`multiplicity`]: Holm's step-down (the crate's one copy), Dunnett's critical value;
//! * [`spending`]: Lan–DeMets α-spending functions;
//! * [`boundaries`]: each look's nominal level under a spending function, by recursive
//!   numerical integration, and the probability of crossing given bounds;
//! * [`sequential`]: group-sequential seeds: Holm across a family of such boundaries (its Monte
//!   Carlo tests in `sequential_mc`);
//! * [`meta`]: the dose-response line and the random-effects pool over a non-ideality's levels;
//! * [`permutation`]: the random swaps and sign flips of exact permutation tests, and their tallies;
//! * [`quadrature`]: Simpson's rule and the normal density the integrals share.
//!
//! Φ, Φ⁻¹ and erfc stay in [`crate::physics`] (the switch law needs them; 1e-15 against statrs'
//! 1e-11); this room uses them, and every room above `physics` and `rng`'s seeds may use this
//! one: `quality`, `train`'s exploration signature, `sweep` and the studies.

pub mod boundaries;
pub mod compare;
pub mod meta;
pub mod multiplicity;
pub mod overlap;
pub mod permutation;
pub mod power;
pub mod quadrature;
pub mod rliable;
pub mod sequential;
#[cfg(test)]
mod sequential_mc;
pub mod spending;
pub mod tails;

pub(crate) use compare::t_quantile;
pub use compare::{Interval, Tost, Welch, detectable_difference, mean_sd, t_interval, tost, welch};
pub use multiplicity::holm;
pub use power::{
    n_for_equivalence, n_for_superiority, nct_cdf, nct_sf, power_equivalence, power_superiority,
};
pub use rliable::{
    MAX_BOOTSTRAP_REPS, bootstrap_iqm_interval, bootstrap_poi_interval, iqm, prob_improvement,
    prob_improvement_tasks,
};
