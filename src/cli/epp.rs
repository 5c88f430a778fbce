//! `psoc epp`: EPP of each architecture against its software baseline (eq. 4 measured next
//! to eq. 5 predicted), and with `--sweep-flux` the Γ-vs-flux curves (Figure 5's analogue).

use crate::chip::ledger::Entry;
use crate::epp::{self, EppResult, SweepPoint, Workload};
use crate::error::{Error, ErrorKind, Result};
use crate::hw::{GenKind, HwModel};
use crate::report::{self, csv_line, csv_num, eng};
use clap::Args as ClapArgs;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Measure each architecture's energy-performance product against the same host making its
/// mask bits in software, and compare Γ measured (eq. 4) with Γ predicted (eq. 5).
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Hardware parameter file (repeatable); default: the embedded pcmos-sa1100 model.
    #[arg(long = "hw", value_name = "FILE")]
    pub hw: Vec<PathBuf>,
    /// R: requests in the workload. Default 1000.
    #[arg(long, value_name = "R")]
    pub requests: Option<u64>,
    /// B: mask bits per request. Default 32.
    #[arg(long, value_name = "B")]
    pub bits: Option<u64>,
    /// H: deterministic host cycles before each request. Default 2000 (not with --sweep-flux,
    /// which sets H from the flux).
    #[arg(long = "host-cycles", value_name = "H")]
    pub host_cycles: Option<u64>,
    /// Seed of the mask bits (architecture and baseline alike).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Keep probability (overrides the files' PCMOS operating points; LFSR and software
    /// default to 0.8). Range (0.5, 1).
    #[arg(long, value_name = "P")]
    pub keep: Option<f64>,
    /// Write epp.json, epp.csv, resolved/NAME.json and config.json (with --sweep-flux:
    /// gamma_vs_flux.csv/.json/.svg) into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the results as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Sweep the flux F = B/H over log steps instead of one workload.
    #[arg(long = "sweep-flux")]
    pub sweep_flux: bool,
    /// Lowest flux of the sweep, bits per host cycle.
    #[arg(long = "flux-min", default_value_t = 1e-4)]
    pub flux_min: f64,
    /// Highest flux of the sweep, bits per host cycle.
    #[arg(long = "flux-max", default_value_t = 1.0)]
    pub flux_max: f64,
    /// Sweep points per decade of flux.
    #[arg(long = "flux-per-decade", default_value_t = 4)]
    pub flux_per_decade: u32,
    /// The workload: `synthetic` (R requests of B bits after H host cycles), `actor` (the
    /// dropout actor's forward passes on the fixed-point host) or `bayesnet` (inference by
    /// sampling a Bayesian network, one switch per distinct CPT probability).
    #[arg(long, value_enum, default_value_t = WorkloadKind::Synthetic)]
    pub workload: WorkloadKind,
    /// Actor: widths input, hidden…, output. Default 11,32,32,3 (Hopper-v5's DDPG actor).
    #[arg(long, value_name = "W,W,…", value_delimiter = ',')]
    pub layers: Option<Vec<usize>>,
    /// Actor: dropout positions, `input`, `hidden1`, … or `none`. Default input.
    #[arg(long = "dropout-at", value_name = "POS,…")]
    pub dropout_at: Option<String>,
    /// Actor: forward passes per architecture. Default 100000.
    #[arg(long, value_name = "N")]
    pub forwards: Option<u64>,
    /// Actor: take the layers, dropout positions and keep p from a training run's config.json.
    #[arg(long = "from-run", value_name = "DIR")]
    pub from_run: Option<PathBuf>,
    /// Actor: run at each of these keep probabilities and show how Γ, the energy per mask bit
    /// and the stall fraction move (P1,P2,…).
    #[arg(long = "sweep-keep", value_name = "P,P,…", value_delimiter = ',', value_parser = keep_rate)]
    pub sweep_keep: Option<Vec<f64>>,
    /// Bayesnet: the network file (psoc-bayesnet/1). Default bayesnets/burglary.json.
    #[arg(long, value_name = "FILE")]
    pub net: Option<PathBuf>,
    /// Bayesnet: samples per architecture. Default 100000.
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,
    /// Bayesnet: deterministic host cycles per node drawn. Default 10 (with --sweep-flux, swept).
    #[arg(long = "node-cycles", value_name = "H")]
    pub node_cycles: Option<u64>,
    /// Bayesnet: deterministic host cycles per sample. Default 10.
    #[arg(long = "sample-cycles", value_name = "S")]
    pub sample_cycles: Option<u64>,
}

/// What `psoc epp` measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WorkloadKind {
    Synthetic,
    Actor,
    Bayesnet,
}

/// A loaded architecture: model, source text, where it came from.
struct Arch {
    model: HwModel,
    text: String,
    origin: String,
}

fn load_all(files: &[PathBuf]) -> Result<Vec<Arch>> {
    let mut out = Vec::new();
    if files.is_empty() {
        let (model, text, origin) = HwModel::load_or_default(None)?;
        out.push(Arch { model, text, origin });
    }
    for f in files {
        let (model, text, origin) = HwModel::load_or_default(Some(f))?;
        if let Some(prev) = out.iter().find(|a: &&Arch| a.model.name == model.name) {
            return Err(Error::bad_input(format!(
                "{origin}: field `name`: value {:?} is also the name of {}; valid: one architecture name per --hw file",
                model.name, prev.origin
            )));
        }
        out.push(Arch { model, text, origin });
    }
    Ok(out)
}

/// A name made safe for a file name (ASCII letters, digits, `.`, `_`, `-`).
fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with('.') {
        format!("_{s}")
    } else {
        s
    }
}

/// The keep p an architecture's resolved view is computed at (as [`crate::chip::soc::Soc::new`] runs it).
fn resolved_keep(model: &HwModel, keep: Option<f64>) -> Result<Option<f64>> {
    Ok(match model.mask_generator.kind() {
        GenKind::Pcmos => keep,
        _ => Some(crate::chip::coprocessor::resolve_keep_p(model, keep)?),
    })
}

fn write_common(out: &Path, archs: &[Arch], a: &Args, settings: serde_json::Value) -> Result<()> {
    for arch in archs {
        let keep = resolved_keep(&arch.model, a.keep)?;
        let resolved =
            crate::chip::resolved::resolve(&arch.model, keep).map_err(|e| e.context(&arch.origin))?;
        let v = json!({
            "hw_file": arch.origin,
            "sha256": report::sha256_hex(arch.text.as_bytes()),
            "keep_p_asked": keep,
            "resolved": resolved,
        });
        report::write_json(
            &out.join("resolved")
                .join(format!("{}.json", file_stem(&arch.model.name))),
            &v,
        )?;
    }
    let files: Vec<_> = archs
        .iter()
        .map(|x| {
            json!({
                "architecture": x.model.name,
                "hw_file": x.origin,
                "sha256": report::sha256_hex(x.text.as_bytes()),
            })
        })
        .collect();
    let config = json!({
        "program": "psoc",
        "version": env!("CARGO_PKG_VERSION"),
        "command": match (a.workload, a.sweep_flux) {
            (WorkloadKind::Actor, _) => "epp --workload actor",
            (WorkloadKind::Bayesnet, false) => "epp --workload bayesnet",
            (WorkloadKind::Bayesnet, true) => "epp --workload bayesnet --sweep-flux",
            (WorkloadKind::Synthetic, true) => "epp --sweep-flux",
            (WorkloadKind::Synthetic, false) => "epp",
        },
        "seed": a.seed,
        "keep_p": a.keep,
        "settings": settings,
        "hw_files": files,
    });
    report::write_json(&out.join("config.json"), &config)
}

pub fn run(a: &Args) -> Result<()> {
    let archs = load_all(&a.hw)?;
    if a.workload == WorkloadKind::Actor {
        return run_actor(a, &archs);
    }
    if a.workload == WorkloadKind::Bayesnet {
        return run_bayesnet(a, &archs);
    }
    for (set, name) in [
        (a.net.is_some(), "--net"),
        (a.samples.is_some(), "--samples"),
        (a.node_cycles.is_some(), "--node-cycles"),
        (a.sample_cycles.is_some(), "--sample-cycles"),
    ] {
        if set {
            return Err(Error::bad_input(format!("{name}: only with --workload bayesnet")));
        }
    }
    for (set, name) in [
        (a.layers.is_some(), "--layers"),
        (a.dropout_at.is_some(), "--dropout-at"),
        (a.forwards.is_some(), "--forwards"),
        (a.from_run.is_some(), "--from-run"),
        (a.sweep_keep.is_some(), "--sweep-keep"),
    ] {
        if set {
            return Err(Error::bad_input(format!("{name}: only with --workload actor")));
        }
    }
    if a.sweep_flux {
        return run_sweep(a, &archs);
    }
    let w = Workload {
        requests: a.requests.unwrap_or(epp::synthetic::DEFAULT_REQUESTS),
        bits_per_request: a.bits.unwrap_or(epp::synthetic::DEFAULT_BITS),
        host_cycles_per_request: a.host_cycles.unwrap_or(epp::synthetic::DEFAULT_HOST_CYCLES),
    };
    w.validate()?;
    let mut results = Vec::new();
    for arch in &archs {
        let r = epp::evaluate(&arch.model, &w, a.keep, a.seed).map_err(|e| e.context(&arch.origin))?;
        results.push(r);
    }
    if a.json {
        println!("{}", to_pretty(&epp_json(&archs, &results, a, &w))?);
    } else {
        print!("{}", epp_text(&archs, &results, &w));
    }
    if let Some(out) = &a.out {
        report::write_json(&out.join("epp.json"), &epp_json(&archs, &results, a, &w))?;
        report::write_atomic(&out.join("epp.csv"), epp_csv(&archs, &results).as_bytes())?;
        write_common(out, &archs, a, json!({ "workload": w, "flux": w.flux() }))?;
        if !a.json {
            println!(
                "\nwritten: {}/{{epp.json, epp.csv, config.json, resolved/}}",
                out.display()
            );
        }
    }
    Ok(())
}

fn to_pretty(v: &serde_json::Value) -> Result<String> {
    serde_json::to_string_pretty(v).map_err(|e| Error::internal(format!("cannot serialise JSON: {e}")))
}

/// A gain for a human table: 5 significant digits, so that eq. 4 and eq. 5 can be told apart
/// when they are close.
/// Plain decimals between 10⁻³ and 10⁵ (a gain of 0.99973 reads better than 999.73e-3).
fn opt_eng(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| {
        if x.is_finite() && (1e-3..1e5).contains(&x.abs()) {
            let decimals = (4 - x.abs().log10().floor() as i32).max(0) as usize;
            format!("{x:.decimals$}")
        } else {
            report::eng_sig(x, "", 5)
        }
    })
}

fn epp_text(archs: &[Arch], results: &[EppResult], w: &Workload) -> String {
    let mut s = format!(
        "EPP workload: R = {} requests × (H = {} host cycles, then B = {} mask bits); flux F = B/H = {}\n\n",
        w.requests,
        w.host_cycles_per_request,
        w.bits_per_request,
        eng(w.flux(), "")
    );
    let summary: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            vec![
                r.architecture.clone(),
                eng(r.ledger.energy_j(), "J"),
                eng(r.ledger.time_s(), "s"),
                eng(r.ledger.epp_js(), "J·s"),
                opt_eng(r.gamma_eq4),
                opt_eng(r.gamma_eq5),
                eng(r.flux(), ""),
                eng(r.ledger.stall_fraction(), ""),
            ]
        })
        .collect();
    s += &report::render_table(
        &[
            "architecture",
            "energy_j",
            "time_s",
            "epp_js",
            "gamma_eq4",
            "gamma_eq5",
            "flux",
            "stall_fraction",
        ],
        &summary,
    );
    for (arch, r) in archs.iter().zip(results) {
        s += &format!(
            "\n== {} ({}), kind {:?}, keep p {:.6} ==\n",
            r.architecture, arch.origin, r.kind, r.keep_p
        );
        let rows: Vec<Vec<String>> = [
            ("energy_j", r.baseline_ledger.energy_j(), r.ledger.energy_j(), "J"),
            ("time_s", r.baseline_ledger.time_s(), r.ledger.time_s(), "s"),
            ("epp_js", r.baseline_ledger.epp_js(), r.ledger.epp_js(), "J·s"),
            (
                "stall_fraction",
                r.baseline_ledger.stall_fraction(),
                r.ledger.stall_fraction(),
                "",
            ),
        ]
        .iter()
        .map(|(k, b, x, u)| vec![k.to_string(), eng(*b, u), eng(*x, u)])
        .chain([
            vec!["gamma_eq4".into(), String::new(), opt_eng(r.gamma_eq4)],
            vec!["gamma_eq5".into(), String::new(), opt_eng(r.gamma_eq5)],
        ])
        .collect();
        s += &report::render_table(&["quantity", "baseline", "architecture"], &rows);
        s.push('\n');
        let total = r.ledger.energy_j();
        let rows: Vec<Vec<String>> = Entry::ALL
            .iter()
            .filter(|&&e| {
                let (a, b) = (r.ledger.get(e), r.baseline_ledger.get(e));
                a.count != 0 || a.energy_j != 0.0 || b.count != 0 || b.energy_j != 0.0
            })
            .map(|&e| {
                let t = r.ledger.get(e);
                vec![
                    e.name().to_string(),
                    eng(r.baseline_ledger.get(e).energy_j, "J"),
                    eng(t.energy_j, "J"),
                    t.count.to_string(),
                    e.count_unit().to_string(),
                    if total > 0.0 {
                        eng(100.0 * t.energy_j / total, "")
                    } else {
                        "-".into()
                    },
                ]
            })
            .collect();
        s += &report::render_table(
            &[
                "entry",
                "baseline_energy_j",
                "energy_j",
                "count",
                "count_unit",
                "share_percent",
            ],
            &rows,
        );
    }
    s
}

fn epp_json(archs: &[Arch], results: &[EppResult], a: &Args, w: &Workload) -> serde_json::Value {
    let rows: Vec<_> = archs
        .iter()
        .zip(results)
        .map(|(arch, r)| {
            json!({
                "architecture": r.architecture,
                "hw_file": arch.origin,
                "sha256": report::sha256_hex(arch.text.as_bytes()),
                "kind": r.kind,
                "keep_p": r.keep_p,
                "flux": r.flux(),
                "energy_j": r.ledger.energy_j(),
                "time_s": r.ledger.time_s(),
                "epp_js": r.ledger.epp_js(),
                "stall_fraction": r.ledger.stall_fraction(),
                "baseline_energy_j": r.baseline_ledger.energy_j(),
                "baseline_time_s": r.baseline_ledger.time_s(),
                "baseline_epp_js": r.baseline_ledger.epp_js(),
                "gamma_eq4": r.gamma_eq4,
                "gamma_eq5": r.gamma_eq5,
                "eq5_terms": r.eq5_terms,
                "ledger": r.ledger,
                "baseline_ledger": r.baseline_ledger,
                "stats": r.stats,
            })
        })
        .collect();
    json!({
        "program": "psoc",
        "version": env!("CARGO_PKG_VERSION"),
        "seed": a.seed,
        "workload": w,
        "flux": w.flux(),
        "architectures": rows,
    })
}

/// epp.csv: one row per architecture; per ledger entry its count and energy, for the
/// architecture and the baseline.
fn epp_csv(archs: &[Arch], results: &[EppResult]) -> String {
    let mut head: Vec<String> = [
        "architecture",
        "hw_file",
        "kind",
        "keep_p",
        "requests",
        "bits_per_request",
        "host_cycles_per_request",
        "flux",
        "energy_j",
        "time_s",
        "epp_js",
        "baseline_energy_j",
        "baseline_time_s",
        "baseline_epp_js",
        "gamma_eq4",
        "gamma_eq5",
        "stall_fraction",
        "host_cycles",
        "baseline_host_cycles",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for e in Entry::ALL {
        head.push(format!("{}_count", e.name()));
        head.push(format!("{}_energy_j", e.name()));
        head.push(format!("baseline_{}_count", e.name()));
        head.push(format!("baseline_{}_energy_j", e.name()));
    }
    let mut s = csv_line(&head);
    for (arch, r) in archs.iter().zip(results) {
        let kind = serde_json::to_value(r.kind)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let mut row = vec![
            r.architecture.clone(),
            arch.origin.clone(),
            kind,
            csv_num(Some(r.keep_p)),
            r.workload.requests.to_string(),
            r.workload.bits_per_request.to_string(),
            r.workload.host_cycles_per_request.to_string(),
            csv_num(Some(r.flux())),
            csv_num(Some(r.ledger.energy_j())),
            csv_num(Some(r.ledger.time_s())),
            csv_num(Some(r.ledger.epp_js())),
            csv_num(Some(r.baseline_ledger.energy_j())),
            csv_num(Some(r.baseline_ledger.time_s())),
            csv_num(Some(r.baseline_ledger.epp_js())),
            csv_num(r.gamma_eq4),
            csv_num(r.gamma_eq5),
            csv_num(Some(r.ledger.stall_fraction())),
            r.ledger.host_cycles.to_string(),
            r.baseline_ledger.host_cycles.to_string(),
        ];
        for e in Entry::ALL {
            let (t, b) = (r.ledger.get(e), r.baseline_ledger.get(e));
            row.push(t.count.to_string());
            row.push(csv_num(Some(t.energy_j)));
            row.push(b.count.to_string());
            row.push(csv_num(Some(b.energy_j)));
        }
        s += &csv_line(&row);
    }
    s
}

fn run_sweep(a: &Args, archs: &[Arch]) -> Result<()> {
    if a.host_cycles.is_some() {
        return Err(Error::bad_input(
            "--host-cycles: not allowed with --sweep-flux (H = B / F is set by each flux)",
        ));
    }
    let fluxes = epp::flux_grid(a.flux_min, a.flux_max, a.flux_per_decade)?;
    let requests = a.requests.unwrap_or(epp::synthetic::DEFAULT_REQUESTS);
    let bits = a.bits.unwrap_or(epp::synthetic::DEFAULT_BITS);
    Workload {
        requests,
        bits_per_request: bits,
        host_cycles_per_request: 1,
    }
    .validate()?;
    let mut points: Vec<SweepPoint> = Vec::new();
    let mut series = Vec::new();
    for arch in archs {
        let pts = epp::sweep(&arch.model, &fluxes, requests, bits, a.keep, a.seed)
            .map_err(|e| e.context(&arch.origin))?;
        // The predicted line on a finer grid than the measured points.
        let fine = epp::flux_grid(a.flux_min, a.flux_max, 20)?;
        series.push(epp::gamma_series(&arch.model, &pts, &fine));
        points.extend(pts);
    }
    if a.json {
        println!("{}", to_pretty(&json!({ "points": points }))?);
    } else {
        let rows: Vec<Vec<String>> = points
            .iter()
            .map(|p| {
                vec![
                    p.architecture.clone(),
                    eng(p.flux, ""),
                    p.host_cycles_per_request.to_string(),
                    opt_eng(p.gamma_eq4),
                    opt_eng(p.gamma_eq5),
                    eng(p.stall_fraction, ""),
                ]
            })
            .collect();
        println!("Γ vs flux: R = {requests} requests of B = {bits} bits, H = B/F host cycles each\n");
        print!(
            "{}",
            report::render_table(
                &[
                    "architecture",
                    "flux",
                    "host_cycles_per_request",
                    "gamma_eq4",
                    "gamma_eq5",
                    "stall_fraction",
                ],
                &rows,
            )
        );
    }
    if let Some(out) = &a.out {
        let mut csv = csv_line(&[
            "architecture",
            "flux",
            "bits_per_request",
            "host_cycles_per_request",
            "requests",
            "gamma_eq4",
            "gamma_eq5",
            "stall_fraction",
            "energy_j",
            "time_s",
            "baseline_energy_j",
            "baseline_time_s",
        ]);
        for p in &points {
            csv += &csv_line(&[
                p.architecture.clone(),
                csv_num(Some(p.flux)),
                p.bits_per_request.to_string(),
                p.host_cycles_per_request.to_string(),
                p.requests.to_string(),
                csv_num(p.gamma_eq4),
                csv_num(p.gamma_eq5),
                csv_num(Some(p.stall_fraction)),
                csv_num(Some(p.energy_j)),
                csv_num(Some(p.time_s)),
                csv_num(Some(p.baseline_energy_j)),
                csv_num(Some(p.baseline_time_s)),
            ]);
        }
        report::write_atomic(&out.join("gamma_vs_flux.csv"), csv.as_bytes())?;
        report::write_json(&out.join("gamma_vs_flux.json"), &json!({ "points": points }))?;
        let svg = report::gamma_vs_flux_svg(
            &series,
            &format!("EPP gain vs flux (B = {bits} bits per request, R = {requests})"),
        )?;
        report::write_atomic(&out.join("gamma_vs_flux.svg"), svg.as_bytes())?;
        write_common(
            out,
            archs,
            a,
            json!({
                "requests": requests,
                "bits_per_request": bits,
                "fluxes": fluxes,
                "flux_min": a.flux_min,
                "flux_max": a.flux_max,
                "flux_per_decade": a.flux_per_decade,
            }),
        )?;
        if !a.json {
            println!(
                "\nwritten: {}/{{gamma_vs_flux.csv, gamma_vs_flux.json, gamma_vs_flux.svg, config.json, resolved/}}",
                out.display()
            );
        }
    }
    Ok(())
}

/// The actor workload from the options, or from a training run's config.json.
fn actor_workload(a: &Args) -> Result<epp::actor::ActorWorkload> {
    use crate::train::TrainConfig;
    let (layers, dropout_at, keep) = if let Some(dir) = &a.from_run {
        for (set, name) in [
            (a.layers.is_some(), "--layers"),
            (a.dropout_at.is_some(), "--dropout-at"),
            (a.keep.is_some(), "--keep"),
        ] {
            if set {
                return Err(Error::bad_input(format!(
                    "{name}: not with --from-run (the run's config.json sets it)"
                )));
            }
        }
        let p = dir.join("config.json");
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io_read(&p, e))?;
        let cfg = TrainConfig::resolve(Some((&text, &p.display().to_string())), &[])?;
        let env = crate::env::make_task(&cfg.env).map_err(|e| e.context(p.display().to_string()))?;
        let mut layers = vec![env.obs_dim()];
        layers.extend_from_slice(cfg.actor_hidden());
        layers.push(env.action_dim());
        let pos = crate::nn::parse_positions(&cfg.dropout_at, cfg.actor_hidden().len())
            .map_err(|e| e.context(format!("{}: dropout_at", p.display())))?;
        (layers, pos, cfg.keep)
    } else {
        let layers = match &a.layers {
            Some(t) => t.clone(),
            None => epp::actor::DEFAULT_LAYERS.to_vec(),
        };
        let pos = crate::nn::parse_positions(
            a.dropout_at.as_deref().unwrap_or("input"),
            layers.len().saturating_sub(2),
        )
        .map_err(|e| e.context("--dropout-at"))?;
        (layers, pos, a.keep.unwrap_or(epp::actor::DEFAULT_KEEP))
    };
    Ok(epp::actor::ActorWorkload {
        layers,
        dropout_at,
        keep,
        forwards: a.forwards.unwrap_or(epp::actor::DEFAULT_FORWARDS),
        seed: a.seed,
    })
}

/// One keep rate of `--sweep-keep`, in (0, 1].
fn keep_rate(t: &str) -> std::result::Result<f64, String> {
    let v: f64 = t
        .trim()
        .parse()
        .map_err(|_| format!("`{t}` is not a number; valid: P,P,… in (0, 1]"))?;
    if v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!("value {v} is out of range; valid: (0, 1]"))
    }
}

const ACTOR_COLUMNS: [&str; 22] = [
    "architecture",
    "kind",
    "keep_p",
    "mask_bits_per_forward",
    "host_cycles_per_forward",
    "flux_bits_per_cycle",
    "gamma_eq4",
    "gamma_eq5",
    "energy_per_forward_j",
    "time_per_forward_s",
    "baseline_energy_per_forward_j",
    "baseline_time_per_forward_s",
    "energy_compute_j",
    "energy_mask_bits_j",
    "energy_bus_j",
    "energy_stalls_j",
    "energy_leakage_j",
    "time_bus_s",
    "time_stalls_s",
    "energy_per_mask_bit_j",
    "stall_fraction",
    "host_saturations",
];

fn actor_row(r: &epp::actor::ActorEpp) -> Vec<String> {
    let s = &r.energy_split_j;
    let t = &r.time_split_s;
    vec![
        r.architecture.clone(),
        format!("{:?}", r.kind).to_lowercase(),
        csv_num(Some(r.keep_p)),
        r.mask_bits_per_forward.to_string(),
        r.host_cycles_per_forward.to_string(),
        csv_num(Some(r.flux)),
        csv_num(r.gamma_eq4),
        csv_num(r.gamma_eq5),
        csv_num(Some(r.energy_per_forward_j)),
        csv_num(Some(r.time_per_forward_s)),
        csv_num(Some(r.baseline_energy_per_forward_j)),
        csv_num(Some(r.baseline_time_per_forward_s)),
        csv_num(Some(s.compute)),
        csv_num(Some(s.mask_bits)),
        csv_num(Some(s.bus)),
        csv_num(Some(s.stalls)),
        csv_num(Some(s.leakage)),
        csv_num(Some(t.bus)),
        csv_num(Some(t.stalls)),
        csv_num(Some(r.energy_per_mask_bit_j).filter(|v| !v.is_nan())),
        csv_num(Some(r.stall_fraction)),
        r.saturations.to_string(),
    ]
}

fn actor_text(w: &epp::actor::ActorWorkload, rs: &[epp::actor::ActorEpp]) -> String {
    let pos: Vec<String> = w
        .dropout_at
        .iter()
        .map(|&k| crate::nn::position_name(k))
        .collect();
    let mut out = format!(
        "actor workload: layers {:?}, dropout at {}, keep {}, {} forward passes, seed {}\n\n",
        w.layers,
        if pos.is_empty() {
            "none".into()
        } else {
            pos.join(",")
        },
        w.keep,
        w.forwards,
        w.seed
    );
    let rows: Vec<Vec<String>> = rs
        .iter()
        .map(|r| {
            let s = &r.energy_split_j;
            vec![
                r.architecture.clone(),
                format!("{:.4}", r.keep_p),
                r.mask_bits_per_forward.to_string(),
                r.host_cycles_per_forward.to_string(),
                report::eng_sig(r.flux, "", 4),
                opt_eng(r.gamma_eq4),
                opt_eng(r.gamma_eq5),
                eng(r.energy_per_forward_j, "J"),
                eng(r.time_per_forward_s, "s"),
                eng(s.compute, "J"),
                eng(s.mask_bits, "J"),
                eng(s.bus, "J"),
                eng(s.stalls, "J"),
                eng(s.leakage, "J"),
                if r.energy_per_mask_bit_j.is_nan() {
                    "n/a".into()
                } else {
                    eng(r.energy_per_mask_bit_j, "J")
                },
                eng(r.stall_fraction, ""),
            ]
        })
        .collect();
    out += &report::render_table(
        &[
            "architecture",
            "keep p",
            "bits/fwd",
            "cycles/fwd",
            "F",
            "Γ eq.4",
            "Γ eq.5",
            "energy/fwd",
            "time/fwd",
            "compute",
            "mask bits",
            "bus",
            "stalls",
            "leakage",
            "J per mask bit",
            "stall frac",
        ],
        &rows,
    );
    out
}

fn run_actor(a: &Args, archs: &[Arch]) -> Result<()> {
    if a.sweep_flux || a.requests.is_some() || a.bits.is_some() || a.host_cycles.is_some() {
        return Err(Error::bad_input(
            "--sweep-flux, --requests, --bits and --host-cycles belong to --workload synthetic; the actor workload's flux is its own (mask bits / host cycles per forward)",
        ));
    }
    let w = actor_workload(a)?;
    crate::host::run::validate(&crate::host::run::RunConfig {
        layers: w.layers.clone(),
        keep: w.keep,
        dropout_at: w.dropout_at.clone(),
        forwards: w.forwards,
        masks: crate::host::run::MaskMode::Ideal,
        seed: w.seed,
    })?;
    let keeps = a.sweep_keep.clone();
    let mut results = Vec::new();
    for arch in archs {
        results.push(epp::actor::evaluate(&arch.model, &w).map_err(|e| e.context(&arch.origin))?);
    }
    let mut sweep = Vec::new();
    if let Some(ks) = &keeps {
        for arch in archs {
            for &k in ks {
                let wk = epp::actor::ActorWorkload { keep: k, ..w.clone() };
                // A keep the architecture cannot serve (PCMOS at ½ or 1) is a gap in its curve.
                match epp::actor::evaluate(&arch.model, &wk) {
                    Ok(r) => sweep.push((arch.model.name.clone(), k, Some(r))),
                    Err(e) if e.kind == ErrorKind::Unservable => {
                        eprintln!(
                            "note: {}: keep {k}: {}",
                            arch.model.name,
                            e.message.lines().next().unwrap_or("")
                        );
                        sweep.push((arch.model.name.clone(), k, None));
                    }
                    Err(e) => return Err(e.context(&arch.origin)),
                }
            }
        }
    }
    let sweep_json: Vec<serde_json::Value> = sweep
        .iter()
        .map(|(n, k, r)| match r {
            Some(r) => json!({ "architecture": n, "keep_asked": k, "servable": true, "keep_p": r.keep_p,
                               "gamma_eq4": r.gamma_eq4, "gamma_eq5": r.gamma_eq5,
                               "energy_per_mask_bit_j": Some(r.energy_per_mask_bit_j).filter(|v| !v.is_nan()),
                               "stall_fraction": r.stall_fraction }),
            None => json!({ "architecture": n, "keep_asked": k, "servable": false }),
        })
        .collect();
    let doc = json!({ "workload": w, "results": results, "keep_sweep": sweep_json });
    if a.json {
        println!("{}", to_pretty(&doc)?);
    } else {
        print!("{}", actor_text(&w, &results));
        if !sweep.is_empty() {
            let rows: Vec<Vec<String>> = sweep
                .iter()
                .map(|(n, k, r)| match r {
                    Some(r) => vec![
                        n.clone(),
                        k.to_string(),
                        format!("{:.4}", r.keep_p),
                        opt_eng(r.gamma_eq4),
                        opt_eng(r.gamma_eq5),
                        if r.energy_per_mask_bit_j.is_nan() {
                            "n/a".into()
                        } else {
                            eng(r.energy_per_mask_bit_j, "J")
                        },
                        eng(r.stall_fraction, ""),
                    ],
                    None => vec![
                        n.clone(),
                        k.to_string(),
                        "cannot serve".into(),
                        "".into(),
                        "".into(),
                        "".into(),
                        "".into(),
                    ],
                })
                .collect();
            println!();
            print!(
                "{}",
                report::render_table(
                    &[
                        "architecture",
                        "keep asked",
                        "keep p",
                        "Γ eq.4",
                        "Γ eq.5",
                        "J per mask bit",
                        "stall frac"
                    ],
                    &rows
                )
            );
        }
    }
    if let Some(out) = &a.out {
        report::write_json(&out.join("actor.json"), &doc)?;
        let mut csv = csv_line(&ACTOR_COLUMNS);
        for r in &results {
            csv += &csv_line(&actor_row(r));
        }
        report::write_atomic(&out.join("actor.csv"), csv.as_bytes())?;
        if !sweep.is_empty() {
            let mut c = csv_line(&[
                "architecture",
                "keep_asked",
                "keep_p",
                "gamma_eq4",
                "gamma_eq5",
                "energy_per_mask_bit_j",
                "stall_fraction",
            ]);
            for (n, k, r) in &sweep {
                c += &match r {
                    Some(r) => csv_line(&[
                        n.clone(),
                        csv_num(Some(*k)),
                        csv_num(Some(r.keep_p)),
                        csv_num(r.gamma_eq4),
                        csv_num(r.gamma_eq5),
                        csv_num(Some(r.energy_per_mask_bit_j).filter(|v| !v.is_nan())),
                        csv_num(Some(r.stall_fraction)),
                    ]),
                    None => csv_line(&[
                        n.clone(),
                        csv_num(Some(*k)),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                    ]),
                };
            }
            report::write_atomic(&out.join("keep_sweep.csv"), c.as_bytes())?;
            let line = |f: &dyn Fn(&epp::actor::ActorEpp) -> Option<f64>| -> Vec<report::Line> {
                archs
                    .iter()
                    .map(|x| report::Line {
                        name: x.model.name.clone(),
                        points: sweep
                            .iter()
                            .filter(|(n, _, _)| *n == x.model.name)
                            .filter_map(|(_, k, r)| r.as_ref().and_then(|r| f(r).map(|v| (*k, v))))
                            .collect(),
                    })
                    .collect()
            };
            let g = report::lines_svg(
                &line(&|r| r.gamma_eq4),
                "Γ (eq. 4) of the actor workload against keep p",
                "keep probability p",
                "Γ, eq. 4",
            )?;
            report::write_atomic(&out.join("keep_sweep_gamma.svg"), g.as_bytes())?;
            let e = report::lines_svg(
                &line(&|r| Some(r.energy_per_mask_bit_j).filter(|v| v.is_finite())),
                "energy per mask bit of the actor workload against keep p",
                "keep probability p",
                "J per mask bit",
            )?;
            report::write_atomic(&out.join("keep_sweep_energy_per_bit.svg"), e.as_bytes())?;
        }
        write_common(out, archs, a, json!({ "workload": "actor", "actor": w }))?;
        if !a.json {
            println!(
                "\nwritten: {}/{{actor.json, actor.csv, config.json, resolved/{}}}",
                out.display(),
                if sweep.is_empty() {
                    ""
                } else {
                    ", keep_sweep.csv, keep_sweep_*.svg"
                }
            );
        }
    }
    Ok(())
}

fn run_bayesnet(a: &Args, archs: &[Arch]) -> Result<()> {
    use crate::epp::bayesnet::{self, Net, SamplerCost};
    for (set, name) in [
        (a.requests.is_some(), "--requests"),
        (a.bits.is_some(), "--bits"),
        (a.host_cycles.is_some(), "--host-cycles"),
        (a.layers.is_some(), "--layers"),
        (a.dropout_at.is_some(), "--dropout-at"),
        (a.forwards.is_some(), "--forwards"),
        (a.from_run.is_some(), "--from-run"),
        (a.sweep_keep.is_some(), "--sweep-keep"),
        (a.keep.is_some(), "--keep"),
    ] {
        if set {
            return Err(Error::bad_input(format!(
                "{name}: not with --workload bayesnet (its probabilities are the network's CPT entries)"
            )));
        }
    }
    let net_path = a
        .net
        .clone()
        .unwrap_or_else(|| PathBuf::from("bayesnets/burglary.json"));
    let net = Net::load(&net_path)?;
    let samples = a.samples.unwrap_or(100_000);
    let sample_cycles = a.sample_cycles.unwrap_or(bayesnet::DEFAULT_SAMPLE_CYCLES);
    let node_grid: Vec<u64> = if a.sweep_flux {
        if a.node_cycles.is_some() {
            return Err(Error::bad_input(
                "--node-cycles: not with --sweep-flux, which sweeps it",
            ));
        }
        vec![1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000]
    } else {
        vec![a.node_cycles.unwrap_or(bayesnet::DEFAULT_NODE_CYCLES)]
    };
    let exact = net.exact_posterior()?;
    let mut results = Vec::new();
    let mut cannot = Vec::new();
    'arch: for arch in archs {
        for &h in &node_grid {
            let cost = SamplerCost {
                node_cycles: h,
                sample_cycles,
            };
            match bayesnet::evaluate(&arch.model, &net, cost, samples, a.seed) {
                Ok(r) => results.push(r),
                // An architecture that cannot make one of the network's probabilities is a
                // finding of the report, not a failure of the others.
                Err(e) if e.kind == ErrorKind::Unservable => {
                    eprintln!("note: {}: {}", arch.origin, e.message);
                    cannot.push(json!({ "architecture": arch.model.name, "reason": e.message }));
                    continue 'arch;
                }
                Err(e) => return Err(e.context(&arch.origin)),
            }
        }
    }
    if results.is_empty() {
        return Err(Error::bad_input(format!(
            "{}: no architecture can serve this network's probabilities",
            net_path.display()
        )));
    }
    let doc = json!({
        "network": net.file, "network_file": net_path.display().to_string(), "exact_posterior": exact,
        "samples": samples, "results": results, "cannot_serve": cannot,
    });
    if a.json {
        println!("{}", to_pretty(&doc)?);
    } else {
        println!(
            "network `{}` ({}), query P({} = 1 | evidence) = {exact:.6} exact; {samples} samples per run; {} switches (one per distinct CPT probability)\n",
            net.file.name,
            net_path.display(),
            net.file.query.node,
            results.first().map_or(0, |r| r.switches)
        );
        let rows: Vec<Vec<String>> = results
            .iter()
            .map(|r| {
                vec![
                    r.architecture.clone(),
                    r.cost.node_cycles.to_string(),
                    report::eng_sig(r.flux, "", 4),
                    format!("{:.5}", r.architecture_run.posterior),
                    format!("{:.5}", r.baseline_run.posterior),
                    opt_eng(r.gamma_eq4),
                    opt_eng(r.gamma_eq5),
                    eng(r.architecture_run.ledger.energy_j() / samples as f64, "J"),
                    eng(r.architecture_run.ledger.time_s() / samples as f64, "s"),
                    eng(r.architecture_run.ledger.stall_fraction(), ""),
                ]
            })
            .collect();
        print!(
            "{}",
            report::render_table(
                &[
                    "architecture",
                    "node cycles",
                    "F",
                    "posterior",
                    "baseline posterior",
                    "Γ eq.4",
                    "Γ eq.5",
                    "energy/sample",
                    "time/sample",
                    "stall frac"
                ],
                &rows
            )
        );
    }
    if let Some(out) = &a.out {
        report::write_json(&out.join("bayesnet.json"), &doc)?;
        let mut csv = csv_line(&[
            "architecture",
            "node_cycles",
            "sample_cycles",
            "flux_bits_per_cycle",
            "switches",
            "posterior",
            "baseline_posterior",
            "exact_posterior",
            "gamma_eq4",
            "gamma_eq5",
            "energy_per_sample_j",
            "time_per_sample_s",
            "baseline_energy_per_sample_j",
            "baseline_time_per_sample_s",
            "stall_fraction",
        ]);
        for r in &results {
            let (al, bl) = (&r.architecture_run.ledger, &r.baseline_run.ledger);
            csv += &csv_line(&[
                r.architecture.clone(),
                r.cost.node_cycles.to_string(),
                r.cost.sample_cycles.to_string(),
                csv_num(Some(r.flux)),
                r.switches.to_string(),
                csv_num(Some(r.architecture_run.posterior)),
                csv_num(Some(r.baseline_run.posterior)),
                csv_num(Some(exact)),
                csv_num(r.gamma_eq4),
                csv_num(r.gamma_eq5),
                csv_num(Some(al.energy_j() / samples as f64)),
                csv_num(Some(al.time_s() / samples as f64)),
                csv_num(Some(bl.energy_j() / samples as f64)),
                csv_num(Some(bl.time_s() / samples as f64)),
                csv_num(Some(al.stall_fraction())),
            ]);
        }
        report::write_atomic(&out.join("bayesnet.csv"), csv.as_bytes())?;
        if a.sweep_flux {
            let series: Vec<report::GammaSeries> = archs
                .iter()
                .map(|x| {
                    let pts: Vec<&crate::epp::bayesnet::BayesEpp> = results
                        .iter()
                        .filter(|r| r.architecture == x.model.name)
                        .collect();
                    // Ascending flux (the plot interpolates eq. 5 between its points).
                    let up = |f: &dyn Fn(&crate::epp::bayesnet::BayesEpp) -> Option<f64>| {
                        let mut v: Vec<(f64, f64)> =
                            pts.iter().filter_map(|r| f(r).map(|g| (r.flux, g))).collect();
                        v.sort_by(|a, b| a.0.total_cmp(&b.0));
                        v
                    };
                    report::GammaSeries {
                        name: x.model.name.clone(),
                        measured: up(&|r| r.gamma_eq4),
                        predicted: up(&|r| r.gamma_eq5),
                    }
                })
                .filter(|s| !s.measured.is_empty())
                .collect();
            let svg = report::gamma_vs_flux_svg(
                &series,
                &format!("Γ against flux, Bayesian network `{}`", net.file.name),
            )?;
            report::write_atomic(&out.join("bayesnet_gamma_vs_flux.svg"), svg.as_bytes())?;
        }
        write_common(
            out,
            archs,
            a,
            json!({ "workload": "bayesnet", "network_file": net_path.display().to_string(), "samples": samples,
            "sample_cycles": sample_cycles, "node_cycles": node_grid }),
        )?;
        if !a.json {
            println!(
                "\nwritten: {}/{{bayesnet.json, bayesnet.csv, config.json, resolved/{}}}",
                out.display(),
                if a.sweep_flux {
                    ", bayesnet_gamma_vs_flux.svg"
                } else {
                    ""
                }
            );
        }
    }
    Ok(())
}
