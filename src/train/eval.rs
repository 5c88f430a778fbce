//! Replaying a finished run's policy (`psoc eval`): whole episodes of the float actor, without
//! exploration noise, dropout off — or on, at a keep p given, with masks from the run's own
//! kind of source — and the states it visits (MuJoCo's qpos and qvel at every step), which a
//! renderer can replay frame by frame.
//!
//! Episode i is reset with seed `seed + i`, so each episode can be replayed alone; with
//! dropout on, the masks come from one stream seeded by `seed`, one fresh mask per step.

use super::policy::RunPolicy;
use super::sources::{build_source, plan_for};
use crate::env::make_task;
use crate::error::{Error, Result};
use crate::hw::KeepP;
use crate::mask::MaskSource;
use crate::nn::{Dropout, Masks, Tape};
use crate::rl::ddpg::scale_action;
use serde::Serialize;
use std::path::Path;

/// Most episodes one evaluation runs (a bound on the trajectory kept in memory: at most
/// 10⁴ × the task's 1000-step limit).
pub const MAX_EPISODES: usize = 10_000;

/// What an evaluation runs.
#[derive(Debug, Clone, Serialize)]
pub struct EvalSettings {
    /// Whole episodes, [1, [`MAX_EPISODES`]].
    pub episodes: usize,
    /// Seed of the first episode's reset (episode i: seed + i) and of the masks.
    pub seed: u64,
    /// Dropout on at this keep p, at the run's positions, with the run's mask source; `None`:
    /// dropout off (the deterministic policy, as a run's own evaluation).
    pub keep: Option<KeepP>,
}

/// One episode: its return and the states it went through.
#[derive(Debug, Clone, Serialize)]
pub struct Episode {
    /// The seed its reset took.
    pub seed: u64,
    /// Undiscounted return (the task's reward units).
    pub return_sum: f64,
    /// Steps taken.
    pub steps: usize,
    /// Whether it ended by termination (the task's failure) rather than the time limit.
    pub terminated: bool,
    /// MuJoCo's generalised positions after the reset and after every step (steps + 1 rows;
    /// m and rad, as the model's joints define).
    pub qpos: Vec<Vec<f64>>,
    /// Generalised velocities, the same rows (m/s, rad/s).
    pub qvel: Vec<Vec<f64>>,
}

/// The result of an evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct PolicyEval {
    pub env: String,
    /// The environment's control step, s (one row of the trajectory per step).
    pub dt_s: f64,
    pub settings: EvalSettings,
    /// The mask source's spec when dropout was on.
    pub masks: Option<String>,
    /// Mask bits drawn in all.
    pub mask_bits: u64,
    pub episodes: Vec<Episode>,
}

impl PolicyEval {
    /// Mean return over the episodes.
    pub fn mean_return(&self) -> f64 {
        self.episodes.iter().map(|e| e.return_sum).sum::<f64>() / self.episodes.len() as f64
    }
}

/// Run `settings.episodes` whole episodes of `policy`'s actor on its run's environment.
pub fn evaluate_policy(policy: &RunPolicy, settings: &EvalSettings) -> Result<PolicyEval> {
    if !(1..=MAX_EPISODES).contains(&settings.episodes) {
        return Err(Error::out_of_range(
            "episodes",
            settings.episodes,
            &format!("[1, {MAX_EPISODES}]"),
        ));
    }
    let mut net = policy.net.clone();
    let mut source: Option<Box<dyn MaskSource>> = None;
    match settings.keep {
        None => net.set_dropout(None)?,
        Some(keep) => {
            if policy.positions.is_empty() {
                return Err(Error::in_field(
                    "keep",
                    format!(
                        "{keep}: {}: field `dropout_at` = `{}`: the run's actor has no dropout positions; valid: --keep only for a run trained with dropout_at naming input or hidden layers",
                        policy.dir.join("config.json").display(),
                        policy.cfg.dropout_at
                    ),
                ));
            }
            let mut cfg = policy.cfg.clone();
            cfg.keep = keep;
            let plan = plan_for(&cfg, &policy.cfg.masks)?;
            source = Some(build_source(&plan, keep, settings.seed)?);
            net.set_dropout(Some(Dropout::new(keep, &policy.positions)?))?;
        }
    }
    let mut env = make_task(&policy.cfg.env)?;
    let (lo, hi) = {
        let (l, h) = env.action_bounds();
        (l.to_vec(), h.to_vec())
    };
    let mut tape = Tape::new();
    let mut clipped = vec![0.0; env.action_dim()];
    let mut a = clipped.clone();
    let mut episodes = Vec::with_capacity(settings.episodes);
    let mut mask_bits = 0u64;
    for i in 0..settings.episodes as u64 {
        let seed = settings.seed.wrapping_add(i);
        let (mut obs, _) = env.reset(Some(seed));
        let mut ep = Episode {
            seed,
            return_sum: 0.0,
            steps: 0,
            terminated: false,
            qpos: vec![env.qpos().to_vec()],
            qvel: vec![env.qvel().to_vec()],
        };
        loop {
            let masks = match source.as_deref_mut() {
                Some(s) => {
                    mask_bits += net.mask_bits_per_sample() as u64;
                    Masks::Draw(s)
                }
                None => Masks::Off,
            };
            net.forward(&obs, &[], 1, masks, &mut tape)?;
            // TRPO's mean is unbounded: clip it as the run's own evaluation does.
            for (c, &m) in clipped.iter_mut().zip(tape.output()) {
                *c = m.clamp(-1.0, 1.0);
            }
            scale_action(&clipped, &lo, &hi, &mut a);
            let s = env.step(&a)?;
            ep.return_sum += s.reward;
            ep.steps += 1;
            ep.qpos.push(env.qpos().to_vec());
            ep.qvel.push(env.qvel().to_vec());
            if s.terminated || s.truncated {
                ep.terminated = s.terminated;
                break;
            }
            obs = s.obs;
        }
        episodes.push(ep);
    }
    Ok(PolicyEval {
        env: policy.cfg.env.to_string(),
        dt_s: env.dt(),
        settings: settings.clone(),
        masks: settings.keep.map(|_| policy.cfg.masks.to_string()),
        mask_bits,
        episodes,
    })
}

/// Write `returns.csv` (one row per episode), `trajectory.json` (the whole [`PolicyEval`]) and
/// `config.json` (what ran: the run folder, its policy's SHA-256, the settings) into `out`,
/// each atomically.
pub fn write_eval(out: &std::path::Path, run_dir: &std::path::Path, eval: &PolicyEval) -> Result<()> {
    use crate::report::{self, csv_line, csv_num};
    let mut csv = csv_line(&["episode", "seed", "return", "steps", "terminated"]);
    for (i, e) in eval.episodes.iter().enumerate() {
        csv += &csv_line(&[
            i.to_string(),
            e.seed.to_string(),
            csv_num(Some(e.return_sum)),
            e.steps.to_string(),
            e.terminated.to_string(),
        ]);
    }
    report::write_atomic(&out.join("returns.csv"), csv.as_bytes())?;
    report::write_json(&out.join("trajectory.json"), eval)?;
    let policy = run_dir.join("policy.json");
    let bytes = std::fs::read(&policy).map_err(|e| Error::io_read(&policy, e))?;
    let config = serde_json::json!({
        "program": "psoc",
        "version": env!("CARGO_PKG_VERSION"),
        "command": "eval",
        "run": run_dir.display().to_string(),
        "policy_sha256": report::sha256_hex(&bytes),
        "env": eval.env,
        "settings": eval.settings,
        "masks": eval.masks,
    });
    report::write_json(&out.join("config.json"), &config)
}

/// `psoc eval`: the policy of the run in `run_dir` evaluated with `settings`, its files written
/// into `out` (default `RUN_DIR/eval`); the summary as JSON (without the trajectory) or the
/// episodes as a table.
pub fn evaluate_run(
    run_dir: &Path,
    settings: &EvalSettings,
    out: Option<&Path>,
    json: bool,
) -> Result<String> {
    use crate::report::{eng, pretty_json, render_table};
    let policy = super::policy::load_policy(run_dir)?;
    let ev = evaluate_policy(&policy, settings)?;
    let out = out.map_or_else(|| run_dir.join("eval"), Path::to_path_buf);
    write_eval(&out, run_dir, &ev)?;
    if json {
        let returns: Vec<f64> = ev.episodes.iter().map(|e| e.return_sum).collect();
        let steps: Vec<usize> = ev.episodes.iter().map(|e| e.steps).collect();
        let v = serde_json::json!({
            "env": ev.env, "settings": ev.settings, "masks": ev.masks, "mask_bits": ev.mask_bits,
            "returns": returns, "steps": steps, "mean_return": ev.mean_return(),
            "out": out.display().to_string(),
        });
        return Ok(pretty_json(&v)? + "\n");
    }
    let rows: Vec<Vec<String>> = ev
        .episodes
        .iter()
        .enumerate()
        .map(|(i, e)| {
            vec![
                i.to_string(),
                e.seed.to_string(),
                format!("{:.3}", e.return_sum),
                e.steps.to_string(),
                if e.terminated { "terminated" } else { "time limit" }.into(),
            ]
        })
        .collect();
    let dropout = match settings.keep {
        Some(k) => format!(
            "dropout on at keep {k} ({} masks, {} bits)",
            policy.cfg.masks, ev.mask_bits
        ),
        None => "dropout off".into(),
    };
    Ok(format!(
        "{}: {} episodes of `{}`, {dropout}\n\n{}\nmean return {:.3}; control step {}; written: {}/{{returns.csv, trajectory.json, config.json}}\n",
        run_dir.display(),
        ev.episodes.len(),
        ev.env,
        render_table(&["episode", "seed", "return", "steps", "end"], &rows),
        ev.mean_return(),
        eng(ev.dt_s, "s"),
        out.display()
    ))
}
