//! `psoc epp synthetic | actor | bayesnet | rnn | pca | hyperenc`: EPP of each architecture
//! against its software baseline (eq. 4 measured next to eq. 5 predicted) on one of six
//! workloads, each with its own flags. The reports are `epp::{synthetic_report, actor_report,
//! bayesnet_report}` and, for the PSOC papers' applications, `epp::apps_report`.

use clap::{Args as ClapArgs, Subcommand};
use psoc::epp::actor::{self, ActorWorkload};
use psoc::epp::actor_report::ActorReport;
use psoc::epp::apps::App;
use psoc::epp::apps_report::AppReport;
use psoc::epp::archs::{Architecture, load_architectures};
use psoc::epp::bayesnet::{DEFAULT_NODE_CYCLES, DEFAULT_SAMPLE_CYCLES};
use psoc::epp::bayesnet_report::{BayesnetReport, BayesnetSettings, NODE_CYCLE_SWEEP};
use psoc::epp::hyperenc::{Hyperenc, HyperencParams};
use psoc::epp::pca::{Pca, PcaParams};
use psoc::epp::rnn::{Rnn, RnnParams};
use psoc::epp::synthetic::{self, Workload};
use psoc::epp::synthetic_report::{FluxSweepReport, FluxSweepSettings, SyntheticReport};
use psoc::epp::versus;
use psoc::error::Result;
use psoc::hw::HwModel;
use psoc::report::pretty_json;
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
    /// A random neural network approximating a minimum vertex cover of a random graph, one
    /// switch per quantised firing probability.
    Rnn(RnnArgs),
    /// A probabilistic cellular automaton: Toom's noisy north-east-centre majority on a torus.
    Pca(PcaArgs),
    /// Hyper-encryption: a one-time pad read from a public random string at secret positions
    /// (PCMOS bits debiased by von Neumann pairs).
    Hyperenc(HyperencArgs),
    /// One architecture against its competitor (PCMOS against CMOS), whole system and
    /// coprocessor alone, on the synthetic workload and the three applications.
    Versus(VersusArgs),
}

/// `psoc epp versus`.
#[derive(Debug, ClapArgs)]
pub struct VersusArgs {
    /// The architecture (default: the embedded pcmos-sa1100 model).
    #[arg(long = "hw", value_name = "FILE")]
    pub hw: Option<PathBuf>,
    /// Its competitor: the gains are the competitor's EPP over the architecture's.
    #[arg(long, value_name = "FILE", default_value = "hw-models/cmos-prng.json")]
    pub against: PathBuf,
    /// Fluxes of the synthetic points, bits per host cycle, in [1e-6, 32].
    #[arg(long = "flux", value_name = "F,F,…", value_delimiter = ',', default_values_t = versus::DEFAULT_FLUXES)]
    pub fluxes: Vec<f64>,
    /// Seed of the mask bits (both architectures alike).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write versus.txt, versus.json, versus.csv, config.json and resolved/ into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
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
    pub keep: Option<psoc::hw::KeepP>,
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
    pub keep: Option<psoc::hw::KeepP>,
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
    #[arg(long = "sweep-keep", value_name = "P,P,…", value_delimiter = ',')]
    pub sweep_keep: Option<Vec<psoc::hw::KeepP>>,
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

/// `psoc epp rnn`. Its probabilities are the network's quantised firing probabilities, so it
/// takes no keep p.
#[derive(Debug, ClapArgs)]
pub struct RnnArgs {
    #[command(flatten)]
    pub common: Common,
    /// N: vertices of the random graph (neurons), 2 to 4096.
    #[arg(long, value_name = "N", default_value_t = RnnParams::default().neurons)]
    pub neurons: u64,
    /// D: mean degree (the graph has round(N·D/2) edges), 1 to min(64, N − 1).
    #[arg(long, value_name = "D", default_value_t = RnnParams::default().degree)]
    pub degree: u64,
    /// Restarts from the full cover, 1 to 10⁶ (restarts × neurons at most 2^28).
    #[arg(long, value_name = "R", default_value_t = RnnParams::default().restarts)]
    pub restarts: u64,
    /// Sweeps per restart at most, 1 to 10⁴.
    #[arg(long = "max-sweeps", value_name = "S", default_value_t = RnnParams::default().max_sweeps)]
    pub max_sweeps: u64,
    /// r: the neurons' firing rate in q = d / (r + d), (0, 1000].
    #[arg(long = "fire-rate", value_name = "R", default_value_t = RnnParams::default().fire_rate, allow_negative_numbers = true)]
    pub fire_rate: f64,
    /// L: quantisation levels of q (even, 2 to 64): at most L switches.
    #[arg(long, value_name = "L", default_value_t = RnnParams::default().levels)]
    pub levels: u64,
    /// Deterministic host cycles per neuron visited.
    #[arg(long = "neuron-cycles", value_name = "H", default_value_t = RnnParams::default().neuron_cycles)]
    pub neuron_cycles: u64,
    /// Deterministic host cycles per neighbour read (moves the flux).
    #[arg(long = "edge-cycles", value_name = "H", default_value_t = RnnParams::default().edge_cycles, conflicts_with = "sweep_flux")]
    pub edge_cycles: u64,
    /// Sweep --edge-cycles from 1 to 10⁴ (Γ against flux; writes rnn_gamma_vs_flux.svg).
    #[arg(long = "sweep-flux")]
    pub sweep_flux: bool,
}

/// `psoc epp pca`. Its one probability is the noise ε, so it takes no keep p.
#[derive(Debug, ClapArgs)]
pub struct PcaArgs {
    #[command(flatten)]
    pub common: Common,
    /// L: the torus is L × L cells, 4 to 1024 (L² × steps at most 2^28).
    #[arg(long, value_name = "L", default_value_t = PcaParams::default().size)]
    pub size: u64,
    /// Steps, 1 to 10⁵.
    #[arg(long, value_name = "T", default_value_t = PcaParams::default().steps)]
    pub steps: u64,
    /// ε: probability that a cell's majority is flipped, (0, 0.5).
    #[arg(long, value_name = "EPS", default_value_t = PcaParams::default().noise, allow_negative_numbers = true)]
    pub noise: f64,
    /// Deterministic host cycles per cell update (moves the flux).
    #[arg(long = "cell-cycles", value_name = "H", default_value_t = PcaParams::default().cell_cycles, conflicts_with = "sweep_flux")]
    pub cell_cycles: u64,
    /// Deterministic host cycles per step.
    #[arg(long = "step-cycles", value_name = "H", default_value_t = PcaParams::default().step_cycles)]
    pub step_cycles: u64,
    /// Sweep --cell-cycles from 1 to 10⁴ (Γ against flux; writes pca_gamma_vs_flux.svg).
    #[arg(long = "sweep-flux")]
    pub sweep_flux: bool,
}

/// `psoc epp hyperenc`. Its bits are fair (p = ½), so it takes no keep p.
#[derive(Debug, ClapArgs)]
pub struct HyperencArgs {
    #[command(flatten)]
    pub common: Common,
    /// M: plaintext bits, 1 to 2^24.
    #[arg(long = "message-bits", value_name = "M", default_value_t = HyperencParams::default().message_bits)]
    pub message_bits: u64,
    /// n: bits of the public random string, a power of two in 2^6 to 2^26.
    #[arg(long = "string-bits", value_name = "N", default_value_t = HyperencParams::default().string_bits)]
    pub string_bits: u64,
    /// k: key positions (taps) per pad bit, 1 to 256 (M × k at most 2^30).
    #[arg(long, value_name = "K", default_value_t = HyperencParams::default().taps)]
    pub taps: u64,
    /// Deterministic host cycles per tap per message bit (moves the flux).
    #[arg(long = "tap-cycles", value_name = "H", default_value_t = HyperencParams::default().tap_cycles, conflicts_with = "sweep_flux")]
    pub tap_cycles: u64,
    /// p of a PCMOS switch's raw bits, debiased by von Neumann pairs, (0.5, 1).
    #[arg(long = "raw-p", value_name = "P", default_value_t = HyperencParams::default().raw_p, allow_negative_numbers = true)]
    pub raw_p: f64,
    /// Host cycles per raw pair debiased (PCMOS), 0 to 1024.
    #[arg(long = "pair-cycles", value_name = "H", default_value_t = HyperencParams::default().pair_cycles)]
    pub pair_cycles: u64,
    /// Sweep --tap-cycles from 1 to 10⁴ (Γ against flux; writes hyperenc_gamma_vs_flux.svg).
    #[arg(long = "sweep-flux")]
    pub sweep_flux: bool,
}

pub fn run(a: &Args) -> Result<()> {
    match &a.workload {
        WorkloadCmd::Synthetic(s) => run_synthetic(s),
        WorkloadCmd::Actor(s) => run_actor(s),
        WorkloadCmd::Bayesnet(s) => run_bayesnet(s),
        WorkloadCmd::Rnn(s) => run_app::<Rnn>(
            &s.common,
            RnnParams {
                neurons: s.neurons,
                degree: s.degree,
                restarts: s.restarts,
                max_sweeps: s.max_sweeps,
                fire_rate: s.fire_rate,
                levels: s.levels,
                neuron_cycles: s.neuron_cycles,
                edge_cycles: s.edge_cycles,
            },
            s.sweep_flux,
        ),
        WorkloadCmd::Pca(s) => run_app::<Pca>(
            &s.common,
            PcaParams {
                size: s.size,
                steps: s.steps,
                noise: s.noise,
                cell_cycles: s.cell_cycles,
                step_cycles: s.step_cycles,
            },
            s.sweep_flux,
        ),
        WorkloadCmd::Versus(s) => run_versus(s),
        WorkloadCmd::Hyperenc(s) => run_app::<Hyperenc>(
            &s.common,
            HyperencParams {
                message_bits: s.message_bits,
                string_bits: s.string_bits,
                taps: s.taps,
                tap_cycles: s.tap_cycles,
                raw_p: s.raw_p,
                pair_cycles: s.pair_cycles,
            },
            s.sweep_flux,
        ),
    }
}

/// Print a report (text or JSON), write its files, and say where.
fn show<S: std::fmt::Display>(
    c: &Common,
    text: impl FnOnce() -> String,
    json: impl FnOnce() -> serde_json::Value,
    write: impl FnOnce(&Path) -> Result<S>,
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
        Some(dir) => psoc::train::sources::actor_workload_of_run(dir, forwards, seed)?,
        None => {
            let layers = a.layers.clone().unwrap_or_else(|| actor::DEFAULT_LAYERS.to_vec());
            let dropout_at = psoc::nn::parse_positions(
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
    let r = ActorReport::measure(
        archs,
        w,
        &a.sweep_keep.iter().flatten().copied().collect::<Vec<_>>(),
    )?;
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

/// One of the PSOC papers' applications: its settings checked before anything is built, then
/// the shared report.
fn run_app<A: App>(c: &Common, params: A::Params, sweep: bool) -> Result<()> {
    A::validate(&params)?;
    let archs = architectures(c)?;
    let r = AppReport::<A>::measure(archs, params, sweep, c.seed)?;
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    show(c, || r.text(), || r.json(), |o| r.write(o))
}

fn run_versus(a: &VersusArgs) -> Result<()> {
    let load = |f: Option<&Path>| -> Result<Architecture> {
        let (model, text, origin) = HwModel::load_or_default(f)?;
        Ok(Architecture { model, text, origin })
    };
    let (architecture, competitor) = (load(a.hw.as_deref())?, load(Some(&a.against))?);
    let r = versus::VersusReport::measure(architecture, competitor, &a.fluxes, a.seed)?;
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    if a.json {
        println!("{}", pretty_json(&r.json())?);
    } else {
        print!("{}", r.text());
    }
    if let Some(out) = &a.out {
        r.write(out)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}
