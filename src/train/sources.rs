//! One mask source from a `--masks` setting, built with the constructors a training run uses:
//! [`MaskPlan::new`] loads the architecture (`hw:FILE`) or the default one, the keep
//! probability is checked against the architecture as [`super::run`] checks it when a run
//! starts, and the source is [`Hardware::new`] (the coprocessor of the file at that keep),
//! [`Ideal::with_stream`] (xoshiro256++ Bernoulli words, p exact to 2⁻¹⁶) or [`Replay::open`]
//! (a `.psmask` trace, read once; running out is an error).
//!
//! For tools that need a run's kind of mask source outside a run (`psoc explore`); the seed is
//! the caller's (a run derives one per epoch and stream). Also the actor workload of a finished
//! run, for its EPP outside the run (`psoc epp actor --from-run`).

use super::acting::MaskPlan;
use super::config::TrainConfig;
use crate::epp::actor::ActorWorkload;
use crate::error::{Error, Result};
use crate::hw::KeepP;
use crate::mask::SourceSpec;
use crate::mask::{Hardware, Ideal, MaskSource, Replay, StreamId};
use crate::rng::bernoulli::DEFAULT_PRECISION_BITS;
use std::path::Path;

/// The architecture and spec behind `spec` (what `psoc train --masks` takes) for a run of
/// `cfg`, checked to serve the run's keep probability when the bits come from hardware.
/// Errors name the spec, the file, the field and the value.
pub fn plan_for(cfg: &TrainConfig, spec: &SourceSpec) -> Result<MaskPlan> {
    let mut c = cfg.clone();
    c.masks = spec.clone();
    let plan = MaskPlan::new(&c).map_err(|e| e.context(spec).in_field_context("masks"))?;
    if let SourceSpec::Hw(_) = plan.spec {
        crate::chip::coprocessor::resolve_keep_p(&plan.model, Some(cfg.keep)).map_err(|e| {
            e.context(format!(
                "{spec}: keep {} (the run's config.json) with architecture `{}`",
                cfg.keep, plan.model.name
            ))
            .in_field_context("masks")
        })?;
    }
    Ok(plan)
}

/// A fresh source of `plan` at keep probability `keep`, its bits seeded by `seed` (ideal:
/// stream (0, 0) of `seed`; hardware: the coprocessor's noise seeded with `seed`; a trace
/// ignores it).
pub fn build_source(plan: &MaskPlan, keep: KeepP, seed: u64) -> Result<Box<dyn MaskSource>> {
    Ok(match &plan.spec {
        SourceSpec::Hw(_) => Box::new(Hardware::new(&plan.model, Some(keep), seed)?),
        SourceSpec::Ideal => Box::new(Ideal::with_stream(
            keep,
            DEFAULT_PRECISION_BITS,
            seed,
            StreamId::default(),
        )?),
        SourceSpec::Trace { path: p, .. } => Box::new(Replay::open(p, false)?),
    })
}

/// Lanes whose bits interleave in the stream of `plan`'s source (bit i of the stream comes
/// from lane i mod L of cycle ⌊i/L⌋); `None` when the bits have no lane structure (ideal,
/// trace, the software generator).
pub fn stream_lanes(plan: &MaskPlan) -> Option<u32> {
    match &plan.spec {
        SourceSpec::Hw(_) => plan.model.mask_generator.coproc().map(|c| c.lanes),
        _ => None,
    }
}

/// The actor workload of the run in `dir`: layer widths (observation, hidden…, action),
/// dropout positions and keep p from its `config.json` (resolved as `psoc train` resolves
/// it), `forwards` forward passes from `seed` — what `psoc epp actor --from-run` measures.
/// Errors name the file and the field.
pub fn actor_workload_of_run(dir: &Path, forwards: u64, seed: u64) -> Result<ActorWorkload> {
    let p = dir.join("config.json");
    let text = std::fs::read_to_string(&p).map_err(|e| Error::io_read(&p, e))?;
    let cfg = TrainConfig::resolve(Some((&text, &p.display().to_string())), &[])?;
    let env = crate::env::make_task(&cfg.env).map_err(|e| e.context(p.display().to_string()))?;
    let mut layers = vec![env.obs_dim()];
    layers.extend_from_slice(cfg.actor_hidden());
    layers.push(env.action_dim());
    let dropout_at = cfg
        .dropout_at
        .positions(cfg.actor_hidden().len())
        .map_err(|e| e.context(format!("{}: dropout_at", p.display())))?;
    Ok(ActorWorkload {
        layers,
        dropout_at,
        keep: cfg.keep,
        forwards,
        seed,
    })
}
