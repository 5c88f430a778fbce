//! The energy–probability curve of an architecture (`psoc hw sweep-keep`): for each keep p of a
//! grid, whether the architecture can make it, its PCMOS supply, the energy of one mask bit by
//! the resolved view's parts (the switch alone, the lanes, delivered to the host), and the time
//! side (the switch delay of a PCMOS delay model, the coprocessor clock that follows, the time
//! and energy–delay product per delivered bit), written as a table, CSV, JSON and SVG curves.

use crate::error::{Error, ErrorKind, Result};
use crate::hw::{GenKind, HwModel};
use crate::report::{self, csv_line, csv_num, eng};
use std::path::Path;

/// One point of the energy–probability curve.
#[derive(Debug, Clone, serde::Serialize)]
pub struct KeepPoint {
    pub architecture: String,
    pub kind: GenKind,
    pub keep_p: f64,
    /// Whether the architecture can make bits at this p at all.
    pub servable: bool,
    /// Why not, when it cannot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Lanes only (switch or LFSR, latch or comparator, noise source, leakage), J per bit.
    pub lane_energy_per_bit_j: Option<f64>,
    /// Delivered to the host (lanes plus FIFO and bus), J per bit; for kind `software` the
    /// host's own software bit.
    pub energy_per_bit_j: Option<f64>,
    /// PCMOS supply voltage at this p, V.
    pub vdd_v: Option<f64>,
    /// PCMOS switched-capacitance energy alone, C·Vdd² × activity, J per bit: the curve of
    /// the PCMOS papers, which the latch, noise source and leakage sit on top of.
    pub switch_energy_per_bit_j: Option<f64>,
    /// PCMOS switch delay t_d(Vdd) of the file's delay model, s; `None` without one (and for
    /// other kinds).
    pub switch_delay_s: Option<f64>,
    /// The clock the coprocessor runs at, Hz: `mask_generator.clock_hz`, or with a PCMOS delay
    /// model min(clock_hz, f_max(Vdd)); `None` for kind `software` (no coprocessor).
    pub coprocessor_clock_hz: Option<f64>,
    /// Time per delivered bit at full throughput, s: 1/(coprocessor_clock_hz × lanes); for kind
    /// `software` the host's own cycles_per_bit / host clock (T_flux,β).
    pub time_per_bit_s: Option<f64>,
    /// Energy–delay product per bit, energy_per_bit_j × time_per_bit_s, J·s.
    pub edp_per_bit_js: Option<f64>,
}

/// `points` values of p evenly spaced from `min` to `max`, both included (0 < min < max ≤ 1,
/// 2 ≤ points ≤ 10,001).
pub fn keep_grid(min: f64, max: f64, points: usize) -> Result<Vec<f64>> {
    if !(min.is_finite() && max.is_finite() && 0.0 < min && min < max && max <= 1.0) {
        return Err(Error::in_field(
            "min",
            format!("{min} with max {max}: valid: 0 < min < max <= 1"),
        ));
    }
    if !(2..=10_001).contains(&points) {
        return Err(Error::out_of_range("points", points, "[2, 10001]"));
    }
    Ok((0..points)
        .map(|i| min + (max - min) * i as f64 / (points - 1) as f64)
        .collect())
}

/// The curve of `model` (loaded from `origin`) over `grid`: a p the architecture cannot make is
/// a point with `servable` false and the reason; any other error stops the sweep.
pub fn keep_curve(model: &HwModel, origin: &str, grid: &[f64]) -> Result<Vec<KeepPoint>> {
    let mut pts = Vec::with_capacity(grid.len());
    for &p in grid {
        let kp = match super::resolved::resolve(model, Some(p)) {
            Ok(r) => {
                let (lane, delivered, clock, time) = match (&r.generator, model.mask_generator.kind()) {
                    (_, GenKind::Software) => (
                        None,
                        Some(r.host.software_rng_energy_per_bit_j),
                        None,
                        Some(r.host.software_rng_time_per_bit_s),
                    ),
                    (Some(g), _) => (
                        Some(g.energy_per_bit.lane_total_j),
                        Some(g.energy_per_bit.delivered_total_j),
                        Some(g.clock_hz),
                        Some(1.0 / g.bits_per_s),
                    ),
                    (None, _) => (None, None, None, None),
                };
                KeepPoint {
                    architecture: model.name.clone(),
                    kind: model.mask_generator.kind(),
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
                    switch_delay_s: r
                        .pcmos
                        .as_ref()
                        .and_then(|x| x.delay.as_ref())
                        .map(|d| d.switch_delay_s),
                    coprocessor_clock_hz: clock,
                    time_per_bit_s: time,
                    edp_per_bit_js: delivered.zip(time).map(|(e, t)| e * t),
                }
            }
            Err(e) if e.kind == ErrorKind::Unservable => KeepPoint {
                architecture: model.name.clone(),
                kind: model.mask_generator.kind(),
                keep_p: p,
                servable: false,
                reason: Some(e.message.replace(&format!("{origin}: "), "")),
                lane_energy_per_bit_j: None,
                energy_per_bit_j: None,
                vdd_v: None,
                switch_energy_per_bit_j: None,
                switch_delay_s: None,
                coprocessor_clock_hz: None,
                time_per_bit_s: None,
                edp_per_bit_js: None,
            },
            Err(e) => return Err(e.context(origin)),
        };
        pts.push(kp);
    }
    Ok(pts)
}

/// The points as a text table, then a line per architecture that cannot serve some of them.
pub fn render_text(pts: &[KeepPoint]) -> String {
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
                k.switch_delay_s.map_or(String::new(), |v| eng(v, "s")),
                k.coprocessor_clock_hz.map_or(String::new(), |v| eng(v, "Hz")),
                k.time_per_bit_s.map_or(String::new(), |v| eng(v, "s")),
                k.edp_per_bit_js.map_or(String::new(), |v| eng(v, "J·s")),
            ]
        })
        .collect();
    let mut text = report::render_table(
        &[
            "architecture",
            "keep p",
            "servable",
            "Vdd",
            "switch J/bit",
            "lanes J/bit",
            "delivered J/bit",
            "switch delay",
            "coproc clock",
            "time/bit",
            "EDP/bit",
        ],
        &rows,
    );
    let mut names: Vec<&str> = Vec::new();
    for k in pts {
        if !names.contains(&k.architecture.as_str()) {
            names.push(&k.architecture);
        }
    }
    for name in names {
        let of: Vec<&KeepPoint> = pts.iter().filter(|k| k.architecture == name).collect();
        let bad: Vec<&&KeepPoint> = of.iter().filter(|k| !k.servable).collect();
        if let Some(first) = bad.first() {
            text += &format!(
                "{name}: cannot serve {} of the {} values of p ({})\n",
                bad.len(),
                of.len(),
                first.reason.as_deref().unwrap_or("")
            );
        }
    }
    text
}

/// Write `keep_energy.csv`, `keep_energy.json`, `keep_energy.svg` (delivered energy per bit) and,
/// when some architecture is PCMOS, `keep_switch_energy.svg` (C·Vdd² alone) into `out`.
pub fn write_files(out: &Path, pts: &[KeepPoint]) -> Result<()> {
    let mut csv = csv_line(&[
        "architecture",
        "kind",
        "keep_p",
        "servable",
        "vdd_v",
        "switch_energy_per_bit_j",
        "lane_energy_per_bit_j",
        "energy_per_bit_j",
        "switch_delay_s",
        "coprocessor_clock_hz",
        "time_per_bit_s",
        "edp_per_bit_js",
    ]);
    for k in pts {
        csv += &csv_line(&[
            k.architecture.clone(),
            format!("{:?}", k.kind).to_lowercase(),
            csv_num(Some(k.keep_p)),
            k.servable.to_string(),
            csv_num(k.vdd_v),
            csv_num(k.switch_energy_per_bit_j),
            csv_num(k.lane_energy_per_bit_j),
            csv_num(k.energy_per_bit_j),
            csv_num(k.switch_delay_s),
            csv_num(k.coprocessor_clock_hz),
            csv_num(k.time_per_bit_s),
            csv_num(k.edp_per_bit_js),
        ]);
    }
    report::write_atomic(&out.join("keep_energy.csv"), csv.as_bytes())?;
    report::write_json(&out.join("keep_energy.json"), &pts)?;
    let curve = |value: fn(&KeepPoint) -> Option<f64>| -> Vec<report::Line> {
        let mut lines: Vec<report::Line> = Vec::new();
        for k in pts {
            if !lines.iter().any(|l| l.name == k.architecture) {
                lines.push(report::Line {
                    name: k.architecture.clone(),
                    points: Vec::new(),
                });
            }
            if let Some(v) = value(k) {
                let line = lines.iter_mut().find(|l| l.name == k.architecture);
                if let Some(line) = line {
                    line.points.push((k.keep_p, v));
                }
            }
        }
        lines
    };
    let svg = report::lines_svg(
        &curve(|k| k.energy_per_bit_j),
        "energy per delivered mask bit against keep p",
        "keep probability p",
        "J per bit",
    )?;
    report::write_atomic(&out.join("keep_energy.svg"), svg.as_bytes())?;
    let sw: Vec<report::Line> = curve(|k| k.switch_energy_per_bit_j)
        .into_iter()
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
    Ok(())
}

/// `psoc hw sweep-keep`: the curve of every file in `files` on the grid from `min` to `max`,
/// as text, its files written into `out` (with a line naming them).
pub fn sweep_files(
    files: &[std::path::PathBuf],
    min: f64,
    max: f64,
    points: usize,
    out: Option<&Path>,
) -> Result<String> {
    let grid = keep_grid(min, max, points)?;
    let mut pts = Vec::new();
    for f in files {
        let (model, _, origin) = HwModel::load_or_default(Some(f))?;
        pts.extend(keep_curve(&model, &origin, &grid)?);
    }
    let mut text = render_text(&pts);
    if let Some(out) = out {
        write_files(out, &pts)?;
        text += &format!(
            "written: {}/{{keep_energy.csv, keep_energy.json, keep_energy.svg, keep_switch_energy.svg}}\n",
            out.display()
        );
    }
    Ok(text)
}
