//! `psoc hw validate|show`: check hardware parameter files and print their resolved view.

use crate::error::{Error, ErrorKind, Result};
use crate::hw::HwModel;
use clap::{Args as ClapArgs, Subcommand};
use std::path::PathBuf;

/// Check or inspect hardware parameter files (`hw-models/*.json`, format psoc-hw/1).
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: HwCmd,
}

#[derive(Debug, Subcommand)]
pub enum HwCmd {
    /// Validate one or more files; exit 0 if all are valid, 2 if any is not.
    ///
    /// Every file is checked; each problem is printed once on stderr, naming the file, the
    /// field (JSON path), the value and the valid range.
    Validate {
        /// Files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print a model's parameters with the derived values: σ, Vdd or p, ρ, energy per mask
    /// bit by ledger entry, bits/s, the lanes' p_i spread.
    Show {
        /// The file to show; the embedded default architecture when omitted.
        file: Option<PathBuf>,
        /// Keep probability to resolve the model at (overrides a PCMOS file's vdd_v /
        /// target_p; sets an LFSR comparator's quantised p). Range (0.5, 1).
        #[arg(long)]
        keep: Option<f64>,
        /// Machine-readable JSON (SI units, the unit in every key) instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Energy per mask bit against the keep probability p, for each architecture: PCMOS
    /// C·Vdd² with Vdd = 2σΦ⁻¹(p) plus latch, noise source and leakage per bit at full
    /// throughput; LFSR and software flat; the p an architecture cannot serve marked.
    SweepKeep {
        /// Hardware parameter files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Lowest p of the grid. Default 0.5.
        #[arg(long, default_value_t = 0.5)]
        min: f64,
        /// Highest p of the grid. Default 1.
        #[arg(long, default_value_t = 1.0)]
        max: f64,
        /// Points of the grid (both ends included). Default 51.
        #[arg(long, default_value_t = 51)]
        points: usize,
        /// Write keep_energy.csv, keep_energy.json and keep_energy.svg here.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

pub fn run(args: &Args) -> Result<()> {
    match &args.cmd {
        HwCmd::Validate { files } => validate(files),
        HwCmd::Show { file, keep, json } => show(file.as_deref(), *keep, *json),
        HwCmd::SweepKeep {
            files,
            min,
            max,
            points,
            out,
        } => sweep_keep(files, *min, *max, *points, out.as_deref()),
    }
}

/// Check every file, print each failure once here, and return one summary error so that the
/// caller's single `error:` line does not repeat any file's message.
fn validate(files: &[PathBuf]) -> Result<()> {
    let mut failed = 0usize;
    for f in files {
        match HwModel::load(f) {
            Ok(m) => println!("{}: ok ({})", f.display(), m.name),
            Err(e) => {
                failed += 1;
                eprintln!("error: {e}");
            }
        }
    }
    if failed == 0 {
        Ok(())
    } else {
        Err(Error::bad_input(format!(
            "{failed} of {} hardware file(s) invalid",
            files.len()
        )))
    }
}

fn show(file: Option<&std::path::Path>, keep: Option<f64>, json: bool) -> Result<()> {
    let (model, _text, origin) = HwModel::load_or_default(file)?;
    let resolved = crate::chip::resolved::resolve(&model, keep).map_err(|e| e.context(origin.as_str()))?;
    if json {
        let s = serde_json::to_string_pretty(&resolved)
            .map_err(|e| Error::internal(format!("serialising the resolved model: {e}")))?;
        println!("{s}");
    } else {
        print!("{}", crate::chip::resolved_text::render_text(&resolved));
    }
    Ok(())
}

/// One point of the energy–probability curve.
#[derive(Debug, Clone, serde::Serialize)]
struct KeepPoint {
    architecture: String,
    kind: crate::hw::GenKind,
    keep_p: f64,
    /// Whether the architecture can make bits at this p at all.
    servable: bool,
    /// Why not, when it cannot.
    #[serde(skip_serializing_if = "Option::is_none")]
    reason: Option<String>,
    /// Lanes only (switch or LFSR, latch or comparator, noise source, leakage), J per bit.
    lane_energy_per_bit_j: Option<f64>,
    /// Delivered to the host (lanes plus FIFO and bus), J per bit; for kind `software` the
    /// host's own software bit.
    energy_per_bit_j: Option<f64>,
    /// PCMOS supply voltage at this p, V.
    vdd_v: Option<f64>,
    /// PCMOS switched-capacitance energy alone, C·Vdd² × activity, J per bit: the curve of
    /// the PCMOS papers, which the latch, noise source and leakage sit on top of.
    switch_energy_per_bit_j: Option<f64>,
}

fn sweep_keep(
    files: &[PathBuf],
    min: f64,
    max: f64,
    points: usize,
    out: Option<&std::path::Path>,
) -> Result<()> {
    use crate::hw::GenKind;
    use crate::report::{self, csv_line, csv_num, eng};
    if !(min.is_finite() && max.is_finite() && 0.0 < min && min < max && max <= 1.0) {
        return Err(Error::bad_input(format!(
            "--min {min} / --max {max}: valid: 0 < min < max <= 1"
        )));
    }
    if !(2..=10_001).contains(&points) {
        return Err(Error::out_of_range("--points", points, "[2, 10001]"));
    }
    let grid: Vec<f64> = (0..points)
        .map(|i| min + (max - min) * i as f64 / (points - 1) as f64)
        .collect();
    let mut pts = Vec::new();
    let mut lines = Vec::new();
    for f in files {
        let (model, _, origin) = HwModel::load_or_default(Some(f))?;
        let mut line = report::Line {
            name: model.name.clone(),
            points: Vec::new(),
        };
        for &p in &grid {
            let r = crate::chip::resolved::resolve(&model, Some(p));
            let kp = match r {
                Ok(r) => {
                    let (lane, delivered) = match (&r.generator, model.mask_generator.kind) {
                        (_, GenKind::Software) => (None, Some(r.host.software_rng_energy_per_bit_j)),
                        (Some(g), _) => (
                            Some(g.energy_per_bit.lane_total_j),
                            Some(g.energy_per_bit.delivered_total_j),
                        ),
                        (None, _) => (None, None),
                    };
                    KeepPoint {
                        architecture: model.name.clone(),
                        kind: model.mask_generator.kind,
                        keep_p: p,
                        servable: true,
                        reason: None,
                        lane_energy_per_bit_j: lane,
                        energy_per_bit_j: delivered,
                        vdd_v: r.pcmos.as_ref().map(|x| x.vdd_v),
                        switch_energy_per_bit_j: r
                            .generator
                            .as_ref()
                            .and_then(|g| g.energy_per_bit.switch_eval_j),
                    }
                }
                Err(e) if e.kind == ErrorKind::Unservable => KeepPoint {
                    architecture: model.name.clone(),
                    kind: model.mask_generator.kind,
                    keep_p: p,
                    servable: false,
                    reason: Some(e.message.replace(&format!("{origin}: "), "")),
                    lane_energy_per_bit_j: None,
                    energy_per_bit_j: None,
                    vdd_v: None,
                    switch_energy_per_bit_j: None,
                },
                Err(e) => return Err(e.context(&origin)),
            };
            if let Some(e) = kp.energy_per_bit_j {
                line.points.push((p, e));
            }
            pts.push(kp);
        }
        lines.push(line);
    }
    let rows: Vec<Vec<String>> = pts
        .iter()
        .map(|k| {
            vec![
                k.architecture.clone(),
                format!("{:.4}", k.keep_p),
                if k.servable { "yes".into() } else { "no".into() },
                k.vdd_v.map_or(String::new(), |v| eng(v, "V")),
                k.switch_energy_per_bit_j.map_or(String::new(), |v| eng(v, "J")),
                k.lane_energy_per_bit_j.map_or(String::new(), |v| eng(v, "J")),
                k.energy_per_bit_j.map_or(String::new(), |v| eng(v, "J")),
            ]
        })
        .collect();
    print!(
        "{}",
        report::render_table(
            &[
                "architecture",
                "keep p",
                "servable",
                "Vdd",
                "switch J/bit",
                "lanes J/bit",
                "delivered J/bit"
            ],
            &rows
        )
    );
    for f in files.iter().zip(&lines) {
        let bad: Vec<&KeepPoint> = pts
            .iter()
            .filter(|k| k.architecture == f.1.name && !k.servable)
            .collect();
        if let Some(first) = bad.first() {
            println!(
                "{}: cannot serve {} of the {points} values of p ({})",
                f.1.name,
                bad.len(),
                first.reason.as_deref().unwrap_or("")
            );
        }
    }
    if let Some(out) = out {
        let mut csv = csv_line(&[
            "architecture",
            "kind",
            "keep_p",
            "servable",
            "vdd_v",
            "switch_energy_per_bit_j",
            "lane_energy_per_bit_j",
            "energy_per_bit_j",
        ]);
        for k in &pts {
            csv += &csv_line(&[
                k.architecture.clone(),
                format!("{:?}", k.kind).to_lowercase(),
                csv_num(Some(k.keep_p)),
                k.servable.to_string(),
                csv_num(k.vdd_v),
                csv_num(k.switch_energy_per_bit_j),
                csv_num(k.lane_energy_per_bit_j),
                csv_num(k.energy_per_bit_j),
            ]);
        }
        report::write_atomic(&out.join("keep_energy.csv"), csv.as_bytes())?;
        report::write_json(&out.join("keep_energy.json"), &pts)?;
        let svg = report::lines_svg(
            &lines,
            "energy per delivered mask bit against keep p",
            "keep probability p",
            "J per bit",
        )?;
        report::write_atomic(&out.join("keep_energy.svg"), svg.as_bytes())?;
        let sw: Vec<report::Line> = lines
            .iter()
            .map(|l| report::Line {
                name: l.name.clone(),
                points: pts
                    .iter()
                    .filter(|k| k.architecture == l.name)
                    .filter_map(|k| k.switch_energy_per_bit_j.map(|e| (k.keep_p, e)))
                    .collect(),
            })
            .filter(|l| !l.points.is_empty())
            .collect();
        if !sw.is_empty() {
            let svg = report::lines_svg(
                &sw,
                "PCMOS switch energy per bit, C·Vdd² with Vdd = 2σΦ⁻¹(p)",
                "keep probability p",
                "J per bit",
            )?;
            report::write_atomic(&out.join("keep_switch_energy.svg"), svg.as_bytes())?;
        }
        println!(
            "written: {}/{{keep_energy.csv, keep_energy.json, keep_energy.svg, keep_switch_energy.svg}}",
            out.display()
        );
    }
    Ok(())
}
