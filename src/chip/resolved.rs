//! The resolved view of a hardware model: every parameter of a `psoc-hw/1` file together with
//! the values derived from it (what `psoc hw show` prints and what reports write beside results).
//!
//! Derived values, all in SI base units (see `docs/hw-models.md`):
//! - host: cycle time, energy and time of one software mask bit (E_flux,β and T_flux,β of eq. 5);
//! - PCMOS: σ from the noise source (σ = G·√(4kTRΔf) or given), Vdd for the target p or p for
//!   the given Vdd (p = Φ(Vdd/2σ)), with a delay model the switch delay t_d(Vdd), f_max and the
//!   effective clock min(clock_hz, f_max) that everything per cycle is taken at, the AR(1)
//!   coefficient ρ = exp(−2πΔf/f_clk), the spread of the lanes' p_i under the per-lane
//!   threshold offsets;
//! - every generator: bits per second, and the energy of one mask bit split by ledger entry,
//!   with the noise source and leakage amortised over the bits of a full-rate cycle.

use crate::chip::{pcmos, switch};
use crate::error::{Error, Result};
use crate::hw::{
    Activity, BusParams, DelayModel, EvalMode, GenKind, Generator, HwModel, LfsrParams, NoiseModel,
    NoiseSource, OperatingPointSpec, PcmosParams,
};
use crate::physics;
use serde::Serialize;

/// A hardware model with its derived values.
#[derive(Debug, Clone, Serialize)]
pub struct Resolved {
    /// Architecture name (from the file).
    pub name: String,
    /// Kind of mask generator.
    pub kind: GenKind,
    /// Host-side derived values.
    pub host: HostDerived,
    /// Coprocessor-level derived values; absent for kind `software`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generator: Option<GeneratorDerived>,
    /// Bus-derived values; absent for kind `software`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bus: Option<BusDerived>,
    /// PCMOS switch operating point; present for kind `pcmos`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pcmos: Option<PcmosDerived>,
    /// LFSR lane values; present for kind `lfsr`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lfsr: Option<LfsrDerived>,
    /// The parameters exactly as given (validated). Serialised without the absent optional
    /// fields, so this object is itself a valid `psoc-hw/1` file.
    #[serde(serialize_with = "without_nulls")]
    pub parameters: HwModel,
}

/// Host values derived from `host`.
#[derive(Debug, Clone, Serialize)]
pub struct HostDerived {
    pub clock_hz: f64,
    /// T_cycle,host = 1 / clock_hz, s.
    pub cycle_time_s: f64,
    /// E_cycle,host, J.
    pub energy_per_cycle_j: f64,
    /// Host cycles per software mask bit.
    pub software_rng_cycles_per_bit: f64,
    /// E_flux,β: energy of one software mask bit = cycles_per_bit × software_rng energy per cycle, J.
    pub software_rng_energy_per_bit_j: f64,
    /// T_flux,β: time of one software mask bit = cycles_per_bit / clock_hz, s.
    pub software_rng_time_per_bit_s: f64,
    /// Software mask bits per second if the host did nothing else, bit/s.
    pub software_rng_bits_per_s: f64,
    /// E_flux,β / E_cycle,host: the energy factor of eq. 5 (dimensionless); absent when the
    /// host's energy per cycle is zero (the ratio is then undefined).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eq5_energy_ratio: Option<f64>,
    /// T_flux,β / T_cycle,host: the time factor of eq. 5 (dimensionless; = cycles per bit).
    pub eq5_time_ratio: f64,
    /// The MLP's number format, in words (`host.fixed_point`): widths and how the fraction
    /// bits are chosen.
    pub number_format: String,
}

/// Coprocessor values common to LFSR and PCMOS generators.
#[derive(Debug, Clone, Serialize)]
pub struct GeneratorDerived {
    pub lanes: u32,
    /// The clock the coprocessor runs at, Hz: `mask_generator.clock_hz`, or with a PCMOS delay
    /// model min(clock_hz, f_max(Vdd)) (`pcmos.delay`).
    pub clock_hz: f64,
    /// 1 / clock_hz, s.
    pub cycle_time_s: f64,
    /// Mask bits produced per second at full rate (lanes × clock_hz), bit/s.
    pub bits_per_s: f64,
    /// FIFO capacity, bits (depth × bus width).
    pub fifo_capacity_bits: u64,
    /// Whether a full FIFO gates the lanes' clock.
    pub clock_gating: bool,
    /// Energy of one mask bit at full rate, by ledger entry.
    pub energy_per_bit: EnergyPerBit,
    /// Power of the lanes (and FIFO/bus delivery) at full rate = delivered energy per bit ×
    /// bits_per_s, W.
    pub power_full_rate_w: f64,
}

/// Energy of one mask bit, split by ledger entry (J). Entries that do not apply to the
/// generator kind are omitted. `lane_total_j` covers the lanes (switch or LFSR, latch or
/// comparator, noise source, leakage); `delivered_total_j` adds the FIFO and bus per bit.
#[derive(Debug, Clone, Default, Serialize)]
pub struct EnergyPerBit {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switch_eval_j: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latch_j: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_source_j: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lfsr_step_j: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comparator_j: Option<f64>,
    pub coproc_leakage_j: f64,
    pub lane_total_j: f64,
    pub fifo_write_j: f64,
    pub fifo_read_j: f64,
    pub bus_transfer_j: f64,
    pub delivered_total_j: f64,
}

/// Bus values derived from `bus` and the host clock.
#[derive(Debug, Clone, Serialize)]
pub struct BusDerived {
    pub width_bits: u32,
    pub latency_cycles: u32,
    /// latency_cycles / host clock, s.
    pub latency_s: f64,
    pub energy_per_transfer_j: f64,
    /// energy_per_transfer_j / width_bits, J.
    pub energy_per_bit_j: f64,
    /// Highest rate the host can pull bits at, width / latency_s, bit/s; absent when the
    /// latency is zero (the bus then never limits).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_bits_per_s: Option<f64>,
}

/// Where the PCMOS operating point came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OperatingFrom {
    /// `vdd_v` given; p derived.
    VddV,
    /// `target_p` given; Vdd derived.
    TargetP,
    /// A keep probability given on the command line overrides the file.
    KeepP,
}

/// The PCMOS switch at its operating point.
#[derive(Debug, Clone, Serialize)]
pub struct PcmosDerived {
    pub noise_model: NoiseModel,
    /// σ, RMS noise at the output node, V.
    pub sigma_v: f64,
    /// For model `thermal`: the unamplified Johnson noise √(4kTRΔf), V.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thermal_input_rms_v: Option<f64>,
    pub operating_point_from: OperatingFrom,
    /// Supply of the switches, V.
    pub vdd_v: f64,
    /// Probability of correctness p = Φ(Vdd / 2σ) of an offset-free switch.
    pub p: f64,
    /// The switch's correct output value for its function and input bit.
    pub correct_value: u8,
    /// Probability that a lane outputs 1 (p if the correct value is 1, else 1 − p).
    pub p_one: f64,
    pub vdd_max_v: f64,
    /// Highest p reachable at vdd_max_v.
    pub p_at_vdd_max: f64,
    /// C·Vdd², energy of one charging of the switched node, J.
    pub switching_energy_j: f64,
    pub activity: Activity,
    /// Expected charging events per evaluation: 1 (dynamic) or P(0→1) = p_one·(1 − p_one)
    /// for i.i.d. bits (static).
    pub charges_per_eval: f64,
    /// AR(1) coefficient of the noise sampled at the clock, exp(−2π·Δf/f_clk), whether or
    /// not temporal correlation is simulated.
    pub rho_noise: f64,
    pub temporal_correlation: bool,
    /// ρ as simulated: rho_noise if temporal correlation is on, else 0.
    pub rho: f64,
    pub common_mode_fraction: f64,
    pub offset_sigma_v: f64,
    pub chip_seed: u64,
    /// Evaluation mode the simulator will use (auto resolved).
    pub eval_mode: EvalMode,
    /// In fast mode, the P(bit = 1) the bit-sliced generator realises: p_one quantised to
    /// 2^-16 (`pcmos::FAST_PRECISION_BITS`); absent in exact mode, where p is not quantised.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_one_fast_quantized: Option<f64>,
    /// Spread over lanes of the per-lane probability of correctness p_i, from the chip's
    /// threshold offsets (`pcmos::lane_offsets_v`).
    pub lane_p: LaneSpread,
    /// The switch delay at this Vdd and the clock it allows; absent without a delay model
    /// (the clock is then `mask_generator.clock_hz` whatever Vdd).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay: Option<DelayDerived>,
}

/// The switch delay at the operating point and the coprocessor clock that follows.
#[derive(Debug, Clone, Serialize)]
pub struct DelayDerived {
    pub model: DelayModel,
    /// φ_t = k·T/q at the model's temperature, V.
    pub thermal_voltage_v: f64,
    /// t_d(Vdd), the delay of one switch evaluation at this supply, s.
    pub switch_delay_s: f64,
    /// Switch delays per coprocessor cycle.
    pub logic_depth: f64,
    /// f_max = 1 / (logic_depth · t_d(Vdd)), Hz.
    pub f_max_hz: f64,
    /// `mask_generator.clock_hz`, the clock the design targets (the clock tree's ceiling), Hz.
    pub design_clock_hz: f64,
    /// min(design_clock_hz, f_max_hz): the clock the coprocessor runs at (also
    /// `generator.clock_hz`), Hz.
    pub effective_clock_hz: f64,
    /// True when f_max_hz < design_clock_hz.
    pub clock_limited_by_delay: bool,
}

/// Summary of the lanes' p_i (population statistics over the chip's lanes).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LaneSpread {
    pub min: f64,
    pub mean: f64,
    pub max: f64,
    pub std: f64,
}

/// LFSR lane values.
#[derive(Debug, Clone, Serialize)]
pub struct LfsrDerived {
    pub width_bits: u32,
    pub compare_bits: u32,
    /// Resolution of p, 2^-compare_bits.
    pub p_resolution: f64,
    /// LFSR bit steps per mask bit (= compare_bits).
    pub steps_per_bit: u32,
    /// For a given keep p: the quantised p = round(p·2^k)/2^k the comparator realises.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_quantized: Option<f64>,
}

/// Serialise a model as JSON with absent optional fields left out rather than written as
/// `null`, so that the output reads back as the same model.
fn without_nulls<S: serde::Serializer>(m: &HwModel, s: S) -> std::result::Result<S::Ok, S::Error> {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(o) => {
                o.retain(|_, x| !x.is_null());
                o.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v = serde_json::to_value(m).map_err(serde::ser::Error::custom)?;
    strip(&mut v);
    v.serialize(s)
}

/// Resolve a model (validated when it loaded; one changed in code is re-checked by
/// [`HwModel::validate`] first). `keep_p`, if given, overrides the PCMOS operating point (Vdd is
/// chosen for that p; an error if it needs more than vdd_max_v) and sets the LFSR comparator's
/// quantised p.
pub fn resolve(model: &HwModel, keep_p: Option<f64>) -> Result<Resolved> {
    if let Some(p) = keep_p {
        crate::hw::check_keep_for(&model.mask_generator, "keep", p).map_err(Error::into_unservable)?;
    }
    let h = &model.host;
    let host = HostDerived {
        clock_hz: h.clock_hz,
        cycle_time_s: 1.0 / h.clock_hz,
        energy_per_cycle_j: h.energy_per_cycle_j,
        software_rng_cycles_per_bit: h.software_rng.cycles_per_bit,
        software_rng_energy_per_bit_j: h.software_rng.cycles_per_bit * h.software_rng.energy_per_cycle_j,
        software_rng_time_per_bit_s: h.software_rng.cycles_per_bit / h.clock_hz,
        software_rng_bits_per_s: h.clock_hz / h.software_rng.cycles_per_bit,
        // With zero energy per host cycle the ratio is undefined; omit it rather than
        // print an infinity (JSON has none) or a made-up number.
        eq5_energy_ratio: (h.energy_per_cycle_j > 0.0).then(|| {
            h.software_rng.cycles_per_bit * h.software_rng.energy_per_cycle_j / h.energy_per_cycle_j
        }),
        eq5_time_ratio: h.software_rng.cycles_per_bit,
        number_format: {
            let f = &h.fixed_point;
            let how = match f.mode {
                crate::hw::FormatMode::Fixed => format!("fixed: {} fraction bits everywhere", f.frac_bits),
                crate::hw::FormatMode::Auto => format!(
                    "auto: fraction bits per layer from the weights and {} calibration observations, {} bit(s) of headroom",
                    f.calibration_samples, f.headroom_bits
                ),
            };
            format!("{}-bit words, {}-bit accumulator; {how}", f.word_bits, f.acc_bits)
        },
    };
    let mut out = Resolved {
        name: model.name.clone(),
        kind: model.mask_generator.kind(),
        host,
        generator: None,
        bus: None,
        pcmos: None,
        lfsr: None,
        parameters: model.clone(),
    };
    let c = match &model.mask_generator {
        Generator::Software => return Ok(out),
        Generator::Lfsr(g) => &g.coproc,
        Generator::Pcmos(g) => &g.coproc,
    };
    let (lanes, bus) = (c.lanes, &c.bus);
    // The PCMOS operating point first: with a delay model it sets the clock the coprocessor
    // runs at, which every per-bit and per-second figure below is taken at.
    let (pcmos, clock_hz) = match &model.mask_generator {
        Generator::Pcmos(g) => {
            let (d, f) = resolve_pcmos(&g.pcmos, c.clock_hz, lanes, keep_p)?;
            (Some(d), f)
        }
        _ => (None, c.clock_hz),
    };
    let bits_per_s = f64::from(lanes) * clock_hz;
    let mut e = EnergyPerBit {
        coproc_leakage_j: c.leakage_power_w / bits_per_s,
        ..EnergyPerBit::default()
    };
    match (&model.mask_generator, pcmos) {
        (Generator::Pcmos(g), Some(d)) => {
            let p = &g.pcmos;
            e.switch_eval_j = Some(d.switching_energy_j * d.charges_per_eval);
            e.latch_j = Some(p.latch_energy_j);
            e.noise_source_j = Some(p.noise_source_power_w / bits_per_s);
            out.pcmos = Some(d);
        }
        (Generator::Lfsr(g), _) => {
            let l = &g.lfsr;
            e.lfsr_step_j = Some(f64::from(l.compare_bits) * l.energy_per_step_j);
            e.comparator_j = Some(l.comparator_energy_j);
            out.lfsr = Some(resolve_lfsr(l, keep_p));
        }
        _ => unreachable!("software returned above; a PCMOS generator has its operating point"),
    }
    e.lane_total_j = [
        e.switch_eval_j,
        e.latch_j,
        e.noise_source_j,
        e.lfsr_step_j,
        e.comparator_j,
    ]
    .iter()
    .flatten()
    .sum::<f64>()
        + e.coproc_leakage_j;
    let width = f64::from(bus.width_bits);
    e.fifo_write_j = c.fifo_write_energy_j / width;
    e.fifo_read_j = c.fifo_read_energy_j / width;
    e.bus_transfer_j = bus.energy_per_transfer_j / width;
    e.delivered_total_j = e.lane_total_j + e.fifo_write_j + e.fifo_read_j + e.bus_transfer_j;
    out.generator = Some(GeneratorDerived {
        lanes,
        clock_hz,
        cycle_time_s: 1.0 / clock_hz,
        bits_per_s,
        fifo_capacity_bits: u64::from(c.fifo_depth_words) * u64::from(bus.width_bits),
        clock_gating: c.clock_gating,
        power_full_rate_w: e.delivered_total_j * bits_per_s,
        energy_per_bit: e,
    });
    out.bus = Some(resolve_bus(bus, model.host.clock_hz));
    Ok(out)
}

fn resolve_bus(b: &BusParams, host_clock_hz: f64) -> BusDerived {
    let latency_s = f64::from(b.latency_cycles) / host_clock_hz;
    BusDerived {
        width_bits: b.width_bits,
        latency_cycles: b.latency_cycles,
        latency_s,
        energy_per_transfer_j: b.energy_per_transfer_j,
        energy_per_bit_j: b.energy_per_transfer_j / f64::from(b.width_bits),
        max_bits_per_s: (b.latency_cycles > 0).then(|| f64::from(b.width_bits) / latency_s),
    }
}

fn resolve_lfsr(l: &LfsrParams, keep_p: Option<f64>) -> LfsrDerived {
    let scale = (f64::from(l.compare_bits)).exp2();
    LfsrDerived {
        width_bits: l.width_bits,
        compare_bits: l.compare_bits,
        p_resolution: 1.0 / scale,
        steps_per_bit: l.compare_bits,
        p_quantized: keep_p.map(|p| (p * scale).round() / scale),
    }
}

/// The switch at its operating point, and the clock the coprocessor runs at there (Hz).
fn resolve_pcmos(
    p: &PcmosParams,
    clock_hz: f64,
    lanes: u32,
    keep_p: Option<f64>,
) -> Result<(PcmosDerived, f64)> {
    let n = &p.noise;
    let thermal_input_rms_v = match n.source {
        NoiseSource::Rms { .. } => None,
        NoiseSource::Thermal {
            resistance_ohm,
            temperature_k,
            ..
        } => Some(physics::thermal_sigma_v(
            1.0,
            resistance_ohm,
            n.bandwidth_hz,
            temperature_k,
        )),
    };
    // The simulator's own operating point (pcmos::OperatingPoint), so that what `hw show`
    // reports is what a run uses.
    let (from, op) = match keep_p {
        Some(k) => (
            OperatingFrom::KeepP,
            switch::OperatingPoint::for_keep_p(p, clock_hz, k).map_err(|e| e.in_field_context("keep"))?,
        ),
        None => (
            match p.operating_point {
                OperatingPointSpec::Vdd(_) => OperatingFrom::VddV,
                OperatingPointSpec::TargetP(_) => OperatingFrom::TargetP,
            },
            switch::OperatingPoint::new(p, clock_hz)?,
        ),
    };
    let (sigma_v, vdd_v, prob) = (op.sigma_v, op.vdd_v, op.p);
    let correct = u8::from(op.correct_value());
    let p_one = op.p_one();
    // Static CMOS draws C·Vdd² from the supply only when the output rises; for i.i.d. bits a
    // rise happens with probability P(prev = 0)·P(now = 1).
    let charges_per_eval = match p.activity {
        Activity::Dynamic => 1.0,
        Activity::Static => p_one * (1.0 - p_one),
    };
    let rho_noise = physics::ar1_rho(n.bandwidth_hz, op.effective_clock_hz);
    let delay = match (&p.delay, op.switch_delay_s, op.f_max_hz) {
        (Some(d), Some(t), Some(f)) => Some(DelayDerived {
            model: d.model,
            thermal_voltage_v: physics::thermal_voltage_v(d.temperature_k),
            switch_delay_s: t,
            logic_depth: d.logic_depth,
            f_max_hz: f,
            design_clock_hz: op.design_clock_hz,
            effective_clock_hz: op.effective_clock_hz,
            clock_limited_by_delay: op.clock_limited_by_delay,
        }),
        _ => None,
    };
    let ni = &p.nonideal;
    let eval_mode = match p.eval_mode {
        EvalMode::Auto if p.has_nonideality() => EvalMode::Exact,
        EvalMode::Auto => EvalMode::Fast,
        m => m,
    };
    let p_one_fast_quantized = match eval_mode {
        EvalMode::Fast => Some(
            crate::rng::bernoulli::BernoulliWords::new(p_one, pcmos::FAST_PRECISION_BITS, 0)?.quantized_p(),
        ),
        _ => None,
    };
    // lanes ≤ hw::MAX_LANES (validated), so this allocation is bounded.
    let lane_ps: Vec<f64> = switch::lane_offsets_v(ni, lanes as usize)
        .iter()
        .map(|&off| switch::lane_p(&op, off, p.function, p.input_bit))
        .collect();
    let lane_p = spread(&lane_ps);
    let d = PcmosDerived {
        noise_model: n.source.model(),
        sigma_v,
        thermal_input_rms_v,
        operating_point_from: from,
        vdd_v,
        p: prob,
        correct_value: correct,
        p_one,
        vdd_max_v: p.vdd_max_v,
        p_at_vdd_max: p.p_at_vdd(p.vdd_max_v),
        switching_energy_j: op.charge_energy_j,
        activity: p.activity,
        charges_per_eval,
        rho_noise,
        temporal_correlation: ni.temporal_correlation,
        rho: op.rho,
        common_mode_fraction: ni.common_mode_fraction,
        offset_sigma_v: ni.offset_sigma_v,
        chip_seed: ni.chip_seed,
        eval_mode,
        p_one_fast_quantized,
        lane_p,
        delay,
    };
    Ok((d, op.effective_clock_hz))
}

/// Population min / mean / max / standard deviation of a non-empty slice.
fn spread(xs: &[f64]) -> LaneSpread {
    let n = xs.len() as f64;
    let min = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let max = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if min == max {
        // Identical lanes: report the exact value and zero spread, not summation round-off.
        return LaneSpread {
            min,
            mean: min,
            max,
            std: 0.0,
        };
    }
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    LaneSpread {
        min,
        mean,
        max,
        std: var.sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_population_statistics() {
        let s = spread(&[0.7, 0.8, 0.9]);
        assert_eq!((s.min, s.max), (0.7, 0.9));
        assert!((s.mean - 0.8).abs() < 1e-15);
        assert!((s.std - (0.02f64 / 3.0).sqrt()).abs() < 1e-15);
        let s = spread(&[0.8; 5]);
        assert_eq!((s.mean, s.std), (0.8, 0.0));
    }

    #[test]
    fn default_model_resolves_with_consistent_energy_parts() {
        let m = HwModel::default_model();
        let r = resolve(&m, None).unwrap();
        let g = r.generator.as_ref().unwrap();
        let e = &g.energy_per_bit;
        let p = r.pcmos.as_ref().unwrap();
        // Noise source and leakage amortised over L bits per cycle at full rate.
        let mp = m.mask_generator.pcmos().unwrap();
        assert_eq!(e.noise_source_j, Some(mp.noise_source_power_w / g.bits_per_s));
        assert_eq!(e.switch_eval_j, Some(p.switching_energy_j));
        let sum =
            e.switch_eval_j.unwrap() + e.latch_j.unwrap() + e.noise_source_j.unwrap() + e.coproc_leakage_j;
        assert!((e.lane_total_j - sum).abs() <= 1e-15 * sum);
        assert!((g.power_full_rate_w - e.delivered_total_j * g.bits_per_s).abs() < 1e-15);
        // Software has no generator section.
        let mut sw = m.clone();
        sw.mask_generator = Generator::Software;
        let r = resolve(&sw, None).unwrap();
        assert!(r.generator.is_none() && r.pcmos.is_none() && r.bus.is_none());
    }
}
