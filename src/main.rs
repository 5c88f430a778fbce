//! The `psoc` command: parses arguments and hands them to the library.

use clap::{CommandFactory, Parser, Subcommand};

mod cli;

#[derive(Debug, Parser)]
#[command(
    name = "psoc",
    version,
    about = "Cycle-level simulator of a PCMOS dropout-mask coprocessor and its host"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Validate and inspect hardware parameter files.
    #[command(subcommand)]
    Hw(cli::hw::HwCmd),
    /// Run the MuJoCo environments (Hopper-v5, HalfCheetah-v5): `psoc env rollout`.
    #[command(subcommand)]
    Env(cli::env::EnvCmd),
    /// Run the cycle-level coprocessor against a synthetic host demand; print its ledger.
    Simulate(cli::simulate::Args),
    /// EPP of each architecture vs its software baseline (eq. 4 and eq. 5): `synthetic`, `actor`, `bayesnet`, `rnn`, `pca`, `hyperenc`, `versus`.
    #[command(subcommand)]
    Epp(cli::epp::WorkloadCmd),
    /// Record, dump and analyse mask bitstreams (`record`, `dump`, `analyze`, `calibrate`, `power`).
    #[command(subcommand)]
    Masks(cli::masks::MasksCmd),
    /// Run the host's fixed-point MLP engine: `psoc host run` (cycles, energy, saturations).
    #[command(subcommand)]
    Host(cli::host::HostCmd),
    /// Train DDPG or TRPO with dropout masks from ideal, hardware or recorded sources.
    Train(Box<cli::train::Args>),
    /// Replay a finished run's policy: returns and the qpos/qvel trajectory (`psoc eval RUN_DIR`).
    Eval(cli::eval::Args),
    /// Exploration signature of mask sources on a trained policy (Δa variance, autocorrelation).
    Explore(cli::explore::Args),
    /// Grids of training runs: plan, run (here or as a Slurm array), status, report.
    #[command(subcommand)]
    Sweep(cli::sweep::Cmd),
    /// The whole story on the shipped architectures, as one report (`make run`).
    Demo(cli::demo::Args),
    /// The model against the PCMOS literature: each published quantity PASS, FAIL, CALIBRATED or NOT MODELLED.
    Validate(cli::validate::Args),
}

fn main() {
    let cli = Cli::parse();
    let res = match &cli.cmd {
        Cmd::Hw(a) => cli::hw::run(a),
        Cmd::Env(a) => cli::env::run(a),
        Cmd::Simulate(a) => cli::simulate::run(a),
        Cmd::Epp(a) => cli::epp::run(a),
        Cmd::Masks(a) => cli::masks::run(a),
        Cmd::Host(a) => cli::host::run(a),
        Cmd::Train(a) => cli::train::run(a),
        Cmd::Eval(a) => cli::eval::run(a),
        Cmd::Explore(a) => cli::explore::run(a),
        Cmd::Sweep(a) => cli::sweep::run(a),
        Cmd::Demo(a) => cli::demo::run(a),
        Cmd::Validate(a) => cli::validate::run(a),
    };
    if let Err(e) = res {
        let e = e.rename_field(|f| flag_of(f, &Cli::command()));
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}

/// The flag a library field is set with (`precision_bits` → `--precision-bits`), if some
/// subcommand has it: the library names fields, the command line its flags.
fn flag_of(field: &str, cmd: &clap::Command) -> Option<String> {
    let long = field.replace('_', "-");
    fn has(cmd: &clap::Command, long: &str) -> bool {
        cmd.get_arguments().any(|a| a.get_long() == Some(long)) || cmd.get_subcommands().any(|c| has(c, long))
    }
    has(cmd, &long).then(|| format!("--{long}"))
}
