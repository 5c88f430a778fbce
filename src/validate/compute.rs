//! The psoc computations an entry of `published.json` names: each gives the model's value of
//! one published quantity from the shipped files and the library's own models, so what is
//! compared is exactly what the simulator computes.
//!
//! A computation is data (`"compute": {"kind": …}`), one of a few kinds: a formula of the
//! switch physics, a value of the resolved view of a hardware file (`psoc hw show --json`), a
//! value of an EPP workload's result (`psoc epp … --json`), eq. 5 at a flux, or the ratio of
//! two computations. Values are picked out of the JSON the library already writes, by JSON
//! pointer, so a new quantity needs no new code.

use crate::epp;
use crate::error::{Error, Result};
use crate::hw::HwModel;
use crate::physics;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Deepest nesting of `ratio` computations.
pub const MAX_DEPTH: usize = 4;

/// One computation of the model's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Compute {
    /// p = Φ(Vdd / 2σ), the switch's probability of correctness.
    SwitchProbability { vdd_v: f64, sigma_v: f64 },
    /// C·Vdd², J: the switched-capacitance energy of one evaluation.
    SwitchEnergy { capacitance_f: f64, vdd_v: f64 },
    /// A value of the resolved view of hardware file `hw` (at `keep_p`, or as configured).
    Resolved {
        hw: PathBuf,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        keep_p: Option<f64>,
        /// JSON pointer into `psoc hw show --json`'s object, e.g. `/pcmos/vdd_v`.
        pointer: String,
    },
    /// A quantity of the PCMOS switch of hardware file `hw` at supply `vdd_v` (the file's own
    /// law, C and delay model, resolved as the simulator resolves it).
    SwitchAt {
        hw: PathBuf,
        vdd_v: f64,
        quantity: SwitchQuantity,
    },
    /// Γ by eq. 5 for the host of `hw` at flux `flux` (random bits per host cycle).
    GammaEq5 { hw: PathBuf, flux: f64 },
    /// A value of an EPP workload's result on architecture `hw`.
    Epp {
        /// `synthetic`, `bayesnet`, `rnn`, `pca` or `hyperenc`.
        workload: String,
        hw: PathBuf,
        /// The workload's settings (its own keys; see [`Workload`]).
        #[serde(default)]
        args: serde_json::Value,
        /// JSON pointer into the result's object, e.g. `/gamma_eq4`.
        pointer: String,
    },
    /// `numerator / denominator`.
    Ratio {
        numerator: Box<Compute>,
        denominator: Box<Compute>,
    },
}

/// What a [`Compute::SwitchAt`] computation gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwitchQuantity {
    /// p of a switch whose input is 0 (correct output 1).
    PInput0,
    /// p of a switch whose input is 1 (correct output 0).
    PInput1,
    /// C·Vdd², J.
    SwitchingEnergyJ,
    /// t_d(Vdd) of the delay model, s.
    SwitchDelayS,
    /// C·Vdd²·t_d(Vdd), J·s.
    EnergyDelayProductJS,
}

/// The settings of the synthetic workload (`psoc epp synthetic`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SyntheticArgs {
    requests: u64,
    bits_per_request: u64,
    host_cycles_per_request: u64,
    #[serde(default)]
    keep_p: Option<crate::hw::KeepP>,
    #[serde(default = "one")]
    seed: u64,
}

/// The settings of Bayesian-network sampling (`psoc epp bayesnet`); `net` is relative to the
/// root like `hw`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct BayesnetArgs {
    net: PathBuf,
    samples: u64,
    #[serde(default = "node_cycles")]
    node_cycles: u64,
    #[serde(default = "sample_cycles")]
    sample_cycles: u64,
    #[serde(default = "one")]
    seed: u64,
}

fn one() -> u64 {
    1
}
fn node_cycles() -> u64 {
    epp::bayesnet::DEFAULT_NODE_CYCLES
}
fn sample_cycles() -> u64 {
    epp::bayesnet::DEFAULT_SAMPLE_CYCLES
}

/// The workloads an `epp` computation can run.
pub const WORKLOADS: &[&str] = &["synthetic", "bayesnet", "rnn", "pca", "hyperenc"];

/// The settings of an application workload under `args` (its own flags' keys; absent keys
/// take the subcommand's defaults), and its result on `model` as JSON.
fn run_app<A: epp::apps::App>(model: &HwModel, args: &serde_json::Value) -> Result<serde_json::Value> {
    let mut args = args.clone();
    let seed = match args.as_object_mut().and_then(|m| m.remove("seed")) {
        Some(v) => v.as_u64().ok_or_else(|| {
            Error::bad_input(format!(
                "args of workload `{}`: seed {v}; valid: an integer ≥ 0",
                A::NAME
            ))
        })?,
        None => 1,
    };
    if args.is_null() {
        args = serde_json::json!({});
    }
    let p: A::Params = serde_json::from_value(args)
        .map_err(|e| Error::bad_input(format!("args of workload `{}`: {e}", A::NAME)))?;
    A::validate(&p)?;
    to_value(&A::evaluate(model, &p, seed)?)
}

/// Where the files a computation names are found, and the models already loaded.
pub struct Context {
    root: PathBuf,
    models: BTreeMap<PathBuf, HwModel>,
}

impl Context {
    /// Paths in computations are relative to `root` (the repository's top directory).
    pub fn new(root: &Path) -> Context {
        Context {
            root: root.to_path_buf(),
            models: BTreeMap::new(),
        }
    }

    fn model(&mut self, hw: &Path) -> Result<HwModel> {
        if let Some(m) = self.models.get(hw) {
            return Ok(m.clone());
        }
        let m = HwModel::load(&self.root.join(hw))?;
        self.models.insert(hw.to_path_buf(), m.clone());
        Ok(m)
    }
}

impl Compute {
    /// The ranges the structs cannot express; `at` is the computation's JSON path.
    pub fn check(&self, at: &str) -> Result<()> {
        self.check_depth(at, 0)
    }

    fn check_depth(&self, at: &str, depth: usize) -> Result<()> {
        if depth > MAX_DEPTH {
            return Err(Error::bad_input(format!(
                "field `{at}`: ratios nested {depth} deep; valid: at most {MAX_DEPTH}"
            )));
        }
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::out_of_range(
                    &format!("{at}.{name}"),
                    v,
                    "a finite number > 0",
                ))
            }
        };
        match self {
            Compute::SwitchProbability { vdd_v, sigma_v } => {
                positive("vdd_v", *vdd_v)?;
                positive("sigma_v", *sigma_v)
            }
            Compute::SwitchEnergy { capacitance_f, vdd_v } => {
                positive("capacitance_f", *capacitance_f)?;
                positive("vdd_v", *vdd_v)
            }
            Compute::Resolved { keep_p, pointer, .. } => {
                if let Some(p) = keep_p {
                    crate::hw::check_keep_p(&format!("{at}.keep_p"), *p)?;
                }
                check_pointer(pointer, at)
            }
            Compute::SwitchAt { vdd_v, .. } => positive("vdd_v", *vdd_v),
            Compute::GammaEq5 { flux, .. } => {
                if flux.is_finite() && *flux >= 0.0 {
                    Ok(())
                } else {
                    Err(Error::out_of_range(
                        &format!("{at}.flux"),
                        flux,
                        "a finite number ≥ 0",
                    ))
                }
            }
            Compute::Epp {
                workload, pointer, ..
            } => {
                if !WORKLOADS.contains(&workload.as_str()) {
                    return Err(Error::bad_input(format!(
                        "field `{at}.workload`: value {workload:?}; valid: one of {WORKLOADS:?}"
                    )));
                }
                check_pointer(pointer, at)
            }
            Compute::Ratio {
                numerator,
                denominator,
            } => {
                numerator.check_depth(&format!("{at}.numerator"), depth + 1)?;
                denominator.check_depth(&format!("{at}.denominator"), depth + 1)
            }
        }
    }

    /// The model's value.
    pub fn evaluate(&self, ctx: &mut Context) -> Result<f64> {
        match self {
            Compute::SwitchProbability { vdd_v, sigma_v } => Ok(physics::p_for_vdd(*vdd_v, *sigma_v)),
            Compute::SwitchEnergy { capacitance_f, vdd_v } => {
                Ok(physics::switching_energy_j(*capacitance_f, *vdd_v))
            }
            Compute::Resolved { hw, keep_p, pointer } => {
                let m = ctx.model(hw)?;
                let r = crate::chip::resolved::resolve(&m, *keep_p)?;
                pick(&to_value(&r)?, pointer, hw)
            }
            Compute::SwitchAt { hw, vdd_v, quantity } => {
                let m = ctx.model(hw)?;
                switch_at(&m, *vdd_v, *quantity).map_err(|e| e.context(hw.display()))
            }
            Compute::GammaEq5 { hw, flux } => {
                let m = ctx.model(hw)?;
                epp::predicted_gamma(&m.host, *flux).0.ok_or_else(|| {
                    Error::bad_input(format!(
                        "{}: eq. 5 is undefined (host.energy_per_cycle_j = 0)",
                        hw.display()
                    ))
                })
            }
            Compute::Epp {
                workload,
                hw,
                args,
                pointer,
            } => {
                let m = ctx.model(hw)?;
                let v = run_workload(workload, &m, args, &ctx.root)?;
                pick(&v, pointer, hw)
            }
            Compute::Ratio {
                numerator,
                denominator,
            } => {
                let (n, d) = (numerator.evaluate(ctx)?, denominator.evaluate(ctx)?);
                if d == 0.0 {
                    return Err(Error::bad_input(
                        "ratio: the denominator computes to 0".to_string(),
                    ));
                }
                Ok(n / d)
            }
        }
    }
}

/// `quantity` of the PCMOS switch of `m` at supply `vdd_v`, through `chip::switch`'s operating
/// point (so the file's law, C and delay model, as a run uses them).
fn switch_at(m: &HwModel, vdd_v: f64, quantity: SwitchQuantity) -> Result<f64> {
    let mut p = m
        .mask_generator
        .pcmos()
        .ok_or_else(|| Error::bad_input("switch_at: not a PCMOS architecture"))?
        .clone();
    let clock = m.mask_generator.coproc().map_or(1.0, |c| c.clock_hz);
    p.operating_point = crate::hw::OperatingPointSpec::Vdd(vdd_v);
    let op = crate::chip::switch::OperatingPoint::new(&p, clock)?;
    let delay = || {
        op.switch_delay_s.ok_or_else(|| {
            Error::bad_input("switch_at: the file has no delay model (mask_generator.pcmos.delay)")
        })
    };
    Ok(match quantity {
        SwitchQuantity::PInput0 => physics::phi(op.margin_one_v / op.sigma_v),
        SwitchQuantity::PInput1 => physics::phi(op.margin_zero_v / op.sigma_v),
        SwitchQuantity::SwitchingEnergyJ => op.charge_energy_j,
        SwitchQuantity::SwitchDelayS => delay()?,
        SwitchQuantity::EnergyDelayProductJS => op.charge_energy_j * delay()?,
    })
}

/// Run `workload` with `args` on `model`; its result as JSON.
fn run_workload(
    workload: &str,
    model: &HwModel,
    args: &serde_json::Value,
    root: &Path,
) -> Result<serde_json::Value> {
    let bad = |e: serde_json::Error| Error::bad_input(format!("args of workload `{workload}`: {e}"));
    match workload {
        "synthetic" => {
            let a: SyntheticArgs = serde_json::from_value(args.clone()).map_err(bad)?;
            let w = epp::Workload {
                requests: a.requests,
                bits_per_request: a.bits_per_request,
                host_cycles_per_request: a.host_cycles_per_request,
            };
            let r = epp::evaluate(model, &w, a.keep_p, a.seed)?;
            let mut v = to_value(&r)?;
            v["flux"] = r.flux().into();
            Ok(v)
        }
        "bayesnet" => {
            let a: BayesnetArgs = serde_json::from_value(args.clone()).map_err(bad)?;
            let net = epp::bayesnet::Net::load(&root.join(&a.net))?;
            let cost = epp::bayesnet::SamplerCost {
                node_cycles: a.node_cycles,
                sample_cycles: a.sample_cycles,
            };
            to_value(&epp::bayesnet::evaluate(model, &net, cost, a.samples, a.seed)?)
        }
        "rnn" => run_app::<epp::rnn::Rnn>(model, args),
        "pca" => run_app::<epp::pca::Pca>(model, args),
        "hyperenc" => run_app::<epp::hyperenc::Hyperenc>(model, args),
        other => Err(Error::bad_input(format!(
            "workload {other:?}; valid: one of {WORKLOADS:?}"
        ))),
    }
}

fn to_value<T: Serialize>(v: &T) -> Result<serde_json::Value> {
    serde_json::to_value(v).map_err(|e| Error::internal(format!("a result as JSON: {e}")))
}

fn check_pointer(pointer: &str, at: &str) -> Result<()> {
    if pointer.starts_with('/') {
        Ok(())
    } else {
        Err(Error::bad_input(format!(
            "field `{at}.pointer`: value {pointer:?}; valid: a JSON pointer, starting with `/`"
        )))
    }
}

/// The number at `pointer` in `v` (a result for `hw`).
fn pick(v: &serde_json::Value, pointer: &str, hw: &Path) -> Result<f64> {
    match v.pointer(pointer) {
        Some(x) => x
            .as_f64()
            .ok_or_else(|| Error::bad_input(format!("{}: `{pointer}` is {x}, not a number", hw.display()))),
        None => Err(Error::bad_input(format!(
            "{}: the result has no `{pointer}`; valid: a pointer to a number of the result's JSON",
            hw.display()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An application's settings come from `args` (absent keys at the subcommand's defaults,
    /// the seed apart), and a key the application does not have is refused, named.
    #[test]
    fn application_workloads_take_their_own_keys() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let m = HwModel::load(&root.join("hw-models/pcmos-sa1100.json")).unwrap();
        let args = serde_json::json!({"size": 16, "steps": 20, "seed": 3});
        let v = run_workload("pca", &m, &args, root).unwrap();
        assert_eq!(v["params"]["size"], serde_json::json!(16));
        let g = v["gamma_eq4"].as_f64().unwrap();
        assert!(g > 1.0, "{g}");
        assert_eq!(
            run_workload("pca", &m, &args, root).unwrap(),
            v,
            "same seed, same result"
        );
        let e = run_workload("pca", &m, &serde_json::json!({"sise": 16}), root).unwrap_err();
        assert!(e.message.contains("sise"), "{e}");
        let e = run_workload("rnn", &m, &serde_json::json!({"seed": -1}), root).unwrap_err();
        assert!(e.message.contains("seed"), "{e}");
    }
}
