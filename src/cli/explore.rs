//! `psoc explore RUN_DIR --masks SPEC …`: the exploration signature of mask sources on a
//! trained policy (`psoc::explore`, `docs/EXPLORATION.md`).

use std::path::PathBuf;
use std::time::Instant;

use clap::Args as ClapArgs;

use psoc::error::Result;
use psoc::explore::{self, DEFAULT_ALPHA, DEFAULT_PERMUTATIONS, DEFAULT_STEPS, Settings};

/// Measure how each mask source perturbs a trained actor's actions (Δa = masked − clean on the
/// clean policy's states), and test its variance and autocorrelation against ideal masks.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// A finished `psoc train` run folder (config.json and policy.json).
    pub run_dir: PathBuf,
    /// A mask source as `psoc train --masks` takes it: `ideal` (an independent second ideal
    /// stream), `hw:FILE`, `trace:FILE`. Repeat for several; each is compared with ideal masks.
    #[arg(long = "masks", value_name = "SPEC", required = true)]
    pub masks: Vec<psoc::mask::SourceSpec>,
    /// Steps N of the clean policy's state path, [100, 1000000].
    #[arg(long, default_value_t = DEFAULT_STEPS)]
    pub steps: usize,
    /// Seed of every stream (states, masks, swaps, OU).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Swaps B of each randomization test, [99, 100000].
    #[arg(long, default_value_t = DEFAULT_PERMUTATIONS)]
    pub permutations: usize,
    /// Family-wise level of each family of tests (Holm), (0, 0.5].
    #[arg(long, default_value_t = psoc::quality::Alpha::constant(DEFAULT_ALPHA))]
    pub alpha: psoc::quality::Alpha,
    /// Folder for explore.md, explore.csv, explore.json [default: RUN_DIR/exploration].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: &Args) -> Result<()> {
    let settings = Settings {
        steps: a.steps,
        seed: a.seed,
        permutations: a.permutations,
        alpha: a.alpha,
    };
    let t0 = Instant::now();
    let quiet = a.quiet;
    let ex = explore::explore(&a.run_dir, &a.masks, &settings, &mut |m| {
        if !quiet {
            eprintln!("explore: {m} ({:.1} s)", t0.elapsed().as_secs_f64());
        }
    })?;
    let out = a.out.clone().unwrap_or_else(|| a.run_dir.join("exploration"));
    explore::write(&ex, &out)?;
    print!("{}", explore::markdown_table(&ex));
    if !quiet {
        eprintln!(
            "written: {}/{{explore.md, explore.csv, explore.json}} in {:.1} s",
            out.display(),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
