//! `psoc epp synthetic | actor | bayesnet | rnn | pca | hyperenc | versus`: EPP of each
//! architecture against its software baseline (eq. 4 measured next to eq. 5 predicted) on one
//! of six workloads, each with its own flags; the reports are the library's (`psoc::epp`).

use clap::{Args as ClapArgs, Subcommand};
use psoc::epp::actor::{self, ActorWorkload};
use psoc::epp::actor_report::ActorReport;
use psoc::epp::apps::App;
use psoc::epp::apps_report::AppReport;
use psoc::epp::archs::load_architectures;
use psoc::epp::bayesnet::{DEFAULT_NODE_CYCLES, DEFAULT_SAMPLE_CYCLES};
use psoc::epp::bayesnet_report::{BayesnetReport, BayesnetSettings, NODE_CYCLE_SWEEP};
use psoc::epp::hyperenc::{Hyperenc, HyperencParams};
use psoc::epp::output::WorkloadReport;
use psoc::epp::pca::{Pca, PcaParams};
use psoc::epp::rnn::{Rnn, RnnParams};
use psoc::epp::synthetic::{self, Workload};
use psoc::epp::synthetic_report::{FluxSweepReport, FluxSweepSettings, SyntheticReport};
use psoc::epp::versus;
use psoc::error::Result;
use psoc::hw::KeepP;
use psoc::nn::DropoutAt;
use psoc::report::pretty_json;
use std::path::PathBuf;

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

#[derive(Debug, ClapArgs)]
pub struct SyntheticArgs {
    #[command(flatten)]
    pub common: Common,
    /// R: requests in the workload.
    #[arg(long, value_name = "R", default_value_t = synthetic::DEFAULT_REQUESTS)]
    pub requests: u64,
    /// B: mask bits per request.
    #[arg(long, value_name = "B", default_value_t = synthetic::DEFAULT_BITS)]
    pub bits: u64,
    /// H: deterministic host cycles before each request (with --sweep-flux, H is set by each
    /// flux).
    #[arg(long = "host-cycles", value_name = "H", default_value_t = synthetic::DEFAULT_HOST_CYCLES, conflicts_with = "sweep_flux")]
    pub host_cycles: u64,
    /// Keep probability (overrides the files' PCMOS operating points; LFSR and software
    /// default to 0.8). Range (0.5, 1).
    #[arg(long, value_name = "P")]
    pub keep: Option<KeepP>,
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

#[derive(Debug, ClapArgs)]
pub struct ActorArgs {
    #[command(flatten)]
    pub common: Common,
    /// Keep probability of the actor's dropout.
    #[arg(long, value_name = "P", default_value_t = actor::DEFAULT_KEEP, conflicts_with = "from_run")]
    pub keep: KeepP,
    /// Widths input, hidden…, output (by default Hopper-v5's DDPG actor).
    #[arg(
        long,
        value_name = "W,W,…",
        value_delimiter = ',',
        default_value = "11,32,32,3",
        conflicts_with = "from_run"
    )]
    pub layers: Vec<usize>,
    /// Dropout positions, `input`, `hidden1`, … or `none`.
    #[arg(
        long = "dropout-at",
        value_name = "POS,…",
        default_value = "input",
        conflicts_with = "from_run"
    )]
    pub dropout_at: DropoutAt,
    /// Forward passes per architecture.
    #[arg(long, value_name = "N", default_value_t = actor::DEFAULT_FORWARDS)]
    pub forwards: u64,
    /// Take the layers, dropout positions and keep p from a training run's config.json.
    #[arg(long = "from-run", value_name = "DIR")]
    pub from_run: Option<PathBuf>,
    /// Run at each of these keep probabilities and show how Γ, the energy per mask bit and
    /// the stall fraction move (P1,P2,…).
    #[arg(long = "sweep-keep", value_name = "P,P,…", value_delimiter = ',')]
    pub sweep_keep: Vec<KeepP>,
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

pub fn run(cmd: &WorkloadCmd) -> Result<()> {
    match cmd {
        WorkloadCmd::Synthetic(s) => {
            let archs = load_architectures(&s.common.hw)?;
            let (keep, seed) = (s.keep, s.common.seed);
            if s.sweep_flux {
                let settings = FluxSweepSettings {
                    requests: s.requests,
                    bits_per_request: s.bits,
                    flux_min: s.flux_min,
                    flux_max: s.flux_max,
                    per_decade: s.flux_per_decade,
                };
                return show(&s.common, &FluxSweepReport::measure(archs, settings, keep, seed)?);
            }
            let w = Workload {
                requests: s.requests,
                bits_per_request: s.bits,
                host_cycles_per_request: s.host_cycles,
            };
            show(&s.common, &SyntheticReport::measure(archs, w, keep, seed)?)
        }
        WorkloadCmd::Actor(s) => {
            let archs = load_architectures(&s.common.hw)?;
            let (forwards, seed) = (s.forwards, s.common.seed);
            let w = match &s.from_run {
                Some(dir) => psoc::train::sources::actor_workload_of_run(dir, forwards, seed)?,
                None => ActorWorkload::new(s.layers.clone(), &s.dropout_at, s.keep, forwards, seed)?,
            };
            show(&s.common, &ActorReport::measure(archs, w, &s.sweep_keep)?)
        }
        WorkloadCmd::Bayesnet(s) => {
            let archs = load_architectures(&s.common.hw)?;
            let settings = BayesnetSettings {
                net_path: s.net.clone(),
                samples: s.samples,
                sample_cycles: s.sample_cycles,
                node_cycles: match s.sweep_flux {
                    true => NODE_CYCLE_SWEEP.to_vec(),
                    false => vec![s.node_cycles],
                },
                seed: s.common.seed,
            };
            show(&s.common, &BayesnetReport::measure(archs, settings)?)
        }
        WorkloadCmd::Rnn(s) => app::<Rnn>(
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
        WorkloadCmd::Pca(s) => app::<Pca>(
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
        WorkloadCmd::Hyperenc(s) => app::<Hyperenc>(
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
        WorkloadCmd::Versus(s) => {
            let r = versus::VersusReport::measure_files(s.hw.as_deref(), &s.against, &s.fluxes, s.seed)?;
            for n in &r.notes {
                eprintln!("note: {n}");
            }
            match s.json {
                true => println!("{}", pretty_json(&r.json())?),
                false => print!("{}", r.text()),
            }
            if let Some(out) = &s.out {
                r.write(out)?;
                eprintln!("wrote {}", out.display());
            }
            Ok(())
        }
    }
}

/// Print a report's notes and the report (text or JSON), write its files, and say where.
fn show(c: &Common, r: &dyn WorkloadReport) -> Result<()> {
    for n in r.notes() {
        eprintln!("note: {n}");
    }
    print!("{}", psoc::epp::output::shown(r, c.json, c.out.as_deref())?);
    Ok(())
}

/// One of the PSOC papers' applications: its settings checked before any file is read.
fn app<A: App>(c: &Common, params: A::Params, sweep: bool) -> Result<()> {
    A::validate(&params)?;
    show(
        c,
        &AppReport::<A>::measure(load_architectures(&c.hw)?, params, sweep, c.seed)?,
    )
}
