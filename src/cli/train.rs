//! `psoc train`: DDPG or TRPO with dropout masks from ideal, hardware or recorded sources.
//!
//! Settings come from the defaults (rllab's, docs/design.md §7), then `--config FILE.json`, then
//! the flags below; every flag maps to one key of `config.json`'s `settings` (shown in
//! brackets). `--seed 1,2,3` runs one run per seed in `OUT/seed-S/`, `--jobs N` of them at
//! a time; each run is deterministic, so the results do not depend on N.

use crate::error::{Error, Result};
use crate::train::{self, Reporter, TrainConfig};
use clap::Args as ClapArgs;
use serde_json::{Value, json};
use std::path::PathBuf;

/// Train an agent; see docs/training.md.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Continue the run(s) in this folder from the last checkpoint (other flags ignored).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// Output folder (created). [required unless --resume or --compare]
    #[arg(long, value_name = "DIR", required_unless_present_any = ["resume", "compare"])]
    pub out: Option<PathBuf>,
    /// Compare finished runs instead of training: LABEL=DIR[,DIR…], where each DIR holds
    /// progress.csv or seed-S/ folders; repeat per setting; the first is the control of the
    /// Welch tests. Prints the report table of `psoc sweep report`; see --svg, --column.
    #[arg(long, value_name = "LABEL=DIR")]
    pub compare: Vec<String>,
    /// With --compare: write the learning curves (mean, 95% band over seeds) to this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// With --compare: the progress.csv column to compare. Default AverageReturn.
    #[arg(long, default_value = "AverageReturn")]
    pub column: String,
    /// With --compare: epochs at the end averaged into the table's final value. Default 10.
    #[arg(long, default_value_t = 10)]
    pub last: usize,
    /// Settings file (JSON, any subset of config.json's `settings`; a config.json works).
    #[arg(long, value_name = "FILE.json")]
    pub config: Option<PathBuf>,
    /// Parallel runs when several seeds are given. Default 1.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Print plain lines only, no progress bar.
    #[arg(long)]
    pub plain: bool,

    /// ddpg | trpo [algo]
    #[arg(long)]
    pub algo: Option<String>,
    /// Hopper-v5 | HalfCheetah-v5 | PointMass [env]
    #[arg(long)]
    pub env: Option<String>,
    /// Seed, or a comma list of seeds (one run each) [seed]
    #[arg(long, value_name = "S,S,…", value_delimiter = ',')]
    pub seed: Option<Vec<u64>>,
    /// Epochs (DDPG: epoch_length steps; TRPO: iterations) [epochs]
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Keep probability of dropout (0, 1] [keep]
    #[arg(long)]
    pub keep: Option<f64>,
    /// none | input | hidden1 | hidden2, comma-separated [dropout_at]
    #[arg(long)]
    pub dropout_at: Option<String>,
    /// ideal | hw:FILE | trace:FILE [masks]
    #[arg(long)]
    pub masks: Option<String>,
    /// fixed | float (default fixed with hw: masks) [host]
    #[arg(long)]
    pub host: Option<String>,
    /// Architecture whose host section runs a fixed-point actor with non-hw masks [hw]
    #[arg(long, value_name = "FILE")]
    pub hw: Option<PathBuf>,
    /// One mask per episode instead of one per step [per_episode_masks]
    #[arg(long)]
    pub per_episode_masks: bool,
    /// Re-quantize the host actor every N DDPG updates (0 = epoch starts) [requantize_every]
    #[arg(long)]
    pub requantize_every: Option<usize>,
    /// Checkpoint every N epochs [checkpoint_every]
    #[arg(long)]
    pub checkpoint_every: Option<usize>,

    /// DDPG actor hidden sizes, e.g. 32,32 [ddpg.policy_hidden_sizes]
    #[arg(long, value_name = "W,W,…", value_delimiter = ',')]
    pub policy_hidden_sizes: Option<Vec<usize>>,
    /// DDPG critic hidden sizes [ddpg.qf_hidden_sizes]
    #[arg(long, value_name = "W,W,…", value_delimiter = ',')]
    pub qf_hidden_sizes: Option<Vec<usize>>,
    /// [ddpg.batch_size]
    #[arg(long)]
    pub batch_size: Option<usize>,
    /// [ddpg.epoch_length]
    #[arg(long)]
    pub epoch_length: Option<usize>,
    /// [ddpg.min_pool_size]
    #[arg(long)]
    pub min_pool_size: Option<usize>,
    /// [ddpg.replay_pool_size]
    #[arg(long)]
    pub replay_pool_size: Option<usize>,
    /// Discount γ of DDPG and TRPO [ddpg.discount, trpo.discount]
    #[arg(long)]
    pub discount: Option<f64>,
    /// [ddpg.soft_target_tau]
    #[arg(long)]
    pub soft_target_tau: Option<f64>,
    /// [ddpg.qf_learning_rate]
    #[arg(long)]
    pub qf_learning_rate: Option<f64>,
    /// [ddpg.policy_learning_rate]
    #[arg(long)]
    pub policy_learning_rate: Option<f64>,
    /// [ddpg.qf_weight_decay]
    #[arg(long)]
    pub qf_weight_decay: Option<f64>,
    /// [ddpg.policy_weight_decay]
    #[arg(long)]
    pub policy_weight_decay: Option<f64>,
    /// [ddpg.n_updates_per_sample]
    #[arg(long)]
    pub n_updates_per_sample: Option<usize>,
    /// [ddpg.scale_reward]
    #[arg(long)]
    pub scale_reward: Option<f64>,
    /// [ddpg.grad_clip_norm]
    #[arg(long)]
    pub grad_clip_norm: Option<f64>,
    /// on | off [ddpg.ou_noise]
    #[arg(long)]
    pub ou: Option<String>,
    /// [ddpg.ou.theta]
    #[arg(long)]
    pub ou_theta: Option<f64>,
    /// [ddpg.ou.sigma]
    #[arg(long)]
    pub ou_sigma: Option<f64>,
    /// [ddpg.ou.mu]
    #[arg(long)]
    pub ou_mu: Option<f64>,
    /// [ddpg.ou.dt]
    #[arg(long)]
    pub ou_dt: Option<f64>,
    /// Evaluation steps per epoch (0 = none) [ddpg.eval_samples]
    #[arg(long)]
    pub eval_samples: Option<usize>,
    /// Evaluate after every k-th epoch (0 = none of these) [evaluation.every]
    #[arg(long)]
    pub eval_every: Option<usize>,
    /// Also evaluate after each of the last m epochs [evaluation.last]
    #[arg(long)]
    pub eval_last: Option<usize>,
    /// Whole episodes per evaluation (0 = until --eval-steps) [evaluation.episodes]
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Whole episodes until at least this many steps per evaluation [evaluation.steps]
    #[arg(long)]
    pub eval_steps: Option<usize>,

    /// TRPO mean-network hidden sizes [trpo.hidden_sizes]
    #[arg(long, value_name = "W,W,…", value_delimiter = ',')]
    pub trpo_hidden_sizes: Option<Vec<usize>>,
    /// TRPO steps per iteration [trpo.batch_size]
    #[arg(long)]
    pub trpo_batch_size: Option<usize>,
    /// GAE λ [trpo.gae_lambda]
    #[arg(long)]
    pub gae_lambda: Option<f64>,
    /// Max mean KL δ [trpo.step_size]
    #[arg(long)]
    pub step_size: Option<f64>,
    /// [trpo.cg_iters]
    #[arg(long)]
    pub cg_iters: Option<usize>,
    /// CG damping [trpo.reg_coeff]
    #[arg(long)]
    pub reg_coeff: Option<f64>,
    /// [trpo.backtrack_ratio]
    #[arg(long)]
    pub backtrack_ratio: Option<f64>,
    /// [trpo.max_backtracks]
    #[arg(long)]
    pub max_backtracks: Option<usize>,
    /// [trpo.init_std]
    #[arg(long)]
    pub init_std: Option<f64>,
    /// true | false [trpo.center_adv]
    #[arg(long)]
    pub center_adv: Option<bool>,
}

fn overrides(a: &Args) -> Result<Vec<(&'static str, Value)>> {
    let mut o: Vec<(&'static str, Value)> = Vec::new();
    macro_rules! put {
        ($field:expr, $key:expr) => {
            if let Some(v) = &$field {
                o.push(($key, json!(v)));
            }
        };
    }
    put!(a.algo, "algo");
    put!(a.env, "env");
    put!(a.epochs, "epochs");
    put!(a.keep, "keep");
    put!(a.dropout_at, "dropout_at");
    put!(a.masks, "masks");
    put!(a.host, "host");
    put!(a.hw, "hw");
    if a.per_episode_masks {
        o.push(("per_episode_masks", json!(true)));
    }
    put!(a.requantize_every, "requantize_every");
    put!(a.checkpoint_every, "checkpoint_every");
    if let Some(s) = &a.policy_hidden_sizes {
        o.push(("ddpg.policy_hidden_sizes", json!(s)));
    }
    if let Some(s) = &a.qf_hidden_sizes {
        o.push(("ddpg.qf_hidden_sizes", json!(s)));
    }
    put!(a.batch_size, "ddpg.batch_size");
    put!(a.epoch_length, "ddpg.epoch_length");
    put!(a.min_pool_size, "ddpg.min_pool_size");
    put!(a.replay_pool_size, "ddpg.replay_pool_size");
    put!(a.discount, "ddpg.discount");
    put!(a.discount, "trpo.discount");
    put!(a.soft_target_tau, "ddpg.soft_target_tau");
    put!(a.qf_learning_rate, "ddpg.qf_learning_rate");
    put!(a.policy_learning_rate, "ddpg.policy_learning_rate");
    put!(a.qf_weight_decay, "ddpg.qf_weight_decay");
    put!(a.policy_weight_decay, "ddpg.policy_weight_decay");
    put!(a.n_updates_per_sample, "ddpg.n_updates_per_sample");
    put!(a.scale_reward, "ddpg.scale_reward");
    put!(a.grad_clip_norm, "ddpg.grad_clip_norm");
    if let Some(s) = &a.ou {
        let on = match s.as_str() {
            "on" => true,
            "off" => false,
            _ => return Err(Error::bad_input(format!("--ou `{s}`: valid: on, off"))),
        };
        o.push(("ddpg.ou_noise", json!(on)));
    }
    put!(a.ou_theta, "ddpg.ou.theta");
    put!(a.ou_sigma, "ddpg.ou.sigma");
    put!(a.ou_mu, "ddpg.ou.mu");
    put!(a.ou_dt, "ddpg.ou.dt");
    put!(a.eval_samples, "ddpg.eval_samples");
    put!(a.eval_every, "evaluation.every");
    put!(a.eval_last, "evaluation.last");
    put!(a.eval_episodes, "evaluation.episodes");
    put!(a.eval_steps, "evaluation.steps");
    if let Some(s) = &a.trpo_hidden_sizes {
        o.push(("trpo.hidden_sizes", json!(s)));
    }
    put!(a.trpo_batch_size, "trpo.batch_size");
    put!(a.gae_lambda, "trpo.gae_lambda");
    put!(a.step_size, "trpo.step_size");
    put!(a.cg_iters, "trpo.cg_iters");
    put!(a.reg_coeff, "trpo.reg_coeff");
    put!(a.backtrack_ratio, "trpo.backtrack_ratio");
    put!(a.max_backtracks, "trpo.max_backtracks");
    put!(a.init_std, "trpo.init_std");
    put!(a.center_adv, "trpo.center_adv");
    Ok(o)
}

pub fn run(a: &Args) -> Result<()> {
    if a.jobs == 0 {
        return Err(Error::out_of_range("--jobs", 0, ">= 1"));
    }
    if !a.compare.is_empty() {
        return compare(a);
    }
    if let Some(dir) = &a.resume {
        // A multi-seed folder holds seed-S sub-folders.
        let subs = train::folders::seed_folders(dir)?;
        if dir.join("config.json").exists() || subs.is_empty() {
            let rep = Reporter::auto("", a.plain);
            let s = train::resume(dir, &rep)?;
            println!(
                "{}: {} epochs, {} env steps, final AverageReturn {:.3}",
                dir.display(),
                s.epochs,
                s.env_steps,
                s.final_return
            );
            return Ok(());
        }
        let runs: Vec<(TrainConfig, PathBuf, bool)> = subs
            .into_iter()
            .map(|p| (TrainConfig::default(), p, true))
            .collect();
        let dirs: Vec<PathBuf> = runs.iter().map(|r| r.1.clone()).collect();
        return report(train::run_many(runs, a.jobs, a.plain), &dirs);
    }
    let out = a.out.clone().expect("clap requires --out");
    let text = match &a.config {
        Some(p) => Some((
            std::fs::read_to_string(p).map_err(|e| Error::io_read(p, e))?,
            p.display().to_string(),
        )),
        None => None,
    };
    let ov = overrides(a)?;
    let seed_list = match &a.seed {
        Some(s) => s.clone(),
        None => vec![TrainConfig::resolve(text.as_ref().map(|(t, n)| (t.as_str(), n.as_str())), &ov)?.seed],
    };
    let mut runs = Vec::new();
    for &s in &seed_list {
        let mut ov = ov.clone();
        ov.push(("seed", json!(s)));
        let cfg = TrainConfig::resolve(text.as_ref().map(|(t, n)| (t.as_str(), n.as_str())), &ov)?;
        let dir = train::folders::seed_folder(&out, s, seed_list.len());
        runs.push((cfg, dir, false));
    }
    if runs.len() == 1 {
        let (cfg, dir, _) = runs.pop().unwrap();
        let rep = Reporter::auto("", a.plain);
        let s = train::start(&cfg, &dir, &rep)?;
        println!(
            "{}: {} epochs, {} env steps, final AverageReturn {:.3}",
            dir.display(),
            s.epochs,
            s.env_steps,
            s.final_return
        );
        return Ok(());
    }
    let dirs: Vec<PathBuf> = runs.iter().map(|r| r.1.clone()).collect();
    report(train::run_many(runs, a.jobs, a.plain), &dirs)
}

fn report(results: Vec<Result<train::RunSummary>>, dirs: &[PathBuf]) -> Result<()> {
    let mut first_err = None;
    for (r, out) in results.into_iter().zip(dirs) {
        match r {
            Ok(s) => println!(
                "{}: {} epochs, {} env steps, final AverageReturn {:.3}",
                out.display(),
                s.epochs,
                s.env_steps,
                s.final_return
            ),
            Err(e) => {
                eprintln!("error: {e}");
                first_err.get_or_insert(e);
            }
        }
    }
    match first_err {
        Some(e) => Err(Error {
            kind: e.kind,
            message: "one or more runs failed (see above)".into(),
        }),
        None => Ok(()),
    }
}

fn compare(a: &Args) -> Result<()> {
    use crate::sweep::report::{self, Setting};
    let mut groups = Vec::new();
    for c in &a.compare {
        let (label, dir) = c
            .split_once('=')
            .ok_or_else(|| Error::bad_input(format!("--compare `{c}`: expected LABEL=DIR")))?;
        let mut runs: Vec<PathBuf> = Vec::new();
        for d in dir.split(',') {
            let dir = PathBuf::from(d);
            let found = train::folders::run_folders(&dir)?;
            if found.is_empty() {
                return Err(Error::bad_input(format!(
                    "--compare {label}: {} holds no progress.csv",
                    dir.display()
                )));
            }
            runs.extend(found);
        }
        groups.push(Setting {
            label: label.to_string(),
            runs,
            unfinished: 0,
        });
    }
    // The first setting is the control of the tests.
    let r = report::analyze(&groups, Some(0), &a.column, a.last.max(1))?;
    print!("{}", r.markdown());
    if let Some(p) = &a.svg {
        let y = format!("{} (mean, 95% band over seeds)", a.column);
        let svg = report::curves_svg(&r.curves, &a.column, &y, false)?;
        crate::report::write_atomic(p, svg.as_bytes())?;
    }
    Ok(())
}
