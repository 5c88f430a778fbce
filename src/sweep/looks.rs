//! The looks of a grid with a `decision` (`docs/sweeps.md`, "Decisions"): which runs are
//! wanted now, and each look's tests and decisions, recorded in `DIR/looks.json`.
//!
//! A decision grid plans all its runs at once (every setting × n_max seeds), but runs them
//! look by look: look k wants, of every setting still undecided, the seeds of ranks below
//! n_k = n0 + k·step; a setting whose comparison with the control was decided at an earlier
//! look wants no more (the control is wanted while any comparison is open). When every
//! wanted run of look k is done, the look is taken: each open comparison's primary metric is
//! tested — Welch's two-sided test of d = 0 (better / worse) and TOST within ±δ
//! (equivalent) — and the family of all these hypotheses is decided by Holm's procedure
//! with group-sequential boundaries ([`crate::stats::sequential::Family`], Lan–DeMets spending at
//! the information fraction n_k/n_max). A comparison with a rejected hypothesis stops; at
//! the last look the open ones are *inconclusive*.
//!
//! A look is a pure function of the finished runs of its seeds, so it is taken once and
//! recorded: `looks.json` is rewritten atomically after each look, and a killed `sweep run`
//! that finds a look's runs done takes it again with the same result. The report re-reads
//! the record and checks it against the runs (an edited record is an error).

use super::grid::{Decision, json_eq};
use super::metric::{Metric, evaluations};
use super::plan::Plan;
use super::plan::setting_label;
use crate::error::{Error, Result};
use crate::report::write_json;
use crate::stats::sequential::{Family, Kind};
use crate::stats::spending::Spending;
use crate::stats::{self, mean_sd};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The record of a decision grid's looks, in the sweep folder.
pub const LOOKS_FILE: &str = "looks.json";
/// Its format tag.
pub const LOOKS_FORMAT: &str = "psoc-looks/1";

/// What a comparison ends as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// The setting's metric is higher than the control's (two-sided test rejected d = 0).
    Better,
    /// Lower than the control's.
    Worse,
    /// Within ±δ of the control's (TOST rejected |d| ≥ δ).
    Equivalent,
    /// Neither, with all the seeds the design allows.
    Inconclusive,
}

impl Verdict {
    /// The verdict in words that say what was shown: this procedure rejects d = 0 without
    /// testing the size of the difference, so *better* and *worse* say so.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Better => "better (size not shown)",
            Verdict::Worse => "worse (size not shown)",
            Verdict::Equivalent => "equivalent within ±δ",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

/// One comparison at one look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tested {
    /// The setting compared with the control.
    pub setting: String,
    /// Seeds of the setting and of the control in the test.
    pub n: usize,
    pub n_control: usize,
    /// Information fraction n/n_max of the look.
    pub fraction: f64,
    /// Metric means, and d = mean − control mean with Welch's standard error and df.
    pub mean: f64,
    pub control_mean: f64,
    pub diff: f64,
    pub se: f64,
    pub df: f64,
    /// Welch's two-sided p of d = 0.
    pub p_superiority: f64,
    /// TOST's p of |d| ≥ δ.
    pub p_equivalence: f64,
    /// The verdict reached at this look (None: still open after it).
    pub decided: Option<Verdict>,
}

/// One look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Look {
    /// From 0.
    pub look: usize,
    /// Seeds per setting the look holds.
    pub n: usize,
    /// The comparisons open before the look, tested at it.
    pub tested: Vec<Tested>,
}

/// `looks.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Looks {
    pub format: String,
    /// The grid the looks belong to.
    pub grid_sha256: String,
    pub decision: Decision,
    pub looks: Vec<Look>,
}

/// A decision grid's runs by setting: its label, and per seed rank the run's index.
struct Layout {
    settings: Vec<String>,
    control: usize,
    /// Per setting, run indices by seed rank (None where the plan has no such run).
    runs: Vec<Vec<Option<usize>>>,
}

fn layout(plan: &Plan, d: &Decision) -> Result<Layout> {
    let mut settings: Vec<String> = Vec::new();
    let mut runs: Vec<Vec<Option<usize>>> = Vec::new();
    let mut control = None;
    for r in &plan.runs {
        let label = setting_label(&r.assignment);
        let i = match settings.iter().position(|s| *s == label) {
            Some(i) => i,
            None => {
                settings.push(label);
                runs.push(vec![None; d.seeds.n_max]);
                settings.len() - 1
            }
        };
        let rank = r.config.seed.wrapping_sub(d.seeds.first) as usize;
        if rank >= d.seeds.n_max {
            return Err(Error::bad_input(format!(
                "{}: run {} has seed {}, outside the decision's seeds {}..{}",
                plan.dir.display(),
                r.index,
                r.config.seed,
                d.seeds.first,
                d.seeds.first + d.seeds.n_max as u64 - 1
            )));
        }
        runs[i][rank] = Some(r.index);
        let is_control = d
            .control
            .iter()
            .all(|(k, v)| r.assignment.iter().any(|(a, x)| a == k && json_eq(x, v)));
        if is_control {
            control = Some(i);
        }
    }
    let control = control.ok_or_else(|| {
        Error::bad_input(format!(
            "{}: no setting matches decision.control",
            plan.dir.display()
        ))
    })?;
    Ok(Layout {
        settings,
        control,
        runs,
    })
}

/// Read `looks.json` of a decision grid (an empty record when there is none yet). A record
/// of another grid, or one that does not parse, is an error naming the file.
pub fn read(plan: &Plan) -> Result<Looks> {
    let d = decision(plan)?;
    let p = plan.dir.join(LOOKS_FILE);
    if !super::store::exists(&p) {
        return Ok(Looks {
            format: LOOKS_FORMAT.into(),
            grid_sha256: plan.grid_sha256.clone(),
            decision: d.clone(),
            looks: Vec::new(),
        });
    }
    let text = super::store::read_to_string(&p)?;
    let l: Looks = serde_json::from_str(&text)
        .map_err(|e| Error::bad_input(format!("{}: not a {LOOKS_FORMAT} record: {e}", p.display())))?;
    if l.format != LOOKS_FORMAT {
        return Err(Error::bad_input(format!(
            "{}: field `format`: `{}`; valid: {LOOKS_FORMAT}",
            p.display(),
            l.format
        )));
    }
    if l.grid_sha256 != plan.grid_sha256 || l.decision != *d {
        return Err(Error::bad_input(format!(
            "{}: records the looks of another grid (field `grid_sha256` or `decision` differs from sweep.json)",
            p.display()
        )));
    }
    if l.looks.len() > d.seeds.looks() || l.looks.iter().enumerate().any(|(k, x)| x.look != k) {
        return Err(Error::bad_input(format!(
            "{}: field `looks`: not looks 0, 1, … of at most {} looks",
            p.display(),
            d.seeds.looks()
        )));
    }
    Ok(l)
}

fn decision(plan: &Plan) -> Result<&Decision> {
    plan.decision.as_ref().ok_or_else(|| {
        Error::bad_input(format!(
            "{}: its grid has no `decision`, so it has no looks",
            plan.dir.display()
        ))
    })
}

/// Where each setting stands after the recorded looks: Some((verdict, look)) once decided.
fn decided(l: &Looks, settings: &[String]) -> Vec<Option<(Verdict, usize)>> {
    settings
        .iter()
        .map(|s| {
            l.looks.iter().find_map(|look| {
                look.tested
                    .iter()
                    .find(|t| t.setting == *s)
                    .and_then(|t| t.decided.map(|v| (v, look.look)))
            })
        })
        .collect()
}

/// The look wanted next (None when every comparison is decided or the last look is taken),
/// and per run whether it is wanted: by now or at an earlier look.
pub fn wanted(plan: &Plan, l: &Looks) -> Result<(Option<usize>, Vec<bool>)> {
    let d = decision(plan)?;
    let lay = layout(plan, d)?;
    let dec = decided(l, &lay.settings);
    let open = |i: usize| i != lay.control && dec[i].is_none();
    let any_open = (0..lay.settings.len()).any(open);
    let next = (any_open && l.looks.len() < d.seeds.looks()).then_some(l.looks.len());
    let mut want = vec![false; plan.runs.len()];
    for (i, ranks) in lay.runs.iter().enumerate() {
        // The last look whose seeds this setting takes.
        let upto = match (next, dec[i]) {
            (_, Some((_, at))) => at,
            (Some(k), None) => k,
            (None, None) => l.looks.len().saturating_sub(1),
        };
        let n = d.seeds.n_at(upto);
        for idx in ranks.iter().take(n).flatten() {
            want[*idx] = true;
        }
    }
    Ok((next, want))
}

/// The metric of each wanted run of `setting` up to seed rank n (None if one is not done).
fn scores(plan: &Plan, ranks: &[Option<usize>], n: usize, d: &Decision) -> Result<Option<Vec<f64>>> {
    let mut v = Vec::with_capacity(n);
    for idx in ranks.iter().take(n) {
        let Some(idx) = idx else {
            return Err(Error::bad_input(format!(
                "{}: a seed of the decision has no run in the plan",
                plan.dir.display()
            )));
        };
        let r = &plan.runs[*idx];
        let dir = plan.run_dir(r);
        if super::state::state(&dir) != super::state::State::Done {
            return Ok(None);
        }
        v.push(run_score(&dir, &d.column, d.metric)?);
    }
    Ok(Some(v))
}

/// The column `column` of the progress.csv in `dir`, one value per epoch; a missing column is an
/// error naming the file and the columns there are.
pub fn run_column(dir: &Path, column: &str) -> Result<Vec<f64>> {
    super::state::RunTable::read(dir)?.require(column)
}

/// A finished run's score under `metric` from its progress.csv column (a finished run's rows
/// are its epochs).
pub fn run_score(dir: &Path, column: &str, metric: Metric) -> Result<f64> {
    let p = dir.join("progress.csv");
    let col = run_column(dir, column)?;
    let s = metric.score(&evaluations(&col), col.len());
    if s.is_nan() {
        return Err(Error::bad_input(format!(
            "{}: column `{column}` has no evaluation for metric {metric}",
            p.display()
        )));
    }
    Ok(s)
}

/// The hypotheses of the family: per comparison (every setting but the control, in plan
/// order) a two-sided superiority test and a one-sided equivalence test.
fn kinds(comparisons: usize) -> Vec<Kind> {
    (0..comparisons)
        .flat_map(|_| [Kind::TwoSided, Kind::OneSided])
        .collect()
}

/// Replay the recorded looks through a fresh family, so the family's state (levels passed
/// on by Holm) is that of the record.
fn family(d: &Decision, comparisons: &[usize], lay: &Layout, l: &Looks) -> Result<Family> {
    let spending = match &d.seeds.spending {
        Some(s) => Spending::parse(s)?,
        None => Spending::OBrienFleming, // one look: spending is immaterial
    };
    let mut f = Family::new(d.alpha.get(), spending, kinds(comparisons.len()))?;
    for look in &l.looks {
        let (fr, p) = look_inputs(comparisons, lay, look, d);
        f.look(&fr, &p)?;
    }
    Ok(f)
}

/// Per hypothesis the information fraction and p-value of a look (NaN: not tested at it).
fn look_inputs(comparisons: &[usize], lay: &Layout, look: &Look, d: &Decision) -> (Vec<f64>, Vec<f64>) {
    let mut fr = vec![f64::NAN; 2 * comparisons.len()];
    let mut p = vec![f64::NAN; 2 * comparisons.len()];
    for (j, &i) in comparisons.iter().enumerate() {
        if let Some(t) = look.tested.iter().find(|t| t.setting == lay.settings[i]) {
            let f = (t.n.min(t.n_control) as f64 / d.seeds.n_max as f64).min(1.0);
            fr[2 * j] = f;
            fr[2 * j + 1] = f;
            p[2 * j] = t.p_superiority;
            p[2 * j + 1] = t.p_equivalence;
        }
    }
    (fr, p)
}

/// Take every look whose runs are all done, in order, recording each in `looks.json`.
/// Returns the looks taken now.
pub fn take_ready(plan: &Plan) -> Result<Vec<Look>> {
    let d = decision(plan)?.clone();
    let lay = layout(plan, &d)?;
    let comparisons: Vec<usize> = (0..lay.settings.len()).filter(|&i| i != lay.control).collect();
    let mut l = read(plan)?;
    let mut taken = Vec::new();
    loop {
        let (next, _) = wanted(plan, &l)?;
        let Some(k) = next else { break };
        let n = d.seeds.n_at(k);
        let Some(control) = scores(plan, &lay.runs[lay.control], n, &d)? else {
            break;
        };
        let dec = decided(&l, &lay.settings);
        let mut tested = Vec::new();
        let mut ready = true;
        for &i in &comparisons {
            if dec[i].is_some() {
                continue;
            }
            let Some(v) = scores(plan, &lay.runs[i], n, &d)? else {
                ready = false;
                break;
            };
            let w = stats::welch(&v, &control);
            let t = stats::tost(&v, &control, d.delta);
            tested.push(Tested {
                setting: lay.settings[i].clone(),
                n: v.len(),
                n_control: control.len(),
                fraction: n as f64 / d.seeds.n_max as f64,
                mean: mean_sd(&v).0,
                control_mean: mean_sd(&control).0,
                diff: w.diff,
                se: w.se,
                df: w.df,
                p_superiority: w.p,
                p_equivalence: t.p,
                decided: None,
            });
        }
        if !ready {
            break;
        }
        let mut look = Look { look: k, n, tested };
        let mut f = family(&d, &comparisons, &lay, &l)?;
        let (fr, p) = look_inputs(&comparisons, &lay, &look, &d);
        f.look(&fr, &p)?;
        let last = k + 1 == d.seeds.looks();
        for t in &mut look.tested {
            let j = comparisons
                .iter()
                .position(|&i| lay.settings[i] == t.setting)
                .expect("tested settings are comparisons");
            t.decided = if f.rejected_at(2 * j).is_some() {
                Some(if t.diff > 0.0 {
                    Verdict::Better
                } else {
                    Verdict::Worse
                })
            } else if f.rejected_at(2 * j + 1).is_some() {
                Some(Verdict::Equivalent)
            } else if last {
                Some(Verdict::Inconclusive)
            } else {
                None
            };
        }
        l.looks.push(look.clone());
        write_json(&plan.dir.join(LOOKS_FILE), &l)?;
        taken.push(look);
    }
    Ok(taken)
}

/// A comparison's setting and, once decided, its verdict and the look it came at.
pub type Standing = (String, Option<(Verdict, usize)>);

/// Each comparison's standing (None: open).
pub fn standing(plan: &Plan, l: &Looks) -> Result<Vec<Standing>> {
    let d = decision(plan)?;
    let lay = layout(plan, d)?;
    let dec = decided(l, &lay.settings);
    Ok((0..lay.settings.len())
        .filter(|&i| i != lay.control)
        .map(|i| (lay.settings[i].clone(), dec[i]))
        .collect())
}

/// What `psoc sweep status` says of a decision grid's looks: how many are taken, what the next
/// wants, and each setting's standing.
pub fn summary(p: &Plan) -> Result<String> {
    let l = read(p)?;
    let (next, want) = wanted(p, &l)?;
    let d = p.decision.as_ref().expect("a decision grid");
    let mut s = format!("looks: {} of {} taken; ", l.looks.len(), d.seeds.looks());
    s += &match next {
        Some(k) => format!(
            "look {k} ({} seeds per open setting) wants {} runs\n",
            d.seeds.n_at(k),
            want.iter().filter(|w| **w).count()
        ),
        None => "every comparison is decided\n".into(),
    };
    for (setting, at) in standing(p, &l)? {
        s += &match at {
            Some((v, k)) => format!("  {setting}: {} at look {k}\n", v.name()),
            None => format!("  {setting}: open\n"),
        };
    }
    Ok(s)
}
