//! The reward–energy front of a sweep (`psoc sweep report --study pareto`).
//!
//! Each setting of the report becomes a point: its final return with the 95% interval, the
//! acting path's energy per epoch and the mask bits' part of it (from the runs' progress.csv),
//! and, for hardware masks, the delivered energy per mask bit and the Γ of acting by eq. 4
//! beside eq. 5 — both from the actor workload (`crate::epp::actor`) on the architecture the
//! runs recorded, at their keep rate and dropout positions. A point is on a front when no
//! other point has at least its mean return at no more energy, and is better in one of the
//! two. The front is a statement about means: the report's Welch column says which returns
//! the seeds can tell apart.

use super::recorded::Recorded;
use super::report::{Report, Setting};
use crate::epp::actor::{ActorWorkload, evaluate};
use crate::error::{Error, Result};
use crate::report::plot::{BarPanel, BarPoint, BarSeries, Corner, XScale, error_bars_svg};
use crate::report::{csv_line, csv_num, eng_sig};
use crate::stats::Interval;
use serde::Serialize;

/// Forward passes of the actor workload behind each point's Γ (`epp actor`'s
/// default, `crate::epp::actor::DEFAULT_FORWARDS`).
pub const DEFAULT_FORWARDS: u64 = crate::epp::actor::DEFAULT_FORWARDS;

/// One setting on the reward–energy plane.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    pub label: String,
    /// The architecture the runs acted on.
    pub architecture: String,
    /// The runs' mask source (`ideal`, `hw:FILE`, `trace:FILE`).
    pub masks: String,
    /// Keep probability asked for.
    pub keep: f64,
    /// Keep probability the architecture's bits have (its operating point); absent without
    /// hardware masks.
    pub keep_p: Option<f64>,
    pub dropout_at: String,
    pub final_return: Interval,
    pub acting_energy_per_epoch_j: f64,
    pub mask_energy_per_epoch_j: f64,
    /// Energy per delivered mask bit on the actor workload (lanes, FIFO, bus, stalls,
    /// leakage), J; absent without hardware mask bits.
    pub mask_energy_per_bit_j: Option<f64>,
    /// Γ of acting by eq. 4 (measured ledgers) and eq. 5 (closed form at the workload's flux).
    pub gamma_eq4: Option<f64>,
    pub gamma_eq5: Option<f64>,
    /// Mask bits per host compute cycle of one forward pass.
    pub flux: Option<f64>,
    /// On the return–acting-energy front.
    pub front_acting: bool,
    /// On the return–energy-per-mask-bit front (points with mask bits only).
    pub front_mask_bit: bool,
    /// The points that beat this one on each plane (labels).
    pub beaten_on_acting_by: Vec<String>,
    pub beaten_on_mask_bit_by: Vec<String>,
}

/// The front study of one report.
#[derive(Debug, Clone, Serialize)]
pub struct Front {
    pub column: String,
    pub last_epochs: usize,
    /// The actor workload's passes and seed behind Γ and the energy per bit.
    pub workload_forwards: u64,
    /// Relative energy difference counted as a tie on the fronts.
    pub cost_tolerance: f64,
    pub workload_seed: u64,
    pub points: Vec<Point>,
}

/// Relative difference of energy below which two settings count as spending the same
/// (default of `--front-tolerance`): keep rates move an architecture's energy per epoch by
/// less than 0.01 %, and a front decided by such a margin would be decided by noise in the
/// returns alone.
pub const DEFAULT_COST_TOLERANCE: f64 = 0.01;

/// For each point (cost, value), the indices of the points that dominate it: cost no higher,
/// value no lower, one of them strictly. Costs within a relative `tol` of each other count as
/// equal, so a point is beaten by a same-cost point of higher value, or by a point cheaper by
/// more than `tol` of no lower value. Points with a non-finite coordinate neither dominate nor
/// are dominated (they are off the plane); their list is empty and they are not on it.
pub fn dominated_by(points: &[(f64, f64)], tol: f64) -> Vec<Vec<usize>> {
    let fin = |&(c, v): &(f64, f64)| c.is_finite() && v.is_finite();
    let same = |a: f64, b: f64| (a - b).abs() <= tol * a.abs().max(b.abs());
    points
        .iter()
        .map(|p| {
            if !fin(p) {
                return Vec::new();
            }
            points
                .iter()
                .enumerate()
                .filter(|(_, q)| {
                    fin(q)
                        && if same(q.0, p.0) {
                            q.1 > p.1
                        } else {
                            q.0 < p.0 && q.1 >= p.1
                        }
                })
                .map(|(j, _)| j)
                .collect()
        })
        .collect()
}

/// Check the study's own arguments (before any report is written).
pub fn check_args(forwards: u64, tol: f64) -> Result<()> {
    if !(1..=10_000_000).contains(&forwards) {
        return Err(Error::out_of_range("forwards", forwards, "[1, 10000000]"));
    }
    if !(0.0..=0.5).contains(&tol) {
        return Err(Error::out_of_range("front_tolerance", tol, "[0, 0.5]"));
    }
    Ok(())
}

/// Build the front from a report and the settings it was made of (same order).
pub fn study(report: &Report, settings: &[Setting], forwards: u64, seed: u64, tol: f64) -> Result<Front> {
    check_args(forwards, tol)?;
    let mut points = Vec::new();
    for (row, s) in report.rows.iter().zip(settings) {
        let Some(rec) = Recorded::of(s)? else {
            continue;
        };
        let (mut keep_p, mut per_bit, mut g4, mut g5, mut flux) = (None, None, None, None, None);
        if rec.hardware_masks() && rec.uses_masks() {
            let w = ActorWorkload {
                layers: rec.actor_layers()?,
                dropout_at: rec.dropout_positions.clone(),
                keep: rec.cfg.keep,
                forwards,
                seed,
            };
            let a = evaluate(&rec.model, &w).map_err(|e| e.context(&s.label))?;
            keep_p = Some(a.keep_p);
            per_bit = Some(a.energy_per_mask_bit_j);
            g4 = a.gamma_eq4;
            g5 = a.gamma_eq5;
            flux = Some(a.flux);
        }
        points.push(Point {
            label: row.label.clone(),
            architecture: rec.model.name.clone(),
            masks: rec.cfg.masks.to_string(),
            keep: rec.cfg.keep.get(),
            keep_p,
            dropout_at: rec.cfg.dropout_at.to_string(),
            final_return: row.final_value,
            acting_energy_per_epoch_j: row.acting_energy_per_epoch_j,
            mask_energy_per_epoch_j: row.mask_energy_per_epoch_j(),
            mask_energy_per_bit_j: per_bit,
            gamma_eq4: g4,
            gamma_eq5: g5,
            flux,
            front_acting: false,
            front_mask_bit: false,
            beaten_on_acting_by: Vec::new(),
            beaten_on_mask_bit_by: Vec::new(),
        });
    }
    if points.is_empty() {
        return Err(Error::in_field("study", "pareto: no setting has a finished run"));
    }
    let acting: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.acting_energy_per_epoch_j, p.final_return.mean))
        .collect();
    let per_bit: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.mask_energy_per_bit_j.unwrap_or(f64::NAN), p.final_return.mean))
        .collect();
    let (da, db) = (dominated_by(&acting, tol), dominated_by(&per_bit, tol));
    let labels: Vec<String> = points.iter().map(|p| p.label.clone()).collect();
    for (i, p) in points.iter_mut().enumerate() {
        let on = |xy: (f64, f64)| xy.0.is_finite() && xy.1.is_finite();
        p.front_acting = on(acting[i]) && da[i].is_empty();
        p.front_mask_bit = on(per_bit[i]) && db[i].is_empty();
        p.beaten_on_acting_by = da[i].iter().map(|&j| labels[j].clone()).collect();
        p.beaten_on_mask_bit_by = db[i].iter().map(|&j| labels[j].clone()).collect();
    }
    Ok(Front {
        column: report.column.clone(),
        last_epochs: report.last_epochs,
        workload_forwards: forwards,
        cost_tolerance: tol,
        workload_seed: seed,
        points,
    })
}

fn opt_eng(v: Option<f64>, unit: &str) -> String {
    match v {
        Some(x) if x.is_finite() => eng_sig(x, unit, 4),
        _ => "–".into(),
    }
}

fn opt_num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.4}"),
        _ => "–".into(),
    }
}

impl Front {
    /// The front members' labels on each plane.
    pub fn members(&self) -> (Vec<&str>, Vec<&str>) {
        let pick = |f: fn(&Point) -> bool| {
            self.points
                .iter()
                .filter(|p| f(p))
                .map(|p| p.label.as_str())
                .collect()
        };
        (pick(|p| p.front_acting), pick(|p| p.front_mask_bit))
    }

    /// The Markdown table and the two fronts.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Final {} (mean of the last {} epochs per run; mean over seeds, 95% Student-t interval) \
             against energy. Acting and mask energy per epoch: the runs' progress.csv. Energy per \
             mask bit and Γ: the actor workload on the recorded architecture ({} forward passes, \
             seed {}). Front: no other setting has at least the mean return at no more energy \
             (energies within {}% of each other count as equal, so a tie is broken by return).\n\n",
            self.column,
            self.last_epochs,
            self.workload_forwards,
            self.workload_seed,
            self.cost_tolerance * 100.0
        );
        s += "| setting | architecture | keep (asked / made) | final (95% CI) | acting energy / epoch | mask energy / epoch | energy / mask bit | Γ eq. 4 | Γ eq. 5 | front: acting | front: per bit |\n";
        s += "|---|---|---|---|---|---|---|---|---|---|---|\n";
        for p in &self.points {
            let f = &p.final_return;
            let mark = |on: bool, by: &[String], has: bool| {
                if on {
                    "**yes**".to_string()
                } else if !has {
                    "–".into()
                } else {
                    format!("no ({} beat it)", by.len())
                }
            };
            s += &format!(
                "| {} | {} | {} / {} | {:.1} [{:.1}, {:.1}] | {} | {} | {} | {} | {} | {} | {} |\n",
                p.label,
                p.architecture,
                p.keep,
                opt_num(p.keep_p),
                f.mean,
                f.lo(),
                f.hi(),
                opt_eng(Some(p.acting_energy_per_epoch_j), "J"),
                opt_eng(Some(p.mask_energy_per_epoch_j), "J"),
                opt_eng(p.mask_energy_per_bit_j, "J"),
                opt_num(p.gamma_eq4),
                opt_num(p.gamma_eq5),
                mark(
                    p.front_acting,
                    &p.beaten_on_acting_by,
                    p.acting_energy_per_epoch_j.is_finite()
                ),
                mark(
                    p.front_mask_bit,
                    &p.beaten_on_mask_bit_by,
                    p.mask_energy_per_bit_j.is_some()
                ),
            );
        }
        let (a, b) = self.members();
        s += &format!(
            "\nOn the return–acting-energy front: {}.\n\nOn the return–energy-per-mask-bit front: {}.\n",
            if a.is_empty() { "none".into() } else { a.join("; ") },
            if b.is_empty() { "none".into() } else { b.join("; ") }
        );
        s
    }

    /// The CSV twin (full precision, units in the column names).
    pub fn csv(&self) -> String {
        let mut s = csv_line(&[
            "setting",
            "architecture",
            "masks",
            "keep",
            "keep_p_made",
            "dropout_at",
            "n",
            "final_mean",
            "final_ci95_low",
            "final_ci95_high",
            "acting_energy_per_epoch_j",
            "mask_energy_per_epoch_j",
            "mask_energy_per_bit_j",
            "gamma_eq4",
            "gamma_eq5",
            "flux_bits_per_cycle",
            "front_acting",
            "front_mask_bit",
        ]);
        for p in &self.points {
            let o = |x: Option<f64>| csv_num(x.filter(|v| v.is_finite()));
            let f = &p.final_return;
            s += &csv_line(&[
                p.label.clone(),
                p.architecture.clone(),
                p.masks.clone(),
                p.keep.to_string(),
                o(p.keep_p),
                p.dropout_at.clone(),
                f.n.to_string(),
                o(Some(f.mean)),
                o(Some(f.lo())),
                o(Some(f.hi())),
                o(Some(p.acting_energy_per_epoch_j)),
                o(Some(p.mask_energy_per_epoch_j)),
                o(p.mask_energy_per_bit_j),
                o(p.gamma_eq4),
                o(p.gamma_eq5),
                o(p.flux),
                p.front_acting.to_string(),
                p.front_mask_bit.to_string(),
            ]);
        }
        s
    }

    /// Two panels: final return against acting energy per epoch, and against energy per mask
    /// bit; log-x, 95% error bars, one colour per architecture (points on the front larger,
    /// labelled with their keep rate), the front as a line ([`error_bars_svg`]).
    pub fn svg(&self, title: &str) -> Result<String> {
        let archs: Vec<&str> = {
            let mut v: Vec<&str> = Vec::new();
            for p in &self.points {
                if !v.contains(&p.architecture.as_str()) {
                    v.push(&p.architecture);
                }
            }
            v
        };
        type Pick = fn(&Point) -> (Option<f64>, bool);
        let specs: [(&str, Pick); 2] = [
            ("acting energy per epoch (J, log)", |p| {
                (Some(p.acting_energy_per_epoch_j), p.front_acting)
            }),
            ("energy per delivered mask bit (J, log)", |p| {
                (p.mask_energy_per_bit_j, p.front_mask_bit)
            }),
        ];
        let panels: Vec<BarPanel> = specs
            .iter()
            .map(|(x_desc, pick)| {
                // The points this plane has an x for, with it and whether they are on its front.
                let placed: Vec<(&Point, f64, bool)> = self
                    .points
                    .iter()
                    .filter_map(|p| {
                        let (x, on) = pick(p);
                        Some((p, x?, on))
                    })
                    .collect();
                let front = placed
                    .iter()
                    .filter(|t| t.2)
                    .map(|(p, x, _)| (*x, p.final_return.mean))
                    .collect();
                let series = archs
                    .iter()
                    .map(|a| BarSeries {
                        name: a.to_string(),
                        points: placed
                            .iter()
                            .filter(|t| t.0.architecture == *a)
                            .map(|(p, x, on)| BarPoint {
                                x: *x,
                                y: p.final_return.mean,
                                half_width: p.final_return.half_width,
                                emphasized: *on,
                                ringed: false,
                                text: Some(if p.keep < 1.0 && !p.dropout_at.eq_ignore_ascii_case("none") {
                                    format!("{}", p.keep)
                                } else {
                                    "none".into()
                                }),
                            })
                            .collect(),
                    })
                    .collect();
                BarPanel {
                    x_desc: x_desc.to_string(),
                    y_desc: format!("final {} (mean, 95% CI)", self.column),
                    x_scale: XScale::Log("J"),
                    reference: None,
                    line: Some(("front".into(), front)),
                    series,
                    rings: None,
                    legend_at: Corner::LowerRight,
                }
            })
            .collect();
        error_bars_svg(&panels, title, (1400, 620)).map_err(|e| e.context("pareto plot"))
    }
}

impl super::output::Study for Front {
    fn stem(&self) -> &'static str {
        "pareto"
    }

    fn heading(&self) -> &'static str {
        ": reward–energy front"
    }

    fn markdown(&self) -> String {
        Front::markdown(self)
    }

    fn csv(&self) -> String {
        Front::csv(self)
    }

    fn figures(&self, title: &str) -> Result<Vec<(String, String)>> {
        Ok(vec![("pareto.svg".into(), Front::svg(self, title)?)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominance_is_cost_no_higher_and_value_no_lower_one_strictly() {
        // (cost, value): 0 is beaten by 1 (cheaper, better); 2 and 1 trade off; 3 equals 1
        // exactly (neither beats the other); 4 is off the plane.
        let pts = [(2.0, 1.0), (1.0, 2.0), (3.0, 5.0), (1.0, 2.0), (f64::NAN, 9.0)];
        let d = dominated_by(&pts, 0.0);
        assert_eq!(d[0], vec![1, 3]);
        assert!(d[1].is_empty() && d[2].is_empty() && d[3].is_empty() && d[4].is_empty());
        // A point better on value at equal cost dominates.
        let d = dominated_by(&[(1.0, 1.0), (1.0, 1.5)], 0.0);
        assert_eq!(d, vec![vec![1], vec![]]);
    }

    #[test]
    fn costs_within_the_tolerance_are_ties_broken_by_value() {
        // 0 is cheaper than 1 by 0.005 %: without a tolerance both are on the front, with 1 %
        // the better return wins; 2 is cheaper by 50 % and stays on it.
        let pts = [(1.0, 237.3), (1.00005, 336.8), (0.5, 100.0)];
        assert!(dominated_by(&pts, 0.0).iter().all(|d| d.is_empty()));
        let d = dominated_by(&pts, 0.01);
        assert_eq!(d, vec![vec![1], vec![], vec![]]);
        // A tie on cost and value beats neither.
        assert!(
            dominated_by(&[(1.0, 2.0), (1.001, 2.0)], 0.01)
                .iter()
                .all(|d| d.is_empty())
        );
    }
}
