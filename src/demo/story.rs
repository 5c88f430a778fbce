//! `psoc demo`: the whole story on the shipped architectures in a few minutes, written to one
//! `report.md` with its figures (what `make run` shows a newcomer):
//!
//! 1. the EPP of the real workload, the dropout actor's forward passes, for every architecture
//!    (Γ by eq. 4 beside eq. 5, and where the energy of a forward pass goes);
//! 2. the Γ-versus-flux curve of the synthetic workload (Figure 5's analogue);
//! 3. a short DDPG run on Hopper-v5 with pcmos-sa1100 masks against ideal masks: a few epochs
//!    and one seed, a demonstration that the pieces work together, not a result.

use crate::epp::actor::{self, ActorEpp, ActorWorkload};
use crate::epp::{self, SweepPoint};
use crate::error::{Error, Result};
use crate::hw::HwModel;
use crate::report::{self, eng, eng_sig, write_atomic};
use crate::study::report::{Setting, analyze, curves_svg};
use crate::train::{self, Reporter, TrainConfig};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The shipped architectures the demonstration compares by default.
pub const SHIPPED_HW: [&str; 4] = [
    "hw-models/software-baseline.json",
    "hw-models/cmos-lfsr.json",
    "hw-models/pcmos-sa1100.json",
    "hw-models/pcmos-modern.json",
];

/// What the demonstration runs.
#[derive(Debug, Clone)]
pub struct DemoConfig {
    /// Architecture files (the shipped ones).
    pub hw: Vec<PathBuf>,
    /// The environment of the training demonstration (Hopper-v5; Pendulum-v1 without MuJoCo).
    pub env: String,
    /// Epochs of each training run.
    pub epochs: usize,
    pub seed: u64,
}

fn gain(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.4}"))
}

fn actor_section(s: &mut String, w: &ActorWorkload, rs: &[ActorEpp]) {
    let _ = writeln!(
        s,
        "## 1. EPP of the dropout actor\n\nThe real workload: {} forward passes of Hopper's DDPG actor {:?} on the fixed-point \
         host, dropout at the input at keep {}, masks from each architecture's generator, against the same host \
         making every mask bit in software (`psoc epp actor`).\n",
        w.forwards, w.layers, w.keep
    );
    let _ = writeln!(
        s,
        "| architecture | keep p | mask bits / forward | host cycles / forward | F | Γ eq. 4 | Γ eq. 5 | energy / forward | mask bits | bus | stalls | leakage |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rs {
        let e = &r.energy_split_j;
        let _ = writeln!(
            s,
            "| {} | {:.4} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.architecture,
            r.keep_p,
            r.mask_bits_per_forward,
            r.host_cycles_per_forward,
            eng_sig(r.flux, "", 4),
            gain(r.gamma_eq4),
            gain(r.gamma_eq5),
            eng(r.energy_per_forward_j, "J"),
            eng(e.mask_bits, "J"),
            eng(e.bus, "J"),
            eng(e.stalls, "J"),
            eng(e.leakage, "J"),
        );
    }
    let _ = writeln!(
        s,
        "\nAt F ≈ 3·10⁻³ mask bits per host cycle the actor's own arithmetic dominates, so offloading the \
         mask bits gains a few percent (Γ ≈ 1 + F·c with c = the software RNG's cycles per bit); eq. 4 \
         falls short of eq. 5 by what the coprocessor, the bus and its leakage cost.\n"
    );
}

fn flux_section(s: &mut String, pts: &[SweepPoint]) {
    let _ = writeln!(
        s,
        "## 2. Γ against flux\n\nThe synthetic workload (R = 1000 requests of B = 32 bits after H host cycles) \
         swept over F = B/H: measured (eq. 4, markers) and predicted (eq. 5, lines); the lower panel is \
         their ratio. This is the analogue of the paper's Figure 5.\n\n![Γ against flux](gamma_vs_flux.svg)\n"
    );
    let _ = writeln!(s, "| architecture | F | Γ eq. 4 | Γ eq. 5 | stall fraction |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for p in pts
        .iter()
        .filter(|p| [1e-4, 1e-2, 1.0].iter().any(|f| (p.flux / f - 1.0).abs() < 0.02))
    {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            p.architecture,
            eng_sig(p.flux, "", 3),
            gain(p.gamma_eq4),
            gain(p.gamma_eq5),
            eng(p.stall_fraction, "")
        );
    }
    let _ = writeln!(s);
}

/// Run the demonstration into `out`; returns the path of report.md.
pub fn run(cfg: &DemoConfig, out: &Path) -> Result<PathBuf> {
    let mut archs = Vec::new();
    for f in &cfg.hw {
        let (m, _, origin) = HwModel::load_or_default(Some(f))?;
        archs.push((m, origin));
    }
    if archs.is_empty() {
        return Err(Error::in_field("hw", "give at least one architecture file"));
    }
    let mut s = String::from("# psoc: the whole story on the shipped architectures\n\n");
    let _ = writeln!(
        s,
        "Made by `psoc demo` (`make run`). Architectures: {}.\n",
        archs
            .iter()
            .map(|(m, o)| format!("`{}` ({o})", m.name))
            .collect::<Vec<_>>()
            .join(", ")
    );

    let w = ActorWorkload {
        layers: actor::DEFAULT_LAYERS.to_vec(),
        dropout_at: vec![0],
        keep: actor::DEFAULT_KEEP,
        forwards: actor::DEFAULT_FORWARDS,
        seed: cfg.seed,
    };
    let mut rs = Vec::new();
    for (m, o) in &archs {
        rs.push(actor::evaluate(m, &w).map_err(|e| e.context(o))?);
    }
    actor_section(&mut s, &w, &rs);
    report::write_json(
        &out.join("epp_actor.json"),
        &json!({ "workload": w, "results": rs }),
    )?;

    let fluxes = epp::flux_grid(1e-4, 1.0, 4)?;
    let fine = epp::flux_grid(1e-4, 1.0, 20)?;
    let mut all = Vec::new();
    let mut series = Vec::new();
    for (m, o) in &archs {
        let pts = epp::sweep(m, &fluxes, 1000, 32, None, cfg.seed).map_err(|e| e.context(o))?;
        series.push(epp::gamma_series(m, &pts, &fine));
        all.extend(pts);
    }
    write_atomic(
        &out.join("gamma_vs_flux.svg"),
        report::gamma_vs_flux_svg(&series, "Γ against flux (synthetic workload)")?.as_bytes(),
    )?;
    report::write_json(&out.join("gamma_vs_flux.json"), &all)?;
    flux_section(&mut s, &all);

    // 3. Learning with hardware masks against ideal masks.
    let pcmos = archs
        .iter()
        .find(|(m, _)| m.name == "pcmos-sa1100")
        .map(|(_, o)| o.clone())
        .unwrap_or_else(|| archs[0].1.clone());
    let base = json!({
        "env": cfg.env, "epochs": cfg.epochs, "seed": cfg.seed, "keep": 0.8, "dropout_at": "input",
        "host": "fixed", "hw": pcmos,
        "ddpg": { "min_pool_size": 1000, "eval_samples": 2000 },
    });
    let mut settings = Vec::new();
    for (label, masks) in [
        ("ideal masks", "ideal".to_string()),
        ("pcmos-sa1100 masks", format!("hw:{pcmos}")),
    ] {
        let mut v: Value = base.clone();
        v["masks"] = json!(masks);
        let text = v.to_string();
        let c = TrainConfig::resolve(Some((&text, "psoc demo")), &[])?;
        let dir = out
            .join("train")
            .join(if masks == "ideal" { "ideal" } else { "pcmos" });
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|e| Error::io_write(&dir, e))?;
        }
        train::start(&c, &dir, &Reporter::plain(label))?;
        settings.push(Setting {
            label: label.into(),
            runs: vec![dir],
            unfinished: 0,
        });
    }
    let rep = analyze(&settings, None, "AverageReturn", 3.min(cfg.epochs.max(1)))?;
    write_atomic(
        &out.join("train_returns.svg"),
        curves_svg(
            &rep.curves,
            &format!("DDPG on {}: one seed", cfg.env),
            "AverageReturn",
            false,
        )?
        .as_bytes(),
    )?;
    let _ = writeln!(
        s,
        "## 3. Learning with hardware masks: a demonstration\n\nDDPG on {} for {} epochs of 1000 steps (learning from step 1000), \
         seed {}, dropout at the input at keep 0.8, the actor acting on the fixed-point pcmos-sa1100 host; masks \
         from the ideal Bernoulli source or from the simulated PCMOS coprocessor. **One seed and a few epochs: \
         this shows the pieces working together, it measures nothing.** The reproduction of the paper's \
         figures, with 5 seeds, 100 epochs and confidence intervals, is in `docs/RESULTS.md`.\n\n\
         ![AverageReturn per epoch](train_returns.svg)\n",
        cfg.env, cfg.epochs, cfg.seed
    );
    let _ = writeln!(
        s,
        "| masks | final AverageReturn (last 3 epochs) | acting energy / epoch | mask share of it |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for r in &rep.rows {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {} | {} |",
            r.label,
            r.final_value.mean,
            eng(r.acting_energy_per_epoch_j, "J"),
            if r.mask_energy_share.is_nan() {
                "n/a".into()
            } else {
                crate::report::percent(r.mask_energy_share)
            }
        );
    }
    let _ = writeln!(
        s,
        "\n## Where to look next\n\nThe files beside this report: `epp_actor.json`, `gamma_vs_flux.{{svg,json}}`, \
         `train/{{ideal,pcmos}}/` (config.json, progress.csv). The commands behind each part: `psoc epp \
         actor`, `psoc epp synthetic --sweep-flux`, `psoc train`; grids of runs: `psoc sweep` (`docs/sweeps.md`)."
    );
    let path = out.join("report.md");
    write_atomic(&path, s.as_bytes())?;
    Ok(path)
}
