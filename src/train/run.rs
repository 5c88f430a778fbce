//! The training run driver behind `psoc train`: builds the environment, the learner, the
//! acting path and its mask source from a [`TrainConfig`], runs epochs, and keeps the run's
//! folder: `config.json`, `variant.json`, `progress.csv`, `checkpoint.bin`, `policy.json`, and
//! with [`Outputs::tensorboard`] the event file under `tb/`.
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
use super::config::{Algo, EvalSize, HostKind, TrainConfig};
use super::hostlog::{HOST_LOG, HostEpoch, HostLog};
use super::progress::Progress;
use super::reporter::Reporter;
use super::rows::{EpochRow, column, columns};
use super::tensorboard::{TB_DIR, Tensorboard};
use super::variant::{Architecture, VARIANT, uses_architecture, variant};
use crate::env::Env;
use crate::error::{Error, Result};
use crate::hw::FormatMode;
use crate::mask::SourceSpec;
use crate::mask::{Hardware, Ideal, MaskSource, MaskVec, Replay, StreamId};
use crate::nn::{Dropout, Masks, Mlp, Tape};
use crate::rl::baseline::LinearFeatureBaseline;
use crate::rl::checkpoint::{Reader, Writer};
use crate::rl::ddpg::{Ddpg, check_all_finite, scale_action};
use crate::rl::replay::ReplayPool;
use crate::rl::trpo::Trpo;
use crate::rng::seed::splitmix64;
use indicatif::MultiProgress;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Names of the environments `psoc train` accepts.
pub const TRAIN_ENVS: [&str; 4] = crate::env::TASKS;

/// Random streams of an epoch (the third argument of [`derive_seed`]).
pub(super) mod stream {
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
pub(super) fn derive_seed(seed: u64, epoch: u64, stream: u64) -> u64 {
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

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub epochs: usize,
    pub env_steps: u64,
    /// The last finite `AverageReturn` (DDPG: the last evaluation's).
    pub final_return: f64,
}

impl RunSummary {
    /// The line `psoc train` prints on the finished run in `dir`.
    pub fn line(&self, dir: &Path) -> String {
        format!(
            "{}: {} epochs, {} env steps, final AverageReturn {:.3}",
            dir.display(),
            self.epochs,
            self.env_steps,
            self.final_return
        )
    }
}

/// What a run writes besides the files every run writes: options that change no result, so
/// they are not settings (config.json does not hold them and a grid's runs do not differ by them).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Outputs {
    /// Write TensorBoard events into `RUN_DIR/tb/` ([`super::tensorboard`]). A run whose folder
    /// already has `tb/` (a resumed one) writes them whatever this says.
    pub tensorboard: bool,
    /// The run's name in `variant.json` (`exp_name`); default: the name of its folder.
    pub exp_name: Option<String>,
}

/// The learner and what carries over between epochs.
pub(super) enum Learner {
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
pub(super) struct Run {
    pub(super) cfg: TrainConfig,
    pub(super) out: PathBuf,
    pub(super) plan: MaskPlan,
    pub(super) dropout: Option<Dropout>,
    pub(super) env: Box<dyn Env + Send>,
    pub(super) eval_env: Box<dyn Env + Send>,
    pub(super) learner: Learner,
    /// Epochs finished.
    pub(super) epoch: usize,
    pub(super) env_steps: u64,
    pub(super) updates: u64,
    pub(super) wall_s: f64,
    /// Trace masks: bits read so far (a trace continues across epochs).
    pub(super) trace_bits: u64,
    pub(super) trace: Option<Box<dyn MaskSource>>,
    pub(super) progress: Progress,
    /// The fixed host's calibration set (`auto` formats only), carried across epochs.
    pub(super) calibration: Option<Calibration>,
    pub(super) host_log: HostLog,
    /// The host's record of the epoch just run, written beside its progress row.
    pub(super) host_epoch: Option<HostEpoch>,
    /// The TensorBoard event file, when the run writes one.
    pub(super) tensorboard: Option<Tensorboard>,
}

/// One evaluation: the undiscounted and discounted return of each path, and its steps.
#[derive(Debug, Default)]
pub(super) struct Evaluated {
    pub(super) returns: Vec<f64>,
    pub(super) discounted: Vec<f64>,
    pub(super) steps: usize,
}

/// Start a new run of `cfg` in `out` (created; must not already hold a run).
pub fn start(cfg: &TrainConfig, out: &Path, rep: &Reporter) -> Result<RunSummary> {
    start_with(cfg, out, rep, &Outputs::default())
}

/// [`start`], writing `outputs` too.
pub fn start_with(cfg: &TrainConfig, out: &Path, rep: &Reporter, outputs: &Outputs) -> Result<RunSummary> {
    cfg.validate()?;
    if out.join("config.json").exists() {
        return Err(Error::bad_input(format!(
            "{}: already holds a run (config.json); use --resume {} or another --out",
            out.display(),
            out.display()
        )));
    }
    start_in(cfg, out, rep, outputs)
}

/// Start `cfg` afresh in `out`, replacing whatever partial start is there (a planned
/// `config.json`, or a start killed before its first checkpoint).
fn start_in(cfg: &TrainConfig, out: &Path, rep: &Reporter, outputs: &Outputs) -> Result<RunSummary> {
    std::fs::create_dir_all(out).map_err(|e| Error::io_write(out, e))?;
    let mut run = Run::new(cfg.clone(), out, None)?;
    run.write_config()?;
    run.write_variant(outputs)?;
    run.progress.write()?;
    run.open_tensorboard(outputs)?;
    run.checkpoint()?;
    run.train_to_end(rep)
}

/// Run `cfg` in `out` to its end: from its checkpoint when it has one (the settings there
/// must be `cfg`), else from the start. What `psoc sweep run` calls for each run.
///
/// A checkpoint without its `progress.csv` (the rows were deleted, e.g. by cleaning a
/// results store of unfinished runs, while the ignored checkpoint stayed) cannot resume
/// without losing those rows; since a run is deterministic, it starts afresh and makes the
/// same rows again.
pub fn start_or_resume(
    cfg: &TrainConfig,
    out: &Path,
    rep: &Reporter,
    outputs: &Outputs,
) -> Result<RunSummary> {
    if !out.join("checkpoint.bin").exists() || !out.join("progress.csv").exists() {
        return start_in(cfg, out, rep, outputs);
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
    resume_with(out, rep, outputs)
}

/// Continue the run in `out` from its last checkpoint.
pub fn resume(out: &Path, rep: &Reporter) -> Result<RunSummary> {
    resume_with(out, rep, &Outputs::default())
}

/// [`resume`], writing `outputs` too. A `variant.json` the folder holds is kept as it is (a run
/// started before variant.json existed gets one).
pub fn resume_with(out: &Path, rep: &Reporter, outputs: &Outputs) -> Result<RunSummary> {
    let cpath = out.join("config.json");
    let text = std::fs::read_to_string(&cpath).map_err(|e| Error::io_read(&cpath, e))?;
    let cfg = TrainConfig::resolve(Some((&text, &cpath.display().to_string())), &[])?;
    let mut r = Reader::open(&out.join("checkpoint.bin"))?;
    let mut run = Run::new(cfg, out, Some(&mut r))?;
    if !out.join(VARIANT).exists() {
        run.write_variant(outputs)?;
    }
    run.open_tensorboard(outputs)?;
    run.train_to_end(rep)
}

/// Run several jobs (config, output folder) on `jobs` threads. Each run is independent
/// and deterministic, so the results do not depend on `jobs` or on scheduling.
/// Parallel runs share one group of bars on a terminal, unless `plain`.
pub fn run_many(
    runs: Vec<(TrainConfig, PathBuf, bool)>,
    jobs: usize,
    plain: bool,
    outputs: &Outputs,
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
                        resume_with(&out, &rep, outputs)
                    } else {
                        start_with(&cfg, &out, &rep, outputs)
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

pub(super) fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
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
        let positions = cfg.dropout_at.positions(n_hidden)?;
        let dropout = if positions.is_empty() || cfg.keep.get() >= 1.0 {
            None
        } else {
            Some(Dropout::new(cfg.keep, &positions)?)
        };
        if dropout.is_some()
            && let SourceSpec::Hw(_) = plan.spec
        {
            crate::chip::coprocessor::resolve_keep_p(&plan.model, Some(cfg.keep)).map_err(|e| {
                e.context(format!("{} with architecture `{}`", cfg.keep, plan.model.name))
                    .in_field_context("keep")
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
        let cols = columns(cfg.algo)?;
        let calibration = (cfg.host_kind() == HostKind::Fixed
            && plan.model.host.fixed_point.mode == FormatMode::Auto)
            .then(|| Calibration::new(od, plan.model.host.fixed_point.calibration_samples as usize));
        let mut run = Run {
            progress: Progress::new(&out.join("progress.csv"), &cols),
            calibration,
            host_log: HostLog::new(&out.join(HOST_LOG)),
            host_epoch: None,
            tensorboard: None,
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
        if let SourceSpec::Trace { path: p, .. } = &run.plan.spec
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

    /// `variant.json` ([`super::variant`]), named `outputs.exp_name` or after the run's folder.
    fn write_variant(&self, outputs: &Outputs) -> Result<()> {
        let name = outputs.exp_name.clone().unwrap_or_else(|| folder_name(&self.out));
        let sha = crate::report::sha256_hex(self.plan.model_text.as_bytes());
        let arch = uses_architecture(&self.cfg).then_some(Architecture {
            name: &self.plan.model.name,
            sha256: &sha,
        });
        crate::report::write_json(&self.out.join(VARIANT), &variant(&self.cfg, &name, arch)?)
    }

    /// Open the event file when `outputs` asks for one or the folder already has `tb/`: written
    /// afresh from the progress rows the run holds now (none at a start; a resumed run's kept rows).
    fn open_tensorboard(&mut self, outputs: &Outputs) -> Result<()> {
        if outputs.tensorboard || self.out.join(TB_DIR).is_dir() {
            self.tensorboard = Some(Tensorboard::open(
                &self.out,
                self.cfg.algo,
                self.progress.header(),
                &self.progress.numeric_rows(),
            )?);
        }
        Ok(())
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
    pub(super) fn source(&self, e: u64, which: u64) -> Result<Box<dyn MaskSource>> {
        let keep = self.cfg.keep;
        let seed = derive_seed(self.cfg.seed, e, which);
        Ok(match &self.plan.spec {
            SourceSpec::Hw(_) => Box::new(Hardware::new(&self.plan.model, Some(keep), seed)?),
            _ => Box::new(Ideal::with_stream(
                keep,
                16,
                self.cfg.seed,
                StreamId { run: e, index: which },
            )?),
        })
    }

    pub(super) fn acting(&mut self, net: &Mlp, e: u64) -> Result<Acting> {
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
            SourceSpec::Trace { .. } => self
                .trace
                .take()
                .ok_or_else(|| Error::internal("trace source missing"))?,
            _ => self.source(e, stream::ACT_MASKS)?,
        };
        Acting::new(&self.cfg, &self.plan.model, net, Some(src), cal, self.updates)
    }

    /// Take back from an epoch's acting path what outlives it: the host's record of the
    /// epoch, the calibration set, and a trace source with the bits it has read.
    pub(super) fn end_acting(&mut self, acting: Acting) {
        self.host_epoch = acting.host_epoch(self.epoch);
        let drawn = acting.bits_drawn();
        let (src, cal) = acting.into_parts();
        self.calibration = cal;
        if let Some(src) = src
            && let SourceSpec::Trace { .. } = self.plan.spec
        {
            self.trace_bits += drawn;
            self.trace = Some(src);
        }
    }

    fn train_to_end(&mut self, rep: &Reporter) -> Result<RunSummary> {
        let mut last_ret = self.progress.last_value(column::AVERAGE_RETURN);
        while self.epoch < self.cfg.epochs {
            let t0 = Instant::now();
            let steps0 = self.env_steps;
            let row = match self.cfg.algo {
                Algo::Ddpg => self.ddpg_epoch().map(EpochRow::Ddpg),
                Algo::Trpo => self.trpo_epoch().map(EpochRow::Trpo),
            };
            let mut row = row.map_err(|e| self.diverged(e))?;
            let dt = t0.elapsed().as_secs_f64();
            self.wall_s += dt;
            row.acting_mut().wall_seconds = self.wall_s;
            // Epochs without an evaluation leave DDPG's AverageReturn NaN: report the last one.
            let ret = row.average_return();
            if ret.is_finite() || last_ret.is_nan() {
                last_ret = ret;
            }
            self.epoch += 1;
            self.progress.push(&row)?;
            // After the row and before the checkpoint: the events never run ahead of
            // progress.csv, and a resume rewrites them from the rows it keeps.
            if let Some(tb) = &mut self.tensorboard
                && let Some(values) = self.progress.last_numeric_row()
            {
                tb.push(&values)?;
            }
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

    pub(super) fn diverged(&self, e: Error) -> Error {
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
    pub(super) fn evaluate(&mut self, net: &Mlp, e: u64, gamma: f64) -> Result<Evaluated> {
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
}

/// The last component of a run folder's path (its absolute path's, for `.` and the like).
fn folder_name(out: &Path) -> String {
    let named = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
    named(out)
        .or_else(|| std::fs::canonicalize(out).ok().as_deref().and_then(named))
        .unwrap_or_else(|| "run".into())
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

#[cfg(test)]
mod seed_tests {
    use super::derive_seed;

    /// Value stability: every committed run's streams are seeded through this composition,
    /// so its outputs are pinned (computed independently from SplitMix64's definition).
    #[test]
    fn derive_seed_values_are_pinned() {
        assert_eq!(derive_seed(1, 0, 0), 0x0828_6a1f_7a9a_c0a7);
        assert_eq!(derive_seed(1, 7, 3), 0xd372_bd3b_be0a_c75b);
        assert_eq!(derive_seed(u64::MAX, 100, 9), 0x767b_62c1_539a_cf67);
    }
}
