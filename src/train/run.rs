//! The training run driver behind `psoc train`: builds the environment, the learner, the
//! acting path and its mask source from a [`TrainConfig`], runs epochs, and keeps the run's
//! folder: `config.json`, `progress.csv`, `checkpoint.bin`, `policy.json`.
//!
//! # Epochs, seeds and exact resume
//!
//! A checkpoint is taken at an epoch end, and every epoch starts from a clean point, so the
//! checkpoint is the complete state of the run:
//! * every random stream of epoch e (environment reset noise, OU noise, minibatch draws,
//!   TRPO action noise, ideal masks, the coprocessor's noise) is seeded afresh from
//!   `(seed, e, stream)`; nothing random carries over between epochs;
//! * DDPG: the episode running at an epoch end is cut there — its transitions are already in
//!   the pool as non-terminal, so they bootstrap like a time-limit truncation — and epoch
//!   e + 1 starts with a reset; the OU state resets with it. TRPO iterations are whole paths.
//! * the acting path (mask source, coprocessor, fixed-point copy, ledger) is rebuilt at each
//!   epoch start, so energy columns are per epoch; a hardware source therefore starts each
//!   epoch with an empty FIFO (a start-up stall of a few cycles per 1000 steps);
//! * what carries over is saved: networks, Adam moments and step counts, the replay pool,
//!   the TRPO baseline, counters (env steps, updates, wall seconds), and for `trace:` masks
//!   the number of bits read.
//!
//! Resuming loads the checkpoint, keeps the progress rows it covers and recomputes the rest;
//! at the same seed the rows are identical to an uninterrupted run's (WallSeconds aside).
//!
//! # The learner's masks
//!
//! TRPO stores the acting masks and reuses them. DDPG's actor update needs fresh per-sample
//! masks: they come from a second source of the same kind (ideal: another stream; `hw:` a
//! second coprocessor instance seeded apart; `trace:` an ideal stream, since a trace is
//! for the acting path), and their cost is not in the acting columns.
//!
//! # Re-quantization
//!
//! The fixed-point host runs a quantized copy of the float actor; it is re-quantized at every
//! epoch start and, for DDPG, after every `requantize_every` learner updates (default 1000:
//! once an epoch), for TRPO at every iteration (the policy only changes there).

use super::acting::{Acting, MaskPlan};
use super::calibration::Calibration;
use super::config::{Algo, EvalSize, HostKind, MaskSpec, TrainConfig};
use super::hostlog::{HOST_LOG, HostEpoch, HostLog};
use super::progress::Progress;
use crate::env::Env;
use crate::error::{Error, Result};
use crate::rng::seed::splitmix64;
use crate::hw::FormatMode;
use crate::mask::{Hardware, Ideal, MaskSource, MaskVec, Replay, StreamId};
use crate::nn::{Dropout, Masks, Mlp, Tape, parse_positions};
use crate::rl::baseline::LinearFeatureBaseline;
use crate::rl::checkpoint::{Reader, Writer};
use crate::rl::ddpg::{Ddpg, UpdateStats, check_all_finite, scale_action, weight_sq};
use crate::rl::ou::OuNoise;
use crate::rl::replay::{Batch, ReplayPool};
use crate::rl::trpo::{Samples, Trpo, gae};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Names of the environments `psoc train` accepts.
pub const TRAIN_ENVS: [&str; 4] = crate::env::TASKS;

/// Random streams of an epoch (the third argument of [`derive_seed`]).
mod stream {
    pub const ENV: u64 = 1;
    pub const EVAL_ENV: u64 = 2;
    pub const OU: u64 = 3;
    pub const MINIBATCH: u64 = 4;
    pub const ACT_NOISE: u64 = 5;
    pub const ACT_MASKS: u64 = 6;
    pub const LEARN_MASKS: u64 = 7;
    pub const INIT: u64 = 8;
    pub const CALIBRATION: u64 = 9;
}

/// A seed for stream `stream` of epoch `epoch` of a run seeded `seed` (SplitMix64 mixing,
/// so nearby inputs give unrelated seeds).
fn derive_seed(seed: u64, epoch: u64, stream: u64) -> u64 {
    let mut z = seed;
    for v in [epoch, stream] {
        z = splitmix64(z ^ splitmix64(v.wrapping_add(0x632b_e59b_d9b4_e019)));
    }
    z
}

/// Build an environment by name (any of [`TRAIN_ENVS`]).
pub fn make_env(name: &str) -> Result<Box<dyn Env + Send>> {
    crate::env::make_task(name)
}

/// How a run reports its epochs to the user: a progress bar (indicatif) on a terminal, plain
/// lines otherwise (or when asked), nothing in tests.
#[derive(Debug, Clone)]
pub struct Reporter {
    /// Prefix of each line (e.g. `seed 3`); empty for a single run.
    pub label: String,
    /// Print nothing.
    pub quiet: bool,
    /// The bar, on a terminal.
    bar: Option<ProgressBar>,
}

impl Reporter {
    /// A bar when stderr is a terminal and `plain` is false, else plain lines.
    pub fn auto(label: &str, plain: bool) -> Reporter {
        let tty = !plain && std::io::stderr().is_terminal();
        Reporter {
            label: label.to_string(),
            quiet: false,
            bar: tty.then(|| Self::new_bar(label)),
        }
    }

    /// Plain lines on stderr, one per epoch.
    pub fn plain(label: &str) -> Reporter {
        Reporter::auto(label, true)
    }

    /// One bar of several drawn together (parallel runs on a terminal).
    pub fn in_group(label: &str, group: &MultiProgress) -> Reporter {
        Reporter {
            label: label.to_string(),
            quiet: false,
            bar: Some(group.add(Self::new_bar(label))),
        }
    }

    /// A silent reporter (tests).
    pub fn quiet() -> Reporter {
        Reporter {
            label: String::new(),
            quiet: true,
            bar: None,
        }
    }

    fn new_bar(label: &str) -> ProgressBar {
        let bar = ProgressBar::hidden();
        let style =
            ProgressStyle::with_template("{prefix}[{bar:30}] epoch {pos}/{len} {msg} ({elapsed}, eta {eta})")
                .expect("valid template")
                .progress_chars("#>-");
        bar.set_style(style);
        if !label.is_empty() {
            bar.set_prefix(format!("[{label}] "));
        }
        bar
    }

    fn epoch(&self, epoch: usize, total: usize, ret: f64, steps_per_s: f64) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(bar) => {
                if bar.is_hidden() {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                }
                bar.set_length(total as u64);
                bar.set_position(epoch as u64);
                bar.set_message(format!("return {ret:>9.2}  {steps_per_s:>7.0} steps/s"));
                if epoch == total {
                    bar.finish();
                }
            }
            None => {
                let pre = if self.label.is_empty() {
                    String::new()
                } else {
                    format!("[{}] ", self.label)
                };
                eprintln!("{pre}epoch {epoch}/{total}: AverageReturn {ret:.3}, {steps_per_s:.0} env steps/s");
            }
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub epochs: usize,
    pub env_steps: u64,
    /// The last finite `AverageReturn` (DDPG: the last evaluation's).
    pub final_return: f64,
}

/// The learner and what carries over between epochs.
enum Learner {
    Ddpg {
        ddpg: Box<Ddpg>,
        pool: Box<ReplayPool>,
        learn_masks: Option<Box<dyn MaskSource>>,
    },
    Trpo {
        trpo: Box<Trpo>,
        baseline: LinearFeatureBaseline,
    },
}

/// A run in progress.
struct Run {
    cfg: TrainConfig,
    out: PathBuf,
    plan: MaskPlan,
    dropout: Option<Dropout>,
    env: Box<dyn Env + Send>,
    eval_env: Box<dyn Env + Send>,
    learner: Learner,
    /// Epochs finished.
    epoch: usize,
    env_steps: u64,
    updates: u64,
    wall_s: f64,
    /// Trace masks: bits read so far (a trace continues across epochs).
    trace_bits: u64,
    trace: Option<Box<dyn MaskSource>>,
    progress: Progress,
    /// The fixed host's calibration set (`auto` formats only), carried across epochs.
    calibration: Option<Calibration>,
    host_log: HostLog,
    /// The host's record of the epoch just run, written beside its progress row.
    host_epoch: Option<HostEpoch>,
}

/// DDPG's columns.
pub const DDPG_COLUMNS: [&str; 26] = [
    "Epoch",
    "Iteration",
    "AverageReturn",
    "StdReturn",
    "MaxReturn",
    "MinReturn",
    "AverageDiscountedReturn",
    "AverageEsReturn",
    "StdEsReturn",
    "MaxEsReturn",
    "MinEsReturn",
    "NumEsTrajs",
    "AverageQLoss",
    "AveragePolicySurr",
    "AverageQ",
    "AverageAbsQ",
    "AverageY",
    "AverageAbsY",
    "AverageAbsQYDiff",
    "AverageAction",
    "PolicyRegParamNorm",
    "QFunRegParamNorm",
    "EnvSteps",
    "WallSeconds",
    "acting_energy_j",
    "acting_time_s",
];
/// TRPO's columns.
pub const TRPO_COLUMNS: [&str; 25] = [
    "Iteration",
    "AverageReturn",
    "StdReturn",
    "MaxReturn",
    "MinReturn",
    "AverageDiscountedReturn",
    "NumTrajs",
    "ExplainedVariance",
    "Entropy",
    "Perplexity",
    "AveragePolicyStd",
    "LossBefore",
    "LossAfter",
    "MeanKLBefore",
    "MeanKL",
    "dLoss",
    "LineSearchAccepted",
    "LineSearchSteps",
    "AverageAction",
    "EnvSteps",
    "WallSeconds",
    "acting_energy_j",
    "acting_time_s",
    "acting_stall_fraction",
    "HostSaturations",
];

/// The acting path's mask-bit share of `acting_energy_j` and `acting_time_s`
/// ([`crate::chip::Ledger::mask_energy_j`], [`crate::chip::Ledger::mask_time_s`]).
pub const MASK_COLUMNS: [&str; 2] = ["acting_mask_energy_j", "acting_mask_time_s"];

/// The evaluation's columns (`TrainConfig::evaluation`): TRPO's deterministic, dropout-off
/// evaluation (DDPG's is its `AverageReturn …`), the number of evaluation paths and the
/// environment steps the evaluation took in the epoch (not counted in `EnvSteps`). NaN
/// (returns) and 0 (counts) in epochs without an evaluation.
pub const TRPO_EVAL_COLUMNS: [&str; 4] = [
    "EvalAverageReturn",
    "EvalStdReturn",
    "EvalNumTrajs",
    "EvalEnvSteps",
];
/// DDPG's evaluation counts (its returns are `AverageReturn …`).
pub const DDPG_EVAL_COLUMNS: [&str; 2] = ["EvalNumTrajs", "EvalEnvSteps"];

/// Every column of a run's progress.csv, in order.
pub fn columns(algo: Algo) -> Vec<&'static str> {
    match algo {
        Algo::Ddpg => {
            let mut c = DDPG_COLUMNS.to_vec();
            c.push("acting_stall_fraction");
            c.push("HostSaturations");
            c.extend(MASK_COLUMNS);
            c.extend(DDPG_EVAL_COLUMNS);
            c
        }
        Algo::Trpo => {
            let mut c = TRPO_COLUMNS.to_vec();
            c.extend(MASK_COLUMNS);
            c.extend(TRPO_EVAL_COLUMNS);
            c
        }
    }
}

/// One evaluation: the undiscounted and discounted return of each path, and its steps.
#[derive(Debug, Default)]
struct Evaluated {
    returns: Vec<f64>,
    discounted: Vec<f64>,
    steps: usize,
}

/// Start a new run of `cfg` in `out` (created; must not already hold a run).
pub fn start(cfg: &TrainConfig, out: &Path, rep: &Reporter) -> Result<RunSummary> {
    cfg.validate()?;
    if out.join("config.json").exists() {
        return Err(Error::bad_input(format!(
            "{}: already holds a run (config.json); use --resume {} or another --out",
            out.display(),
            out.display()
        )));
    }
    start_in(cfg, out, rep)
}

/// Start `cfg` afresh in `out`, replacing whatever partial start is there (a planned
/// `config.json`, or a start killed before its first checkpoint).
fn start_in(cfg: &TrainConfig, out: &Path, rep: &Reporter) -> Result<RunSummary> {
    std::fs::create_dir_all(out).map_err(|e| Error::io_write(out, e))?;
    let mut run = Run::new(cfg.clone(), out, None)?;
    run.write_config()?;
    run.progress.write()?;
    run.checkpoint()?;
    run.go(rep)
}

/// Run `cfg` in `out` to its end: from its checkpoint when it has one (the settings there
/// must be `cfg`), else from the start. What `psoc sweep run` calls for each run.
pub fn start_or_resume(cfg: &TrainConfig, out: &Path, rep: &Reporter) -> Result<RunSummary> {
    if !out.join("checkpoint.bin").exists() {
        return start_in(cfg, out, rep);
    }
    let cpath = out.join("config.json");
    let text = std::fs::read_to_string(&cpath).map_err(|e| Error::io_read(&cpath, e))?;
    let have = TrainConfig::resolve(Some((&text, &cpath.display().to_string())), &[])?;
    if have != *cfg {
        return Err(Error::bad_input(format!(
            "{}: holds a run with other settings than the one planned for this folder",
            out.display()
        )));
    }
    resume(out, rep)
}

/// Continue the run in `out` from its last checkpoint.
pub fn resume(out: &Path, rep: &Reporter) -> Result<RunSummary> {
    let cpath = out.join("config.json");
    let text = std::fs::read_to_string(&cpath).map_err(|e| Error::io_read(&cpath, e))?;
    let cfg = TrainConfig::resolve(Some((&text, &cpath.display().to_string())), &[])?;
    let mut r = Reader::open(&out.join("checkpoint.bin"))?;
    let mut run = Run::new(cfg, out, Some(&mut r))?;
    run.go(rep)
}

/// Run several jobs (config, output folder) on `jobs` threads. Each run is independent
/// and deterministic, so the results do not depend on `jobs` or on scheduling.
/// Parallel runs share one group of bars on a terminal, unless `plain`.
pub fn run_many(
    runs: Vec<(TrainConfig, PathBuf, bool)>,
    jobs: usize,
    plain: bool,
) -> Vec<Result<RunSummary>> {
    let n = runs.len();
    let group = (!plain && std::io::stderr().is_terminal()).then(MultiProgress::new);
    let queue = std::sync::Mutex::new(
        runs.into_iter()
            .enumerate()
            .collect::<std::collections::VecDeque<_>>(),
    );
    let results = std::sync::Mutex::new((0..n).map(|_| None).collect::<Vec<Option<Result<RunSummary>>>>());
    let multi = n > 1;
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            s.spawn(|| {
                loop {
                    let Some((i, (cfg, out, resume_it))) = queue.lock().unwrap().pop_front() else {
                        break;
                    };
                    let label = if multi {
                        format!("seed {}", cfg.seed)
                    } else {
                        String::new()
                    };
                    let rep = match &group {
                        Some(g) => Reporter::in_group(&label, g),
                        None => Reporter::auto(&label, true),
                    };
                    let r = if resume_it {
                        resume(&out, &rep)
                    } else {
                        start(&cfg, &out, &rep)
                    };
                    results.lock().unwrap()[i] = Some(r);
                }
            });
        }
    });
    results
        .into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(Error::internal("job did not run"))))
        .collect()
}

fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt();
    let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
    (m, sd, max, min)
}

impl Run {
    fn new(cfg: TrainConfig, out: &Path, ck: Option<&mut Reader>) -> Result<Run> {
        let plan = MaskPlan::new(&cfg)?;
        let env = make_env(&cfg.env)?;
        let eval_env = make_env(&cfg.env)?;
        let (od, ad) = (env.obs_dim(), env.action_dim());
        let n_hidden = cfg.actor_hidden().len();
        let positions = parse_positions(&cfg.dropout_at, n_hidden).map_err(|e| e.context("dropout_at"))?;
        let dropout = if positions.is_empty() || cfg.keep >= 1.0 {
            None
        } else {
            Some(Dropout::new(cfg.keep, &positions)?)
        };
        if dropout.is_some()
            && let MaskSpec::Hw(_) = plan.spec
        {
            crate::chip::coprocessor::resolve_keep_p(&plan.model, Some(cfg.keep)).map_err(|e| {
                e.context(format!(
                    "--keep {} with architecture `{}`",
                    cfg.keep, plan.model.name
                ))
            })?;
        }
        let init_seed = derive_seed(cfg.seed, 0, stream::INIT);
        let learner = match cfg.algo {
            Algo::Ddpg => Learner::Ddpg {
                ddpg: Box::new(Ddpg::new(cfg.ddpg.clone(), od, ad, dropout.clone(), init_seed)?),
                pool: Box::new(ReplayPool::new(od, ad, cfg.ddpg.replay_pool_size)?),
                learn_masks: None,
            },
            Algo::Trpo => Learner::Trpo {
                trpo: Box::new(Trpo::new(cfg.trpo.clone(), od, ad, dropout.clone(), init_seed)?),
                baseline: LinearFeatureBaseline::new(od),
            },
        };
        let cols = columns(cfg.algo);
        let calibration = (cfg.host_kind() == HostKind::Fixed
            && plan.model.host.fixed_point.mode == FormatMode::Auto)
            .then(|| Calibration::new(od, plan.model.host.fixed_point.calibration_samples as usize));
        let mut run = Run {
            progress: Progress::new(&out.join("progress.csv"), &cols),
            calibration,
            host_log: HostLog::new(&out.join(HOST_LOG)),
            host_epoch: None,
            out: out.to_path_buf(),
            plan,
            dropout,
            env,
            eval_env,
            learner,
            epoch: 0,
            env_steps: 0,
            updates: 0,
            wall_s: 0.0,
            trace_bits: 0,
            trace: None,
            cfg,
        };
        if let Some(r) = ck {
            run.load(r)?;
            run.progress = Progress::reopen(&out.join("progress.csv"), &cols, run.epoch)?;
            run.host_log = HostLog::reopen(&out.join(HOST_LOG), run.epoch)?;
        }
        if let MaskSpec::Trace(p) = &run.plan.spec
            && run.dropout.is_some()
        {
            let mut src = Replay::open(p, false)?;
            skip_bits(&mut src, run.trace_bits)?;
            run.trace = Some(Box::new(src));
        }
        Ok(run)
    }

    fn write_config(&self) -> Result<()> {
        let sha = crate::report::sha256_hex(self.plan.model_text.as_bytes());
        let doc = serde_json::json!({
            "program": { "name": "psoc", "version": env!("CARGO_PKG_VERSION") },
            "settings": self.cfg,
            "resolved": {
                "host": self.cfg.host_kind(),
                "dropout_positions": self.dropout.as_ref().map(|d| d.positions().to_vec()).unwrap_or_default(),
                "environment": self.cfg.env,
            },
            "architecture": {
                "name": self.plan.model.name,
                "file": self.plan.model_name,
                "sha256": sha,
                "content": self.plan.model_text,
            },
        });
        let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::internal(e.to_string()))?;
        crate::report::write_atomic(&self.out.join("config.json"), text.as_bytes())
    }

    fn checkpoint(&self) -> Result<()> {
        let mut w = Writer::new();
        w.u64(match self.cfg.algo {
            Algo::Ddpg => 1,
            Algo::Trpo => 2,
        });
        w.u64(self.epoch as u64);
        w.u64(self.env_steps);
        w.u64(self.updates);
        w.f64(self.wall_s);
        w.u64(self.trace_bits);
        match &self.learner {
            Learner::Ddpg { ddpg, pool, .. } => {
                ddpg.save(&mut w);
                pool.save(&mut w);
            }
            Learner::Trpo { trpo, baseline } => {
                trpo.save(&mut w);
                w.bool(baseline.coeffs().is_some());
                w.f64s(baseline.coeffs().unwrap_or(&[]));
            }
        }
        // A trailing section: checkpoints of runs without it (older ones) end before it.
        w.bool(self.calibration.is_some());
        if let Some(c) = &self.calibration {
            c.save(&mut w);
        }
        w.write_atomic(&self.out.join("checkpoint.bin"))
    }

    fn load(&mut self, r: &mut Reader) -> Result<()> {
        let tag = r.u64()?;
        let want = match self.cfg.algo {
            Algo::Ddpg => 1,
            Algo::Trpo => 2,
        };
        if tag != want {
            return Err(r.error("checkpoint of another algorithm than config.json names"));
        }
        self.epoch = r.u64()? as usize;
        self.env_steps = r.u64()?;
        self.updates = r.u64()?;
        self.wall_s = r.f64()?;
        self.trace_bits = r.u64()?;
        match &mut self.learner {
            Learner::Ddpg { ddpg, pool, .. } => {
                ddpg.load(r)?;
                pool.load(r)?;
            }
            Learner::Trpo { trpo, baseline } => {
                trpo.load(r)?;
                let has = r.bool()?;
                let c = r.f64s_any()?;
                baseline.set_coeffs(has.then_some(c))?;
            }
        }
        let has_cal = !r.at_end() && r.bool()?;
        match (&mut self.calibration, has_cal) {
            (Some(c), true) => *c = Calibration::load(r, c.dim(), c.capacity())?,
            (None, true) => {
                return Err(r.error("calibration set in a checkpoint of a run whose host needs none"));
            }
            // A run that needs one resumes from a checkpoint without: the set restarts.
            (_, false) => {}
        }
        r.finish()
    }

    fn write_policy(&self) -> Result<()> {
        let (net, log_std): (&Mlp, Option<&[f64]>) = match &self.learner {
            Learner::Ddpg { ddpg, .. } => (&ddpg.actor, None),
            Learner::Trpo { trpo, .. } => (&trpo.policy.mean, Some(&trpo.policy.log_std)),
        };
        let layers: Vec<_> = net
            .layers()
            .iter()
            .map(|s| serde_json::json!({"n_in": s.n_in, "n_out": s.n_out, "activation": format!("{:?}", s.activation).to_lowercase()}))
            .collect();
        let doc = serde_json::json!({
            "algo": self.cfg.algo,
            "env": self.cfg.env,
            "epochs": self.epoch,
            "layers": layers,
            "dropout": self.dropout.as_ref().map(|d| serde_json::json!({"keep": d.keep, "positions": d.positions()})),
            "params": net.params(),
            "log_std": log_std,
            "action_scaling": "actions in [-1, 1] map linearly to the environment's bounds",
        });
        let text = serde_json::to_string(&doc).map_err(|e| Error::internal(e.to_string()))?;
        crate::report::write_atomic(&self.out.join("policy.json"), text.as_bytes())
    }

    /// Mask source of stream `which` of epoch `e` (ideal or a coprocessor instance).
    fn source(&self, e: u64, which: u64) -> Result<Box<dyn MaskSource>> {
        let keep = self.cfg.keep;
        let seed = derive_seed(self.cfg.seed, e, which);
        Ok(match &self.plan.spec {
            MaskSpec::Hw(_) => Box::new(Hardware::new(&self.plan.model, Some(keep), seed)?),
            _ => Box::new(Ideal::with_stream(
                keep,
                16,
                self.cfg.seed,
                StreamId { run: e, index: which },
            )?),
        })
    }

    fn acting(&mut self, net: &Mlp, e: u64) -> Result<Acting> {
        let mut cal = self.calibration.take();
        if let Some(c) = &mut cal
            && c.is_empty()
        {
            c.fill_by_rollout(
                self.eval_env.as_mut(),
                derive_seed(self.cfg.seed, e, stream::CALIBRATION),
            )?;
        }
        if net.mask_bits_per_sample() == 0 {
            return Acting::new(&self.cfg, &self.plan.model, net, None, cal, self.updates);
        }
        let src = match &self.plan.spec {
            MaskSpec::Trace(_) => self
                .trace
                .take()
                .ok_or_else(|| Error::internal("trace source missing"))?,
            _ => self.source(e, stream::ACT_MASKS)?,
        };
        Acting::new(&self.cfg, &self.plan.model, net, Some(src), cal, self.updates)
    }

    /// Take back from an epoch's acting path what outlives it: the host's record of the
    /// epoch, the calibration set, and a trace source with the bits it has read.
    fn end_acting(&mut self, acting: Acting) {
        self.host_epoch = acting.host_epoch(self.epoch);
        let drawn = acting.bits_drawn();
        let (src, cal) = acting.into_parts();
        self.calibration = cal;
        if let Some(src) = src
            && let MaskSpec::Trace(_) = self.plan.spec
        {
            self.trace_bits += drawn;
            self.trace = Some(src);
        }
    }

    fn go(&mut self, rep: &Reporter) -> Result<RunSummary> {
        let mut last_ret = self.progress.last_value("AverageReturn");
        while self.epoch < self.cfg.epochs {
            let t0 = Instant::now();
            let steps0 = self.env_steps;
            let row = match self.cfg.algo {
                Algo::Ddpg => self.ddpg_epoch(),
                Algo::Trpo => self.trpo_epoch(),
            };
            let mut row = row.map_err(|e| self.diverged(e))?;
            let dt = t0.elapsed().as_secs_f64();
            self.wall_s += dt;
            let cols = columns(self.cfg.algo);
            let wi = cols.iter().position(|c| *c == "WallSeconds").unwrap();
            row[wi] = self.wall_s;
            // Epochs without an evaluation leave DDPG's AverageReturn NaN: report the last one.
            let ret = row[cols.iter().position(|c| *c == "AverageReturn").unwrap()];
            if ret.is_finite() || last_ret.is_nan() {
                last_ret = ret;
            }
            self.epoch += 1;
            self.progress.push(&row)?;
            if let Some(h) = self.host_epoch.take() {
                self.host_log.push(&h)?;
            }
            if self.epoch.is_multiple_of(self.cfg.checkpoint_every) || self.epoch == self.cfg.epochs {
                self.checkpoint()?;
            }
            rep.epoch(
                self.epoch,
                self.cfg.epochs,
                last_ret,
                (self.env_steps - steps0) as f64 / dt.max(1e-9),
            );
        }
        self.write_policy()?;
        Ok(RunSummary {
            epochs: self.epoch,
            env_steps: self.env_steps,
            final_return: last_ret,
        })
    }

    fn diverged(&self, e: Error) -> Error {
        if e.message.starts_with("diverged") {
            let last = self.epoch - self.epoch % self.cfg.checkpoint_every;
            Error::internal(format!(
                "training stopped in epoch {}: {}; the checkpoint after epoch {last} in {} is kept (resume with --resume after changing the settings, e.g. smaller learning rates)",
                self.epoch + 1,
                e.message,
                self.out.join("checkpoint.bin").display()
            ))
        } else {
            e.context(format!("epoch {}", self.epoch + 1))
        }
    }

    /// The evaluation after epoch `e` (from 0), if the protocol has one there: whole
    /// noise-free, dropout-off paths of the float network `net`, as many as `eval_at` says.
    fn evaluate(&mut self, net: &Mlp, e: u64, gamma: f64) -> Result<Evaluated> {
        let mut out = Evaluated::default();
        let done = |out: &Evaluated| match self.cfg.eval_at(e as usize + 1) {
            EvalSize::None => true,
            EvalSize::Episodes(n) => out.returns.len() >= n,
            EvalSize::MinSteps(n) => out.steps >= n,
        };
        if done(&out) {
            return Ok(out);
        }
        let env = &mut self.eval_env;
        let (lo, hi) = {
            let (l, h) = env.action_bounds();
            (l.to_vec(), h.to_vec())
        };
        let mut tape = Tape::new();
        let mut a = vec![0.0; env.action_dim()];
        let mut clipped = a.clone();
        let mut first = true;
        loop {
            let (mut obs, _) = env.reset(if first {
                Some(derive_seed(self.cfg.seed, e, stream::EVAL_ENV))
            } else {
                None
            });
            first = false;
            let (mut r, mut dr, mut g) = (0.0, 0.0, 1.0);
            loop {
                net.forward(&obs, &[], 1, Masks::Off, &mut tape)?;
                // TRPO's mean is unbounded: clip as its sampled actions are (DDPG's tanh
                // output is inside already, so this changes none of its actions).
                for (c, &m) in clipped.iter_mut().zip(tape.output()) {
                    *c = m.clamp(-1.0, 1.0);
                }
                scale_action(&clipped, &lo, &hi, &mut a);
                check_all_finite("evaluation action", &a)?;
                let s = env.step(&a)?;
                out.steps += 1;
                r += s.reward;
                dr += g * s.reward;
                g *= gamma;
                if s.terminated || s.truncated {
                    break;
                }
                obs = s.obs;
            }
            out.returns.push(r);
            out.discounted.push(dr);
            if done(&out) {
                return Ok(out);
            }
        }
    }

    fn ddpg_epoch(&mut self) -> Result<Vec<f64>> {
        let e = self.epoch as u64;
        let seed = self.cfg.seed;
        let Learner::Ddpg { ddpg, .. } = &self.learner else {
            unreachable!()
        };
        let actor = ddpg.actor.clone();
        let mut acting = self.acting(&actor, e)?;
        let learn_src: Box<dyn MaskSource> = match &self.plan.spec {
            MaskSpec::Trace(_) => Box::new(Ideal::with_stream(
                self.cfg.keep,
                16,
                seed,
                StreamId {
                    run: e,
                    index: stream::LEARN_MASKS,
                },
            )?),
            _ if self.dropout.is_none() => Box::new(Ideal::new(1.0, 0)?),
            _ => self.source(e, stream::LEARN_MASKS)?,
        };
        if let Learner::Ddpg { learn_masks, .. } = &mut self.learner {
            *learn_masks = Some(learn_src);
        }
        let p = self.cfg.ddpg.clone();
        let (lo, hi) = {
            let (l, h) = self.env.action_bounds();
            (l.to_vec(), h.to_vec())
        };
        let ad = self.env.action_dim();
        let mut ou = OuNoise::new(p.ou, ad);
        let mut rng_ou = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, e, stream::OU));
        let mut rng_mb = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, e, stream::MINIBATCH));
        let (mut obs, _) = self.env.reset(Some(derive_seed(seed, e, stream::ENV)));
        acting.begin_episode();
        let mut a = vec![0.0; ad];
        let mut a_env = vec![0.0; ad];
        let mut batch = Batch::default();
        let mut st = UpdateStats::default();
        let mut es_returns = Vec::new();
        let mut ep_ret = 0.0;
        let mut action_sum = 0.0;
        let requant = self.cfg.requantize_every as u64;
        for _ in 0..p.epoch_length {
            let Learner::Ddpg {
                ddpg,
                pool,
                learn_masks,
            } = &mut self.learner
            else {
                unreachable!()
            };
            acting.act(&ddpg.actor, &obs, &mut a)?;
            check_all_finite("actor action", &a)?;
            if p.ou_noise {
                let n = ou.sample(&mut rng_ou);
                for (x, nv) in a.iter_mut().zip(n) {
                    *x = (*x + nv).clamp(-1.0, 1.0);
                }
            }
            action_sum += a.iter().sum::<f64>() / ad as f64;
            scale_action(&a, &lo, &hi, &mut a_env);
            let s = self.env.step(&a_env)?;
            self.env_steps += 1;
            pool.add(&obs, &a, s.reward, &s.obs, s.terminated);
            ep_ret += s.reward;
            if pool.len() >= p.min_pool_size {
                for _ in 0..p.n_updates_per_sample {
                    pool.sample(p.batch_size, &mut rng_mb, &mut batch);
                    ddpg.update(&batch, learn_masks.as_deref_mut().unwrap(), &mut st)?;
                    self.updates += 1;
                    if requant > 0 && self.updates.is_multiple_of(requant) {
                        acting.sync(&ddpg.actor, self.updates)?;
                    }
                }
            }
            if s.terminated || s.truncated {
                es_returns.push(ep_ret);
                ep_ret = 0.0;
                obs = self.env.reset(None).0;
                ou.reset();
                acting.begin_episode();
            } else {
                obs = s.obs;
            }
        }
        let Learner::Ddpg { ddpg, .. } = &self.learner else {
            unreachable!()
        };
        if !ddpg.params_finite() {
            return Err(Error::internal("diverged: a network parameter is not finite"));
        }
        let actor = ddpg.actor.clone();
        let (pn, qn) = (weight_sq(&ddpg.actor).sqrt(), weight_sq(&ddpg.critic).sqrt());
        let ledger = acting.ledger();
        let sat = acting.saturations().total();
        self.end_acting(acting);
        let ev = self.evaluate(&actor, e, p.discount)?;
        let (m, sd, mx, mn) = stats(&ev.returns);
        let (em, esd, emx, emn) = stats(&es_returns);
        let n = st.n.max(1) as f64;
        let ns = st.samples.max(1) as f64;
        let nan_if = |v: f64| if st.n == 0 { f64::NAN } else { v };
        Ok(vec![
            self.epoch as f64,
            self.epoch as f64,
            m,
            sd,
            mx,
            mn,
            stats(&ev.discounted).0,
            em,
            esd,
            emx,
            emn,
            es_returns.len() as f64,
            nan_if(st.qf_loss_sum / n),
            nan_if(st.policy_surr_sum / n),
            nan_if(st.q_sum / ns),
            nan_if(st.abs_q_sum / ns),
            nan_if(st.y_sum / ns),
            nan_if(st.abs_y_sum / ns),
            nan_if(st.abs_qy_diff_sum / ns),
            action_sum / p.epoch_length as f64,
            pn,
            qn,
            self.env_steps as f64,
            0.0,
            ledger.energy_j(),
            ledger.time_s(),
            ledger.stall_fraction(),
            sat as f64,
            ledger.mask_energy_j(),
            ledger.mask_time_s(),
            ev.returns.len() as f64,
            ev.steps as f64,
        ])
    }

    fn trpo_epoch(&mut self) -> Result<Vec<f64>> {
        let e = self.epoch as u64;
        let seed = self.cfg.seed;
        let Learner::Trpo { trpo, .. } = &self.learner else {
            unreachable!()
        };
        let net = trpo.policy.mean.clone();
        let log_std = trpo.policy.log_std.clone();
        let p = self.cfg.trpo.clone();
        let mut acting = self.acting(&net, e)?;
        let (lo, hi) = {
            let (l, h) = self.env.action_bounds();
            (l.to_vec(), h.to_vec())
        };
        let (od, ad) = (self.env.obs_dim(), self.env.action_dim());
        let bits = net.mask_bits_per_sample();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, e, stream::ACT_NOISE));
        let mut samples = Samples::default();
        let mut mu = vec![0.0; ad];
        let mut a = vec![0.0; ad];
        let mut a_env = vec![0.0; ad];
        // Per path: start index, rewards, bootstrap observation (None when terminal).
        let mut paths: Vec<(usize, Vec<f64>, Option<Vec<f64>>)> = Vec::new();
        let mut steps = 0;
        let mut first = true;
        let mut action_sum = 0.0;
        while steps < p.batch_size {
            let (mut obs, _) = self.env.reset(if first {
                Some(derive_seed(seed, e, stream::ENV))
            } else {
                None
            });
            first = false;
            acting.begin_episode();
            let start = samples.obs.len() / od;
            let mut rewards = Vec::new();
            let boot = loop {
                acting.act(&net, &obs, &mut mu)?;
                check_all_finite("policy mean", &mu)?;
                for d in 0..ad {
                    let eps: f64 = rng.sample(StandardNormal);
                    a[d] = mu[d] + log_std[d].exp() * eps;
                }
                action_sum += a.iter().sum::<f64>() / ad as f64;
                samples.obs.extend_from_slice(&obs);
                samples.actions.extend_from_slice(&a);
                if bits > 0 {
                    samples.masks.extend_from_bitslice(acting.last_mask());
                }
                // rllab's normalized env: scale from [−1, 1] and clip to the bounds.
                for d in 0..ad {
                    a[d] = a[d].clamp(-1.0, 1.0);
                }
                scale_action(&a, &lo, &hi, &mut a_env);
                let s = self.env.step(&a_env)?;
                steps += 1;
                rewards.push(s.reward);
                if s.terminated {
                    break None;
                }
                if s.truncated {
                    break Some(s.obs);
                }
                obs = s.obs;
            };
            paths.push((start, rewards, boot));
        }
        self.env_steps += steps as u64;
        let ledger = acting.ledger();
        let sat = acting.saturations().total();
        self.end_acting(acting);
        let Learner::Trpo { trpo, baseline } = &mut self.learner else {
            unreachable!()
        };
        // Advantages (GAE) with the baseline fitted on earlier iterations.
        let mut rets_all = Vec::new();
        let mut preds_all = Vec::new();
        let mut undisc = Vec::new();
        let mut disc = Vec::new();
        let mut v = Vec::new();
        for (start, rewards, boot) in &paths {
            let t = rewards.len();
            let o = &samples.obs[start * od..(start + t) * od];
            let mut ob = o.to_vec();
            if let Some(b) = boot {
                ob.extend_from_slice(b);
            }
            baseline.predict(&ob, 0, &mut v);
            if boot.is_none() {
                v.push(0.0);
            }
            preds_all.extend_from_slice(&v[..t]);
            gae(
                rewards,
                &v,
                p.discount,
                p.gae_lambda,
                &mut samples.advantages,
                &mut rets_all,
            );
            undisc.push(rewards.iter().sum::<f64>());
            disc.push(rewards.iter().rev().fold(0.0, |acc, r| r + p.discount * acc));
        }
        let ev = explained_variance(&preds_all, &rets_all);
        {
            let mut it = Vec::new();
            for (start, rewards, _) in &paths {
                let t = rewards.len();
                it.push((
                    &samples.obs[start * od..(start + t) * od],
                    &rets_all[*start..start + t],
                ));
            }
            baseline.fit(it.into_iter())?;
        }
        if p.center_adv {
            let (m, sd, _, _) = stats(&samples.advantages);
            for x in &mut samples.advantages {
                *x = (*x - m) / (sd + 1e-8);
            }
        }
        let us = trpo.update(&samples)?;
        if !trpo.policy.flat().iter().all(|x| x.is_finite()) {
            return Err(Error::internal("diverged: a policy parameter is not finite"));
        }
        let (m, sd, mx, mn) = stats(&undisc);
        let ent = trpo.policy.entropy();
        let avg_std = trpo.policy.log_std.iter().map(|l| l.exp()).sum::<f64>() / ad as f64;
        let us_accepted = us.accepted;
        let policy = trpo.policy.mean.clone();
        let eval = self.evaluate(&policy, e, p.discount)?;
        let (em, esd, _, _) = stats(&eval.returns);
        Ok(vec![
            self.epoch as f64,
            m,
            sd,
            mx,
            mn,
            stats(&disc).0,
            paths.len() as f64,
            ev,
            ent,
            ent.exp(),
            avg_std,
            us.loss_before,
            us.loss_after,
            us.mean_kl_before,
            us.mean_kl,
            us.loss_before - us.loss_after,
            us_accepted as u8 as f64,
            us.backtracks as f64,
            action_sum / steps as f64,
            self.env_steps as f64,
            0.0,
            ledger.energy_j(),
            ledger.time_s(),
            ledger.stall_fraction(),
            sat as f64,
            ledger.mask_energy_j(),
            ledger.mask_time_s(),
            em,
            esd,
            eval.returns.len() as f64,
            eval.steps as f64,
        ])
    }
}

/// 1 − Var(returns − predictions)/Var(returns) (rllab's `explained_variance_1d`; 1 when
/// the returns are constant and predicted exactly, 0 when they are constant but not).
fn explained_variance(pred: &[f64], y: &[f64]) -> f64 {
    let (_, sy, _, _) = stats(y);
    let d: Vec<f64> = y.iter().zip(pred).map(|(a, b)| a - b).collect();
    let (_, sd, _, _) = stats(&d);
    if sy * sy < 1e-8 {
        if sd * sd < 1e-8 { 1.0 } else { 0.0 }
    } else {
        1.0 - (sd * sd) / (sy * sy)
    }
}

fn skip_bits(src: &mut dyn MaskSource, mut n: u64) -> Result<()> {
    let mut buf = MaskVec::repeat(false, 1 << 16);
    while n > 0 {
        let k = n.min(1 << 16) as usize;
        src.fill(&mut buf[..k])?;
        n -= k as u64;
    }
    Ok(())
}
