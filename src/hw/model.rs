//! Hardware parameter files (`hw-models/*.json`, format `psoc-hw/1`).
//!
//! These are plain parameter structs, kept apart from the models that use them (gem5 style):
//! every field is in SI base units with the unit in its name, and is documented with its
//! valid range in `docs/hw-models.md`. Loading is two steps: serde turns the JSON into these
//! structs (unknown keys, wrong types and missing fields are errors naming the JSON path),
//! then [`HwModel::validate`] checks ranges and cross-field rules. Nothing is defaulted
//! silently where an energy number is concerned: every energy field is required.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format tag every file must carry.
pub const FORMAT: &str = "psoc-hw/1";

/// Largest lane count accepted; lanes are simulated one by one in exact mode, and an
/// untrusted file must not size an allocation beyond this.
pub const MAX_LANES: u32 = 4096;
/// Largest FIFO depth accepted (words).
pub const MAX_FIFO_DEPTH: u32 = 1 << 20;

/// The embedded default architecture, used when `--hw` is not given.
pub const DEFAULT_MODEL_JSON: &str = include_str!("../../hw-models/pcmos-sa1100.json");
/// File name of the embedded default, for messages and reports.
pub const DEFAULT_MODEL_NAME: &str = "hw-models/pcmos-sa1100.json (embedded)";

/// One architecture: a host, optionally a mask-generating coprocessor, and the bus between.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HwModel {
    /// Must be `"psoc-hw/1"`.
    pub format: String,
    /// Short identifier of the architecture (used in reports).
    pub name: String,
    /// Free text: what this architecture is and where its numbers come from.
    #[serde(default)]
    pub description: String,
    /// The host processor / MLP engine.
    pub host: HostParams,
    /// Where mask bits come from.
    pub mask_generator: MaskGenParams,
    /// The bus between coprocessor and host; required unless the generator is `software`.
    #[serde(default)]
    pub bus: Option<BusParams>,
}

/// The host: a processor or neuromorphic MLP engine with one clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostParams {
    /// Host clock frequency, Hz. Range (0, 1e11].
    pub clock_hz: f64,
    /// Energy of one active host cycle, J. Range [0, 1e-3].
    pub energy_per_cycle_j: f64,
    /// Energy of one host cycle spent stalled waiting for mask bits, J. Range [0, 1e-3].
    pub stall_energy_per_cycle_j: f64,
    /// The software random-bit generator of the baseline (host alone).
    pub software_rng: SoftwareRngParams,
    /// Data memory of the host (weights, activations).
    pub memory: MemoryParams,
    /// Multiply-accumulate units of the host MLP engine.
    pub mac: MacParams,
    /// Fixed-point number format of the host MLP.
    pub fixed_point: FixedPointParams,
}

/// The host's software generator of Bernoulli(p) mask bits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoftwareRngParams {
    /// Host cycles spent per mask bit (PRNG step, compare, pack), cycles. Range (0, 1e6].
    pub cycles_per_bit: f64,
    /// Energy of one of those cycles, J. Range [0, 1e-3].
    pub energy_per_cycle_j: f64,
}

/// The host's data memory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemoryParams {
    /// Energy of one memory read, J. Range [0, 1e-3].
    pub energy_per_read_j: f64,
    /// Bytes delivered by one read. Range [1, 64].
    pub bytes_per_read: u32,
    /// Host cycles one read occupies (beyond the cycle that issues it). Range [0, 1000].
    pub read_cycles: u32,
}

/// The host's multiply-accumulate units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MacParams {
    /// Number of MAC units working in parallel. Range [1, 65536].
    pub units: u32,
    /// Host cycles one MAC occupies one unit. Range (0, 1000].
    pub cycles_per_mac: f64,
    /// Datapath energy of one MAC beyond the cycle energy, J. Range [0, 1e-6].
    pub energy_per_mac_j: f64,
}

/// Rounding of the host's fixed-point arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rounding {
    /// Round to nearest, ties to even.
    NearestEven,
    /// Truncate toward minus infinity (drop the low bits).
    Truncate,
}

/// Fixed-point (Q) format of the host MLP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedPointParams {
    /// Total width of a stored word (weights, activations), bits. Range [8, 32].
    pub word_bits: u32,
    /// Fraction bits of a word. Range [0, word_bits − 1].
    pub frac_bits: u32,
    /// Accumulator width, bits. Range [word_bits, 64].
    pub acc_bits: u32,
    /// Rounding mode when narrowing the accumulator.
    pub rounding: Rounding,
    /// Saturate on overflow (true) or wrap (false).
    pub saturate: bool,
    /// Number of linear segments of the tanh unit over [0, tanh_range]. Range [2, 4096].
    pub tanh_segments: u32,
    /// How the fraction bits of each layer are chosen. Absent = `fixed` (files written before
    /// the mode existed); the shipped files name it.
    #[serde(default)]
    pub mode: FormatMode,
    /// `auto` only: integer bits added above the calibrated range of every activation, for
    /// observations larger than any in the calibration set (1 bit = twice the range).
    /// Range [0, 8]. Default 1.
    #[serde(default = "default_headroom_bits")]
    pub headroom_bits: u32,
    /// `auto` only: observations in the calibration set, the most recent ones acted on.
    /// Range [1, 100000]. Default 1000.
    #[serde(default = "default_calibration_samples")]
    pub calibration_samples: u32,
}

fn default_headroom_bits() -> u32 {
    1
}

fn default_calibration_samples() -> u32 {
    1000
}

/// How the host's fixed-point formats are chosen (`host.fixed_point.mode`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FormatMode {
    /// One format for every weight and activation: `frac_bits` fraction bits.
    #[default]
    Fixed,
    /// Per layer, from the weight ranges and a calibration set of observations
    /// (`frac_bits` is then unused); see `docs/host.md`.
    Auto,
}

/// Which kind of mask generator the architecture has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GenKind {
    /// No coprocessor: the host makes mask bits in software (the baseline β).
    Software,
    /// An LFSR pseudo-random generator with a comparator per lane.
    Lfsr,
    /// An array of PCMOS probabilistic switches.
    Pcmos,
}

/// The mask-generating coprocessor. For `software`, only `kind` may be present.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskGenParams {
    pub kind: GenKind,
    /// Bits produced per coprocessor cycle (one per lane). Range [1, 4096]; must divide the
    /// bus width or be a multiple of it.
    #[serde(default)]
    pub lanes: Option<u32>,
    /// Coprocessor clock, Hz. Range (0, 1e11].
    #[serde(default)]
    pub clock_hz: Option<f64>,
    /// Output FIFO depth, words of the bus width. Range [1, 2^20].
    #[serde(default)]
    pub fifo_depth_words: Option<u32>,
    /// Energy of writing one word into the FIFO, J. Range [0, 1e-6].
    #[serde(default)]
    pub fifo_write_energy_j: Option<f64>,
    /// Energy of reading one word out of the FIFO, J. Range [0, 1e-6].
    #[serde(default)]
    pub fifo_read_energy_j: Option<f64>,
    /// Whether a full FIFO gates the lanes' clock (true) or the lanes keep evaluating and
    /// their bits are discarded (false).
    #[serde(default)]
    pub clock_gating: Option<bool>,
    /// Static leakage power of the whole coprocessor, W. Range [0, 10].
    #[serde(default)]
    pub leakage_power_w: Option<f64>,
    /// LFSR parameters; required for kind `lfsr`.
    #[serde(default)]
    pub lfsr: Option<LfsrParams>,
    /// PCMOS parameters; required for kind `pcmos`.
    #[serde(default)]
    pub pcmos: Option<PcmosParams>,
}

/// An LFSR + comparator lane: `compare_bits` LFSR bits form a uniform integer U, and the mask
/// bit is 1 when U < round(p · 2^compare_bits).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LfsrParams {
    /// LFSR register width, bits (a maximal-length polynomial is used). One of 16, 32, 64.
    pub width_bits: u32,
    /// Bits compared per mask bit (precision of p is 2^-compare_bits). Range [1, 32].
    pub compare_bits: u32,
    /// Energy of one single-bit LFSR step, i.e. per pseudo-random bit produced (register
    /// clocking and feedback XORs amortised per bit; see docs/hw-models.md), J. Range [0, 1e-9].
    pub energy_per_step_j: f64,
    /// Energy of one comparison, J. Range [0, 1e-9].
    pub comparator_energy_j: f64,
    /// Seed of lane 0's register; other lanes are leaps ahead of it. Any u64 except 0.
    pub seed: u64,
}

/// Activity model of the switch's switched capacitance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activity {
    /// Precharged node: C·Vdd² drawn at every evaluation.
    Dynamic,
    /// Static gate: C·Vdd² drawn only at output 0→1 transitions.
    Static,
}

/// The one-bit functions of the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwitchFunction {
    Identity,
    Complement,
    ConstantZero,
    ConstantOne,
}

/// How σ, the RMS noise voltage at the switch's output node, is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseModel {
    /// `rms_v` given directly.
    Rms,
    /// Amplified thermal noise: σ = gain · √(4·k·T·R·Δf).
    Thermal,
}

/// The noise coupled to the switch's output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseParams {
    pub model: NoiseModel,
    /// RMS noise voltage, V (model `rms`). Range (0, 10].
    #[serde(default)]
    pub rms_v: Option<f64>,
    /// Voltage gain of the noise amplifier, V/V (model `thermal`). Range (0, 1e9].
    #[serde(default)]
    pub gain: Option<f64>,
    /// Noise resistor, Ω (model `thermal`). Range (0, 1e12].
    #[serde(default)]
    pub resistance_ohm: Option<f64>,
    /// Temperature, K (model `thermal`). Range (0, 1000].
    #[serde(default)]
    pub temperature_k: Option<f64>,
    /// Noise bandwidth, Hz (both models; sets σ for `thermal` and the temporal correlation
    /// ρ = exp(−2π·Δf/f_clk) when that is enabled). Range (0, 1e12].
    pub bandwidth_hz: f64,
}

/// Non-idealities of the switch array, each switchable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonIdealParams {
    /// Sample band-limited noise at the clock as AR(1) with ρ = exp(−2π·Δf/f_clk).
    pub temporal_correlation: bool,
    /// Fraction of the noise variance shared by all lanes (supply noise). Range [0, 1).
    pub common_mode_fraction: f64,
    /// Standard deviation of the per-lane threshold offset (process variation), V. Range [0, 1].
    pub offset_sigma_v: f64,
    /// Seed that draws the per-lane offsets once per chip. Any u64.
    pub chip_seed: u64,
}

/// How lanes are evaluated by the simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EvalMode {
    /// Fast when the noise is i.i.d. (no non-ideality on), exact otherwise.
    #[default]
    Auto,
    /// Sample the Gaussian noise of every switch at every cycle.
    Exact,
    /// Bit-sliced Bernoulli words (valid only for i.i.d. noise).
    Fast,
}

/// A PCMOS switch lane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PcmosParams {
    /// Switched capacitance of the output node, F. Range (0, 1e-9].
    pub capacitance_f: f64,
    pub noise: NoiseParams,
    /// Supply voltage, V. Exactly one of `vdd_v` and `target_p`. Range (0, vdd_max_v].
    #[serde(default)]
    pub vdd_v: Option<f64>,
    /// Target probability of correctness. Exactly one of `vdd_v` and `target_p`.
    /// Range (0.5, 1), and it must need no more than `vdd_max_v`.
    #[serde(default)]
    pub target_p: Option<f64>,
    /// Highest supply the lane's regulator can produce, V. Range (0, 10].
    pub vdd_max_v: f64,
    /// Energy of the sampling latch per evaluation, J. Range [0, 1e-9].
    pub latch_energy_j: f64,
    /// Power drawn by the noise source (amplifier) while the coprocessor runs, W. Range [0, 10].
    pub noise_source_power_w: f64,
    pub activity: Activity,
    /// The Table-1 function of each switch.
    pub function: SwitchFunction,
    /// The input bit applied to each switch (0 or 1).
    pub input_bit: u8,
    pub nonideal: NonIdealParams,
    /// Evaluation mode of the simulator (not a property of the chip).
    #[serde(default)]
    pub eval_mode: EvalMode,
}

/// The bus from the coprocessor's FIFO to the host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BusParams {
    /// Bits per transfer (also the FIFO word width). One of 8, 16, 32, 64, 128, 256, 512, 1024.
    pub width_bits: u32,
    /// Host cycles one transfer occupies the host. Range [0, 10000].
    pub latency_cycles: u32,
    /// Energy of one transfer, J. Range [0, 1e-6].
    pub energy_per_transfer_j: f64,
}

impl HwModel {
    /// Parse and validate a model from JSON text; `origin` names the source in messages.
    pub fn from_json_str(text: &str, origin: &str) -> Result<HwModel> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let model: HwModel = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            // serde_json's bare messages do not say why a token was rejected; name the usual
            // causes (NaN/Infinity are not JSON, numbers beyond f64, a cut-off file).
            let hint = match inner.classify() {
                serde_json::error::Category::Eof => "; the file ends early (truncated?)",
                _ if inner.to_string().starts_with("expected value") => {
                    "; JSON has no NaN or Infinity: give a finite number (or a quoted string where one is expected)"
                }
                _ if inner.to_string().starts_with("number out of range") => {
                    "; a number must fit a finite f64 (|x| < 1.8e308)"
                }
                _ => "",
            };
            let syntax = matches!(
                inner.classify(),
                serde_json::error::Category::Syntax | serde_json::error::Category::Eof
            );
            let what = if syntax { "invalid JSON" } else { "invalid model" };
            if path.is_empty() || path == "." {
                Error::bad_input(format!("{origin}: {what}: {inner}{hint}"))
            } else {
                Error::bad_input(format!("{origin}: field `{path}`: {inner}{hint}"))
            }
        })?;
        model.validate().map_err(|e| e.context(origin))?;
        Ok(model)
    }

    /// Read, parse and validate a model file.
    pub fn load(path: &Path) -> Result<HwModel> {
        let bytes = std::fs::read(path).map_err(|e| Error::io_read(path, e))?;
        let text = std::str::from_utf8(&bytes).map_err(|e| {
            Error::bad_input(format!(
                "{}: not valid UTF-8 (byte offset {}); a psoc-hw/1 file is JSON text",
                path.display(),
                e.valid_up_to()
            ))
        })?;
        HwModel::from_json_str(text, &path.display().to_string())
    }

    /// The embedded default architecture.
    pub fn default_model() -> HwModel {
        HwModel::from_json_str(DEFAULT_MODEL_JSON, DEFAULT_MODEL_NAME)
            .expect("the embedded default hardware model is valid (checked by tests)")
    }

    /// Load `path`, or the embedded default when `None`. Returns the model and its source text
    /// (for hashing and for writing beside results).
    pub fn load_or_default(path: Option<&Path>) -> Result<(HwModel, String, String)> {
        match path {
            Some(p) => {
                let m = HwModel::load(p)?;
                let text = std::fs::read_to_string(p).map_err(|e| Error::io_read(p, e))?;
                Ok((m, text, p.display().to_string()))
            }
            None => Ok((
                HwModel::default_model(),
                DEFAULT_MODEL_JSON.to_string(),
                DEFAULT_MODEL_NAME.to_string(),
            )),
        }
    }

    /// Check every range and cross-field rule. Messages name the JSON path.
    pub fn validate(&self) -> Result<()> {
        if self.format != FORMAT {
            return Err(Error::bad_input(format!(
                "field `format`: value {:?} is not supported; valid: \"{FORMAT}\"",
                self.format
            )));
        }
        if self.name.trim().is_empty() {
            return Err(Error::bad_input("field `name`: must not be empty"));
        }
        let h = &self.host;
        pos("host.clock_hz", h.clock_hz, 1e11)?;
        nonneg("host.energy_per_cycle_j", h.energy_per_cycle_j, 1e-3)?;
        nonneg("host.stall_energy_per_cycle_j", h.stall_energy_per_cycle_j, 1e-3)?;
        pos(
            "host.software_rng.cycles_per_bit",
            h.software_rng.cycles_per_bit,
            1e6,
        )?;
        nonneg(
            "host.software_rng.energy_per_cycle_j",
            h.software_rng.energy_per_cycle_j,
            1e-3,
        )?;
        nonneg("host.memory.energy_per_read_j", h.memory.energy_per_read_j, 1e-3)?;
        int_range("host.memory.bytes_per_read", h.memory.bytes_per_read, 1, 64)?;
        int_range("host.memory.read_cycles", h.memory.read_cycles, 0, 1000)?;
        int_range("host.mac.units", h.mac.units, 1, 65536)?;
        pos("host.mac.cycles_per_mac", h.mac.cycles_per_mac, 1000.0)?;
        nonneg("host.mac.energy_per_mac_j", h.mac.energy_per_mac_j, 1e-6)?;
        let fp = &h.fixed_point;
        int_range("host.fixed_point.word_bits", fp.word_bits, 8, 32)?;
        int_range("host.fixed_point.frac_bits", fp.frac_bits, 0, fp.word_bits - 1)?;
        int_range("host.fixed_point.acc_bits", fp.acc_bits, fp.word_bits, 64)?;
        int_range("host.fixed_point.tanh_segments", fp.tanh_segments, 2, 4096)?;
        int_range("host.fixed_point.headroom_bits", fp.headroom_bits, 0, 8)?;
        int_range(
            "host.fixed_point.calibration_samples",
            fp.calibration_samples,
            1,
            100_000,
        )?;

        let g = &self.mask_generator;
        match g.kind {
            GenKind::Software => {
                let present = [
                    ("lanes", g.lanes.is_some()),
                    ("clock_hz", g.clock_hz.is_some()),
                    ("fifo_depth_words", g.fifo_depth_words.is_some()),
                    ("fifo_write_energy_j", g.fifo_write_energy_j.is_some()),
                    ("fifo_read_energy_j", g.fifo_read_energy_j.is_some()),
                    ("clock_gating", g.clock_gating.is_some()),
                    ("leakage_power_w", g.leakage_power_w.is_some()),
                    ("lfsr", g.lfsr.is_some()),
                    ("pcmos", g.pcmos.is_some()),
                ];
                if let Some((k, _)) = present.iter().find(|(_, p)| *p) {
                    return Err(Error::bad_input(format!(
                        "field `mask_generator.{k}`: not allowed for kind `software` (the host makes its own bits)"
                    )));
                }
                if self.bus.is_some() {
                    return Err(Error::bad_input(
                        "field `bus`: not allowed for mask_generator kind `software` (there is no coprocessor)",
                    ));
                }
            }
            GenKind::Lfsr | GenKind::Pcmos => {
                let kind = if g.kind == GenKind::Lfsr { "lfsr" } else { "pcmos" };
                let lanes = required(g.lanes, "mask_generator.lanes", kind)?;
                int_range("mask_generator.lanes", lanes, 1, MAX_LANES)?;
                pos(
                    "mask_generator.clock_hz",
                    required(g.clock_hz, "mask_generator.clock_hz", kind)?,
                    1e11,
                )?;
                let depth = required(g.fifo_depth_words, "mask_generator.fifo_depth_words", kind)?;
                int_range("mask_generator.fifo_depth_words", depth, 1, MAX_FIFO_DEPTH)?;
                nonneg(
                    "mask_generator.fifo_write_energy_j",
                    required(g.fifo_write_energy_j, "mask_generator.fifo_write_energy_j", kind)?,
                    1e-6,
                )?;
                nonneg(
                    "mask_generator.fifo_read_energy_j",
                    required(g.fifo_read_energy_j, "mask_generator.fifo_read_energy_j", kind)?,
                    1e-6,
                )?;
                required(g.clock_gating, "mask_generator.clock_gating", kind)?;
                nonneg(
                    "mask_generator.leakage_power_w",
                    required(g.leakage_power_w, "mask_generator.leakage_power_w", kind)?,
                    10.0,
                )?;
                let bus = self.bus.as_ref().ok_or_else(|| {
                    Error::bad_input(format!("field `bus`: required for mask_generator kind `{kind}`"))
                })?;
                if ![8, 16, 32, 64, 128, 256, 512, 1024].contains(&bus.width_bits) {
                    return Err(Error::bad_input(format!(
                        "field `bus.width_bits`: value {} is not supported; valid: 8, 16, 32, 64, 128, 256, 512, 1024",
                        bus.width_bits
                    )));
                }
                int_range("bus.latency_cycles", bus.latency_cycles, 0, 10000)?;
                nonneg("bus.energy_per_transfer_j", bus.energy_per_transfer_j, 1e-6)?;
                if !(bus.width_bits % lanes == 0 || lanes % bus.width_bits == 0) {
                    return Err(Error::bad_input(format!(
                        "field `mask_generator.lanes`: value {lanes} must divide bus.width_bits ({}) or be a multiple of it",
                        bus.width_bits
                    )));
                }
                match g.kind {
                    GenKind::Lfsr => {
                        if g.pcmos.is_some() {
                            return Err(Error::bad_input(
                                "field `mask_generator.pcmos`: not allowed for kind `lfsr`",
                            ));
                        }
                        let l = g.lfsr.as_ref().ok_or_else(|| {
                            Error::bad_input("field `mask_generator.lfsr`: required for kind `lfsr`")
                        })?;
                        if ![16, 32, 64].contains(&l.width_bits) {
                            return Err(Error::bad_input(format!(
                                "field `mask_generator.lfsr.width_bits`: value {} is not supported; valid: 16, 32, 64",
                                l.width_bits
                            )));
                        }
                        int_range("mask_generator.lfsr.compare_bits", l.compare_bits, 1, 32)?;
                        nonneg("mask_generator.lfsr.energy_per_step_j", l.energy_per_step_j, 1e-9)?;
                        nonneg(
                            "mask_generator.lfsr.comparator_energy_j",
                            l.comparator_energy_j,
                            1e-9,
                        )?;
                        if l.seed == 0 || (l.width_bits < 64 && l.seed >> l.width_bits != 0) {
                            return Err(Error::out_of_range(
                                "mask_generator.lfsr.seed",
                                l.seed,
                                "a non-zero integer below 2^width_bits",
                            ));
                        }
                    }
                    GenKind::Pcmos => {
                        if g.lfsr.is_some() {
                            return Err(Error::bad_input(
                                "field `mask_generator.lfsr`: not allowed for kind `pcmos`",
                            ));
                        }
                        let p = g.pcmos.as_ref().ok_or_else(|| {
                            Error::bad_input("field `mask_generator.pcmos`: required for kind `pcmos`")
                        })?;
                        p.validate("mask_generator.pcmos")?;
                    }
                    GenKind::Software => unreachable!(),
                }
            }
        }
        Ok(())
    }
}

impl PcmosParams {
    /// RMS noise voltage σ at the output node, V.
    pub fn sigma_v(&self) -> f64 {
        match self.noise.model {
            NoiseModel::Rms => self.noise.rms_v.unwrap_or(f64::NAN),
            NoiseModel::Thermal => crate::physics::thermal_sigma_v(
                self.noise.gain.unwrap_or(f64::NAN),
                self.noise.resistance_ohm.unwrap_or(f64::NAN),
                self.noise.bandwidth_hz,
                self.noise.temperature_k.unwrap_or(f64::NAN),
            ),
        }
    }

    fn validate(&self, at: &str) -> Result<()> {
        pos(&format!("{at}.capacitance_f"), self.capacitance_f, 1e-9)?;
        let n = &self.noise;
        pos(&format!("{at}.noise.bandwidth_hz"), n.bandwidth_hz, 1e12)?;
        match n.model {
            NoiseModel::Rms => {
                let v = n.rms_v.ok_or_else(|| {
                    Error::bad_input(format!(
                        "field `{at}.noise.rms_v`: required for noise model `rms`"
                    ))
                })?;
                pos(&format!("{at}.noise.rms_v"), v, 10.0)?;
                for (k, present) in [
                    ("gain", n.gain.is_some()),
                    ("resistance_ohm", n.resistance_ohm.is_some()),
                    ("temperature_k", n.temperature_k.is_some()),
                ] {
                    if present {
                        return Err(Error::bad_input(format!(
                            "field `{at}.noise.{k}`: not allowed for noise model `rms` (use model `thermal`)"
                        )));
                    }
                }
            }
            NoiseModel::Thermal => {
                if n.rms_v.is_some() {
                    return Err(Error::bad_input(format!(
                        "field `{at}.noise.rms_v`: not allowed for noise model `thermal` (σ is derived)"
                    )));
                }
                for (k, v, hi) in [
                    ("gain", n.gain, 1e9),
                    ("resistance_ohm", n.resistance_ohm, 1e12),
                    ("temperature_k", n.temperature_k, 1000.0),
                ] {
                    let v = v.ok_or_else(|| {
                        Error::bad_input(format!(
                            "field `{at}.noise.{k}`: required for noise model `thermal`"
                        ))
                    })?;
                    pos(&format!("{at}.noise.{k}"), v, hi)?;
                }
                let s = self.sigma_v();
                if !(s > 0.0 && s <= 10.0) {
                    return Err(Error::out_of_range(
                        &format!("{at}.noise (derived σ, V)"),
                        s,
                        "(0, 10] V",
                    ));
                }
            }
        }
        pos(&format!("{at}.vdd_max_v"), self.vdd_max_v, 10.0)?;
        match (self.vdd_v, self.target_p) {
            (Some(_), Some(_)) => {
                return Err(Error::bad_input(format!(
                    "fields `{at}.vdd_v` and `{at}.target_p`: give exactly one, not both"
                )));
            }
            (None, None) => {
                return Err(Error::bad_input(format!(
                    "fields `{at}.vdd_v` / `{at}.target_p`: one of them is required"
                )));
            }
            (Some(v), None) => {
                if !(v > 0.0 && v <= self.vdd_max_v) {
                    return Err(Error::out_of_range(
                        &format!("{at}.vdd_v"),
                        v,
                        &format!("(0, vdd_max_v = {}] V", self.vdd_max_v),
                    ));
                }
            }
            (None, Some(p)) => {
                check_keep_p(&format!("{at}.target_p"), p)?;
                let vdd = crate::physics::vdd_for_p(p, self.sigma_v());
                if vdd > self.vdd_max_v {
                    return Err(Error::bad_input(format!(
                        "field `{at}.target_p`: value {p} needs Vdd = {vdd:.4} V with σ = {:.4} V, above vdd_max_v = {} V; valid: p ≤ {:.6}",
                        self.sigma_v(),
                        self.vdd_max_v,
                        crate::physics::p_for_vdd(self.vdd_max_v, self.sigma_v())
                    )));
                }
            }
        }
        nonneg(&format!("{at}.latch_energy_j"), self.latch_energy_j, 1e-9)?;
        nonneg(
            &format!("{at}.noise_source_power_w"),
            self.noise_source_power_w,
            10.0,
        )?;
        if self.input_bit > 1 {
            return Err(Error::out_of_range(
                &format!("{at}.input_bit"),
                self.input_bit,
                "0 or 1",
            ));
        }
        let ni = &self.nonideal;
        let cm = ni.common_mode_fraction;
        if !(cm.is_finite() && (0.0..1.0).contains(&cm)) {
            return Err(Error::out_of_range(
                &format!("{at}.nonideal.common_mode_fraction"),
                cm,
                "[0, 1)",
            ));
        }
        nonneg(&format!("{at}.nonideal.offset_sigma_v"), ni.offset_sigma_v, 1.0)?;
        if self.eval_mode == EvalMode::Fast && self.has_nonideality() {
            return Err(Error::bad_input(format!(
                "field `{at}.eval_mode`: value \"fast\" needs i.i.d. noise, but a non-ideality is on \
                 (temporal_correlation, common_mode_fraction > 0 or offset_sigma_v > 0); valid: \"exact\" or \"auto\""
            )));
        }
        Ok(())
    }

    /// True when any non-ideality that breaks i.i.d. noise is on.
    pub fn has_nonideality(&self) -> bool {
        self.nonideal.temporal_correlation
            || self.nonideal.common_mode_fraction > 0.0
            || self.nonideal.offset_sigma_v > 0.0
    }
}

/// Check a keep / correctness probability lies strictly inside (0.5, 1).
pub fn check_keep_p(path: &str, p: f64) -> Result<()> {
    if p.is_finite() && p > 0.5 && p < 1.0 {
        Ok(())
    } else {
        Err(Error::out_of_range(
            path,
            p,
            "(0.5, 1) — a PCMOS switch is correct with probability above ½ and below 1",
        ))
    }
}

/// Check that the mask generator `g` can make bits that are 1 with probability `p`; the valid
/// range and the message belong to the generator's kind:
/// - `pcmos`: (½, 1), a switch is correct with probability above ½ and below 1;
/// - `lfsr`: the comparator makes p = T/2^k for an integer threshold T in [1, 2^k − 1], so
///   any p in (0, 1) that rounds to such a T (p = ½ exactly);
/// - `software`: the host's RNG makes any p in (0, 1].
pub fn check_keep_for(g: &MaskGenParams, path: &str, p: f64) -> Result<()> {
    match g.kind {
        GenKind::Pcmos => check_keep_p(path, p),
        GenKind::Lfsr => {
            let k = g.lfsr.as_ref().map_or(16, |l| l.compare_bits.clamp(1, 32));
            let scale = (1u64 << k) as f64;
            let t = (p * scale).round();
            if p.is_finite() && t >= 1.0 && t < scale {
                Ok(())
            } else {
                Err(Error::out_of_range(
                    path,
                    p,
                    &format!(
                        "[{}, {}) — an LFSR comparator with {k} compare bits makes p = T/2^{k} for T in [1, 2^{k} − 1]",
                        0.5 / scale,
                        1.0 - 0.5 / scale
                    ),
                ))
            }
        }
        GenKind::Software => {
            if p.is_finite() && p > 0.0 && p <= 1.0 {
                Ok(())
            } else {
                Err(Error::out_of_range(
                    path,
                    p,
                    "(0, 1] — the host's software RNG makes any p",
                ))
            }
        }
    }
}

fn required<T: Copy>(v: Option<T>, path: &str, kind: &str) -> Result<T> {
    v.ok_or_else(|| {
        Error::bad_input(format!(
            "field `{path}`: required for mask_generator kind `{kind}`"
        ))
    })
}

/// A strictly positive finite value up to `hi`.
fn pos(path: &str, v: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(())
    } else {
        Err(Error::out_of_range(
            path,
            readable(v),
            &format!("(0, {}]", readable(hi)),
        ))
    }
}

/// A non-negative finite value up to `hi`.
fn nonneg(path: &str, v: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 && v <= hi {
        Ok(())
    } else {
        Err(Error::out_of_range(
            path,
            readable(v),
            &format!("[0, {}]", readable(hi)),
        ))
    }
}

/// A number as a reader would write it: plain for moderate magnitudes, scientific otherwise
/// (`-2e-11`, not `-0.00000000002`).
fn readable(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn int_range(path: &str, v: u32, lo: u32, hi: u32) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Error::out_of_range(path, v, &format!("[{lo}, {hi}]")))
    }
}
