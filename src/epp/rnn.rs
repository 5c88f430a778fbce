//! A random neural network approximating a minimum vertex cover (`psoc epp rnn`), the PSOC
//! papers' RNN application as we build it: Gelenbe's random neural network (a neuron is excited
//! with probability q = λ⁺ / (r + λ⁻), its excitatory arrival rate over its firing rate plus its
//! inhibitory rate), used for a graph covering problem as in Gelenbe & Batty, "Minimum graph
//! covering with the random neural network model" (1992). The dynamics below are ours.
//!
//! **The instance.** A random graph G(N, M) with N = `neurons` vertices and M = round(N·D/2)
//! distinct edges (D = `degree`), drawn from the seed (the same graph on both sides).
//!
//! **The network.** One neuron per vertex; excited = in the cover. Each restart starts from the
//! full cover (every neuron excited) and sweeps the neurons in order. An excited neuron all of
//! whose neighbours are excited is *redundant* (its edges are covered without it): its edges
//! excite it (λ⁺ = d, its degree) and its excited neighbours inhibit it (λ⁻ = d), so it stays
//! excited with probability q = d / (r + d), r = `fire_rate`, drawn as one random bit, and
//! otherwise fires out of the cover. A neuron with an uncovered-without-it edge is held excited
//! (no bit); a neuron out of the cover stays out; an isolated vertex leaves (q = 0, no bit).
//! Every state is a valid cover; a restart has converged when a sweep finds no redundant
//! neuron (the cover is minimal), or stops at `max_sweeps`. The best cover over `restarts`
//! restarts is the result. Low-degree neurons leave first, as in the greedy heuristic.
//!
//! **Quantisation.** q is rounded to the nearest of L = `levels` levels (2k + 1)/(2L),
//! k = 0 … L − 1 (L even, so no level is ½, which a PCMOS switch cannot make; the error is at
//! most 1/(2L)). The architecture needs one switch per level in use, at most L (8 by default)
//! whatever the graph, instead of one per distinct degree.
//!
//! **Architecture and baseline in lockstep.** How long a restart runs depends on its random
//! bits, so two independent runs would cost two different computations. The network runs once,
//! following the architecture's bits, and every host operation (compute cycles, a bit at a
//! level) is done on the architecture's supplies and on the baseline's alike; the baseline's
//! bits are made and priced but unused. Both ledgers cost the same operation sequence, as eq. 4
//! requires, and the baseline's result is the architecture's.
//!
//! **The host's cycles** (ESTIMATES): `neuron_cycles` per neuron visited (load its state and
//! degree, the loop), `edge_cycles` per neighbour read while testing redundancy (load, test,
//! branch; the scan stops at the first neighbour out of the cover), and
//! [`RESTART_CYCLES_PER_NEURON`] per neuron per restart (reset the state, count the cover).
//! The random bit's level is a table lookup by degree, inside `neuron_cycles`.
//!
//! **The check.** Every restart's cover is checked to cover every edge (by the simulator, not
//! the host); the best is compared with a maximal matching's size (a lower bound on the
//! minimum) and, for N ≤ [`MAX_EXACT_NEURONS`], with the exact minimum by enumeration.

use super::apps::{App, AppEpp, AppInfo, Column, InstanceRng, Side, check_range, compare};
use super::supplies::{Lanes, Shape, Supplies};
use crate::error::{Error, Result};
use crate::hw::HwModel;
use serde::{Deserialize, Serialize};

pub const MAX_NEURONS: u64 = 4096;
pub const MAX_DEGREE: u64 = 64;
pub const MAX_RESTARTS: u64 = 1_000_000;
/// Most restarts × neurons (the work of a run is about this times the sweeps per restart).
pub const MAX_RESTART_NEURONS: u64 = 1 << 28;
pub const MAX_SWEEPS: u64 = 10_000;
pub const MAX_LEVELS: u64 = 64;
pub const MAX_FIRE_RATE: f64 = 1000.0;
/// Most host cycles per neuron or per edge.
pub const MAX_CYCLES: u64 = 1 << 20;
/// Most vertices the exact minimum is enumerated for (2^N subsets).
pub const MAX_EXACT_NEURONS: usize = 20;
/// Host cycles per neuron per restart: reset its state, add it to the cover's count (ESTIMATE).
pub const RESTART_CYCLES_PER_NEURON: u64 = 2;

/// The settings of `psoc epp rnn`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RnnParams {
    /// N, vertices of the graph (neurons).
    pub neurons: u64,
    /// D, mean degree: the graph has round(N·D/2) edges.
    pub degree: u64,
    pub restarts: u64,
    /// Sweeps per restart at most.
    pub max_sweeps: u64,
    /// r, the neurons' firing rate in q = d / (r + d).
    pub fire_rate: f64,
    /// L, quantisation levels of q (even).
    pub levels: u64,
    /// Host cycles per neuron visited.
    pub neuron_cycles: u64,
    /// Host cycles per neighbour read (the flux knob).
    pub edge_cycles: u64,
}

impl Default for RnnParams {
    fn default() -> Self {
        RnnParams {
            neurons: 64,
            degree: 4,
            restarts: 200,
            max_sweeps: 50,
            fire_rate: 2.0,
            levels: 8,
            neuron_cycles: 8,
            edge_cycles: 3,
        }
    }
}

impl RnnParams {
    /// Every flag in its range; errors name the flag, the value and the range.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "neurons",
            self.neurons,
            2,
            MAX_NEURONS,
            &format!("[2, {MAX_NEURONS}]"),
        )?;
        let dmax = MAX_DEGREE.min(self.neurons - 1);
        check_range(
            "degree",
            self.degree,
            1,
            dmax,
            &format!("[1, min({MAX_DEGREE}, --neurons − 1)] = [1, {dmax}]"),
        )?;
        check_range(
            "restarts",
            self.restarts,
            1,
            MAX_RESTARTS,
            &format!("[1, {MAX_RESTARTS}]"),
        )?;
        if self.restarts * self.neurons > MAX_RESTART_NEURONS {
            return Err(Error::in_field(
                "restarts",
                format!(
                    "{} × neurons {} = {}: valid: at most 2^28 = {MAX_RESTART_NEURONS}",
                    self.restarts,
                    self.neurons,
                    self.restarts * self.neurons
                ),
            ));
        }
        check_range(
            "max_sweeps",
            self.max_sweeps,
            1,
            MAX_SWEEPS,
            &format!("[1, {MAX_SWEEPS}]"),
        )?;
        if !(self.fire_rate.is_finite() && self.fire_rate > 0.0 && self.fire_rate <= MAX_FIRE_RATE) {
            return Err(Error::out_of_range(
                "fire_rate",
                self.fire_rate,
                &format!("(0, {MAX_FIRE_RATE}]"),
            ));
        }
        if self.levels < 2 || self.levels > MAX_LEVELS || self.levels % 2 == 1 {
            return Err(Error::out_of_range(
                "levels",
                self.levels,
                &format!("an even number in [2, {MAX_LEVELS}] (an odd L would put a level at 1/2)"),
            ));
        }
        check_range("neuron_cycles", self.neuron_cycles, 0, MAX_CYCLES, "[0, 2^20]")?;
        check_range("edge_cycles", self.edge_cycles, 0, MAX_CYCLES, "[0, 2^20]")
    }

    /// The graph's edges, round(N·D/2).
    pub fn edges(&self) -> u64 {
        (self.neurons * self.degree).div_ceil(2)
    }
}

/// An undirected simple graph as adjacency lists (sorted).
#[derive(Debug, Clone)]
pub struct Graph {
    pub adj: Vec<Vec<u32>>,
    pub edges: Vec<(u32, u32)>,
}

/// G(n, m): `m` distinct edges, uniformly among all pairs, from `seed` (m ≤ n(n − 1)/2).
pub fn random_graph(n: usize, m: usize, seed: u64) -> Graph {
    let mut rng = InstanceRng::new(seed, 1);
    let mut seen = std::collections::HashSet::with_capacity(m);
    let mut edges = Vec::with_capacity(m);
    while edges.len() < m {
        let u = rng.below(n as u64) as u32;
        let v = rng.below(n as u64) as u32;
        if u == v {
            continue;
        }
        let e = (u.min(v), u.max(v));
        if seen.insert(e) {
            edges.push(e);
        }
    }
    let mut adj = vec![Vec::new(); n];
    for &(u, v) in &edges {
        adj[u as usize].push(v);
        adj[v as usize].push(u);
    }
    for a in &mut adj {
        a.sort_unstable();
    }
    Graph { adj, edges }
}

impl Graph {
    /// Whether `cover` covers every edge.
    pub fn is_cover(&self, cover: &[bool]) -> bool {
        self.edges
            .iter()
            .all(|&(u, v)| cover[u as usize] || cover[v as usize])
    }

    /// A greedy maximal matching's size: a lower bound on the minimum cover (every matched
    /// edge needs its own cover vertex).
    pub fn matching_lower_bound(&self) -> u64 {
        let mut used = vec![false; self.adj.len()];
        let mut m = 0;
        for &(u, v) in &self.edges {
            if !used[u as usize] && !used[v as usize] {
                used[u as usize] = true;
                used[v as usize] = true;
                m += 1;
            }
        }
        m
    }

    /// The minimum cover's size by enumerating every subset (n ≤ [`MAX_EXACT_NEURONS`]).
    pub fn exact_minimum(&self) -> Option<u64> {
        let n = self.adj.len();
        if n > MAX_EXACT_NEURONS {
            return None;
        }
        let masks: Vec<u32> = self.edges.iter().map(|&(u, v)| (1 << u) | (1 << v)).collect();
        let mut best = n as u32;
        for s in 0u32..(1u32 << n) {
            let c = s.count_ones();
            if c < best && masks.iter().all(|&e| s & e != 0) {
                best = c;
            }
        }
        Some(best as u64)
    }
}

/// The level of q: the nearest of (2k + 1)/(2L), k = 0 … L − 1.
pub fn quantise(q: f64, levels: u64) -> f64 {
    let l = levels as f64;
    let k = (q * l).floor().clamp(0.0, l - 1.0);
    (2.0 * k + 1.0) / (2.0 * l)
}

/// A side's result.
#[derive(Debug, Clone, Serialize)]
pub struct RnnOutcome {
    /// The graph's edges.
    pub edges: u64,
    /// The smallest cover over the restarts.
    pub best_cover: u64,
    pub mean_cover: f64,
    pub restarts: u64,
    /// Restarts whose cover covers every edge (all of them, or the run is wrong).
    pub valid_restarts: u64,
    /// Restarts that reached a minimal cover within the sweep budget.
    pub converged_restarts: u64,
    /// Sweeps over all restarts.
    pub sweeps: u64,
    /// A maximal matching's size, a lower bound on the minimum cover.
    pub matching_lower_bound: u64,
    /// The minimum cover by enumeration (N ≤ 20), else `null`.
    pub exact_minimum: Option<u64>,
    /// Most |q − level| over the graph's degrees.
    pub max_quantisation_error: f64,
}

impl RnnOutcome {
    /// Every restart a valid cover, the best at or above both lower bounds.
    pub fn passed(&self) -> bool {
        self.valid_restarts == self.restarts
            && self.best_cover >= self.matching_lower_bound
            && self.exact_minimum.is_none_or(|e| self.best_cover >= e)
    }
}

/// What one side needs of the instance.
struct Instance {
    graph: Graph,
    /// The quantised q by degree (0 for an isolated vertex: it leaves without a bit).
    stay: Vec<f64>,
    lower: u64,
    exact: Option<u64>,
    max_err: f64,
}

fn instance(p: &RnnParams, seed: u64) -> Instance {
    let graph = random_graph(p.neurons as usize, p.edges() as usize, seed);
    let dmax = graph.adj.iter().map(Vec::len).max().unwrap_or(0);
    let mut stay = vec![0.0; dmax + 1];
    let mut max_err: f64 = 0.0;
    for d in graph.adj.iter().map(Vec::len).filter(|&d| d > 0) {
        let q = d as f64 / (p.fire_rate + d as f64);
        stay[d] = quantise(q, p.levels);
        max_err = max_err.max((q - stay[d]).abs());
    }
    let lower = graph.matching_lower_bound();
    let exact = graph.exact_minimum();
    Instance {
        graph,
        stay,
        lower,
        exact,
        max_err,
    }
}

/// The distinct levels in use, ascending.
fn levels_used(inst: &Instance) -> Vec<f64> {
    let mut v: Vec<f64> = inst.stay.iter().copied().filter(|&q| q > 0.0).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// The architecture's supplies and the baseline's, served in lockstep: every host operation is
/// done on both, and the network follows the architecture's bits.
struct Lockstep<'a> {
    arch: &'a mut Supplies,
    base: &'a mut Supplies,
}

impl Lockstep<'_> {
    fn compute(&mut self, cycles: u64) -> Result<()> {
        self.arch.compute(cycles)?;
        self.base.compute(cycles)
    }

    /// The architecture's bit at `q`; the baseline makes (and is charged for) its own, unused.
    fn bit(&mut self, q: f64) -> Result<bool> {
        self.base.bit(q)?;
        self.arch.bit(q)
    }
}

fn run(inst: &Instance, p: &RnnParams, sup: &mut Lockstep) -> Result<(Side<RnnOutcome>, Side<RnnOutcome>)> {
    let g = &inst.graph;
    let n = g.adj.len();
    let mut x = vec![true; n];
    let (mut best, mut total, mut valid, mut converged, mut sweeps, mut bits) =
        (u64::MAX, 0u64, 0, 0, 0, 0u64);
    for _ in 0..p.restarts {
        x.iter_mut().for_each(|v| *v = true);
        sup.compute(RESTART_CYCLES_PER_NEURON * n as u64)?;
        let mut done = false;
        for _ in 0..p.max_sweeps {
            sweeps += 1;
            let mut redundant_seen = false;
            for i in 0..n {
                if !x[i] {
                    sup.compute(p.neuron_cycles)?;
                    continue;
                }
                let mut read = 0u64;
                let mut redundant = true;
                for &j in &g.adj[i] {
                    read += 1;
                    if !x[j as usize] {
                        redundant = false;
                        break;
                    }
                }
                sup.compute(p.neuron_cycles + read * p.edge_cycles)?;
                if !redundant {
                    continue;
                }
                redundant_seen = true;
                let q = inst.stay[g.adj[i].len()];
                x[i] = if q > 0.0 {
                    bits += 1;
                    sup.bit(q)?
                } else {
                    false
                };
            }
            if !redundant_seen {
                done = true;
                break;
            }
        }
        converged += done as u64;
        let size = x.iter().filter(|&&v| v).count() as u64;
        valid += g.is_cover(&x) as u64;
        best = best.min(size);
        total += size;
    }
    let outcome = RnnOutcome {
        edges: g.edges.len() as u64,
        best_cover: best,
        mean_cover: total as f64 / p.restarts as f64,
        restarts: p.restarts,
        valid_restarts: valid,
        converged_restarts: converged,
        sweeps,
        matching_lower_bound: inst.lower,
        exact_minimum: inst.exact,
        max_quantisation_error: inst.max_err,
    };
    Ok((
        Side::new(outcome.clone(), bits, bits, 0, sup.arch.ledger())?,
        Side::new(outcome, bits, bits, 0, sup.base.ledger())?,
    ))
}

/// One switch per quantisation level in use.
const SHAPE: Shape = Shape {
    lanes: Lanes::One,
    what: "firing probability level",
};

/// The RNN workload on one architecture.
pub type RnnEpp = AppEpp<RnnParams, RnnOutcome>;

/// The network on `model` and on its software baseline, the graph and the bits from `seed`.
pub fn evaluate(model: &HwModel, p: &RnnParams, seed: u64) -> Result<RnnEpp> {
    p.validate()?;
    let inst = instance(p, seed);
    let ps = levels_used(&inst);
    if ps.is_empty() {
        return Err(Error::internal("a graph with edges has a degree ≥ 1"));
    }
    let (mut arch, mut base) = Supplies::pair(model, &ps, &ps, seed, SHAPE, "epp rnn")?;
    let (a, b) = run(
        &inst,
        p,
        &mut Lockstep {
            arch: &mut arch,
            base: &mut base,
        },
    )?;
    let info = AppInfo {
        workload: "rnn",
        params: p.clone(),
        switches: arch.switches(),
        probabilities: ps,
    };
    Ok(compare(model, info, a, b))
}

/// `psoc epp rnn` for the shared report.
pub struct Rnn;

impl App for Rnn {
    type Params = RnnParams;
    type Outcome = RnnOutcome;
    const NAME: &'static str = "rnn";
    const TITLE: &'static str = "random neural network, vertex cover";
    const KNOB: &'static str = "--edge-cycles";
    const SWEEP: &'static [u64] = &[1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000];

    fn knob(p: &RnnParams) -> u64 {
        p.edge_cycles
    }
    fn set_knob(p: &mut RnnParams, v: u64) {
        p.edge_cycles = v;
    }
    fn validate(p: &RnnParams) -> Result<()> {
        p.validate()
    }
    fn evaluate(model: &HwModel, p: &RnnParams, seed: u64) -> Result<RnnEpp> {
        evaluate(model, p, seed)
    }
    fn describe(r: &RnnEpp) -> String {
        let (p, o) = (&r.params, &r.architecture_run.outcome);
        format!(
            "G({}, {}) (mean degree {}), {} restarts of at most {} sweeps, r = {}, q on {} levels ({} in use, error ≤ {:.4}); cover ≥ {} (maximal matching){}",
            p.neurons,
            o.edges,
            p.degree,
            p.restarts,
            p.max_sweeps,
            p.fire_rate,
            p.levels,
            r.probabilities.len(),
            o.max_quantisation_error,
            o.matching_lower_bound,
            o.exact_minimum
                .map_or(String::new(), |e| format!(", minimum {e} (enumerated)"))
        )
    }
    fn columns() -> Vec<Column> {
        vec![
            Column {
                text: "best cover",
                csv: "best_cover",
            },
            Column {
                text: "mean cover",
                csv: "mean_cover",
            },
            Column {
                text: "converged",
                csv: "converged_restarts",
            },
            Column {
                text: "valid",
                csv: "valid_restarts",
            },
        ]
    }
    fn cells(o: &RnnOutcome) -> Vec<(String, String)> {
        vec![
            (o.best_cover.to_string(), o.best_cover.to_string()),
            (
                format!("{:.2}", o.mean_cover),
                crate::report::csv_num(Some(o.mean_cover)),
            ),
            (
                format!("{}/{}", o.converged_restarts, o.restarts),
                o.converged_restarts.to_string(),
            ),
            (
                format!("{}/{}", o.valid_restarts, o.restarts),
                o.valid_restarts.to_string(),
            ),
        ]
    }
    fn checked(o: &RnnOutcome) -> bool {
        o.passed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::epp::apps::testing::{self, assert_near_one, gains, shipped};

    fn small() -> RnnParams {
        RnnParams {
            neurons: 32,
            restarts: 20,
            ..RnnParams::default()
        }
    }

    #[test]
    fn levels_are_never_one_half_and_err_by_at_most_half_a_step() {
        for l in (2..=MAX_LEVELS).step_by(2) {
            for i in 0..=1000 {
                let q = i as f64 / 1000.0;
                let v = quantise(q, l);
                assert_ne!(v, 0.5, "L = {l}, q = {q}");
                assert!(v > 0.0 && v < 1.0);
                assert!((v - q).abs() <= 0.5 / l as f64 + 1e-12, "L = {l}, q = {q} → {v}");
            }
        }
        assert_eq!(quantise(2.0 / 3.0, 8), 11.0 / 16.0);
    }

    /// Low flux: 10⁴ host cycles per neighbour read makes F ≈ 10⁻⁵, so eq. 5 is within
    /// (1 + 8F)² − 1 ≈ 2·10⁻⁴ of 1; eq. 4 adds the coprocessor's own energy and leakage, a
    /// smaller share still. Tolerance 10⁻³ on pcmos-sa1100 and cmos-lfsr.
    #[test]
    fn gains_tend_to_one_at_low_flux() {
        let p = RnnParams {
            edge_cycles: 10_000,
            ..small()
        };
        for f in ["pcmos-sa1100", "cmos-lfsr"] {
            let r = evaluate(&shipped(f), &p, 3).unwrap();
            assert!(r.flux < 1e-4, "{f}: F = {}", r.flux);
            assert_near_one(&r, 1e-3);
        }
    }

    /// At the default flux (≈ 0.01) eq. 4 falls short of eq. 5 by what eq. 5 leaves out: the
    /// bus (2 host cycles per 32-bit word of each level's supply), the FIFO, the switches and
    /// leakage.
    /// Tolerance 1% (measured 0.15% on pcmos-sa1100, 0.9% on pcmos-modern, whose slow host
    /// pays more leakage per cycle).
    #[test]
    fn eq4_agrees_with_eq5_at_the_default_flux() {
        for f in ["pcmos-sa1100", "cmos-lfsr", "pcmos-modern"] {
            let r = evaluate(&shipped(f), &RnnParams::default(), 1).unwrap();
            let (g4, g5) = gains(&r);
            assert!(g4 <= g5 && g4 / g5 > 0.99, "{f}: eq.4 {g4}, eq.5 {g5}");
            assert!(g4 > 1.1, "{f}: {g4}");
            // Lockstep: both sides cost the same operations.
            assert_eq!(r.architecture_run.bits, r.baseline_run.bits);
            assert_eq!(r.architecture_run.app_cycles, r.baseline_run.app_cycles);
            assert_eq!(r.switches, r.probabilities.len());
            assert!(r.switches <= 8);
        }
        let s = evaluate(&shipped("software-baseline"), &RnnParams::default(), 1).unwrap();
        assert_eq!((s.gamma_eq4, s.gamma_eq5, s.switches), (Some(1.0), Some(1.0), 0));
    }

    /// The covers: every restart's cover covers every edge and is minimal (converged); on
    /// 20-vertex graphs (seeds 1–5, 40 edges) the best of 100 restarts is the enumerated
    /// minimum, on each kind of supply; on the default 64-vertex graph it lies between the
    /// maximal matching's size and twice it. Deterministic given the seeds.
    #[test]
    fn the_network_finds_valid_small_covers() {
        for f in ["pcmos-sa1100", "cmos-lfsr", "software-baseline"] {
            let m = shipped(f);
            for seed in 1..=5 {
                let p = RnnParams {
                    neurons: 20,
                    restarts: 100,
                    ..RnnParams::default()
                };
                let o = evaluate(&m, &p, seed).unwrap().architecture_run.outcome;
                assert!(o.passed(), "{f} seed {seed}: {o:?}");
                assert_eq!(o.converged_restarts, 100);
                assert_eq!(Some(o.best_cover), o.exact_minimum, "{f} seed {seed}");
            }
            let o = evaluate(&m, &RnnParams::default(), 1)
                .unwrap()
                .architecture_run
                .outcome;
            assert!(o.passed() && o.valid_restarts == 200, "{f}: {o:?}");
            assert!(o.best_cover <= 2 * o.matching_lower_bound, "{f}: {o:?}");
        }
        // The checker itself: a set missing an edge's both ends is no cover.
        let g = random_graph(10, 15, 1);
        let mut all = vec![true; 10];
        assert!(g.is_cover(&all));
        let (u, v) = g.edges[0];
        all[u as usize] = false;
        all[v as usize] = false;
        assert!(!g.is_cover(&all));
    }

    #[test]
    fn the_same_seed_gives_the_same_json() {
        testing::assert_reproducible::<Rnn>("pcmos-sa1100", &small());
    }

    #[test]
    fn bad_settings_name_the_flag() {
        testing::assert_refused::<Rnn>(vec![
            (
                RnnParams {
                    neurons: 1,
                    ..RnnParams::default()
                },
                "neurons",
            ),
            (
                RnnParams {
                    degree: 0,
                    ..RnnParams::default()
                },
                "degree",
            ),
            (
                RnnParams {
                    levels: 9,
                    ..RnnParams::default()
                },
                "levels",
            ),
            (
                RnnParams {
                    fire_rate: f64::NAN,
                    ..RnnParams::default()
                },
                "fire_rate",
            ),
            (
                RnnParams {
                    max_sweeps: 0,
                    ..RnnParams::default()
                },
                "max_sweeps",
            ),
            (
                RnnParams {
                    edge_cycles: 1 << 21,
                    ..RnnParams::default()
                },
                "edge_cycles",
            ),
        ]);
    }
}
