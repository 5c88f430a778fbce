//! Hardware parameter files (`hw-models/*.json`, format `psoc-hw/1`).
//!
//! These are plain parameter structs, kept apart from the models that use them (gem5 style):
//! every field is in SI base units with the unit in its name, and is documented with its
//! valid range in `docs/hw-models.md`.
//!
//! Parse, don't validate: loading turns the JSON into a [`HwModel`] whose types say which
//! parameters an architecture has, so that no user of the model checks for them again.
//! Two steps. (1) serde reads the JSON into private raw structs that mirror the file (unknown
//! keys, wrong types and missing fields are errors naming the JSON path; the fields that
//! depend on the generator kind or the noise model are options there). (2) One validation
//! pass checks ranges and cross-field rules, in a fixed order so that each bad file gets the
//! same first message, and builds the typed model as it goes: the kind of generator becomes
//! the [`Generator`] variant carrying exactly that kind's parameters, the noise model the
//! [`NoiseSource`] variant, and `vdd_v` / `target_p` the [`OperatingPointSpec`]. Nothing is
//! defaulted silently where an energy number is concerned: every energy field is required.
//!
//! A model serialises back to the file format (the raw structs again), so what reports write
//! beside results is itself a valid `psoc-hw/1` file.

use super::law::SwitchLaw;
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

/// One architecture: a host and where its mask bits come from (the host itself, or a
/// coprocessor with the bus between them). Built by [`HwModel::from_json_str`] /
/// [`HwModel::load`], which validate it; its format tag is [`FORMAT`].
#[derive(Debug, Clone, PartialEq)]
pub struct HwModel {
    /// Short identifier of the architecture (used in reports); not empty.
    pub name: String,
    /// Free text: what this architecture is and where its numbers come from.
    pub description: String,
    /// The host processor / MLP engine.
    pub host: HostParams,
    /// Where mask bits come from.
    pub mask_generator: Generator,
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

/// Which kind of mask generator the architecture has: the tag of [`Generator`], as the file
/// writes it (`mask_generator.kind`) and reports name it.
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

/// Where the architecture's mask bits come from; each variant carries exactly the parameters
/// of its kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Generator {
    /// No coprocessor and no bus: the host makes mask bits in software (the baseline β).
    Software,
    /// A coprocessor of LFSR + comparator lanes.
    Lfsr(LfsrGen),
    /// A coprocessor of PCMOS probabilistic switches.
    Pcmos(PcmosGen),
}

/// An LFSR coprocessor: its shape and bus, and its lanes.
#[derive(Debug, Clone, PartialEq)]
pub struct LfsrGen {
    pub coproc: CoprocParams,
    pub lfsr: LfsrParams,
}

/// A PCMOS coprocessor: its shape and bus, and its switches.
#[derive(Debug, Clone, PartialEq)]
pub struct PcmosGen {
    pub coproc: CoprocParams,
    pub pcmos: PcmosParams,
}

/// What every coprocessor has whatever its lanes: lanes, clock, output FIFO, leakage, and the
/// bus to the host (the file's top-level `bus`, which exists exactly when a coprocessor does).
#[derive(Debug, Clone, PartialEq)]
pub struct CoprocParams {
    /// Bits produced per coprocessor cycle (one per lane). Range [1, 4096]; divides the bus
    /// width or is a multiple of it.
    pub lanes: u32,
    /// Coprocessor clock, Hz. Range (0, 1e11].
    pub clock_hz: f64,
    /// Output FIFO depth, words of the bus width. Range [1, 2^20].
    pub fifo_depth_words: u32,
    /// Energy of writing one word into the FIFO, J. Range [0, 1e-6].
    pub fifo_write_energy_j: f64,
    /// Energy of reading one word out of the FIFO, J. Range [0, 1e-6].
    pub fifo_read_energy_j: f64,
    /// Whether a full FIFO gates the lanes' clock (true) or the lanes keep evaluating and
    /// their bits are discarded (false).
    pub clock_gating: bool,
    /// Static leakage power of the whole coprocessor (all its lanes), W; a one-lane bank
    /// ([`HwModel::one_lane`]) pays 1/`lanes` of it. Range [0, 10].
    pub leakage_power_w: f64,
    /// The bus from the FIFO to the host.
    pub bus: BusParams,
}

impl Generator {
    /// The kind tag of this generator.
    pub fn kind(&self) -> GenKind {
        match self {
            Generator::Software => GenKind::Software,
            Generator::Lfsr(_) => GenKind::Lfsr,
            Generator::Pcmos(_) => GenKind::Pcmos,
        }
    }

    /// The coprocessor's shape and bus; `None` for the software generator.
    pub fn coproc(&self) -> Option<&CoprocParams> {
        match self {
            Generator::Software => None,
            Generator::Lfsr(g) => Some(&g.coproc),
            Generator::Pcmos(g) => Some(&g.coproc),
        }
    }

    /// Mutable [`Generator::coproc`] (for variants of a model built in code; re-check them
    /// with [`HwModel::validate`]).
    pub fn coproc_mut(&mut self) -> Option<&mut CoprocParams> {
        match self {
            Generator::Software => None,
            Generator::Lfsr(g) => Some(&mut g.coproc),
            Generator::Pcmos(g) => Some(&mut g.coproc),
        }
    }

    /// The PCMOS switches; `None` unless the kind is `pcmos`.
    pub fn pcmos(&self) -> Option<&PcmosParams> {
        match self {
            Generator::Pcmos(g) => Some(&g.pcmos),
            _ => None,
        }
    }

    /// Mutable [`Generator::pcmos`].
    pub fn pcmos_mut(&mut self) -> Option<&mut PcmosParams> {
        match self {
            Generator::Pcmos(g) => Some(&mut g.pcmos),
            _ => None,
        }
    }

    /// The LFSR lanes; `None` unless the kind is `lfsr`.
    pub fn lfsr(&self) -> Option<&LfsrParams> {
        match self {
            Generator::Lfsr(g) => Some(&g.lfsr),
            _ => None,
        }
    }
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

/// How σ, the RMS noise voltage at the switch's output node, is given: the tag of
/// [`NoiseSource`], as the file writes it (`noise.model`) and reports name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseModel {
    /// `rms_v` given directly.
    Rms,
    /// Amplified thermal noise: σ = gain · √(4·k·T·R·Δf).
    Thermal,
}

/// The noise coupled to the switch's output.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseParams {
    /// Where σ comes from.
    pub source: NoiseSource,
    /// Noise bandwidth Δf, Hz (sets σ for a thermal source, and the temporal correlation
    /// ρ = exp(−2π·Δf/f_clk) when that is enabled). Range (0, 1e12].
    pub bandwidth_hz: f64,
}

/// The noise source, with exactly the parameters of its model.
#[derive(Debug, Clone, PartialEq)]
pub enum NoiseSource {
    /// σ given directly.
    Rms {
        /// RMS noise voltage at the output node, V. Range (0, 10].
        rms_v: f64,
    },
    /// An amplified noise resistor: σ = gain · √(4·k·T·R·Δf), which must lie in (0, 10] V.
    Thermal {
        /// Voltage gain of the noise amplifier, V/V. Range (0, 1e9].
        gain: f64,
        /// Noise resistor R, Ω. Range (0, 1e12].
        resistance_ohm: f64,
        /// Temperature T, K. Range (0, 1000].
        temperature_k: f64,
    },
}

impl NoiseSource {
    /// The model tag of this source.
    pub fn model(&self) -> NoiseModel {
        match self {
            NoiseSource::Rms { .. } => NoiseModel::Rms,
            NoiseSource::Thermal { .. } => NoiseModel::Thermal,
        }
    }
}

impl NoiseParams {
    /// RMS noise voltage σ at the output node, V.
    pub fn sigma_v(&self) -> f64 {
        match self.source {
            NoiseSource::Rms { rms_v } => rms_v,
            NoiseSource::Thermal {
                gain,
                resistance_ohm,
                temperature_k,
            } => crate::physics::thermal_sigma_v(gain, resistance_ohm, self.bandwidth_hz, temperature_k),
        }
    }
}

/// How the switches' supply is fixed (the file gives exactly one of `vdd_v` and `target_p`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperatingPointSpec {
    /// The supply Vdd itself, V (`vdd_v`); p = Φ(Vdd/2σ) follows. Range (0, vdd_max_v].
    Vdd(f64),
    /// The target probability of correctness p (`target_p`); Vdd = 2σ·Φ⁻¹(p) follows.
    /// Range (0.5, 1), and the supply it needs is at most `vdd_max_v`.
    TargetP(f64),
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
#[derive(Debug, Clone, PartialEq)]
pub struct PcmosParams {
    /// Switched capacitance of the output node, F. Range (0, 1e-9].
    pub capacitance_f: f64,
    /// The noise at the output node.
    pub noise: NoiseParams,
    /// The supply, given directly or by the probability of correctness it must reach.
    pub operating_point: OperatingPointSpec,
    /// Highest supply the lane's regulator can produce, V. Range (0, 10].
    pub vdd_max_v: f64,
    /// Energy of the sampling latch per evaluation, J. Range [0, 1e-9].
    pub latch_energy_j: f64,
    /// Power drawn by the noise sources (amplifiers) of all lanes together while the
    /// coprocessor runs, W; a one-lane bank ([`HwModel::one_lane`]) pays 1/`lanes` of it.
    /// Range [0, 10].
    pub noise_source_power_w: f64,
    pub activity: Activity,
    /// The Table-1 function of each switch.
    pub function: SwitchFunction,
    /// The input bit applied to each switch (0 or 1).
    pub input_bit: u8,
    pub nonideal: NonIdealParams,
    /// Evaluation mode of the simulator (not a property of the chip).
    pub eval_mode: EvalMode,
    /// How fast the switch is at its supply (`delay`, optional): with it the coprocessor runs
    /// at min(`clock_hz`, f_max(Vdd)); `None` (files without the key) keeps the clock fixed at
    /// `clock_hz` whatever Vdd. Resolved once, into the operating point (`chip::switch`).
    pub delay: Option<SwitchDelayParams>,
    /// How p depends on the supply (`law`, optional, [`SwitchLaw`]): `None` (files without the
    /// key) is today's law p = Φ(Vdd/2σ); a switching-threshold table gives p₁ = Φ(V_M/σ) and
    /// p₀ = Φ((Vdd − V_M)/σ) within its characterised supplies.
    pub law: Option<Box<SwitchLaw>>,
}

/// Which formula gives the switch delay against its supply (`delay.model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DelayModel {
    /// The Sakurai–Newton alpha-power law above threshold, joined smoothly to the
    /// sub-threshold exponential (`physics::switch_delay_s`, `docs/hw-models.md` "Switch delay").
    AlphaPower,
}

/// The propagation delay of a PCMOS switch as a function of its supply Vdd
/// (`mask_generator.pcmos.delay`): t_d(V) = t_nom·(V/V_nom)·I(V_nom)/I(V) with the drive
/// current I of `physics::switch_delay_s`, and the coprocessor clock it allows,
/// f_max(V) = 1/(logic_depth·t_d(V)). Every field is required when the block is present.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchDelayParams {
    /// The delay formula.
    pub model: DelayModel,
    /// t_nom: delay of one switch evaluation (the inverter charging its output node and the
    /// latch capturing it) at `nominal_vdd_v`, s. Range (0, 1e-3].
    pub nominal_delay_s: f64,
    /// V_nom: the supply at which `nominal_delay_s` holds, V. Range (0, 10].
    pub nominal_vdd_v: f64,
    /// V_t: threshold voltage of the switch's transistors, V. Range [2·n·φ_t, nominal_vdd_v).
    pub threshold_v: f64,
    /// α: velocity-saturation index of the alpha-power law (2 long-channel, 1 fully
    /// velocity-saturated), dimensionless. Range [1, 2].
    pub alpha: f64,
    /// n: sub-threshold slope factor (the current grows e-fold per n·φ_t of gate voltage
    /// below threshold), dimensionless. Range [1, 2].
    pub subthreshold_slope_factor: f64,
    /// T: temperature of the thermal voltage φ_t = k·T/q, K. Range (0, 1000].
    pub temperature_k: f64,
    /// Switch delays in the critical path of one coprocessor cycle, dimensionless:
    /// f_max = 1/(logic_depth·t_d(Vdd)). Range [1, 1e6].
    pub logic_depth: f64,
}

impl SwitchFunction {
    /// The value a switch computing this function on `input_bit` should emit (Table 1).
    pub fn correct_value(self, input_bit: u8) -> bool {
        match self {
            SwitchFunction::Identity => input_bit != 0,
            SwitchFunction::Complement => input_bit == 0,
            SwitchFunction::ConstantZero => false,
            SwitchFunction::ConstantOne => true,
        }
    }
}

impl PcmosParams {
    /// RMS noise voltage σ at the output node, V.
    pub fn sigma_v(&self) -> f64 {
        self.noise.sigma_v()
    }

    /// The value every switch should emit (its function applied to its input bit).
    pub fn correct_value(&self) -> bool {
        self.function.correct_value(self.input_bit)
    }

    /// The noise margin of a switch whose correct output is `correct`, at supply `vdd_v`, V:
    /// Vdd/2 under today's law, V_M or Vdd − V_M under a switching-threshold law (NaN outside
    /// its characterised supplies).
    pub fn margin_v(&self, vdd_v: f64, correct: bool) -> f64 {
        match &self.law {
            None => 0.5 * vdd_v,
            Some(l) => l.margin_v(vdd_v, correct).unwrap_or(f64::NAN),
        }
    }

    /// Probability that a switch emits its correct value at supply `vdd_v`: Φ(Vdd/2σ) without a
    /// law (exactly `physics::p_for_vdd`), Φ(margin/σ) with one (NaN outside its supplies).
    pub fn p_at_vdd(&self, vdd_v: f64) -> f64 {
        match &self.law {
            None => crate::physics::p_for_vdd(vdd_v, self.sigma_v()),
            Some(_) => crate::physics::phi(self.margin_v(vdd_v, self.correct_value()) / self.sigma_v()),
        }
    }

    /// The supply at which a switch emits its correct value with probability `p`, V:
    /// 2σ·Φ⁻¹(p) without a law (exactly `physics::vdd_for_p`), the supply whose margin is
    /// σ·Φ⁻¹(p) with one (NaN when no characterised supply gives it).
    pub fn vdd_for_keep(&self, p: f64) -> f64 {
        match &self.law {
            None => crate::physics::vdd_for_p(p, self.sigma_v()),
            Some(l) => l
                .vdd_for_margin(self.sigma_v() * crate::physics::phi_inv(p), self.correct_value())
                .unwrap_or(f64::NAN),
        }
    }

    /// True when any non-ideality that breaks i.i.d. noise is on.
    pub fn has_nonideality(&self) -> bool {
        self.nonideal.temporal_correlation
            || self.nonideal.common_mode_fraction > 0.0
            || self.nonideal.offset_sigma_v > 0.0
    }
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

// ---------------------------------------------------------------------------------------------
// The file as written: what serde reads and what a model serialises back to. The fields that
// depend on the generator kind or the noise model are options here and nowhere else. The
// structs keep the names the public ones had when they were read directly, because serde's
// messages quote a struct's Rust name ("expected struct HwModel") and those messages are part
// of the format's contract (`tests/data/hw-corpus/`).

mod raw {
    use super::{
        Activity, BusParams, EvalMode, GenKind, HostParams, LfsrParams, NoiseModel, NonIdealParams,
        SwitchDelayParams, SwitchFunction, SwitchLaw,
    };
    use serde::{Deserialize, Serialize};

    /// A `psoc-hw/1` file as written.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct HwModel {
        /// Must be `"psoc-hw/1"`.
        pub(super) format: String,
        pub(super) name: String,
        #[serde(default)]
        pub(super) description: String,
        pub(super) host: HostParams,
        pub(super) mask_generator: MaskGenParams,
        /// Required unless the generator is `software`, forbidden then.
        #[serde(default)]
        pub(super) bus: Option<BusParams>,
    }

    /// `mask_generator` as written: for `software` only `kind` may be present; for `lfsr` and
    /// `pcmos` every field but the other kind's section is required.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct MaskGenParams {
        pub(super) kind: GenKind,
        #[serde(default)]
        pub(super) lanes: Option<u32>,
        #[serde(default)]
        pub(super) clock_hz: Option<f64>,
        #[serde(default)]
        pub(super) fifo_depth_words: Option<u32>,
        #[serde(default)]
        pub(super) fifo_write_energy_j: Option<f64>,
        #[serde(default)]
        pub(super) fifo_read_energy_j: Option<f64>,
        #[serde(default)]
        pub(super) clock_gating: Option<bool>,
        #[serde(default)]
        pub(super) leakage_power_w: Option<f64>,
        #[serde(default)]
        pub(super) lfsr: Option<LfsrParams>,
        #[serde(default)]
        pub(super) pcmos: Option<PcmosParams>,
    }

    /// `mask_generator.pcmos` as written: exactly one of `vdd_v` and `target_p`.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct PcmosParams {
        pub(super) capacitance_f: f64,
        pub(super) noise: NoiseParams,
        #[serde(default)]
        pub(super) vdd_v: Option<f64>,
        #[serde(default)]
        pub(super) target_p: Option<f64>,
        pub(super) vdd_max_v: f64,
        pub(super) latch_energy_j: f64,
        pub(super) noise_source_power_w: f64,
        pub(super) activity: Activity,
        pub(super) function: SwitchFunction,
        pub(super) input_bit: u8,
        pub(super) nonideal: NonIdealParams,
        #[serde(default)]
        pub(super) eval_mode: EvalMode,
        /// Optional; absent = the clock is fixed (and not written back, so that a file
        /// without it serialises as it was).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub(super) delay: Option<SwitchDelayParams>,
        /// Optional; absent = today's law Φ(Vdd/2σ) (and not written back).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub(super) law: Option<SwitchLaw>,
    }

    /// `noise` as written: `rms_v` for model `rms`; `gain`, `resistance_ohm` and `temperature_k`
    /// for model `thermal`.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct NoiseParams {
        pub(super) model: NoiseModel,
        #[serde(default)]
        pub(super) rms_v: Option<f64>,
        #[serde(default)]
        pub(super) gain: Option<f64>,
        #[serde(default)]
        pub(super) resistance_ohm: Option<f64>,
        #[serde(default)]
        pub(super) temperature_k: Option<f64>,
        pub(super) bandwidth_hz: f64,
    }
}

impl From<&HwModel> for raw::HwModel {
    fn from(m: &HwModel) -> raw::HwModel {
        let (mask_generator, bus) = match &m.mask_generator {
            Generator::Software => (
                raw::MaskGenParams {
                    kind: GenKind::Software,
                    lanes: None,
                    clock_hz: None,
                    fifo_depth_words: None,
                    fifo_write_energy_j: None,
                    fifo_read_energy_j: None,
                    clock_gating: None,
                    leakage_power_w: None,
                    lfsr: None,
                    pcmos: None,
                },
                None,
            ),
            Generator::Lfsr(g) => (
                raw::MaskGenParams {
                    lfsr: Some(g.lfsr.clone()),
                    ..raw::MaskGenParams::coproc(GenKind::Lfsr, &g.coproc)
                },
                Some(g.coproc.bus.clone()),
            ),
            Generator::Pcmos(g) => (
                raw::MaskGenParams {
                    pcmos: Some(raw::PcmosParams::from(&g.pcmos)),
                    ..raw::MaskGenParams::coproc(GenKind::Pcmos, &g.coproc)
                },
                Some(g.coproc.bus.clone()),
            ),
        };
        raw::HwModel {
            format: FORMAT.to_string(),
            name: m.name.clone(),
            description: m.description.clone(),
            host: m.host.clone(),
            mask_generator,
            bus,
        }
    }
}

impl raw::MaskGenParams {
    /// The fields every coprocessor writes, with neither lane section.
    fn coproc(kind: GenKind, c: &CoprocParams) -> raw::MaskGenParams {
        raw::MaskGenParams {
            kind,
            lanes: Some(c.lanes),
            clock_hz: Some(c.clock_hz),
            fifo_depth_words: Some(c.fifo_depth_words),
            fifo_write_energy_j: Some(c.fifo_write_energy_j),
            fifo_read_energy_j: Some(c.fifo_read_energy_j),
            clock_gating: Some(c.clock_gating),
            leakage_power_w: Some(c.leakage_power_w),
            lfsr: None,
            pcmos: None,
        }
    }
}

impl From<&PcmosParams> for raw::PcmosParams {
    fn from(p: &PcmosParams) -> raw::PcmosParams {
        let (vdd_v, target_p) = match p.operating_point {
            OperatingPointSpec::Vdd(v) => (Some(v), None),
            OperatingPointSpec::TargetP(t) => (None, Some(t)),
        };
        let (rms_v, gain, resistance_ohm, temperature_k) = match p.noise.source {
            NoiseSource::Rms { rms_v } => (Some(rms_v), None, None, None),
            NoiseSource::Thermal {
                gain,
                resistance_ohm,
                temperature_k,
            } => (None, Some(gain), Some(resistance_ohm), Some(temperature_k)),
        };
        raw::PcmosParams {
            capacitance_f: p.capacitance_f,
            noise: raw::NoiseParams {
                model: p.noise.source.model(),
                rms_v,
                gain,
                resistance_ohm,
                temperature_k,
                bandwidth_hz: p.noise.bandwidth_hz,
            },
            vdd_v,
            target_p,
            vdd_max_v: p.vdd_max_v,
            latch_energy_j: p.latch_energy_j,
            noise_source_power_w: p.noise_source_power_w,
            activity: p.activity,
            function: p.function,
            input_bit: p.input_bit,
            nonideal: p.nonideal.clone(),
            eval_mode: p.eval_mode,
            delay: p.delay.clone(),
            law: p.law.as_deref().cloned(),
        }
    }
}

/// A model serialises as the file it was read from would (absent sections as `null`).
impl Serialize for HwModel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        raw::HwModel::from(self).serialize(s)
    }
}

impl HwModel {
    /// Parse and validate a model from JSON text; `origin` names the source in messages.
    pub fn from_json_str(text: &str, origin: &str) -> Result<HwModel> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let file: raw::HwModel = serde_path_to_error::deserialize(de).map_err(|e| {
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
        file.check().map_err(|e| e.context(origin))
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

    /// `psoc hw validate`: every file loaded, a line on each valid one handed to `ok` and each
    /// invalid one's error to `bad` (once: the summary error returned then repeats none).
    pub fn validate_files(
        files: &[std::path::PathBuf],
        ok: &mut dyn FnMut(&str),
        bad: &mut dyn FnMut(&Error),
    ) -> Result<()> {
        let mut failed = 0usize;
        for f in files {
            match HwModel::load(f) {
                Ok(m) => ok(&format!("{}: ok ({})", f.display(), m.name)),
                Err(e) => {
                    failed += 1;
                    bad(&e);
                }
            }
        }
        match failed {
            0 => Ok(()),
            _ => Err(Error::bad_input(format!(
                "{failed} of {} hardware file(s) invalid",
                files.len()
            ))),
        }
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

    /// Check every range and cross-field rule of a model changed in code, by the same pass
    /// (and with the same messages, naming the JSON path) as a file gets when it loads.
    pub fn validate(&self) -> Result<()> {
        raw::HwModel::from(self).check().map(drop)
    }

    /// One lane of this architecture's coprocessor: the bank of a workload that needs a single
    /// switch (or LFSR lane) per probability (`epp::supplies`, `Lanes::One`). A one-lane bank
    /// is 1/L of the file's lane array (L = the file's `mask_generator.lanes`), so `lanes`
    /// becomes 1 and the two figures the file gives for all L lanes together are scaled by 1/L:
    /// `leakage_power_w` (PCMOS and LFSR) and `pcmos.noise_source_power_w` (one amplifier per
    /// lane, `docs/hw-models.md`). Nothing else is a whole-array figure, so nothing else
    /// changes: the FIFO energies are per word, the bus's per transfer, C·Vdd² and the latch
    /// per evaluation, the LFSR's per step and per comparison; the clock, the FIFO's depth and
    /// the bus width are the bank's shape, and σ, the supply and the non-idealities are a
    /// switch's own. The leakage's 1/L share also takes 1/L of the FIFO's and the control's
    /// leakage, which a one-lane bank still has in full: slightly optimistic, by at most the
    /// file's whole leakage (1 µW on `pcmos-sa1100`, against the lane's 50 µW amplifier). The
    /// result is valid (one lane divides any bus width). A software architecture has no lanes
    /// and comes back unchanged.
    pub fn one_lane(&self) -> HwModel {
        let mut m = self.clone();
        let Some(c) = m.mask_generator.coproc_mut() else {
            return m;
        };
        let l = f64::from(c.lanes);
        c.lanes = 1;
        c.leakage_power_w /= l;
        if let Some(p) = m.mask_generator.pcmos_mut() {
            p.noise_source_power_w /= l;
        }
        m
    }
}

impl raw::HwModel {
    /// Check every range and cross-field rule, in the order the messages are specified by
    /// (`tests/data/hw-corpus/`), and build the typed model. Messages name the JSON path.
    fn check(self) -> Result<HwModel> {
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
        Ok(HwModel {
            mask_generator: self.mask_generator.check(self.bus)?,
            name: self.name,
            description: self.description,
            host: self.host,
        })
    }
}

impl raw::MaskGenParams {
    /// The generator of kind `self.kind` with the file's `bus`.
    fn check(self, bus: Option<BusParams>) -> Result<Generator> {
        let g = self;
        let kind = match g.kind {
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
                if bus.is_some() {
                    return Err(Error::bad_input(
                        "field `bus`: not allowed for mask_generator kind `software` (there is no coprocessor)",
                    ));
                }
                return Ok(Generator::Software);
            }
            GenKind::Lfsr => "lfsr",
            GenKind::Pcmos => "pcmos",
        };
        let lanes = required(g.lanes, "mask_generator.lanes", kind)?;
        int_range("mask_generator.lanes", lanes, 1, MAX_LANES)?;
        let clock_hz = required(g.clock_hz, "mask_generator.clock_hz", kind)?;
        pos("mask_generator.clock_hz", clock_hz, 1e11)?;
        let fifo_depth_words = required(g.fifo_depth_words, "mask_generator.fifo_depth_words", kind)?;
        int_range(
            "mask_generator.fifo_depth_words",
            fifo_depth_words,
            1,
            MAX_FIFO_DEPTH,
        )?;
        let fifo_write_energy_j =
            required(g.fifo_write_energy_j, "mask_generator.fifo_write_energy_j", kind)?;
        nonneg("mask_generator.fifo_write_energy_j", fifo_write_energy_j, 1e-6)?;
        let fifo_read_energy_j = required(g.fifo_read_energy_j, "mask_generator.fifo_read_energy_j", kind)?;
        nonneg("mask_generator.fifo_read_energy_j", fifo_read_energy_j, 1e-6)?;
        let clock_gating = required(g.clock_gating, "mask_generator.clock_gating", kind)?;
        let leakage_power_w = required(g.leakage_power_w, "mask_generator.leakage_power_w", kind)?;
        nonneg("mask_generator.leakage_power_w", leakage_power_w, 10.0)?;
        let bus = bus.ok_or_else(|| {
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
        let coproc = CoprocParams {
            lanes,
            clock_hz,
            fifo_depth_words,
            fifo_write_energy_j,
            fifo_read_energy_j,
            clock_gating,
            leakage_power_w,
            bus,
        };
        match (g.kind, g.lfsr, g.pcmos) {
            (GenKind::Lfsr, _, Some(_)) => Err(Error::bad_input(
                "field `mask_generator.pcmos`: not allowed for kind `lfsr`",
            )),
            (GenKind::Lfsr, None, None) => Err(Error::bad_input(
                "field `mask_generator.lfsr`: required for kind `lfsr`",
            )),
            (GenKind::Lfsr, Some(l), None) => {
                check_lfsr(&l)?;
                Ok(Generator::Lfsr(LfsrGen { coproc, lfsr: l }))
            }
            (GenKind::Pcmos, Some(_), _) => Err(Error::bad_input(
                "field `mask_generator.lfsr`: not allowed for kind `pcmos`",
            )),
            (GenKind::Pcmos, None, None) => Err(Error::bad_input(
                "field `mask_generator.pcmos`: required for kind `pcmos`",
            )),
            (GenKind::Pcmos, None, Some(p)) => Ok(Generator::Pcmos(PcmosGen {
                coproc,
                pcmos: p.check("mask_generator.pcmos")?,
            })),
            (GenKind::Software, ..) => unreachable!("returned above"),
        }
    }
}

fn check_lfsr(l: &LfsrParams) -> Result<()> {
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
    Ok(())
}

impl raw::NoiseParams {
    /// The noise source of model `self.model`; `at` is the JSON path of the pcmos section.
    fn check(self, at: &str) -> Result<NoiseParams> {
        let n = self;
        pos(&format!("{at}.noise.bandwidth_hz"), n.bandwidth_hz, 1e12)?;
        let source = match n.model {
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
                NoiseSource::Rms { rms_v: v }
            }
            NoiseModel::Thermal => {
                if n.rms_v.is_some() {
                    return Err(Error::bad_input(format!(
                        "field `{at}.noise.rms_v`: not allowed for noise model `thermal` (σ is derived)"
                    )));
                }
                let mut got = [0.0; 3];
                for (slot, (k, v, hi)) in got.iter_mut().zip([
                    ("gain", n.gain, 1e9),
                    ("resistance_ohm", n.resistance_ohm, 1e12),
                    ("temperature_k", n.temperature_k, 1000.0),
                ]) {
                    let v = v.ok_or_else(|| {
                        Error::bad_input(format!(
                            "field `{at}.noise.{k}`: required for noise model `thermal`"
                        ))
                    })?;
                    pos(&format!("{at}.noise.{k}"), v, hi)?;
                    *slot = v;
                }
                let [gain, resistance_ohm, temperature_k] = got;
                NoiseSource::Thermal {
                    gain,
                    resistance_ohm,
                    temperature_k,
                }
            }
        };
        let noise = NoiseParams {
            source,
            bandwidth_hz: n.bandwidth_hz,
        };
        if let NoiseSource::Thermal { .. } = noise.source {
            let s = noise.sigma_v();
            if !(s > 0.0 && s <= 10.0) {
                return Err(Error::out_of_range(
                    &format!("{at}.noise (derived σ, V)"),
                    s,
                    "(0, 10] V",
                ));
            }
        }
        Ok(noise)
    }
}

impl raw::PcmosParams {
    /// The switch lane; `at` is the JSON path of this section.
    fn check(self, at: &str) -> Result<PcmosParams> {
        pos(&format!("{at}.capacitance_f"), self.capacitance_f, 1e-9)?;
        let noise = self.noise.check(at)?;
        let sigma_v = noise.sigma_v();
        pos(&format!("{at}.vdd_max_v"), self.vdd_max_v, 10.0)?;
        if let Some(l) = &self.law {
            l.check(&format!("{at}.law"))?;
            let (lo, hi) = l.vdd_range_v();
            if self.vdd_max_v > hi {
                return Err(Error::out_of_range(
                    &format!("{at}.vdd_max_v"),
                    self.vdd_max_v,
                    &format!(
                        "at most the law's highest characterised supply, {hi} V (its supplies span [{lo}, {hi}] V)"
                    ),
                ));
            }
        }
        let law_range = self.law.as_ref().map(SwitchLaw::vdd_range_v);
        let operating_point = match (self.vdd_v, self.target_p) {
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
                if let Some((lo, _)) = law_range.filter(|(lo, _)| v < *lo) {
                    return Err(Error::out_of_range(
                        &format!("{at}.vdd_v"),
                        v,
                        &format!(
                            "[{lo}, vdd_max_v = {}] V, the law's characterised supplies",
                            self.vdd_max_v
                        ),
                    ));
                }
                OperatingPointSpec::Vdd(v)
            }
            (None, Some(p)) => {
                check_keep_p(&format!("{at}.target_p"), p)?;
                let vdd = match &self.law {
                    None => crate::physics::vdd_for_p(p, sigma_v),
                    Some(l) => {
                        let correct = self.function.correct_value(self.input_bit);
                        let m = sigma_v * crate::physics::phi_inv(p);
                        match l.vdd_for_margin(m, correct) {
                            Some(v) => v,
                            None => {
                                let (lo, hi) = l.vdd_range_v();
                                return Err(Error::bad_input(format!(
                                    "field `{at}.target_p`: value {p} needs a noise margin of {m:.4} V with σ = {sigma_v:.4} V, \
                                     which no supply of the law's characterised range [{lo}, {hi}] V gives"
                                )));
                            }
                        }
                    }
                };
                if vdd > self.vdd_max_v {
                    return Err(Error::bad_input(format!(
                        "field `{at}.target_p`: value {p} needs Vdd = {vdd:.4} V with σ = {sigma_v:.4} V, above vdd_max_v = {} V; valid: p ≤ {:.6}",
                        self.vdd_max_v,
                        match &self.law {
                            None => crate::physics::p_for_vdd(self.vdd_max_v, sigma_v),
                            Some(l) => crate::physics::phi(
                                l.margin_v(self.vdd_max_v, self.function.correct_value(self.input_bit))
                                    .unwrap_or(f64::NAN)
                                    / sigma_v
                            ),
                        }
                    )));
                }
                OperatingPointSpec::TargetP(p)
            }
        };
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
        let p = PcmosParams {
            capacitance_f: self.capacitance_f,
            noise,
            operating_point,
            vdd_max_v: self.vdd_max_v,
            latch_energy_j: self.latch_energy_j,
            noise_source_power_w: self.noise_source_power_w,
            activity: self.activity,
            function: self.function,
            input_bit: self.input_bit,
            nonideal: self.nonideal,
            eval_mode: self.eval_mode,
            delay: match self.delay {
                Some(d) => Some(check_delay(d, &format!("{at}.delay"))?),
                None => None,
            },
            law: self.law.map(Box::new),
        };
        if p.eval_mode == EvalMode::Fast && p.has_nonideality() {
            return Err(Error::bad_input(format!(
                "field `{at}.eval_mode`: value \"fast\" needs i.i.d. noise, but a non-ideality is on \
                 (temporal_correlation, common_mode_fraction > 0 or offset_sigma_v > 0); valid: \"exact\" or \"auto\""
            )));
        }
        Ok(p)
    }
}

/// The switch-delay block at JSON path `at`: each number in its range, checked in the order
/// of the fields (the threshold after n and T, which bound it from below).
fn check_delay(d: SwitchDelayParams, at: &str) -> Result<SwitchDelayParams> {
    pos(&format!("{at}.nominal_delay_s"), d.nominal_delay_s, 1e-3)?;
    pos(&format!("{at}.nominal_vdd_v"), d.nominal_vdd_v, 10.0)?;
    closed(&format!("{at}.alpha"), d.alpha, 1.0, 2.0)?;
    closed(
        &format!("{at}.subthreshold_slope_factor"),
        d.subthreshold_slope_factor,
        1.0,
        2.0,
    )?;
    pos(&format!("{at}.temperature_k"), d.temperature_k, 1000.0)?;
    // Below 2·n·φ_t the threshold is within thermal noise of zero and the model's delay is
    // no longer monotone in Vdd (docs/hw-models.md, "Switch delay").
    let floor = 2.0 * d.subthreshold_slope_factor * crate::physics::thermal_voltage_v(d.temperature_k);
    if !(d.threshold_v.is_finite() && d.threshold_v >= floor && d.threshold_v < d.nominal_vdd_v) {
        return Err(Error::out_of_range(
            &format!("{at}.threshold_v"),
            readable(d.threshold_v),
            &format!(
                "[2·n·φ_t = {floor:.4}, nominal_vdd_v = {}) V (φ_t = kT/q at temperature_k = {} K)",
                readable(d.nominal_vdd_v),
                readable(d.temperature_k)
            ),
        ));
    }
    closed(&format!("{at}.logic_depth"), d.logic_depth, 1.0, 1e6)?;
    Ok(d)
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
pub fn check_keep_for(g: &Generator, path: &str, p: f64) -> Result<()> {
    match g {
        Generator::Pcmos(_) => check_keep_p(path, p),
        Generator::Lfsr(l) => {
            // The clamp keeps the shift defined for a model changed in code and not re-checked.
            let k = l.lfsr.compare_bits.clamp(1, 32);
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
        Generator::Software => {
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

/// A finite value in [lo, hi].
fn closed(path: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::out_of_range(
            path,
            readable(v),
            &format!("[{}, {}]", readable(lo), readable(hi)),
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn shipped() -> Vec<(String, HwModel)> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("hw-models");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        files
            .into_iter()
            .map(|p| (p.display().to_string(), HwModel::load(&p).unwrap()))
            .collect()
    }

    #[test]
    fn a_model_serialises_to_a_file_that_reads_back_as_the_same_model() {
        let all = shipped();
        let kinds: Vec<GenKind> = all.iter().map(|(_, m)| m.mask_generator.kind()).collect();
        for k in [GenKind::Software, GenKind::Lfsr, GenKind::Pcmos] {
            assert!(kinds.contains(&k), "no shipped file of kind {k:?}");
        }
        for (name, m) in all {
            let text = serde_json::to_string(&m).unwrap();
            let back = HwModel::from_json_str(&text, &name).unwrap();
            assert_eq!(back, m, "{name}");
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            assert_eq!(v["format"], FORMAT);
            assert_eq!(v["bus"].is_null(), m.mask_generator.coproc().is_none(), "{name}");
        }
    }

    #[test]
    fn each_variant_carries_what_its_file_gave() {
        for (name, m) in shipped() {
            let raw: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&name).unwrap()).unwrap();
            let g = &raw["mask_generator"];
            match &m.mask_generator {
                Generator::Software => assert_eq!(g["kind"], "software"),
                Generator::Lfsr(l) => {
                    assert_eq!(g["lanes"], l.coproc.lanes);
                    assert_eq!(g["lfsr"]["seed"], l.lfsr.seed);
                    assert_eq!(raw["bus"]["width_bits"], l.coproc.bus.width_bits);
                }
                Generator::Pcmos(p) => {
                    assert_eq!(g["lanes"], p.coproc.lanes);
                    let pc = &g["pcmos"];
                    match p.pcmos.operating_point {
                        OperatingPointSpec::Vdd(v) => assert_eq!(pc["vdd_v"], v),
                        OperatingPointSpec::TargetP(t) => assert_eq!(pc["target_p"], t),
                    }
                    match p.pcmos.noise.source {
                        NoiseSource::Rms { rms_v } => assert_eq!(pc["noise"]["rms_v"], rms_v),
                        NoiseSource::Thermal { gain, .. } => assert_eq!(pc["noise"]["gain"], gain),
                    }
                }
            }
        }
    }

    #[test]
    fn a_model_changed_in_code_is_checked_by_the_load_rules() {
        let mut m = HwModel::default_model();
        m.mask_generator.coproc_mut().unwrap().lanes = 0;
        let e = m.validate().unwrap_err();
        assert!(e.message.contains("field `mask_generator.lanes`: value 0"), "{e}");
        let mut m = HwModel::default_model();
        m.mask_generator.pcmos_mut().unwrap().operating_point = OperatingPointSpec::TargetP(0.5);
        let e = m.validate().unwrap_err();
        assert!(e.message.contains("mask_generator.pcmos.target_p"), "{e}");
        // Dropping the coprocessor drops its bus with it: a valid software architecture.
        let mut m = HwModel::default_model();
        m.mask_generator = Generator::Software;
        m.validate().unwrap();
    }

    /// A one-lane bank is 1/L of the file's lanes: one lane, 1/L of the leakage and (PCMOS)
    /// of the noise sources' power, every other field as the file gives it; still valid.
    #[test]
    fn one_lane_takes_a_lanes_share_of_the_whole_array_figures() {
        let mut seen = [false; 2];
        for (name, m) in shipped() {
            let one = m.one_lane();
            let Some(c) = m.mask_generator.coproc() else {
                assert_eq!(one, m, "{name}: software has no lanes");
                continue;
            };
            one.validate().unwrap();
            let l = f64::from(c.lanes);
            assert!(l > 1.0, "{name}: a shipped coprocessor has several lanes");
            let mut want = m.clone();
            let wc = want.mask_generator.coproc_mut().unwrap();
            wc.lanes = 1;
            wc.leakage_power_w = c.leakage_power_w / l;
            if let Some(p) = want.mask_generator.pcmos_mut() {
                p.noise_source_power_w = m.mask_generator.pcmos().unwrap().noise_source_power_w / l;
                seen[0] = true;
            } else {
                seen[1] = true;
            }
            assert_eq!(one, want, "{name}");
        }
        assert_eq!(seen, [true, true], "a shipped PCMOS and a shipped LFSR file");
        // pcmos-sa1100: 1.6 mW for 32 amplifiers is 50 µW for one.
        let one = HwModel::default_model().one_lane();
        let p = one.mask_generator.pcmos().unwrap();
        assert!(
            (p.noise_source_power_w - 50e-6).abs() < 1e-18,
            "{}",
            p.noise_source_power_w
        );
    }

    /// The 0.25 µm delay block of `hw-models/pcmos-sa1100-delay.json` (also the chip's tests').
    pub(crate) fn delay_block() -> SwitchDelayParams {
        SwitchDelayParams {
            model: DelayModel::AlphaPower,
            nominal_delay_s: 100e-12,
            nominal_vdd_v: 2.5,
            threshold_v: 0.5,
            alpha: 1.3,
            subthreshold_slope_factor: 1.45,
            temperature_k: 300.0,
            logic_depth: 2.0,
        }
    }

    #[test]
    fn the_delay_block_is_optional_and_every_field_is_checked() {
        // Without it a model serialises as before: no `delay` key at all.
        let m = HwModel::default_model();
        assert_eq!(m.mask_generator.pcmos().unwrap().delay, None);
        let v: serde_json::Value = serde_json::to_value(&m).unwrap();
        assert!(v["mask_generator"]["pcmos"].get("delay").is_none());
        // With it, it reads back as given.
        let mut m = HwModel::default_model();
        m.mask_generator.pcmos_mut().unwrap().delay = Some(delay_block());
        m.validate().unwrap();
        let text = serde_json::to_string(&m).unwrap();
        assert_eq!(HwModel::from_json_str(&text, "x").unwrap(), m);
        let at = "mask_generator.pcmos.delay";
        type Edit = fn(&mut SwitchDelayParams);
        let cases: [(Edit, &str, &str); 12] = [
            (|d| d.nominal_delay_s = -1e-10, "nominal_delay_s", "(0, 0.001]"),
            (|d| d.nominal_delay_s = f64::NAN, "nominal_delay_s", "(0, 0.001]"),
            (|d| d.nominal_vdd_v = 0.0, "nominal_vdd_v", "(0, 10]"),
            (|d| d.alpha = 0.0, "alpha", "[1, 2]"),
            (|d| d.alpha = -1.0, "alpha", "[1, 2]"),
            (|d| d.alpha = 3.5, "alpha", "[1, 2]"),
            (|d| d.alpha = f64::NAN, "alpha", "[1, 2]"),
            (
                |d| d.subthreshold_slope_factor = 0.9,
                "subthreshold_slope_factor",
                "[1, 2]",
            ),
            (|d| d.temperature_k = 0.0, "temperature_k", "(0, 1000]"),
            (|d| d.threshold_v = 2.5, "threshold_v", "nominal_vdd_v = 2.5) V"),
            (
                |d| d.threshold_v = 0.05,
                "threshold_v",
                "[2·n·φ_t = 0.0750, nominal_vdd_v = 2.5) V",
            ),
            (|d| d.logic_depth = 0.5, "logic_depth", "[1, 1e6]"),
        ];
        for (edit, field, range) in cases {
            let mut d = delay_block();
            edit(&mut d);
            let mut m = HwModel::default_model();
            m.mask_generator.pcmos_mut().unwrap().delay = Some(d);
            let e = m.validate().unwrap_err();
            assert!(
                e.message.contains(&format!("field `{at}.{field}`: value"))
                    && e.message.contains("valid: ")
                    && e.message.contains(range),
                "{field}: {e}"
            );
        }
    }
}
