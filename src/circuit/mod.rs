//! The switch held against a circuit: PCMOS switches characterised with ngspice on the
//! SkyWater SKY130 process (`psoc hw characterize`, `docs/circuit.md`).
//!
//! psoc draws the noise from its own seeded model ([`noise`]), generates the netlists from
//! plain structs ([`netlist`]), runs them as batch ngspice processes side by side
//! ([`ngspice`]) on the SKY130 models ([`process`]), reads p for each input value, the
//! switching threshold, the delays, the supply charge and the leakage ([`characterize`]), fits
//! the delay and energy models on some supplies and tests them on the others ([`fit`]), and
//! writes the evidence and a `psoc-hw/1` file made from it ([`record`]; its text report,
//! [`record_text`]); [`job`] is `psoc hw characterize`'s whole job over them.
//!
//! Offers the rooms above the [`record::Characterization`] (run, read, written) and the
//! hardware file it makes. Uses `hw` (the file format and its switch law), `physics`, `rng`
//! (the noise), `stats::tails` (the exact binomial interval) and the leaves.

pub mod characterize;
pub mod fit;
pub mod job;
pub mod netlist;
pub mod ngspice;
pub mod noise;
pub mod process;
pub mod record;
pub mod record_text;
