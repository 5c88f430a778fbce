//! The `psoc host run` workload: N forward passes of a quantized actor on the host, with
//! masks from the ideal source (free, the learner's view) or from the architecture's own
//! mask generator (the coprocessor, or the host's software RNG for kind `software`), and a
//! report of cycles, time, energy by ledger entry, stall fraction and saturations.
//!
//! The network is rllab's DDPG actor shape (ReLU hidden layers, HeUniform; tanh output,
//! U(±3e-3)) initialised from the seed; each forward pass gets a fresh observation with
//! components U(−1, 1) from the seed (a stand-in for a normalised MuJoCo observation).
//! With hardware masks, each forward pass first takes its mask bits from the
//! [`Hardware`] source (stalling while the FIFO is empty), then hands it its compute cycles
//! ([`MaskSource::host_compute`]) while the coprocessor keeps running; the report's ledger
//! holds both sides.

use super::{FixedMlp, FormatChoice, ForwardCost, HostScratch, Saturations};
use crate::chip::ledger::Ledger;
use crate::error::{Error, Result};
use crate::hw::{HwModel, KeepP};
use crate::mask::{Hardware, Ideal, MaskSource, MaskVec, StreamId};
use crate::nn::{Dropout, Mlp, MlpSpec, init::unit_f64, position_name};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

/// Largest layer width accepted from the command line (bounds every allocation).
pub const MAX_WIDTH: usize = 4096;
/// Largest number of layers (input and output included).
pub const MAX_LAYERS: usize = 16;
/// Largest number of forward passes of one run.
pub const MAX_FORWARDS: u64 = 1_000_000_000;

/// Where the masks come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MaskMode {
    /// The ideal Bernoulli source: exact p, no cost.
    Ideal,
    /// The architecture's generator through the host's "take n bits" interface.
    Hw,
    /// The architecture's host making the bits in software at the architecture's keep p
    /// (the baseline β of eq. 4).
    Software,
}

/// Configuration of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Widths input, hidden…, output; at least two entries, each in [1, 4096].
    pub layers: Vec<usize>,
    /// Keep probability p.
    pub keep: KeepP,
    /// Dropout positions (0 = input, k = hiddenk).
    pub dropout_at: Vec<usize>,
    /// Forward passes to run.
    pub forwards: u64,
    pub masks: MaskMode,
    /// Seeds the network, the observations and the mask bits.
    pub seed: u64,
}

/// The result of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Architecture name.
    pub hw: String,
    pub layers: Vec<usize>,
    pub keep: f64,
    pub dropout_at: Vec<String>,
    pub masks: MaskMode,
    pub seed: u64,
    pub forwards: u64,
    /// Q format (fraction bits of the input words) and the tanh units' guaranteed maximum
    /// error.
    pub word_bits: u32,
    pub frac_bits: u32,
    pub acc_bits: u32,
    pub tanh_max_error: f64,
    /// Every layer's fraction bits (`auto` mode: calibrated on inputs of the workload's own
    /// distribution, drawn from a separate stream).
    pub formats: FormatChoice,
    /// Cost of one forward pass (host side only).
    pub per_forward: ForwardCost,
    pub mask_bits_consumed: u64,
    pub saturations: Saturations,
    /// Host cycles of the whole run (compute, stalls, bus waits, software RNG).
    pub host_cycles: u64,
    pub time_s: f64,
    pub energy_j: f64,
    pub epp_js: f64,
    pub stall_fraction: f64,
    pub time_per_forward_s: f64,
    pub energy_per_forward_j: f64,
    /// Mean of the first output over the run (a checksum of the arithmetic).
    pub mean_output0: f64,
    pub ledger: Ledger,
}

/// Check a configuration's ranges (messages name the option).
pub fn validate(cfg: &RunConfig) -> Result<()> {
    if cfg.layers.len() < 2 || cfg.layers.len() > MAX_LAYERS {
        return Err(Error::in_field(
            "layers",
            format!(
                "{} widths given; valid: 2 to {MAX_LAYERS} (input, hidden…, output)",
                cfg.layers.len()
            ),
        ));
    }
    if let Some(w) = cfg.layers.iter().find(|&&w| w == 0 || w > MAX_WIDTH) {
        return Err(Error::out_of_range(
            "layers",
            w,
            &format!("widths in [1, {MAX_WIDTH}]"),
        ));
    }
    if !(1..=MAX_FORWARDS).contains(&cfg.forwards) {
        return Err(Error::out_of_range(
            "forwards",
            cfg.forwards,
            &format!("[1, {MAX_FORWARDS}]"),
        ));
    }
    Ok(())
}

/// Run the workload on `model`.
pub fn run(model: &HwModel, cfg: &RunConfig) -> Result<RunReport> {
    validate(cfg)?;
    let n = cfg.layers.len();
    let spec = MlpSpec::ddpg_actor(cfg.layers[0], &cfg.layers[1..n - 1], cfg.layers[n - 1]);
    let net = Mlp::new(&spec, cfg.seed)?;
    let dropout = if cfg.dropout_at.is_empty() {
        None
    } else {
        Some(Dropout::new(cfg.keep, &cfg.dropout_at)?)
    };
    // Calibration inputs: the workload's distribution, from a stream of their own.
    let mut cal_rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed ^ 0x6361_6c69_6272_6174);
    let n_cal = model.host.fixed_point.calibration_samples as usize * cfg.layers[0];
    let calibration: Vec<f64> = (0..n_cal).map(|_| 2.0 * unit_f64(&mut cal_rng) - 1.0).collect();
    let fixed = FixedMlp::quantize(&net, &model.host, dropout.as_ref(), &calibration)?;
    let cost = *fixed.cost();
    let nbits = fixed.mask_bits();
    let mut masks = MaskVec::repeat(false, nbits);
    let mut obs_rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed ^ 0x6f62_7365_7276_6174);
    let mut x = vec![0.0; fixed.input_dim()];
    let mut out = vec![0.0; fixed.output_dim()];
    let mut scratch = HostScratch::default();
    let mut sat = fixed.new_saturations();
    let mut sum0 = 0.0;
    let host_period_s = 1.0 / model.host.clock_hz;

    // Ideal bits are free and timeless; the hardware source shares the host's time base, so
    // the forward pass's cycles go to it (its coprocessor refills meanwhile).
    let mut source: Box<dyn MaskSource> = match cfg.masks {
        MaskMode::Ideal => Box::new(Ideal::with_stream(
            cfg.keep,
            16,
            cfg.seed,
            StreamId { run: 0, index: 1 },
        )?),
        MaskMode::Hw => Box::new(Hardware::new(model, Some(cfg.keep), cfg.seed)?),
        MaskMode::Software => Box::new(Hardware::software_baseline(model, cfg.keep, cfg.seed)?),
    };
    let mut host_ledger = Ledger::new(host_period_s);
    for _ in 0..cfg.forwards {
        for v in x.iter_mut() {
            *v = 2.0 * unit_f64(&mut obs_rng) - 1.0;
        }
        if nbits > 0 {
            source.fill(&mut masks)?;
        }
        fixed.forward(
            &x,
            (nbits > 0).then_some(&masks[..]),
            &mut scratch,
            &mut out,
            &mut sat,
        )?;
        cost.post_datapath(&mut host_ledger);
        if !source.host_compute(cost.cycles)? {
            cost.post_cycles(&mut host_ledger);
        }
        sum0 += out[0];
    }
    let mut ledger = source
        .ledger()
        .cloned()
        .unwrap_or_else(|| Ledger::new(host_period_s));
    ledger.merge(&host_ledger);
    let f = cfg.forwards.max(1) as f64;
    Ok(RunReport {
        hw: model.name.clone(),
        layers: cfg.layers.clone(),
        keep: cfg.keep.get(),
        dropout_at: cfg.dropout_at.iter().map(|&k| position_name(k)).collect(),
        masks: cfg.masks,
        seed: cfg.seed,
        forwards: cfg.forwards,
        word_bits: fixed.format().word_bits,
        frac_bits: fixed.format().frac_bits,
        acc_bits: fixed.format().acc_bits,
        tanh_max_error: fixed.tanh_max_error(),
        formats: fixed.formats().clone(),
        per_forward: cost,
        mask_bits_consumed: nbits as u64 * cfg.forwards,
        saturations: sat,
        host_cycles: ledger.host_cycles,
        time_s: ledger.time_s(),
        energy_j: ledger.energy_j(),
        epp_js: ledger.epp_js(),
        stall_fraction: ledger.stall_fraction(),
        time_per_forward_s: ledger.time_s() / f,
        energy_per_forward_j: ledger.energy_j() / f,
        mean_output0: sum0 / f,
        ledger,
    })
}
