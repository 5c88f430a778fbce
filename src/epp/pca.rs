//! A probabilistic cellular automaton (`psoc epp pca`): Toom's north-east-centre majority rule
//! on an L × L torus with noise, the PSOC papers' PCA application as we build it.
//!
//! **The rule.** Every step, every cell at once takes the majority of itself, its northern and
//! its eastern neighbour, then is flipped with probability ε = `noise`: one random bit per cell
//! per step at p = ε (on PCMOS a complement switch at q = 1 − ε, its bit inverted by the host).
//! Why Toom's rule: it is the standard probabilistic CA whose behaviour is known (Toom 1980: for
//! small enough ε the noisy rule is non-ergodic: started from all ones it stays mostly ones
//! for ever, where the symmetric majority of a 1-D neighbourhood forgets its start), it needs a
//! single probability p ≠ ½, which every shipped PCMOS file can make, and its observable has an
//! exact bound to check against.
//!
//! **The observable.** The density of zeros δ, averaged over the second half of the steps, and
//! the magnetisation m = 1 − 2δ, from all ones. Exactly, for every cell and step,
//! P(0) = ε·P(maj = 1) + (1 − ε)·P(maj = 0) = ε + (1 − 2ε)·P(maj = 0) ≥ ε (ε < ½): the
//! density is at least ε in expectation, and (Toom's order) stays close to it; the mean-field
//! value δ* = ε + (1 − 2ε)(3δ*² − 2δ*³), which ignores the correlations the majority makes, is
//! reported beside. The measured rate of the noise bits is reported too: the switch's p as the
//! host saw it.
//!
//! **The host's cycles** (ESTIMATES): `cell_cycles` per cell update (three loads with the
//! torus's index arithmetic, the majority as a 3-bit table lookup, the XOR with the random bit,
//! the store and the count of ones) and `step_cycles` per step (swap the two buffers, the loop,
//! record the count).

use super::apps::{App, AppEpp, AppInfo, Column, Side, check_range, compare};
use super::supplies::{Lanes, Shape, Supplies};
use crate::error::{Error, Result};
use crate::hw::HwModel;
use serde::{Deserialize, Serialize};

pub const MIN_SIZE: u64 = 4;
pub const MAX_SIZE: u64 = 1024;
pub const MAX_STEPS: u64 = 100_000;
/// Most cell updates (size² × steps) per run.
pub const MAX_CELL_UPDATES: u64 = 1 << 28;
pub const MAX_CYCLES: u64 = 1 << 20;

/// The settings of `psoc epp pca`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PcaParams {
    /// L: the torus is L × L cells.
    pub size: u64,
    pub steps: u64,
    /// ε, the probability that a cell's majority is flipped.
    pub noise: f64,
    /// Host cycles per cell update (the flux knob).
    pub cell_cycles: u64,
    /// Host cycles per step.
    pub step_cycles: u64,
}

impl Default for PcaParams {
    fn default() -> Self {
        PcaParams {
            size: 64,
            steps: 200,
            noise: 0.05,
            cell_cycles: 10,
            step_cycles: 20,
        }
    }
}

impl PcaParams {
    /// Every flag in its range; errors name the flag, the value and the range.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "size",
            self.size,
            MIN_SIZE,
            MAX_SIZE,
            &format!("[{MIN_SIZE}, {MAX_SIZE}]"),
        )?;
        check_range("steps", self.steps, 1, MAX_STEPS, &format!("[1, {MAX_STEPS}]"))?;
        let updates = self.size * self.size * self.steps;
        if updates > MAX_CELL_UPDATES {
            return Err(Error::in_field(
                "size",
                format!(
                    "{}² × steps {} = {updates} cell updates: valid: at most 2^28 = {MAX_CELL_UPDATES}",
                    self.size, self.steps
                ),
            ));
        }
        if !(self.noise.is_finite() && self.noise > 0.0 && self.noise < 0.5) {
            return Err(Error::out_of_range("noise", self.noise, "(0, 0.5)"));
        }
        check_range("cell_cycles", self.cell_cycles, 0, MAX_CYCLES, "[0, 2^20]")?;
        check_range("step_cycles", self.step_cycles, 0, MAX_CYCLES, "[0, 2^20]")
    }
}

/// The mean-field density of zeros: the low fixed point of δ = ε + (1 − 2ε)(3δ² − 2δ³).
pub fn mean_field_zero_density(eps: f64) -> f64 {
    let mut d = 0.0;
    for _ in 0..10_000 {
        let next = eps + (1.0 - 2.0 * eps) * (3.0 * d * d - 2.0 * d * d * d);
        if (next - d).abs() < 1e-15 {
            return next;
        }
        d = next;
    }
    d
}

/// A side's result.
#[derive(Debug, Clone, Serialize)]
pub struct PcaOutcome {
    pub cells: u64,
    pub steps: u64,
    /// δ, the density of zeros averaged over steps ⌊T/2⌋ + 1 … T.
    pub mean_zero_density: f64,
    pub final_zero_density: f64,
    /// m = 1 − 2δ.
    pub magnetisation: f64,
    /// The exact lower bound on δ's expectation, ε.
    pub lower_bound: f64,
    pub mean_field_zero_density: f64,
    /// Noise bits that were 1, over all noise bits: the switch's p as the host saw it.
    pub noise_rate: f64,
    /// Whether Toom's order held (δ < ¼).
    pub ordered: bool,
    /// δ at or above ε and the noise rate at ε, each within 5 standard deviations.
    pub passed: bool,
}

fn run(p: &PcaParams, sup: &mut Supplies) -> Result<Side<PcaOutcome>> {
    let l = p.size as usize;
    let cells = l * l;
    let mut grid = vec![1u8; cells];
    let mut next = vec![0u8; cells];
    let (mut flips, mut bits) = (0u64, 0u64);
    let (mut zeros_sum, mut counted, mut last) = (0u64, 0u64, 0u64);
    let from = p.steps / 2;
    for t in 0..p.steps {
        sup.compute(p.step_cycles)?;
        let mut zeros = 0u64;
        for y in 0..l {
            let north = (y + l - 1) % l;
            for x in 0..l {
                sup.compute(p.cell_cycles)?;
                let east = (x + 1) % l;
                let s = grid[north * l + x] + grid[y * l + east] + grid[y * l + x];
                let flip = sup.bit(p.noise)?;
                bits += 1;
                flips += flip as u64;
                let v = (s >= 2) != flip;
                next[y * l + x] = v as u8;
                zeros += (!v) as u64;
            }
        }
        std::mem::swap(&mut grid, &mut next);
        if t >= from {
            zeros_sum += zeros;
            counted += 1;
        }
        last = zeros;
    }
    let n = (counted * cells as u64) as f64;
    let delta = zeros_sum as f64 / n;
    let eps = p.noise;
    let rate = flips as f64 / bits as f64;
    let sd_delta = (eps * (1.0 - eps) / n).sqrt();
    let sd_rate = (eps * (1.0 - eps) / bits as f64).sqrt();
    let outcome = PcaOutcome {
        cells: cells as u64,
        steps: p.steps,
        mean_zero_density: delta,
        final_zero_density: last as f64 / cells as f64,
        magnetisation: 1.0 - 2.0 * delta,
        lower_bound: eps,
        mean_field_zero_density: mean_field_zero_density(eps),
        noise_rate: rate,
        ordered: delta < 0.25,
        passed: delta >= eps - 5.0 * sd_delta && (rate - eps).abs() <= 5.0 * sd_rate,
    };
    Side::new(outcome, bits, bits, 0, sup.ledger())
}

/// One switch (or LFSR lane) at ε.
const SHAPE: Shape = Shape {
    lanes: Lanes::One,
    what: "noise probability",
};

/// The automaton on one architecture.
pub type PcaEpp = AppEpp<PcaParams, PcaOutcome>;

/// The automaton on `model` and on its software baseline, the noise bits from `seed`.
pub fn evaluate(model: &HwModel, p: &PcaParams, seed: u64) -> Result<PcaEpp> {
    p.validate()?;
    let ps = [p.noise];
    let (mut arch, mut base) = Supplies::pair(model, &ps, &ps, seed, SHAPE, "epp pca")?;
    let a = run(p, &mut arch)?;
    let b = run(p, &mut base)?;
    let info = AppInfo {
        workload: "pca",
        params: p.clone(),
        switches: arch.switches(),
        probabilities: ps.to_vec(),
    };
    Ok(compare(model, info, a, b))
}

/// `psoc epp pca` for the shared report.
pub struct Pca;

impl App for Pca {
    type Params = PcaParams;
    type Outcome = PcaOutcome;
    const NAME: &'static str = "pca";
    const TITLE: &'static str = "probabilistic cellular automaton, Toom's noisy NEC majority";
    const KNOB: &'static str = "--cell-cycles";
    const SWEEP: &'static [u64] = &[1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000];

    fn knob(p: &PcaParams) -> u64 {
        p.cell_cycles
    }
    fn set_knob(p: &mut PcaParams, v: u64) {
        p.cell_cycles = v;
    }
    fn validate(p: &PcaParams) -> Result<()> {
        p.validate()
    }
    fn evaluate(model: &HwModel, p: &PcaParams, seed: u64) -> Result<PcaEpp> {
        evaluate(model, p, seed)
    }
    fn describe(r: &PcaEpp) -> String {
        let (p, o) = (&r.params, &r.architecture_run.outcome);
        format!(
            "{}×{} torus, {} steps from all ones, noise ε = {}; zero density: exact lower bound {}, mean field {:.5}",
            p.size, p.size, p.steps, p.noise, o.lower_bound, o.mean_field_zero_density
        )
    }
    fn columns() -> Vec<Column> {
        vec![
            Column {
                text: "zero density",
                csv: "mean_zero_density",
            },
            Column {
                text: "magnetisation",
                csv: "magnetisation",
            },
            Column {
                text: "noise rate",
                csv: "noise_rate",
            },
        ]
    }
    fn cells(o: &PcaOutcome) -> Vec<(String, String)> {
        let c = |v: f64| crate::report::csv_num(Some(v));
        vec![
            (format!("{:.5}", o.mean_zero_density), c(o.mean_zero_density)),
            (format!("{:.5}", o.magnetisation), c(o.magnetisation)),
            (format!("{:.5}", o.noise_rate), c(o.noise_rate)),
        ]
    }
    fn checked(o: &PcaOutcome) -> bool {
        o.passed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::epp::apps::testing::{self, assert_near_one, gains, shipped};

    /// Low flux: 10⁴ host cycles per cell update make F ≈ 10⁻⁴, eq. 5 = (1 + 8F)² ≈ 1.0016 on
    /// both hosts; eq. 4 adds the coprocessor's energy. Tolerance 5·10⁻³.
    #[test]
    fn gains_tend_to_one_at_low_flux() {
        let p = PcaParams {
            size: 16,
            steps: 20,
            cell_cycles: 10_000,
            ..PcaParams::default()
        };
        for f in ["pcmos-sa1100", "cmos-lfsr"] {
            let r = evaluate(&shipped(f), &p, 2).unwrap();
            assert!(r.flux < 1.01e-4, "{f}: F = {}", r.flux);
            assert_near_one(&r, 5e-3);
        }
    }

    /// At the default flux (0.1: one bit per 10-cycle cell update) the two agree within 3%: eq.
    /// 4 pays the bus (2 host cycles per 32-bit word, i.e. per 32 cells of 10 cycles: 0.6% of
    /// the time and of the host's energy, about 1.2% of Γ) and the switch, latch, noise source
    /// and FIFO energy (measured: 1.5% below on pcmos-sa1100 and cmos-lfsr, 1.7% on
    /// pcmos-modern). The one switch at 50 MHz gives 0.24 bits per SA-1100 cycle against a
    /// demand of 0.1, so the host hardly stalls.
    #[test]
    fn eq4_agrees_with_eq5_at_the_default_flux() {
        for f in ["pcmos-sa1100", "cmos-lfsr", "pcmos-modern"] {
            let r = evaluate(&shipped(f), &PcaParams::default(), 1).unwrap();
            let (g4, g5) = gains(&r);
            assert!(g4 <= g5 && g4 / g5 > 0.97, "{f}: eq.4 {g4}, eq.5 {g5}");
            assert!(r.architecture_run.ledger.stall_fraction() < 1e-3, "{f}");
            assert_eq!(r.switches, 1);
        }
    }

    /// The observable, from all ones on a 64 × 64 torus, 200 steps, seed 7, averaged over the
    /// last 100 steps (409,600 cell-steps): on every kind of supply the density of zeros lies in
    /// [ε, 2ε] for ε = 0.05 and 0.02. The lower bound is exact (each cell is 0 with probability
    /// ε + (1 − 2ε)·P(majority 0) ≥ ε); the upper is Toom's order (the mean field gives 1.18ε
    /// and 1.06ε). The binomial standard deviation of the average is 3.4·10⁻⁴ at ε = 0.05, so
    /// both bounds are more than 25 standard deviations from the measured 0.061 (the
    /// majority's correlations widen it by a small factor at most). The noise bits' rate is
    /// within 5 standard deviations of ε (two-sided 6·10⁻⁷ per check). A flipped complement
    /// switch (noise 0.95) would put the density near ½.
    #[test]
    fn toom_keeps_its_order_with_the_density_in_range() {
        for f in ["pcmos-sa1100", "cmos-lfsr", "software-baseline"] {
            let m = shipped(f);
            for eps in [0.05, 0.02] {
                let p = PcaParams {
                    noise: eps,
                    ..PcaParams::default()
                };
                let r = evaluate(&m, &p, 7).unwrap();
                for o in [&r.architecture_run.outcome, &r.baseline_run.outcome] {
                    let d = o.mean_zero_density;
                    assert!(d >= eps && d <= 2.0 * eps, "{f} ε = {eps}: δ = {d}");
                    assert!(o.passed && o.ordered, "{f} ε = {eps}: {o:?}");
                    let sd = (eps * (1.0 - eps) / (64.0 * 64.0 * 200.0)).sqrt();
                    assert!((o.noise_rate - eps).abs() < 5.0 * sd, "{f}: {}", o.noise_rate);
                    assert!((o.magnetisation - (1.0 - 2.0 * d)).abs() < 1e-15);
                }
            }
        }
        let mf = mean_field_zero_density(0.05);
        assert!((mf - (0.05 + 0.9 * (3.0 * mf * mf - 2.0 * mf.powi(3)))).abs() < 1e-14);
        assert!(mf > 0.058 && mf < 0.06, "{mf}");
    }

    #[test]
    fn the_same_seed_gives_the_same_json() {
        let p = PcaParams {
            size: 16,
            steps: 10,
            ..PcaParams::default()
        };
        testing::assert_reproducible::<Pca>("cmos-lfsr", &p);
    }

    #[test]
    fn bad_settings_name_the_flag() {
        testing::assert_refused::<Pca>(vec![
            (
                PcaParams {
                    size: 3,
                    ..PcaParams::default()
                },
                "size",
            ),
            (
                PcaParams {
                    steps: 0,
                    ..PcaParams::default()
                },
                "steps",
            ),
            (
                PcaParams {
                    noise: 0.5,
                    ..PcaParams::default()
                },
                "noise",
            ),
            (
                PcaParams {
                    size: 1024,
                    steps: 257,
                    ..PcaParams::default()
                },
                "steps",
            ),
        ]);
    }
}
