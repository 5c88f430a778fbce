//! `psoc epp synthetic | actor | bayesnet`: EPP of each architecture against its software
//! baseline (eq. 4 measured next to eq. 5 predicted) on one of three workloads, each with its
//! own flags. The reports are `epp::{synthetic_report, actor_report, bayesnet_report}`.

use crate::epp::actor::{self, ActorWorkload};
use crate::epp::actor_report::ActorReport;
use crate::epp::archs::{Architecture, load_architectures};
use crate::epp::bayesnet::{DEFAULT_NODE_CYCLES, DEFAULT_SAMPLE_CYCLES};
use crate::epp::bayesnet_report::{BayesnetReport, BayesnetSettings, NODE_CYCLE_SWEEP};
use crate::epp::synthetic::{self, Workload};
use crate::epp::synthetic_report::{FluxSweepReport, FluxSweepSettings, SyntheticReport};
use crate::error::Result;
use crate::report::pretty_json;
use clap::{Args as ClapArgs, Subcommand};
use std::path::{Path, PathBuf};

/// Measure each architecture's energy-performance product against the same host making its
/// mask bits in software, and compare Γ measured (eq. 4) with Γ predicted (eq. 5).
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub workload: WorkloadCmd,
}

/// The workloads.
#[derive(Debug, Subcommand)]
pub enum WorkloadCmd {
    /// R requests of B mask bits, each after H deterministic host cycles; `--sweep-flux` sweeps
    /// the flux F = B/H (Figure 5's analogue).
    Synthetic(SyntheticArgs),
    /// The dropout actor's forward passes on the fixed-point host; `--sweep-keep` moves p.
    Actor(ActorArgs),
    /// Inference by sampling a Bayesian network, one switch per distinct CPT probability.
    Bayesnet(BayesnetArgs),
}

/// Flags every workload takes.
#[derive(Debug, ClapArgs)]
pub struct Common {
    /// Hardware parameter file (repeatable); default: the embedded pcmos-sa1100 model.
    #[arg(long = "hw", value_name = "FILE")]
    pub hw: Vec<PathBuf>,
    /// Seed of the mask bits (architecture and baseline alike).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the results, config.json and resolved/NAME.json (each architecture's resolved
    /// view) into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the results as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// `psoc epp synthetic`.
#[derive(Debug, ClapArgs)]
pub struct SyntheticArgs {
    #[command(flatten)]
    pub common: Common,
    /// R: requests in the workload. Default 1000.
    #[arg(long, value_name = "R")]
    pub requests: Option<u64>,
    /// B: mask bits per request. Default 32.
    #[arg(long, value_name = "B")]
    pub bits: Option<u64>,
    /// H: deterministic host cycles before each request. Default 2000 (with --sweep-flux, H is
    /// set by each flux).
    #[arg(long = "host-cycles", value_name = "H", conflicts_with = "sweep_flux")]
    pub host_cycles: Option<u64>,
    /// Keep probability (overrides the files' PCMOS operating points; LFSR and software
    /// default to 0.8). Range (0.5, 1).
    #[arg(long, value_name = "P")]
    pub keep: Option<f64>,
    /// Sweep the flux F = B/H over log steps instead of one workload (writes
    /// gamma_vs_flux.csv/.json/.svg).
    #[arg(long = "sweep-flux")]
    pub sweep_flux: bool,
    /// Lowest flux of the sweep, bits per host cycle.
    #[arg(long = "flux-min", default_value_t = 1e-4, requires = "sweep_flux")]
    pub flux_min: f64,
    /// Highest flux of the sweep, bits per host cycle.
    #[arg(long = "flux-max", default_value_t = 1.0, requires = "sweep_flux")]
    pub flux_max: f64,
    /// Sweep points per decade of flux.
    #[arg(long = "flux-per-decade", default_value_t = 4, requires = "sweep_flux")]
    pub flux_per_decade: u32,
}

/// `psoc epp actor`.
#[derive(Debug, ClapArgs)]
pub struct ActorArgs {
    #[command(flatten)]
    pub common: Common,
    /// Keep probability of the actor's dropout. Default 0.8.
    #[arg(long, value_name = "P", conflicts_with = "from_run")]
    pub keep: Option<f64>,
    /// Widths input, hidden…, output. Default 11,32,32,3 (Hopper-v5's DDPG actor).
    #[arg(
        long,
        value_name = "W,W,…",
        value_delimiter = ',',
        conflicts_with = "from_run"
    )]
    pub layers: Option<Vec<usize>>,
    /// Dropout positions, `input`, `hidden1`, … or `none`. Default input.
    #[arg(long = "dropout-at", value_name = "POS,…", conflicts_with = "from_run")]
    pub dropout_at: Option<String>,
    /// Forward passes per architecture. Default 100000.
    #[arg(long, value_name = "N")]
    pub forwards: Option<u64>,
    /// Take the layers, dropout positions and keep p from a training run's config.json.
    #[arg(long = "from-run", value_name = "DIR")]
    pub from_run: Option<PathBuf>,
    /// Run at each of these keep probabilities and show how Γ, the energy per mask bit and
    /// the stall fraction move (P1,P2,…).
    #[arg(long = "sweep-keep", value_name = "P,P,…", value_delimiter = ',', value_parser = keep_rate)]
    pub sweep_keep: Option<Vec<f64>>,
}

/// `psoc epp bayesnet`. Its probabilities are the network's CPT entries, so it takes no keep p.
#[derive(Debug, ClapArgs)]
pub struct BayesnetArgs {
    #[command(flatten)]
    pub common: Common,
    /// The network file (psoc-bayesnet/1).
    #[arg(long, value_name = "FILE", default_value = "bayesnets/burglary.json")]
    pub net: PathBuf,
    /// Samples per architecture (and per point of a sweep).
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    pub samples: u64,
    /// Deterministic host cycles per node drawn.
    #[arg(long = "node-cycles", value_name = "H", default_value_t = DEFAULT_NODE_CYCLES, conflicts_with = "sweep_flux")]
    pub node_cycles: u64,
    /// Deterministic host cycles per sample.
    #[arg(long = "sample-cycles", value_name = "S", default_value_t = DEFAULT_SAMPLE_CYCLES)]
    pub sample_cycles: u64,
    /// Sweep the host cycles per node from 1 to 10⁴ (Γ against flux; writes
    /// bayesnet_gamma_vs_flux.svg).
    #[arg(long = "sweep-flux")]
    pub sweep_flux: bool,
}

/// One keep rate of `--sweep-keep`, in (0, 1].
fn keep_rate(t: &str) -> std::result::Result<f64, String> {
    let v: f64 = t
        .trim()
        .parse()
        .map_err(|_| format!("`{t}` is not a number; valid: P,P,… in (0, 1]"))?;
    if v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!("value {v} is out of range; valid: (0, 1]"))
    }
}

pub fn run(a: &Args) -> Result<()> {
    match &a.workload {
        WorkloadCmd::Synthetic(s) => run_synthetic(s),
        WorkloadCmd::Actor(s) => run_actor(s),
        WorkloadCmd::Bayesnet(s) => run_bayesnet(s),
    }
}

/// Print a report (text or JSON), write its files, and say where.
fn show(
    c: &Common,
    text: impl FnOnce() -> String,
    json: impl FnOnce() -> serde_json::Value,
    write: impl FnOnce(&Path) -> Result<&'static str>,
) -> Result<()> {
    if c.json {
        println!("{}", pretty_json(&json())?);
    } else {
        print!("{}", text());
    }
    if let Some(out) = &c.out {
        let names = write(out)?;
        if !c.json {
            println!("\nwritten: {}/{names}", out.display());
        }
    }
    Ok(())
}

fn architectures(c: &Common) -> Result<Vec<Architecture>> {
    load_architectures(&c.hw)
}

fn run_synthetic(a: &SyntheticArgs) -> Result<()> {
    let archs = architectures(&a.common)?;
    let requests = a.requests.unwrap_or(synthetic::DEFAULT_REQUESTS);
    let bits = a.bits.unwrap_or(synthetic::DEFAULT_BITS);
    let seed = a.common.seed;
    if a.sweep_flux {
        let settings = FluxSweepSettings {
            requests,
            bits_per_request: bits,
            flux_min: a.flux_min,
            flux_max: a.flux_max,
            per_decade: a.flux_per_decade,
        };
        let r = FluxSweepReport::measure(archs, settings, a.keep, seed)?;
        return show(&a.common, || r.text(), || r.json(), |o| r.write(o));
    }
    let w = Workload {
        requests,
        bits_per_request: bits,
        host_cycles_per_request: a.host_cycles.unwrap_or(synthetic::DEFAULT_HOST_CYCLES),
    };
    let r = SyntheticReport::measure(archs, w, a.keep, seed)?;
    show(&a.common, || r.text(), || r.json(), |o| r.write(o))
}

fn run_actor(a: &ActorArgs) -> Result<()> {
    let archs = architectures(&a.common)?;
    let forwards = a.forwards.unwrap_or(actor::DEFAULT_FORWARDS);
    let seed = a.common.seed;
    let w = match &a.from_run {
        Some(dir) => crate::train::sources::actor_workload_of_run(dir, forwards, seed)?,
        None => {
            let layers = a.layers.clone().unwrap_or_else(|| actor::DEFAULT_LAYERS.to_vec());
            let dropout_at = crate::nn::parse_positions(
                a.dropout_at.as_deref().unwrap_or("input"),
                layers.len().saturating_sub(2),
            )
            .map_err(|e| e.context("--dropout-at"))?;
            ActorWorkload {
                layers,
                dropout_at,
                keep: a.keep.unwrap_or(actor::DEFAULT_KEEP),
                forwards,
                seed,
            }
        }
    };
    let r = ActorReport::measure(archs, w, a.sweep_keep.as_deref().unwrap_or(&[]))?;
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    show(&a.common, || r.text(), || r.json(), |o| r.write(o))
}

fn run_bayesnet(a: &BayesnetArgs) -> Result<()> {
    let archs = architectures(&a.common)?;
    let settings = BayesnetSettings {
        net_path: a.net.clone(),
        samples: a.samples,
        sample_cycles: a.sample_cycles,
        node_cycles: if a.sweep_flux {
            NODE_CYCLE_SWEEP.to_vec()
        } else {
            vec![a.node_cycles]
        },
        seed: a.common.seed,
    };
    let r = BayesnetReport::measure(archs, settings)?;
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    show(&a.common, || r.text(), || r.json(), |o| r.write(o))
}
