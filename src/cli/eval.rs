//! `psoc eval RUN_DIR`: replay a finished run's policy for whole episodes (dropout off, or on
//! with `--keep`), print the returns and write the qpos/qvel trajectory.

use clap::Args as ClapArgs;
use psoc::error::Result;
use psoc::report::{eng, pretty_json, render_table};
use psoc::train::eval::{EvalSettings, evaluate_policy, write_eval};
use psoc::train::policy::load_policy;
use std::path::PathBuf;

/// Evaluate a saved policy deterministically: no exploration noise; dropout off unless
/// `--keep` is given. Writes returns.csv, trajectory.json (qpos, qvel per step) and config.json.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// The run folder (config.json and policy.json, as `psoc train` leaves them).
    #[arg(value_name = "RUN_DIR")]
    pub run: PathBuf,
    /// Whole episodes to run. Range [1, 10000].
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Seed of episode 0's reset (episode i: seed + i) and of the masks.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Dropout on at this keep p (0, 1], at the run's positions, masks from the run's source.
    #[arg(long, value_name = "P")]
    pub keep: Option<psoc::hw::KeepP>,
    /// Output folder. Default RUN_DIR/eval.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON (without the trajectory).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Args) -> Result<()> {
    let policy = load_policy(&a.run)?;
    let settings = EvalSettings {
        episodes: a.episodes,
        seed: a.seed,
        keep: a.keep,
    };
    let ev = evaluate_policy(&policy, &settings)?;
    let out = a.out.clone().unwrap_or_else(|| a.run.join("eval"));
    write_eval(&out, &a.run, &ev)?;
    if a.json {
        let returns: Vec<f64> = ev.episodes.iter().map(|e| e.return_sum).collect();
        let steps: Vec<usize> = ev.episodes.iter().map(|e| e.steps).collect();
        let v = serde_json::json!({
            "env": ev.env, "settings": ev.settings, "masks": ev.masks, "mask_bits": ev.mask_bits,
            "returns": returns, "steps": steps, "mean_return": ev.mean_return(),
            "out": out.display().to_string(),
        });
        println!("{}", pretty_json(&v)?);
        return Ok(());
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
    println!(
        "{}: {} episodes of `{}`, {}\n",
        a.run.display(),
        ev.episodes.len(),
        ev.env,
        match a.keep {
            Some(k) => format!(
                "dropout on at keep {k} ({} masks, {} bits)",
                policy.cfg.masks, ev.mask_bits
            ),
            None => "dropout off".into(),
        }
    );
    print!(
        "{}",
        render_table(&["episode", "seed", "return", "steps", "end"], &rows)
    );
    println!(
        "\nmean return {:.3}; control step {}; written: {}/{{returns.csv, trajectory.json, config.json}}",
        ev.mean_return(),
        eng(ev.dt_s, "s"),
        out.display()
    );
    Ok(())
}
