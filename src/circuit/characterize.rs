//! The characterisation: a plan (supplies, corner, noise, samples, seed), split into benches
//! that run as ngspice processes side by side, and what they measure, per supply:
//! - p of correctness for input 0 and for input 1, by Monte Carlo transients under psoc's own
//!   noise waveform, with its exact (Clopper–Pearson) 95 % interval, beside today's law
//!   Φ(Vdd/2σ) and the switching-threshold law Φ(margin/σ) at the same σ, and the fraction of
//!   samples on which each law, shown the very same noise sample, gives the circuit's bit;
//! - the switching threshold V_M from the DC transfer curve;
//! - the propagation delays, the supply charge per cycle, the leakage, and from them the
//!   switching energy per output rising event.

use super::netlist::{Bench, BenchTiming, DC_FILE, Inverter, NoiseCase, NoiseSourceKind, SAMPLES_FILE};
use super::ngspice::{Ngspice, RunOutput, Table};
use super::noise::HeldNoise;
use super::process::Corner;
use crate::error::{Error, Result};
use crate::physics::{p_for_vdd, phi};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Confidence of the stated intervals on p.
pub const CONFIDENCE: f64 = 0.95;

/// What to characterise: plain, documented parameters (SI units, the unit in every name).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    pub corner: Corner,
    /// Simulation temperature, °C.
    pub temperature_c: f64,
    pub inverter: Inverter,
    /// Supplies, V, each in the process's accepted range.
    pub supplies_v: Vec<f64>,
    /// RMS of the noise at the inverter's input node, V.
    pub sigma_v: f64,
    pub timing: BenchTiming,
    /// Noise samples (sampler readings) per supply and input value.
    pub samples: usize,
    /// Seed of every noise waveform: the waveform at supply V and input b has index
    /// 2·round(V / 0.1 mV) + b, so a point keeps its noise whatever other supplies a plan has.
    pub seed: u64,
    /// Step of the DC sweep, V.
    pub dc_step_v: f64,
    /// How the noise enters the netlist (the same waveform either way).
    pub noise_source: NoiseSourceKind,
    /// Noise cases per noise bench. The copies of one bench share its time steps, so a
    /// bench's cost grows about as the square of its cases: small benches, each paying the
    /// library's load, are cheaper in all (2 cases: 29 s against 9 cases: 500 s of CPU for 2000
    /// samples each, measured here).
    #[serde(default = "two")]
    pub cases_per_bench: usize,
}

fn two() -> usize {
    2
}

/// One input value at one supply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputResult {
    /// The inverter's input: 0 (held at 0 V) or 1 (held at Vdd).
    pub input_bit: u8,
    /// The output the switch should give: the complement of its input.
    pub correct_output: u8,
    pub samples: u64,
    /// Samples on which the sampled output was not the correct one.
    pub errors: u64,
    /// Measured probability of correctness, 1 − errors/samples.
    pub p: f64,
    /// Its exact 95 % (Clopper–Pearson) interval.
    pub p_lower: f64,
    pub p_upper: f64,
    /// Today's law at the same σ: Φ(Vdd/2σ).
    pub p_law: f64,
    /// The switching-threshold law at the same σ: Φ(V_M/σ) for input 0, Φ((Vdd − V_M)/σ) for
    /// input 1, with V_M from this supply's DC transfer curve.
    pub p_threshold_law: f64,
    /// Fraction of samples on which today's law, shown the same noise sample (error when it
    /// carries the input past Vdd/2), gives the circuit's bit.
    pub agreement_law: f64,
    /// The same for the switching-threshold law (error when the sample carries the input past V_M).
    pub agreement_threshold_law: f64,
    /// RMS of the noise samples drawn, V.
    pub noise_rms_v: f64,
    /// The sampled output bit (1: above Vdd/2) of every sample, in order, four to a hex digit,
    /// the first sample in the digit's highest bit.
    pub bits_hex: String,
}

/// `bits` packed four to a hex digit, the first in the highest bit (the last digit padded with 0).
pub fn bits_to_hex(bits: &[u8]) -> String {
    bits.chunks(4)
        .map(|c| {
            let v = c
                .iter()
                .enumerate()
                .fold(0u32, |a, (i, &b)| a | (u32::from(b & 1) << (3 - i)));
            char::from_digit(v, 16).unwrap_or('0')
        })
        .collect()
}

/// Everything measured at one supply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupplyPoint {
    pub vdd_v: f64,
    /// The input voltage at which the DC output crosses Vdd/2, V.
    pub switching_threshold_v: f64,
    /// Input 0, then input 1.
    pub inputs: Vec<InputResult>,
    /// Input rising, output falling (50 % to 50 %), s.
    pub delay_fall_s: f64,
    /// Input falling, output rising, s.
    pub delay_rise_s: f64,
    /// Their mean, s.
    pub delay_s: f64,
    /// Charge drawn from the supply over one pulse period (one rising and one falling output), C.
    pub cycle_charge_c: f64,
    /// Static supply current with the input at 0 and at Vdd, A.
    pub leakage_current_input0_a: f64,
    pub leakage_current_input1_a: f64,
    /// Mean static power, Vdd·(I₀ + I₁)/2, W.
    pub leakage_power_w: f64,
    /// Energy per output rising event: Vdd·Q_cycle less the leakage over the period, J.
    pub switching_energy_j: f64,
    /// switching_energy_j / Vdd², F.
    pub effective_capacitance_f: f64,
    /// switching_energy_j · delay_s, J·s.
    pub energy_delay_product_j_s: f64,
}

/// One bench's run: which supplies it held and how long its process took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchRun {
    /// The static bench: its supplies; a noise bench: the supply of each of its cases.
    pub supplies_v: Vec<f64>,
    /// Noise cases it held (0 for the static bench).
    pub noise_cases: usize,
    pub wall_s: f64,
    /// SHA-256 of the netlist text run.
    pub netlist_sha256: String,
}

/// The result of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measured {
    pub points: Vec<SupplyPoint>,
    pub benches: Vec<BenchRun>,
    /// The static bench's netlist as run, with the model library's path written `{SKY130_LIB}`.
    pub netlist_example: String,
    /// The head of the first noise bench's netlist (its first two cases, PWL values cut).
    pub noise_netlist_head: String,
}

/// The supplies of a standard characterisation, V: from near the SKY130 devices' threshold to
/// their nominal 1.8 V.
pub const STANDARD_SUPPLIES_V: [f64; 9] = [0.5, 0.55, 0.6, 0.7, 0.8, 1.0, 1.2, 1.5, 1.8];

impl Plan {
    /// The standard plan at `corner` (`docs/circuit.md`): the `inv_1` inverter at 27 °C, the
    /// nine [`STANDARD_SUPPLIES_V`], σ = 0.4 V at the input (the σ of the shipped 0.25 µm
    /// files), noise held 100 ns (5 MHz bandwidth, sampled at 10 MHz) and played by XSPICE
    /// `filesource`, 1000 samples per supply and input, a 2 µs pulse with 10 ps edges, time
    /// steps of at most 20 ns, 5 mV DC steps, two noise cases per bench.
    pub fn standard(corner: Corner, seed: u64) -> Plan {
        Plan {
            corner,
            temperature_c: 27.0,
            inverter: Inverter::inv_1(),
            supplies_v: STANDARD_SUPPLIES_V.to_vec(),
            sigma_v: 0.4,
            timing: BenchTiming {
                hold_s: 100e-9,
                warmup_holds: 4,
                pulse_period_s: 2e-6,
                pulse_edge_s: 10e-12,
                max_step_s: 20e-9,
            },
            samples: 1000,
            seed,
            dc_step_v: 5e-3,
            noise_source: NoiseSourceKind::Filesource,
            cases_per_bench: 2,
        }
    }

    /// The noise waveform of supply `s`, input `b`.
    pub fn noise(&self, s: usize, b: u8) -> HeldNoise {
        let start = f64::from(self.timing.warmup_holds) * self.timing.hold_s;
        let tenth_mv = (self.supplies_v[s] * 1e4).round() as u64;
        let seed = HeldNoise::seed_for(self.seed, 2 * tenth_mv + u64::from(b));
        HeldNoise::draw(seed, self.sigma_v, self.timing.hold_s, start, self.samples)
    }

    /// The static bench: the pulse and DC copies of every supply (no noise).
    pub fn static_bench(&self, library: &Path) -> Bench {
        Bench {
            library: library.to_path_buf(),
            corner: self.corner,
            temperature_c: self.temperature_c,
            inverter: self.inverter.clone(),
            timing: self.timing.clone(),
            supplies_v: self.supplies_v.clone(),
            cases: Vec::new(),
            noise_source: self.noise_source,
            dc_step_v: self.dc_step_v,
        }
    }

    /// Every noise case as (supply index, input bit), in order.
    pub fn case_ids(&self) -> Vec<(usize, u8)> {
        (0..self.supplies_v.len())
            .flat_map(|s| [(s, 0u8), (s, 1u8)])
            .collect()
    }

    /// The noise bench holding cases `which` (indices into [`Plan::case_ids`]).
    pub fn noise_bench(&self, library: &Path, which: &[usize]) -> Bench {
        let ids = self.case_ids();
        let cases = which
            .iter()
            .map(|&c| {
                let (s, b) = ids[c];
                NoiseCase {
                    vdd_v: self.supplies_v[s],
                    input_bit: b,
                    noise: self.noise(s, b),
                }
            })
            .collect();
        Bench {
            supplies_v: Vec::new(),
            cases,
            ..self.static_bench(library)
        }
    }

    /// Split the noise cases into benches of `cases_per_bench` (the two inputs of a supply
    /// together, in supply order).
    pub fn split(&self) -> Vec<Vec<usize>> {
        let n = self.case_ids().len();
        let k = self.cases_per_bench.max(1);
        (0..n).step_by(k).map(|j| (j..(j + k).min(n)).collect()).collect()
    }

    /// Run the static bench and the noise benches (at most `processes` ngspice processes at
    /// once, taking benches in order, the static bench first) in folders under `work`, and
    /// read what they measured.
    pub fn run(&self, ng: &Ngspice, library: &Path, work: &Path, processes: usize) -> Result<Measured> {
        super::process::check_supplies(&self.supplies_v)?;
        if !(self.sigma_v.is_finite() && self.sigma_v > 0.0 && self.sigma_v <= 2.0) {
            return Err(Error::out_of_range("sigma_v", self.sigma_v, "(0, 2] V"));
        }
        if !(1..=1_000_000).contains(&self.samples) {
            return Err(Error::out_of_range("samples", self.samples, "[1, 1000000]"));
        }
        let groups = self.split();
        let mut benches = vec![self.static_bench(library)];
        benches.extend(groups.iter().map(|g| self.noise_bench(library, g)));
        let next = std::sync::atomic::AtomicUsize::new(0);
        let slots: Vec<Slot> = benches.iter().map(|_| std::sync::Mutex::new(None)).collect();
        std::thread::scope(|sc| {
            for _ in 0..processes.clamp(1, benches.len()) {
                sc.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(b) = benches.get(k) else { break };
                        let dir = work.join(format!("bench{k}"));
                        let r = b
                            .files()
                            .and_then(|files| Ok((ng.run(&dir, &files)?, files.netlist)));
                        *slots[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    }
                });
            }
        });
        let mut outs = Vec::new();
        for (k, slot) in slots.into_iter().enumerate() {
            let r = slot
                .into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or_else(|| Err(Error::internal(format!("bench {k} was not run"))));
            outs.push(r?);
        }
        let mut runs = Vec::new();
        for (b, (out, netlist)) in benches.iter().zip(&outs) {
            runs.push(BenchRun {
                supplies_v: if b.cases.is_empty() {
                    b.supplies_v.clone()
                } else {
                    b.cases.iter().map(|c| c.vdd_v).collect()
                },
                noise_cases: b.cases.len(),
                wall_s: out.wall_s,
                netlist_sha256: crate::report::sha256_hex(netlist.as_bytes()),
            });
        }
        let lib = library.display().to_string();
        let example_static = outs[0].1.replace(&lib, "{SKY130_LIB}");
        let mut statics = read_static(self, &benches[0], &outs[0].0)?;
        let ids = self.case_ids();
        for (g, (b, (out, _))) in groups.iter().zip(benches.iter().zip(&outs).skip(1)) {
            let results = read_noise(self, b, out, &statics)?;
            for (&c, r) in g.iter().zip(results) {
                let (s, _) = ids[c];
                statics[s].inputs.push(r);
            }
        }
        for p in &mut statics {
            p.inputs.sort_by_key(|r| r.input_bit);
        }
        Ok(Measured {
            points: statics,
            benches: runs,
            netlist_example: example_static,
            noise_netlist_head: outs
                .get(1)
                .map(|o| head_of(&o.1.replace(&lib, "{SKY130_LIB}")))
                .unwrap_or_default(),
        })
    }
}

/// The first lines of a netlist, up to and including its first noise case's source line (the
/// PWL values cut after 200 characters): what a noise bench looks like, without its waveforms.
fn head_of(netlist: &str) -> String {
    let mut out = String::new();
    for line in netlist.lines() {
        if line.starts_with('+') {
            continue;
        }
        let l: String = line.chars().take(200).collect();
        out.push_str(&l);
        if l.len() < line.len() {
            out.push_str(" …");
        }
        out.push('\n');
        if line.starts_with("Cn1 ") {
            break;
        }
    }
    out
}

/// The crossing of `y` through `level` on the polyline (x, y) between x = 0 and x = `x_max`,
/// by linear interpolation; `None` when it does not cross.
fn crossing(xs: &[f64], ys: &[f64], level: f64, x_max: f64) -> Option<f64> {
    for i in 1..xs.len() {
        if xs[i] > x_max + 1e-12 {
            break;
        }
        let (a, b) = (ys[i - 1] - level, ys[i] - level);
        if a == 0.0 {
            return Some(xs[i - 1]);
        }
        if a * b < 0.0 || b == 0.0 {
            return Some(xs[i - 1] + (xs[i] - xs[i - 1]) * a / (a - b));
        }
    }
    None
}

/// y at x on the polyline (xs ascending), clamped to its ends.
fn at(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v < x).clamp(1, xs.len() - 1);
    let t = ((x - xs[i - 1]) / (xs[i] - xs[i - 1])).clamp(0.0, 1.0);
    ys[i - 1] + t * (ys[i] - ys[i - 1])
}

/// What the static bench measured at each supply (inputs still empty).
fn read_static(plan: &Plan, bench: &Bench, out: &RunOutput) -> Result<Vec<SupplyPoint>> {
    let dc = Table::read(&out.dir.join(DC_FILE))?;
    let vin: Vec<f64> = dc.rows.iter().map(|r| r[0]).collect();
    let measure = |name: String| {
        out.measures.get(&name).copied().ok_or_else(|| {
            Error::bad_input(format!(
                "ngspice printed no measure `{name}`; its log is {}",
                out.dir.join("ngspice.log").display()
            ))
        })
    };
    let mut points = Vec::new();
    for (i, &vdd) in plan.supplies_v.iter().enumerate() {
        let vcol = dc.column(&format!("v(dout{i})"))?;
        let vout: Vec<f64> = dc.rows.iter().map(|r| r[vcol]).collect();
        let icol = dc.column(&format!("i(vd{i})"))?;
        let idd: Vec<f64> = dc.rows.iter().map(|r| -r[icol]).collect();
        let vm = crossing(&vin, &vout, 0.5 * vdd, vdd).ok_or_else(|| {
            Error::bad_input(format!(
                "the DC transfer curve at Vdd = {vdd} V never crosses Vdd/2; see {}",
                out.dir.join(DC_FILE).display()
            ))
        })?;
        let i0 = at(&vin, &idd, 0.0);
        let i1 = at(&vin, &idd, vdd);
        let leak_w = vdd * 0.5 * (i0 + i1);
        let fall = measure(format!("tphl{i}"))?;
        let rise = measure(format!("tplh{i}"))?;
        // The integrator's voltage falls by Q/C as the supply delivers Q, less what its
        // resistor bleeds: Q = −C·Δv − ∫v dt / R.
        let dv = measure(format!("qb{i}"))? - measure(format!("qa{i}"))?;
        let q =
            -super::netlist::INTEGRATOR_F * dv - measure(format!("qv{i}"))? / super::netlist::INTEGRATOR_OHM;
        let (w0, w1) = bench.charge_window_s();
        let e_sw = vdd * q - leak_w * (w1 - w0);
        let delay = 0.5 * (fall + rise);
        points.push(SupplyPoint {
            vdd_v: vdd,
            switching_threshold_v: vm,
            inputs: Vec::new(),
            delay_fall_s: fall,
            delay_rise_s: rise,
            delay_s: delay,
            cycle_charge_c: q,
            leakage_current_input0_a: i0,
            leakage_current_input1_a: i1,
            leakage_power_w: leak_w,
            switching_energy_j: e_sw,
            effective_capacitance_f: e_sw / (vdd * vdd),
            energy_delay_product_j_s: e_sw * delay,
        });
    }
    Ok(points)
}

/// What a noise bench measured, one result per case, with V_M from `statics`.
fn read_noise(
    plan: &Plan,
    bench: &Bench,
    out: &RunOutput,
    statics: &[SupplyPoint],
) -> Result<Vec<InputResult>> {
    let samples = Table::read(&out.dir.join(SAMPLES_FILE))?;
    let st: Vec<f64> = samples.rows.iter().map(|r| r[0]).collect();
    let mut results = Vec::new();
    for (j, case) in bench.cases.iter().enumerate() {
        let vdd = case.vdd_v;
        let b = case.input_bit;
        let vm = statics
            .iter()
            .find(|p| p.vdd_v == vdd)
            .map(|p| p.switching_threshold_v)
            .ok_or_else(|| Error::internal(format!("no static point at {vdd} V")))?;
        let col = samples.column(&format!("v(o{j})"))?;
        let noise = &case.noise;
        let correct = 1 - b;
        let margin = if b == 0 { vm } else { vdd - vm };
        let (mut errors, mut agree_law, mut agree_vm) = (0u64, 0u64, 0u64);
        let mut bits = Vec::with_capacity(noise.values_v.len());
        for (k, &n) in noise.values_v.iter().enumerate() {
            let t = noise.sample_time_s(k);
            let r = st.partition_point(|&x| x < t - 0.25 * plan.timing.hold_s);
            if r >= st.len() || (st[r] - t).abs() > 0.25 * plan.timing.hold_s {
                return Err(Error::bad_input(format!(
                    "{}: no sample at t = {t:e} s for noise case {j}",
                    out.dir.join(SAMPLES_FILE).display()
                )));
            }
            let bit = u8::from(samples.rows[r][col] > 0.5 * vdd);
            bits.push(bit);
            errors += u64::from(bit != correct);
            // The noise sample carries the input towards the other value by n (input 0)
            // or by −n (input 1).
            let push = if b == 0 { n } else { -n };
            let law_bit = if push > 0.5 * vdd { b } else { correct };
            let vm_bit = if push > margin { b } else { correct };
            agree_law += u64::from(law_bit == bit);
            agree_vm += u64::from(vm_bit == bit);
        }
        let n = noise.values_v.len() as u64;
        let (lo, hi) = crate::stats::tails::clopper_pearson(n, n - errors, 1.0 - CONFIDENCE);
        let rms = (noise.values_v.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        results.push(InputResult {
            input_bit: b,
            correct_output: correct,
            samples: n,
            errors,
            p: 1.0 - errors as f64 / n as f64,
            p_lower: lo,
            p_upper: hi,
            p_law: p_for_vdd(vdd, plan.sigma_v),
            p_threshold_law: phi(margin / plan.sigma_v),
            agreement_law: agree_law as f64 / n as f64,
            agreement_threshold_law: agree_vm as f64 / n as f64,
            noise_rms_v: rms,
            bits_hex: bits_to_hex(&bits),
        });
    }
    Ok(results)
}

/// Where a worker leaves one bench's run: its output and the netlist it ran.
type Slot = std::sync::Mutex<Option<Result<(RunOutput, String)>>>;

/// A folder for the benches of one characterisation: under the system's temporary folder,
/// unique to this process.
pub fn work_dir(tag: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::env::temp_dir().join(format!("psoc-circuit-{tag}-{}-{n}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_pack_four_to_a_hex_digit_first_highest() {
        assert_eq!(bits_to_hex(&[1, 0, 0, 0, 1, 1, 1, 1, 0, 1]), "8f4");
        assert_eq!(bits_to_hex(&[]), "");
    }

    #[test]
    fn crossings_and_interpolation_on_a_polyline() {
        let xs = [0.0, 0.1, 0.2, 0.3];
        let ys = [1.0, 0.9, 0.3, 0.0];
        // 0.5 lies between 0.9 and 0.3: x = 0.1 + 0.1·(0.4/0.6).
        assert!((crossing(&xs, &ys, 0.5, 0.3).unwrap() - (0.1 + 0.1 * 0.4 / 0.6)).abs() < 1e-15);
        assert_eq!(crossing(&xs, &ys, 0.5, 0.1), None);
        assert_eq!(crossing(&xs, &ys, 2.0, 0.3), None);
        assert!((at(&xs, &ys, 0.15) - 0.6).abs() < 1e-15);
        assert_eq!(at(&xs, &ys, -1.0), 1.0);
    }

    #[test]
    fn cases_are_split_by_supply_and_each_has_its_own_waveform() {
        let mut plan = Plan::standard(Corner::Tt, 1);
        let g = plan.split();
        assert_eq!(g.len(), plan.supplies_v.len());
        assert_eq!(g.concat(), (0..2 * plan.supplies_v.len()).collect::<Vec<_>>());
        let b = plan.noise_bench(Path::new("/lib"), &g[1]);
        assert_eq!(b.cases.len(), 2);
        assert!(b.supplies_v.is_empty() && b.cases.iter().all(|c| c.vdd_v == plan.supplies_v[1]));
        assert_eq!((b.cases[0].input_bit, b.cases[1].input_bit), (0, 1));
        plan.cases_per_bench = 4;
        assert_eq!(
            plan.split().iter().map(Vec::len).collect::<Vec<_>>(),
            [4, 4, 4, 4, 2]
        );
        let s = plan.static_bench(Path::new("/lib"));
        assert!(s.cases.is_empty() && s.supplies_v == plan.supplies_v);
        // Same seed, same noise; each (supply, input) its own waveform.
        assert_eq!(plan.noise(0, 0), plan.noise(0, 0));
        assert_ne!(plan.noise(0, 0).values_v, plan.noise(0, 1).values_v);
        assert_ne!(
            plan.noise(0, 0).values_v,
            Plan::standard(Corner::Tt, 2).noise(0, 0).values_v
        );
        // A supply keeps its waveform in a plan of other supplies.
        let mut one = plan.clone();
        one.supplies_v = vec![plan.supplies_v[2]];
        assert_eq!(one.noise(0, 1), plan.noise(2, 1));
    }
}
