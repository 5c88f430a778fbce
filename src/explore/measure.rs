//! One measurement: the run's clean path, each source's perturbations, signature and tests
//! against ideal masks and its twin, every stream seeded from the settings' seed.
//!
//! Determinism: every stream is seeded from the settings' seed (states, each source's masks,
//! each comparison's swaps, the sampled OU), one thread, fixed summation order: the same
//! inputs give bit-identical files.

use super::compare::{Comparison, Temporal, compare, temporal};
use super::lanes::{LaneShare, lane_sharing};
use super::path::{clean_path, deltas, load_run};
use super::signature::{DimSignature, MAX_LAG, OuReference, ou_reference, signature};
use crate::error::{Error, Result};
use crate::mask::SourceSpec;
use crate::nn::position_name;
use crate::quality::Alpha;
use crate::train::acting::MaskPlan;
use crate::train::config::Algo;
use crate::train::sources::{build_source, plan_for, stream_lanes};
use serde::Serialize;
use std::path::Path;

/// Fewest steps a measurement takes (lag-10 pairs need episodes longer than 10 steps).
pub const MIN_STEPS: usize = 100;
/// Most steps a measurement takes (memory ~ 8·N·(obs + 3·actions) bytes; time ~ N·B).
pub const MAX_STEPS: usize = 1_000_000;
/// Default number of steps: enough to see a lag-1 difference of 0.05 (`docs/EXPLORATION.md`).
pub const DEFAULT_STEPS: usize = 50_000;
/// Range and default of the number of swaps B of a test.
pub const MIN_PERMUTATIONS: usize = 99;
pub const MAX_PERMUTATIONS: usize = 100_000;
pub const DEFAULT_PERMUTATIONS: usize = 1999;
/// Default family-wise level of each family of tests.
pub const DEFAULT_ALPHA: f64 = 0.05;
/// Format tag of `explore.json`.
pub const FORMAT: &str = "psoc-explore/1";

/// Streams of the settings' seed (third argument of [`sub_seed`]).
mod stream {
    pub const ENV: u64 = 1;
    pub const MASKS: u64 = 2;
    pub const SWAPS: u64 = 3;
    pub const OU: u64 = 4;
    pub const TWIN: u64 = 5;
    pub const FLIPS: u64 = 6;
}

/// Seed of stream `stream` of item `index` (0 = the reference, i ≥ 1 = the i-th source) of
/// `seed`: SplitMix64 mixing, so nearby inputs give unrelated seeds.
fn sub_seed(seed: u64, index: u64, stream: u64) -> u64 {
    use crate::rng::seed::splitmix64 as mix;
    mix(mix(seed ^ 0x5851_f42d_4c95_7f2d) ^ mix(index.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ stream))
}

/// What a measurement takes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// Steps N of the state path, [`MIN_STEPS`] ..= [`MAX_STEPS`].
    pub steps: usize,
    /// Seed of every stream of the measurement.
    pub seed: u64,
    /// Swaps B of each test, [`MIN_PERMUTATIONS`] ..= [`MAX_PERMUTATIONS`].
    pub permutations: usize,
    /// Family-wise level of each family.
    pub alpha: Alpha,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            steps: DEFAULT_STEPS,
            seed: 1,
            permutations: DEFAULT_PERMUTATIONS,
            alpha: Alpha::constant(DEFAULT_ALPHA),
        }
    }
}

impl Settings {
    /// Check the ranges; errors name the flag, the value and the range.
    pub fn validate(&self) -> Result<()> {
        if !(MIN_STEPS..=MAX_STEPS).contains(&self.steps) {
            return Err(Error::out_of_range(
                "steps",
                self.steps,
                &format!("[{MIN_STEPS}, {MAX_STEPS}]"),
            ));
        }
        if !(MIN_PERMUTATIONS..=MAX_PERMUTATIONS).contains(&self.permutations) {
            return Err(Error::out_of_range(
                "permutations",
                self.permutations,
                &format!("[{MIN_PERMUTATIONS}, {MAX_PERMUTATIONS}]"),
            ));
        }
        Ok(())
    }
}

/// One measured source.
#[derive(Debug, Clone, Serialize)]
pub struct SourceResult {
    /// 0 for the ideal reference, i ≥ 1 for the i-th `--masks`.
    pub index: usize,
    /// The setting as given (`ideal`, `hw:FILE`, `trace:FILE`).
    pub spec: String,
    /// The architecture's name (hw:) or the kind of source.
    pub architecture: String,
    /// The keep probability the source produces (after its quantisation).
    pub keep_p: f64,
    /// Seed of the source's bits.
    pub mask_seed: u64,
    /// Lanes interleaved in the source's stream (hardware PCMOS or LFSR arrays).
    pub lanes: Option<u32>,
    /// Where the lanes can correlate Δa across steps (hardware arrays only).
    pub lane_sharing: Vec<LaneShare>,
    /// Per action dimension.
    pub dims: Vec<DimSignature>,
    /// Tests against the reference (`None` for the reference itself).
    pub comparison: Option<Comparison>,
    /// The autocorrelation of the source's own mask noise, against its twin, and its test.
    pub temporal: Temporal,
}

/// The run and the path a measurement used.
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    pub dir: String,
    pub env: String,
    pub algo: Algo,
    pub epochs: usize,
    pub keep: f64,
    pub dropout_at: Vec<String>,
    pub mask_bits_per_step: usize,
    pub action_dim: usize,
    /// The run's own acting setting, for the record (the measurement draws a fresh mask per
    /// step on the float host whatever it was).
    pub per_episode_masks: bool,
}

/// The state path's summary.
#[derive(Debug, Clone, Serialize)]
pub struct PathInfo {
    pub steps: usize,
    /// Seed of the first reset.
    pub env_seed: u64,
    pub episodes: usize,
    /// Episodes that ended inside the path (the last one may be cut by N).
    pub completed_episodes: usize,
    pub mean_episode_steps: f64,
    /// Mean undiscounted return of the completed episodes of the clean policy.
    pub clean_return_mean: f64,
}

/// Everything `psoc explore` writes.
#[derive(Debug, Clone, Serialize)]
pub struct Exploration {
    pub format: &'static str,
    pub run: RunInfo,
    pub settings: Settings,
    pub path: PathInfo,
    pub ou: OuReference,
    /// The ideal reference (index 0).
    pub ideal: SourceResult,
    pub sources: Vec<SourceResult>,
}

fn architecture_of(plan: &MaskPlan) -> String {
    match plan.spec {
        SourceSpec::Hw(_) => plan.model.name.clone(),
        SourceSpec::Ideal => "ideal (xoshiro256++ Bernoulli, 2^-16)".into(),
        SourceSpec::Trace { .. } => "recorded trace".into(),
    }
}

/// Measure the run in `dir` with each mask source of `specs` against ideal masks (module
/// docs). Every spec is loaded and checked before any rollout; `progress` hears one line per
/// stage.
pub fn explore(
    dir: &Path,
    specs: &[SourceSpec],
    s: &Settings,
    progress: &mut dyn FnMut(&str),
) -> Result<Exploration> {
    s.validate()?;
    if specs.is_empty() {
        return Err(Error::in_field(
            "masks",
            "no mask source given; valid: one or more of ideal, hw:FILE, trace:FILE",
        ));
    }
    let pol = load_run(dir)?;
    let keep = pol.cfg.keep;
    let plans = specs
        .iter()
        .map(|sp| plan_for(&pol.cfg, sp))
        .collect::<Result<Vec<_>>>()?;
    let ideal_plan = plan_for(&pol.cfg, &SourceSpec::Ideal)?;
    let env_seed = sub_seed(s.seed, 0, stream::ENV);
    progress(&format!(
        "clean path: {} steps of {} on {}",
        s.steps,
        dir.display(),
        pol.cfg.env
    ));
    let path = clean_path(&pol, s.steps, env_seed)?;
    let bits = pol.net.mask_bits_per_sample();
    let measure = |index: usize, spec: &str, plan: &MaskPlan| -> Result<(SourceResult, Vec<Vec<f64>>)> {
        let ctx = |e: Error| e.context(spec).in_field_context("masks");
        let seed = sub_seed(s.seed, index as u64, stream::MASKS);
        let src = build_source(plan, keep, seed).map_err(ctx)?;
        let keep_p = src.keep_p();
        let (cols, src) = deltas(&pol, plan, &path, src).map_err(ctx)?;
        // The twin: an independent copy (its own seed); a trace has one stream, so its twin is
        // the trace's next N masks.
        let twin_seed = sub_seed(s.seed, index as u64, stream::TWIN);
        let twin_src = match plan.spec {
            SourceSpec::Trace { .. } => src,
            _ => build_source(plan, keep, twin_seed).map_err(ctx)?,
        };
        let (twin, _) = deltas(&pol, plan, &path, twin_src).map_err(ctx)?;
        let temporal = temporal(
            &cols,
            &twin,
            &path.episodes,
            s.permutations,
            s.alpha.get(),
            twin_seed,
            sub_seed(s.seed, index as u64, stream::FLIPS),
        )?;
        let lanes = stream_lanes(plan);
        Ok((
            SourceResult {
                index,
                spec: spec.to_string(),
                architecture: architecture_of(plan),
                keep_p,
                mask_seed: seed,
                lanes,
                lane_sharing: lanes.map_or_else(Vec::new, |l| lane_sharing(bits, l as usize, MAX_LAG)),
                dims: cols.iter().map(|c| signature(c, &path.episodes)).collect(),
                comparison: None,
                temporal,
            },
            cols,
        ))
    };
    progress("reference: ideal masks");
    let (ideal, ref_cols) = measure(0, "ideal", &ideal_plan)?;
    let mut sources = Vec::with_capacity(specs.len());
    for (i, (spec, plan)) in specs.iter().zip(&plans).enumerate() {
        progress(&format!("source {}/{}: {spec}", i + 1, specs.len()));
        let (mut r, cols) = measure(i + 1, &spec.to_string(), plan)?;
        r.comparison = Some(compare(
            &cols,
            &ref_cols,
            &path.episodes,
            s.permutations,
            s.alpha.get(),
            sub_seed(s.seed, (i + 1) as u64, stream::SWAPS),
        )?);
        sources.push(r);
    }
    let ou = ou_reference(&path, sub_seed(s.seed, 0, stream::OU));
    let completed = path.returns.len();
    Ok(Exploration {
        format: FORMAT,
        run: RunInfo {
            dir: dir.display().to_string(),
            env: pol.cfg.env.to_string(),
            algo: pol.cfg.algo,
            epochs: pol.epochs,
            keep: keep.get(),
            dropout_at: pol.positions.iter().map(|&k| position_name(k)).collect(),
            mask_bits_per_step: bits,
            action_dim: path.action_dim,
            per_episode_masks: pol.cfg.per_episode_masks,
        },
        settings: s.clone(),
        path: PathInfo {
            steps: path.len(),
            env_seed,
            episodes: path.episodes.len(),
            completed_episodes: completed,
            mean_episode_steps: path.len() as f64 / path.episodes.len() as f64,
            clean_return_mean: if completed > 0 {
                path.returns.iter().sum::<f64>() / completed as f64
            } else {
                f64::NAN
            },
        },
        ou,
        ideal,
        sources,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value stability: the signature's committed measurements are seeded through this
    /// composition, so its outputs are pinned (computed independently from SplitMix64).
    #[test]
    fn sub_seed_values_are_pinned() {
        assert_eq!(sub_seed(1, 0, 0), 0x14c2_f043_5fae_17a7);
        assert_eq!(sub_seed(990, 2, 6), 0x55b0_d601_8f9a_edf2);
        assert_eq!(sub_seed(u64::MAX, 1, 1), 0x7cee_2383_8675_171b);
    }

    #[test]
    fn settings_are_checked() {
        let s = Settings {
            steps: 0,
            ..Settings::default()
        };
        assert!(s.validate().unwrap_err().message.contains("steps"));
        let s = Settings {
            steps: MAX_STEPS + 1,
            ..Settings::default()
        };
        assert!(s.validate().is_err());
        let s = Settings {
            permutations: 10,
            ..Settings::default()
        };
        assert!(s.validate().unwrap_err().message.contains("permutations"));
    }
}
