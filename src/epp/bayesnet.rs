//! Bayesian-network inference by sampling on the host (`psoc epp bayesnet`): the
//! workload of the paper's Figure 5 and of its "EPP gain for Bayesian inference is 3 … using 7
//! probabilistic switches".
//!
//! **The network** is a small JSON file, `psoc-bayesnet/1` (`bayesnets/*.json`): binary nodes in
//! topological order, each with its parents and a conditional probability table (CPT) giving
//! P(node = 1 | parents), indexed by the parents' values read as a binary number, the first
//! parent most significant; and a query, P(node = 1 | evidence).
//!
//! **The host** estimates the query by rejection sampling: per sample it draws every node in
//! order, one random bit at the node's CPT probability, spending `node_cycles` deterministic host
//! cycles per node (the CPT index, the load, the compare) and `sample_cycles` per sample (the
//! evidence check, the counters). CPT entries of 0 or 1 need no random bit.
//!
//! **The bits.** One supply per distinct CPT probability p, all on the host's one time base:
//! - architecture kind `pcmos`: one operating point per distinct probability, a single switch
//!   (lane) at q = max(p, 1 − p), its bit inverted by the host when p < ½ (a complement
//!   switch); p = ½ cannot be served (Φ(Vdd/2σ) = ½ needs Vdd = 0), nor a q whose Vdd exceeds
//!   the file's `vdd_max_v`;
//! - kind `lfsr`: one LFSR lane per distinct probability, its comparator threshold at p;
//! - the baseline β and kind `software`: the host's software RNG at each p.
//!
//! The host's compute is charged once; each supply's stalls, bus waits and software-RNG cycles
//! are charged by that supply and the others wait meanwhile ([`super::supplies`]), so every
//! supply's clock stays on the host's. Γ by eq. 4 compares the two sums; Γ by eq. 5 uses
//! F = random bits per sample / deterministic host cycles per sample.

use super::gamma::{Eq5Terms, measured_gamma, predicted_gamma};
use super::supplies::{Lanes, Shape, Supplies};
use crate::chip::ledger::Ledger;
use crate::error::{Error, Result};
use crate::hw::{GenKind, HwModel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Format tag of a network file.
pub const FORMAT: &str = "psoc-bayesnet/1";
/// Most nodes a network may have.
pub const MAX_NODES: usize = 64;
/// Most parents of one node (a CPT of 2^16 entries).
pub const MAX_PARENTS: usize = 16;
/// Most nodes exact enumeration (2^n assignments) is run for.
pub const MAX_ENUMERATION_NODES: usize = 24;
/// Default deterministic host cycles per node sampled.
pub const DEFAULT_NODE_CYCLES: u64 = 10;
/// Default deterministic host cycles per sample (evidence check, counters).
pub const DEFAULT_SAMPLE_CYCLES: u64 = 10;

/// One node as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Node {
    pub name: String,
    pub parents: Vec<String>,
    /// P(node = 1 | parents), 2^parents entries.
    pub cpt: Vec<f64>,
}

/// The query: P(node = 1 | evidence).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Query {
    pub node: String,
    #[serde(default)]
    pub evidence: BTreeMap<String, u8>,
}

/// A network file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BayesNet {
    pub format: String,
    pub name: String,
    /// Where the network and its numbers come from.
    pub source: String,
    pub nodes: Vec<Node>,
    pub query: Query,
}

/// A checked network, with parents and query as node indices.
#[derive(Debug, Clone)]
pub struct Net {
    pub file: BayesNet,
    parents: Vec<Vec<usize>>,
    query: usize,
    evidence: Vec<(usize, bool)>,
}

impl Net {
    /// Parse and check a network's text (`origin` names it in errors).
    pub fn parse(text: &str, origin: &str) -> Result<Net> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let f: BayesNet = serde_path_to_error::deserialize(de)
            .map_err(|e| Error::bad_input(format!("{origin}: field `{}`: {}", e.path(), e.inner())))?;
        let bad = |field: String, msg: String| Error::bad_input(format!("{origin}: field `{field}`: {msg}"));
        if f.format != FORMAT {
            return Err(bad(
                "format".into(),
                format!("`{}` is not supported; valid: {FORMAT}", f.format),
            ));
        }
        if f.nodes.is_empty() || f.nodes.len() > MAX_NODES {
            return Err(bad(
                "nodes".into(),
                format!("{} nodes; valid: 1 to {MAX_NODES}", f.nodes.len()),
            ));
        }
        let mut index: BTreeMap<&str, usize> = BTreeMap::new();
        let mut parents = Vec::new();
        for (i, n) in f.nodes.iter().enumerate() {
            if index.contains_key(n.name.as_str()) {
                return Err(bad(
                    format!("nodes[{i}].name"),
                    format!("`{}` appears twice", n.name),
                ));
            }
            if n.parents.len() > MAX_PARENTS {
                return Err(bad(
                    format!("nodes[{i}].parents"),
                    format!("{} parents; valid: at most {MAX_PARENTS}", n.parents.len()),
                ));
            }
            let mut ps = Vec::new();
            for p in &n.parents {
                match index.get(p.as_str()) {
                    Some(&j) if !ps.contains(&j) => ps.push(j),
                    Some(_) => {
                        return Err(bad(format!("nodes[{i}].parents"), format!("`{p}` appears twice")));
                    }
                    None => {
                        return Err(bad(
                            format!("nodes[{i}].parents"),
                            format!(
                                "`{p}` is not a node listed before `{}`; valid: the names of earlier nodes (topological order)",
                                n.name
                            ),
                        ));
                    }
                }
            }
            let want = 1usize << ps.len();
            if n.cpt.len() != want {
                return Err(bad(
                    format!("nodes[{i}].cpt"),
                    format!("{} entries; valid: 2^{} = {want}", n.cpt.len(), ps.len()),
                ));
            }
            if let Some((k, v)) = n
                .cpt
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && (0.0..=1.0).contains(*v)))
            {
                return Err(bad(
                    format!("nodes[{i}].cpt[{k}]"),
                    format!("{v} is not a probability; valid: [0, 1]"),
                ));
            }
            index.insert(&n.name, i);
            parents.push(ps);
        }
        let query = *index
            .get(f.query.node.as_str())
            .ok_or_else(|| bad("query.node".into(), format!("`{}` is not a node", f.query.node)))?;
        let mut evidence = Vec::new();
        for (k, &v) in &f.query.evidence {
            let i = *index
                .get(k.as_str())
                .ok_or_else(|| bad(format!("query.evidence.{k}"), "not a node".into()))?;
            if v > 1 {
                return Err(bad(format!("query.evidence.{k}"), format!("{v}; valid: 0 or 1")));
            }
            if i == query {
                return Err(bad(
                    format!("query.evidence.{k}"),
                    "the query node cannot be evidence".into(),
                ));
            }
            evidence.push((i, v == 1));
        }
        Ok(Net {
            file: f,
            parents,
            query,
            evidence,
        })
    }

    /// Read a network file.
    pub fn load(path: &std::path::Path) -> Result<Net> {
        let t = std::fs::read_to_string(path).map_err(|e| Error::io_read(path, e))?;
        Net::parse(&t, &path.display().to_string())
    }

    fn cpt_index(&self, i: usize, x: &[bool]) -> usize {
        self.parents[i]
            .iter()
            .fold(0, |acc, &p| (acc << 1) | x[p] as usize)
    }

    /// P(query = 1 | evidence) by exact enumeration over all 2^n assignments.
    pub fn exact_posterior(&self) -> Result<f64> {
        let n = self.file.nodes.len();
        if n > MAX_ENUMERATION_NODES {
            return Err(Error::bad_input(format!(
                "exact enumeration of {n} nodes; valid: at most {MAX_ENUMERATION_NODES}"
            )));
        }
        let (mut num, mut den) = (0.0, 0.0);
        let mut x = vec![false; n];
        for a in 0u64..(1u64 << n) {
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = a >> i & 1 == 1;
            }
            if self.evidence.iter().any(|&(i, v)| x[i] != v) {
                continue;
            }
            let mut w = 1.0;
            for i in 0..n {
                let p = self.file.nodes[i].cpt[self.cpt_index(i, &x)];
                w *= if x[i] { p } else { 1.0 - p };
            }
            den += w;
            if x[self.query] {
                num += w;
            }
        }
        if den == 0.0 {
            return Err(Error::bad_input(format!(
                "{}: the evidence has probability 0",
                self.file.name
            )));
        }
        Ok(num / den)
    }

    /// The distinct CPT probabilities strictly between 0 and 1, ascending.
    pub fn distinct_probabilities(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .file
            .nodes
            .iter()
            .flat_map(|n| n.cpt.iter().copied())
            .filter(|p| *p > 0.0 && *p < 1.0)
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
}

/// The host's cost model of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SamplerCost {
    /// Deterministic host cycles per node drawn.
    pub node_cycles: u64,
    /// Deterministic host cycles per sample.
    pub sample_cycles: u64,
}

/// One switch per distinct CPT probability.
const SHAPE: Shape = Shape {
    lanes: Lanes::One,
    what: "CPT probability",
};

/// A sampling run of the network on one side (architecture or baseline).
#[derive(Debug, Clone, Serialize)]
pub struct SamplingRun {
    pub samples: u64,
    /// Samples consistent with the evidence.
    pub accepted: u64,
    /// The estimate of P(query = 1 | evidence) (NaN when no sample was accepted).
    pub posterior: f64,
    /// Random bits drawn.
    pub bits: u64,
    pub ledger: Ledger,
}

fn sample(net: &Net, sup: &mut Supplies, cost: SamplerCost, samples: u64) -> Result<SamplingRun> {
    let n = net.file.nodes.len();
    let mut x = vec![false; n];
    let (mut acc, mut hits, mut bits) = (0u64, 0u64, 0u64);
    for _ in 0..samples {
        sup.compute(cost.sample_cycles)?;
        for i in 0..n {
            sup.compute(cost.node_cycles)?;
            let p = net.file.nodes[i].cpt[net.cpt_index(i, &x)];
            x[i] = if p <= 0.0 {
                false
            } else if p >= 1.0 {
                true
            } else {
                bits += 1;
                sup.bit(p)?
            };
        }
        if net.evidence.iter().all(|&(i, v)| x[i] == v) {
            acc += 1;
            hits += x[net.query] as u64;
        }
    }
    Ok(SamplingRun {
        samples,
        accepted: acc,
        posterior: if acc > 0 {
            hits as f64 / acc as f64
        } else {
            f64::NAN
        },
        bits,
        ledger: sup.ledger(),
    })
}

/// The network workload on one architecture.
#[derive(Debug, Clone, Serialize)]
pub struct BayesEpp {
    pub architecture: String,
    pub kind: GenKind,
    pub network: String,
    pub cost: SamplerCost,
    /// Probabilistic switches (one per distinct CPT probability), or software supplies.
    pub switches: usize,
    pub exact_posterior: f64,
    pub architecture_run: SamplingRun,
    pub baseline_run: SamplingRun,
    /// F = random bits per sample / deterministic host cycles per sample.
    pub flux: f64,
    pub gamma_eq4: Option<f64>,
    pub gamma_eq5: Option<f64>,
    pub eq5_terms: Eq5Terms,
}

/// Run `samples` samples of `net` on `model` and on its software baseline, both from `seed`.
pub fn evaluate(model: &HwModel, net: &Net, cost: SamplerCost, samples: u64, seed: u64) -> Result<BayesEpp> {
    if samples == 0 || samples > 1 << 32 {
        return Err(Error::out_of_range("samples", samples, "[1, 2^32]"));
    }
    if cost.node_cycles + cost.sample_cycles == 0
        || cost.node_cycles > 1 << 30
        || cost.sample_cycles > 1 << 30
    {
        return Err(Error::in_field(
            "node_cycles",
            format!(
                "{} / --sample-cycles {}: valid: each in [0, 2^30], not both 0",
                cost.node_cycles, cost.sample_cycles
            ),
        ));
    }
    let ps = net.distinct_probabilities();
    if ps.is_empty() {
        return Err(Error::bad_input(format!(
            "{}: every CPT entry is 0 or 1; there is nothing to sample",
            net.file.name
        )));
    }
    let what = format!("network `{}`", net.file.name);
    let (mut arch, mut base) = Supplies::pair(model, &ps, &ps, seed, SHAPE, &what)?;
    let a = sample(net, &mut arch, cost, samples)?;
    let b = sample(net, &mut base, cost, samples)?;
    let det = a.ledger.get(crate::chip::ledger::Entry::HostCompute).count;
    let flux = a.bits as f64 / det.max(1) as f64;
    let (mut g5, terms) = predicted_gamma(&model.host, flux);
    if model.mask_generator.kind() == GenKind::Software {
        g5 = Some(1.0);
    }
    Ok(BayesEpp {
        architecture: model.name.clone(),
        kind: model.mask_generator.kind(),
        network: net.file.name.clone(),
        cost,
        switches: ps.len(),
        exact_posterior: net.exact_posterior()?,
        gamma_eq4: measured_gamma(&b.ledger, &a.ledger),
        gamma_eq5: g5,
        eq5_terms: terms,
        flux,
        architecture_run: a,
        baseline_run: b,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const NET: &str = include_str!("../../bayesnets/burglary.json");

    #[test]
    fn exact_enumeration_matches_the_hand_computation() {
        let net = Net::parse(NET, "burglary.json").unwrap();
        // P(A) = Σ_b,e P(b)P(e)P(A|b,e); P(A|j) = 0.9·P(A) / (0.9·P(A) + 0.05·(1 − P(A))).
        let (pb, pe) = (0.001, 0.002);
        let pa = pb * pe * 0.95
            + pb * (1.0 - pe) * 0.94
            + (1.0 - pb) * pe * 0.29
            + (1.0 - pb) * (1.0 - pe) * 0.001;
        let want = 0.9 * pa / (0.9 * pa + 0.05 * (1.0 - pa));
        assert!((net.exact_posterior().unwrap() - want).abs() < 1e-15);
        assert_eq!(
            net.distinct_probabilities(),
            vec![0.001, 0.002, 0.01, 0.05, 0.29, 0.7, 0.9, 0.94, 0.95]
        );
    }

    #[test]
    fn bad_networks_name_the_field() {
        for (edit, want) in [
            (("\"cpt\": [0.05, 0.90]", "\"cpt\": [0.05]"), "nodes[3].cpt"),
            (
                ("\"cpt\": [0.05, 0.90]", "\"cpt\": [0.05, 1.5]"),
                "nodes[3].cpt[1]",
            ),
            (
                (
                    "\"parents\": [\"Alarm\"], \"cpt\": [0.05",
                    "\"parents\": [\"Nope\"], \"cpt\": [0.05",
                ),
                "Nope",
            ),
            (
                ("\"JohnCalls\": 1", "\"JohnCalls\": 2"),
                "query.evidence.JohnCalls",
            ),
            (("\"node\": \"Alarm\"", "\"node\": \"X\""), "query.node"),
        ] {
            let t = NET.replacen(edit.0, edit.1, 1);
            assert_ne!(t, NET, "{edit:?} did not apply");
            let e = Net::parse(&t, "b.json").unwrap_err();
            assert!(
                e.message.contains(want) && e.message.contains("b.json"),
                "`{want}` not in {e}"
            );
        }
    }

    /// The posterior from every architecture's switches, and from the baseline's software bits,
    /// matches exact enumeration: seed 7, 300,000 samples (about 15,600 accepted), tolerance 5
    /// binomial standard deviations of the accepted count (two-sided 6·10⁻⁷ per check). A
    /// complement switch left un-inverted, or a CPT read with its parents swapped, moves the
    /// estimate by far more.
    #[test]
    fn sampling_on_the_switches_matches_exact_enumeration() {
        let net = Net::parse(NET, "burglary.json").unwrap();
        let exact = net.exact_posterior().unwrap();
        let cost = SamplerCost {
            node_cycles: DEFAULT_NODE_CYCLES,
            sample_cycles: DEFAULT_SAMPLE_CYCLES,
        };
        for f in ["pcmos-sa1100.json", "cmos-lfsr.json", "software-baseline.json"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("hw-models")
                .join(f);
            let m = HwModel::load(&path).unwrap();
            let r = evaluate(&m, &net, cost, 300_000, 7).unwrap();
            for run in [&r.architecture_run, &r.baseline_run] {
                let sd = (exact * (1.0 - exact) / run.accepted as f64).sqrt();
                assert!(run.accepted > 10_000, "{f}: {} accepted", run.accepted);
                assert!(
                    (run.posterior - exact).abs() < 5.0 * sd,
                    "{f}: {} vs exact {exact} (sd {sd})",
                    run.posterior
                );
            }
            assert_eq!(r.switches, 9);
            assert_eq!(r.architecture_run.bits, 5 * 300_000, "no CPT entry is 0 or 1");
            if m.mask_generator.kind() != GenKind::Software {
                let (g4, g5) = (r.gamma_eq4.unwrap(), r.gamma_eq5.unwrap());
                assert!(g4 > 1.5 && g4 <= g5 * 1.0001, "{f}: eq.4 {g4}, eq.5 {g5}");
            }
        }
    }
}
