//! The looks of a grid with a `design` ([`super::design`]): which runs are wanted now, and
//! each look's tests and verdicts per family, recorded in `DIR/decisions.json`.
//!
//! Look k sets n_k = n0 + k·step seeds per arm; a setting takes ⌈f·n_k⌉ seeds (f its
//! allocation factor) while any comparison it takes part in is open. When every wanted run of
//! look k is done the look is taken: each open comparison's scores are tested — paired by seed
//! where the design pairs ([`crate::stats::overlap`]), Welch's numbers beside — and each family is
//! decided by [`ComparisonFamily`]: one level per comparison, Lan–DeMets boundaries at the
//! information fraction n_k/n_max, Holm's recycling to the comparisons still open.
//!
//! A look is a pure function of its runs' progress files, so a killed `sweep run` takes it
//! again identically, and the record is checked against the grid when read.

use super::design::{Comparison, Design, Pairing, Resolved, Test};
use super::grid::json_eq;
use super::looks::run_score;
use super::plan::{Plan, setting_label};
use crate::error::{Error, Result};
use crate::report::write_json;
use crate::stats::mean_sd;
use crate::stats::overlap::{self, Difference};
use crate::stats::sequential::{ComparisonFamily, Kind};
use crate::stats::spending::Spending;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The record of a design grid's looks, in the sweep folder.
pub const RECORD_FILE: &str = "decisions.json";
/// Its format tag.
pub const RECORD_FORMAT: &str = "psoc-decisions/1";

/// What a comparison ends as, in words that say exactly which hypothesis was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// d ≠ 0 shown, d > 0; its size not shown.
    Better,
    /// d ≠ 0 shown, d < 0; its size not shown.
    Worse,
    /// d > 0 and |d| < δ both shown.
    BetterByLessThanDelta,
    /// d < 0 and |d| < δ both shown.
    WorseByLessThanDelta,
    /// |d| < δ shown (TOST).
    Equivalent,
    /// d > −δ shown: a loss of δ or more excluded (non-inferiority).
    Harmless,
    /// d < −δ shown: a loss of more than δ (worse by more than δ).
    Harmful,
    /// Nothing rejected with all the seeds the design allows.
    Inconclusive,
}

impl Verdict {
    /// The verdict in the report's words.
    pub fn words(&self) -> &'static str {
        match self {
            Verdict::Better => "better (size not shown)",
            Verdict::Worse => "worse (size not shown)",
            Verdict::BetterByLessThanDelta => "better, by less than δ",
            Verdict::WorseByLessThanDelta => "worse, by less than δ",
            Verdict::Equivalent => "equivalent within ±δ",
            Verdict::Harmless => "harmless (a loss of δ or more excluded)",
            Verdict::Harmful => "harmful (worse by more than δ)",
            Verdict::Inconclusive => "inconclusive",
        }
    }

    /// Whether the verdict answers the question (all but *inconclusive*).
    pub fn decided(&self) -> bool {
        *self != Verdict::Inconclusive
    }

    /// The verdict of a comparison whose hypotheses `rejected` (in [`kinds`] order) were
    /// rejected, with difference `diff` and margin δ; None when nothing was.
    pub fn from_rejections(test: Test, rejected: &[bool], diff: f64, delta: f64) -> Option<Verdict> {
        match (test, rejected) {
            (Test::Difference, [true, true]) => Some(if diff > 0.0 {
                Verdict::BetterByLessThanDelta
            } else {
                Verdict::WorseByLessThanDelta
            }),
            (Test::Difference, [true, false]) => Some(if diff > 0.0 {
                Verdict::Better
            } else {
                Verdict::Worse
            }),
            (Test::Difference, [false, true]) => Some(Verdict::Equivalent),
            (Test::Margin, [true]) => Some(if diff > -delta {
                Verdict::Harmless
            } else {
                Verdict::Harmful
            }),
            _ => None,
        }
    }
}

/// The hypotheses of a test, in the order of their p-values: `difference` has superiority
/// (two-sided) then equivalence (TOST, one-sided); `margin` the two-sided test at −δ.
pub fn kinds(test: Test) -> Vec<Kind> {
    match test {
        Test::Difference => vec![Kind::TwoSided, Kind::OneSided],
        Test::Margin => vec![Kind::TwoSided],
    }
}

/// The p-values of a test's hypotheses from the difference.
pub fn p_values(test: Test, d: &Difference, delta: f64) -> Vec<f64> {
    match test {
        Test::Difference => vec![d.p_two_sided(0.0), d.p_equivalence(delta)],
        Test::Margin => vec![d.p_two_sided(-delta)],
    }
}

/// One comparison at one look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tested {
    pub arm: String,
    pub reference: String,
    pub test: Test,
    pub ordering: bool,
    /// Information fraction n/n_max.
    pub fraction: f64,
    pub mean_arm: f64,
    pub mean_reference: f64,
    /// The design's analysis (paired where it pairs).
    pub difference: Difference,
    /// The same scores as independent samples (Welch).
    pub unpaired: Difference,
    /// One p per hypothesis of the test ([`kinds`]).
    pub p: Vec<f64>,
    /// The comparison's level α·w at the look, before the look's rejections.
    pub level: f64,
    /// The verdict reached at this look (None: still open after it).
    pub decided: Option<Verdict>,
}

impl Tested {
    /// Comparison `c` tested on its arm's scores `a` and its reference's `b` (seed, score),
    /// open (no level, no verdict, no fraction yet).
    pub fn of(
        lay: &Layout,
        c: &Comparison,
        a: &[(u64, f64)],
        b: &[(u64, f64)],
        pairing: Pairing,
        delta: f64,
    ) -> Tested {
        let (difference, unpaired, p) = test_scores(a, b, pairing, c.test, delta);
        let mean = |v: &[(u64, f64)]| mean_sd(&v.iter().map(|x| x.1).collect::<Vec<_>>()).0;
        Tested {
            arm: lay.labels[c.arm].clone(),
            reference: lay.labels[c.reference].clone(),
            test: c.test,
            ordering: c.ordering,
            fraction: f64::NAN,
            mean_arm: mean(a),
            mean_reference: mean(b),
            difference,
            unpaired,
            p,
            level: f64::NAN,
            decided: None,
        }
    }
}

/// One family at one look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FamilyLook {
    pub family: String,
    /// The comparisons open before the look, tested at it.
    pub tested: Vec<Tested>,
}

/// One look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Look {
    pub look: usize,
    /// Seeds per arm (a control takes its allocation's multiple).
    pub n: usize,
    pub families: Vec<FamilyLook>,
}

/// `decisions.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub format: String,
    pub grid_sha256: String,
    pub design: Design,
    pub looks: Vec<Look>,
}

/// A design grid's runs by setting.
pub struct Layout {
    pub labels: Vec<String>,
    /// Per setting, run indices by seed rank.
    pub runs: Vec<Vec<usize>>,
    pub resolved: Resolved,
}

/// The plan's settings, their runs by seed rank, and the design resolved on them.
pub fn layout(plan: &Plan, d: &Design) -> Result<Layout> {
    let mut keys: Vec<Vec<(String, Value)>> = Vec::new();
    let mut labels = Vec::new();
    let mut runs: Vec<Vec<usize>> = Vec::new();
    for r in &plan.runs {
        let key: Vec<(String, Value)> = r
            .assignment
            .iter()
            .filter(|(k, _)| k != "seed")
            .cloned()
            .collect();
        let i = match keys.iter().position(|k| {
            k.len() == key.len() && k.iter().zip(&key).all(|(a, b)| a.0 == b.0 && json_eq(&a.1, &b.1))
        }) {
            Some(i) => i,
            None => {
                keys.push(key);
                labels.push(setting_label(&r.assignment));
                runs.push(Vec::new());
                keys.len() - 1
            }
        };
        let rank = r.config.seed.wrapping_sub(d.seeds.first) as usize;
        if rank != runs[i].len() {
            return Err(Error::bad_input(format!(
                "{}: run {} has seed {}; the design's seeds of a setting run {}, {}+1, … in order",
                plan.dir.display(),
                r.index,
                r.config.seed,
                d.seeds.first,
                d.seeds.first
            )));
        }
        runs[i].push(r.index);
    }
    let resolved = d.resolve(&keys, &plan.dir.display().to_string())?;
    Ok(Layout {
        labels,
        runs,
        resolved,
    })
}

fn design(plan: &Plan) -> Result<&Design> {
    plan.design
        .as_ref()
        .ok_or_else(|| Error::bad_input(format!("{}: its grid has no `design`", plan.dir.display())))
}

/// Read `decisions.json` (an empty record when there is none yet); a record of another grid
/// is an error naming the file.
pub fn read(plan: &Plan) -> Result<Record> {
    let d = design(plan)?;
    let p = plan.dir.join(RECORD_FILE);
    if !super::store::exists(&p) {
        return Ok(Record {
            format: RECORD_FORMAT.into(),
            grid_sha256: plan.grid_sha256.clone(),
            design: d.clone(),
            looks: Vec::new(),
        });
    }
    let text = super::store::read_to_string(&p)?;
    let r: Record = serde_json::from_str(&text)
        .map_err(|e| Error::bad_input(format!("{}: not a {RECORD_FORMAT} record: {e}", p.display())))?;
    if r.format != RECORD_FORMAT {
        return Err(Error::bad_input(format!(
            "{}: field `format`: `{}`; valid: {RECORD_FORMAT}",
            p.display(),
            r.format
        )));
    }
    if r.grid_sha256 != plan.grid_sha256 || r.design != *d {
        return Err(Error::bad_input(format!(
            "{}: records the looks of another grid (field `grid_sha256` or `design` differs from sweep.json)",
            p.display()
        )));
    }
    if r.looks.len() > d.seeds.looks() || r.looks.iter().enumerate().any(|(k, x)| x.look != k) {
        return Err(Error::bad_input(format!(
            "{}: field `looks`: not looks 0, 1, … of at most {} looks",
            p.display(),
            d.seeds.looks()
        )));
    }
    Ok(r)
}

/// Per family, per comparison: Some((verdict, look)) once decided.
pub fn standing(lay: &Layout, r: &Record) -> Vec<Vec<Option<(Verdict, usize)>>> {
    lay.resolved
        .families
        .iter()
        .map(|f| {
            f.comparisons
                .iter()
                .map(|c| {
                    r.looks.iter().find_map(|look| {
                        look.families
                            .iter()
                            .find(|fl| fl.family == f.spec.name)
                            .and_then(|fl| {
                                fl.tested.iter().find(|t| {
                                    t.arm == lay.labels[c.arm] && t.reference == lay.labels[c.reference]
                                })
                            })
                            .and_then(|t| t.decided.map(|v| (v, look.look)))
                    })
                })
                .collect()
        })
        .collect()
}

/// The look wanted next (None when all is decided or the last look taken), and per run
/// whether it is wanted (by now or at an earlier look).
pub fn wanted(plan: &Plan, r: &Record) -> Result<(Option<usize>, Vec<bool>)> {
    let d = design(plan)?;
    let lay = layout(plan, d)?;
    let st = standing(&lay, r);
    let any_open = st.iter().flatten().any(|s| s.is_none());
    let next = (any_open && r.looks.len() < d.seeds.looks()).then_some(r.looks.len());
    let last_taken = r.looks.len().saturating_sub(1);
    // The last look whose seeds each setting takes: the next while any of its comparisons is
    // open, else the look that decided its last one.
    let mut upto: Vec<Option<usize>> = vec![None; lay.labels.len()];
    for (f, s) in lay.resolved.families.iter().zip(&st) {
        for (c, s) in f.comparisons.iter().zip(s) {
            let k = match (s, next) {
                (Some((_, at)), _) => *at,
                (None, Some(k)) => k,
                (None, None) => last_taken,
            };
            for i in [c.arm, c.reference] {
                upto[i] = Some(upto[i].map_or(k, |u| u.max(k)));
            }
        }
    }
    let mut want = vec![false; plan.runs.len()];
    for (i, ranks) in lay.runs.iter().enumerate() {
        let k = upto[i].unwrap_or(next.unwrap_or(last_taken));
        let n = lay.resolved.seeds_of(i, d.seeds.n_at(k));
        for idx in ranks.iter().take(n) {
            want[*idx] = true;
        }
    }
    Ok((next, want))
}

/// The (seed, score) of each of setting `s`'s runs in the layout's order, read as the
/// iterator is walked: None for a run that is not done.
pub fn seed_scores<'a>(
    plan: &'a Plan,
    lay: &'a Layout,
    s: usize,
    d: &'a Design,
) -> impl Iterator<Item = Result<Option<(u64, f64)>>> + 'a {
    lay.runs[s].iter().map(move |&idx| {
        let run = &plan.runs[idx];
        let dir = plan.run_dir(run);
        if super::state::state(&dir) != super::state::State::Done {
            return Ok(None);
        }
        Ok(Some((run.config.seed, run_score(&dir, &d.column, d.metric)?)))
    })
}

/// The (seed, score) of setting `s`'s first n runs (None if one is not done).
fn scores(plan: &Plan, lay: &Layout, s: usize, n: usize, d: &Design) -> Result<Option<Vec<(u64, f64)>>> {
    let mut v = Vec::with_capacity(n);
    for x in seed_scores(plan, lay, s, d).take(n) {
        match x? {
            Some(p) => v.push(p),
            None => return Ok(None),
        }
    }
    if v.len() < n {
        return Err(Error::bad_input(format!(
            "{}: setting {} has {} runs; the design wants {n}",
            plan.dir.display(),
            lay.labels[s],
            v.len()
        )));
    }
    Ok(Some(v))
}

/// The test of one comparison on its scores.
pub fn test_scores(
    a: &[(u64, f64)],
    b: &[(u64, f64)],
    pairing: Pairing,
    test: Test,
    delta: f64,
) -> (Difference, Difference, Vec<f64>) {
    let unpaired = overlap::unpaired(a, b);
    let diff = match pairing {
        Pairing::Seed => overlap::difference(a, b),
        Pairing::None => unpaired,
    };
    let p = p_values(test, &diff, delta);
    (diff, unpaired, p)
}

/// A family's state after the recorded looks, replayed.
fn replay(d: &Design, lay: &Layout, fi: usize, r: &Record) -> Result<ComparisonFamily> {
    let spending = match &d.seeds.spending {
        Some(s) => Spending::parse(s)?,
        None => Spending::OBrienFleming,
    };
    let f = &lay.resolved.families[fi];
    let mut fam = ComparisonFamily::new(
        d.alpha.get(),
        spending,
        f.comparisons.iter().map(|c| kinds(c.test)).collect(),
    )?;
    for look in &r.looks {
        let (fr, p) = inputs(lay, fi, look.families.iter().find(|x| x.family == f.spec.name));
        fam.look(&fr, &p)?;
    }
    Ok(fam)
}

/// A family look's inputs to [`ComparisonFamily::look`].
fn inputs(lay: &Layout, fi: usize, fl: Option<&FamilyLook>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let f = &lay.resolved.families[fi];
    let mut fr = vec![f64::NAN; f.comparisons.len()];
    let mut p = vec![Vec::new(); f.comparisons.len()];
    if let Some(fl) = fl {
        for (j, c) in f.comparisons.iter().enumerate() {
            if let Some(t) = fl
                .tested
                .iter()
                .find(|t| t.arm == lay.labels[c.arm] && t.reference == lay.labels[c.reference])
            {
                fr[j] = t.fraction;
                p[j] = t.p.clone();
            }
        }
    }
    (fr, p)
}

/// Take every look whose runs are all done, in order, recording each. Returns those taken.
pub fn take_ready(plan: &Plan) -> Result<Vec<Look>> {
    let d = design(plan)?.clone();
    let lay = layout(plan, &d)?;
    let mut r = read(plan)?;
    let mut taken = Vec::new();
    loop {
        let (next, _) = wanted(plan, &r)?;
        let Some(k) = next else { break };
        let n = d.seeds.n_at(k);
        let st = standing(&lay, &r);
        let mut look = Look {
            look: k,
            n,
            families: Vec::new(),
        };
        let mut ready = true;
        'families: for (fi, f) in lay.resolved.families.iter().enumerate() {
            let mut fl = FamilyLook {
                family: f.spec.name.clone(),
                tested: Vec::new(),
            };
            for (c, s) in f.comparisons.iter().zip(&st[fi]) {
                if s.is_some() {
                    continue;
                }
                let a = scores(plan, &lay, c.arm, lay.resolved.seeds_of(c.arm, n), &d)?;
                let b = scores(plan, &lay, c.reference, lay.resolved.seeds_of(c.reference, n), &d)?;
                let (Some(a), Some(b)) = (a, b) else {
                    ready = false;
                    break 'families;
                };
                let mut t = Tested::of(&lay, c, &a, &b, d.pairing, f.spec.delta);
                t.fraction = n as f64 / d.seeds.n_max as f64;
                fl.tested.push(t);
            }
            look.families.push(fl);
        }
        if !ready {
            break;
        }
        let last = k + 1 == d.seeds.looks();
        for (fi, f) in lay.resolved.families.iter().enumerate() {
            let mut fam = replay(&d, &lay, fi, &r)?;
            let levels: Vec<f64> = (0..f.comparisons.len()).map(|j| fam.level(j)).collect();
            let (fr, p) = inputs(&lay, fi, Some(&look.families[fi]));
            fam.look(&fr, &p)?;
            for t in &mut look.families[fi].tested {
                let j = f
                    .comparisons
                    .iter()
                    .position(|c| lay.labels[c.arm] == t.arm && lay.labels[c.reference] == t.reference)
                    .expect("tested comparisons are the family's");
                t.level = levels[j];
                let cs = &fam.comparisons()[j];
                t.decided = match cs.decided_at {
                    Some(at) if at == k => {
                        Verdict::from_rejections(t.test, &cs.rejected, t.difference.diff, f.spec.delta)
                    }
                    _ => None,
                }
                .or(last.then_some(Verdict::Inconclusive));
            }
        }
        r.looks.push(look.clone());
        write_json(&plan.dir.join(RECORD_FILE), &r)?;
        taken.push(look);
    }
    Ok(taken)
}

/// What `sweep status` says of a design grid: the looks taken, the runs the next one wants,
/// and each family's comparisons with their standing.
pub fn status_text(plan: &Plan) -> Result<String> {
    let d = design(plan)?;
    let r = read(plan)?;
    let (next, want) = wanted(plan, &r)?;
    let lay = layout(plan, d)?;
    let done = plan
        .runs
        .iter()
        .filter(|x| want[x.index] && super::state::state(&plan.run_dir(x)) == super::state::State::Done)
        .count();
    let mut s = format!("looks: {} of {} taken; ", r.looks.len(), d.seeds.looks());
    s += &match next {
        Some(k) => format!(
            "look {k} ({} seeds per arm, controls ×√k) wants {} runs, {done} done\n",
            d.seeds.n_at(k),
            want.iter().filter(|w| **w).count()
        ),
        None => "every comparison is decided\n".into(),
    };
    for (f, st) in lay.resolved.families.iter().zip(standing(&lay, &r)) {
        s += &format!("  {} (δ = {}):\n", f.spec.name, f.spec.delta);
        for (c, at) in f.comparisons.iter().zip(st) {
            s += &format!(
                "    {} vs {}: {}\n",
                lay.labels[c.arm],
                lay.labels[c.reference],
                match at {
                    Some((v, k)) => format!("{} at look {k}", v.words()),
                    None => "open".into(),
                }
            );
        }
    }
    Ok(s)
}

/// One line on a look just taken: per family, its comparisons closed by verdict.
pub fn summary(l: &Look) -> String {
    let mut parts = Vec::new();
    for f in &l.families {
        let closed: Vec<&str> = f
            .tested
            .iter()
            .filter_map(|t| t.decided.map(|v| v.words()))
            .collect();
        let decided = f
            .tested
            .iter()
            .filter(|t| t.decided.is_some_and(|v| v.decided()))
            .count();
        parts.push(format!(
            "{}: {decided} of {} open decided{}",
            f.family,
            f.tested.len(),
            if closed.is_empty() {
                String::new()
            } else {
                format!(" ({})", closed.join("; "))
            }
        ));
    }
    format!(
        "look {} taken ({} seeds per arm): {}",
        l.look,
        l.n,
        parts.join(" | ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    const ALPHA: f64 = 0.05;

    /// One simulated family: k arms with true differences `d` (sd 1 per score) against a
    /// control of ⌈√k·n⌉ seeds, looks at n = 10, 20, 30, scores of one seed correlated by ρ.
    /// Returns per arm the verdict reached (Inconclusive when none).
    fn family(
        rng: &mut Xoshiro256PlusPlus,
        d: &[f64],
        rho: f64,
        pairing: Pairing,
        test: Test,
        delta: f64,
    ) -> Vec<Verdict> {
        let k = d.len();
        let (looks, n_max) = ([10usize, 20, 30], 30usize);
        let factor = if k > 1 { (k as f64).sqrt() } else { 1.0 };
        let n_control = (factor * n_max as f64 - 1e-9).ceil() as usize;
        let mut draw = || -> f64 { StandardNormal.sample(&mut *rng) };
        let shared: Vec<f64> = (0..n_control).map(|_| draw()).collect();
        let (a, b) = (rho.sqrt(), (1.0 - rho).sqrt());
        let control: Vec<(u64, f64)> = (0..n_control)
            .map(|s| (s as u64, a * shared[s] + b * draw()))
            .collect();
        let arms: Vec<Vec<(u64, f64)>> = d
            .iter()
            .map(|di| {
                (0..n_max)
                    .map(|s| (s as u64, di + a * shared[s] + b * draw()))
                    .collect()
            })
            .collect();
        let mut fam = ComparisonFamily::new(ALPHA, Spending::OBrienFleming, vec![kinds(test); k]).unwrap();
        let mut verdicts = vec![Verdict::Inconclusive; k];
        for &n in &looks {
            let nc = (factor * n as f64 - 1e-9).ceil() as usize;
            let mut fr = vec![f64::NAN; k];
            let mut p = vec![Vec::new(); k];
            let mut diffs = vec![f64::NAN; k];
            for j in 0..k {
                if fam.comparisons()[j].decided_at.is_some() {
                    continue;
                }
                let (dd, _, pv) = test_scores(&arms[j][..n], &control[..nc], pairing, test, delta);
                fr[j] = n as f64 / n_max as f64;
                p[j] = pv;
                diffs[j] = dd.diff;
            }
            for j in fam.look(&fr, &p).unwrap() {
                let c = &fam.comparisons()[j];
                verdicts[j] = Verdict::from_rejections(test, &c.rejected, diffs[j], delta).unwrap();
            }
        }
        verdicts
    }

    fn rate(trials: usize, mut hit: impl FnMut() -> bool) -> (f64, f64) {
        let r = (0..trials).filter(|_| hit()).count() as f64 / trials as f64;
        (r, (ALPHA * (1.0 - ALPHA) / trials as f64).sqrt())
    }

    /// The family-wise error of the whole procedure (paired with ρ = 0.5 and unpaired; k = 4
    /// arms against a control of ⌈2·n⌉ seeds; O'Brien–Fleming looks at 10, 20, 30 seeds; δ =
    /// 0.8 sd; seed 2029, 10,000 families per case): every case stays at or below α + 3σ
    /// (σ the binomial standard error at α, 0.0022). (a) all d = 0: any *better*/*worse*;
    /// (b) d = ±δ: any *equivalent* or *by less than δ*; (c) margin tests, all d = −δ: any
    /// *harmless* or *harmful*. Where the boundaries allow — (a), the null at its worst — it
    /// is also at least 0.8·α: the procedure does not waste the level it has (the old one,
    /// α/(2m) per hypothesis, measured 0.022).
    #[test]
    fn family_wise_error_is_at_most_alpha_paired_and_unpaired() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2029);
        let trials = 10_000;
        let delta = 0.8;
        for (pairing, rho) in [(Pairing::Seed, 0.5), (Pairing::None, 0.0)] {
            let (r, se) = rate(trials, || {
                family(&mut rng, &[0.0; 4], rho, pairing, Test::Difference, delta)
                    .iter()
                    .any(|v| {
                        matches!(
                            v,
                            Verdict::Better
                                | Verdict::Worse
                                | Verdict::BetterByLessThanDelta
                                | Verdict::WorseByLessThanDelta
                        )
                    })
            });
            println!("(a) {pairing:?}: false better/worse {r:.4} ± {se:.4}");
            assert!(r <= ALPHA + 3.0 * se && r >= 0.8 * ALPHA, "(a) {pairing:?}: {r}");
            let (r, se) = rate(trials, || {
                family(
                    &mut rng,
                    &[delta, -delta, delta, -delta],
                    rho,
                    pairing,
                    Test::Difference,
                    delta,
                )
                .iter()
                .any(|v| {
                    matches!(
                        v,
                        Verdict::Equivalent | Verdict::BetterByLessThanDelta | Verdict::WorseByLessThanDelta
                    )
                })
            });
            println!("(b) {pairing:?}: false equivalent {r:.4} ± {se:.4}");
            assert!(r <= ALPHA + 3.0 * se, "(b) {pairing:?}: {r}");
            let (r, se) = rate(trials, || {
                family(&mut rng, &[-delta; 4], rho, pairing, Test::Margin, delta)
                    .iter()
                    .any(|v| v.decided())
            });
            println!("(c) {pairing:?}: margin tests at d = −δ, any verdict {r:.4} ± {se:.4}");
            assert!(r <= ALPHA + 3.0 * se, "(c) {pairing:?}: {r}");
        }
    }

    /// Recycling reaches the open comparisons only: with three arms far below the control
    /// (decided *harmful* at the first look) and one at d = 0, the last one's level grows to the
    /// whole α by its next look, and it is decided *harmless* more often than a family that
    /// recycled to the decided ones would allow (it would keep α/4 plus shares). Seed 5, 2,000
    /// families: the share decided *harmless* with δ = 0.8 sd by 30 seeds is at least 0.8.
    #[test]
    fn recycled_level_goes_to_open_comparisons() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let (mut harmless, trials) = (0, 2_000);
        for _ in 0..trials {
            let v = family(
                &mut rng,
                &[-5.0, -5.0, -5.0, 0.0],
                0.5,
                Pairing::Seed,
                Test::Margin,
                0.8,
            );
            assert!(v[..3].iter().all(|v| *v == Verdict::Harmful), "{v:?}");
            harmless += usize::from(v[3] == Verdict::Harmless);
        }
        let share = harmless as f64 / trials as f64;
        assert!(share >= 0.8, "harmless in {share}");
        let mut f =
            ComparisonFamily::new(ALPHA, Spending::OBrienFleming, vec![kinds(Test::Margin); 4]).unwrap();
        let open = vec![1.0 / 3.0; 4];
        f.look(&open, &[vec![0.0], vec![0.0], vec![0.0], vec![0.5]])
            .unwrap();
        assert!((f.level(3) - ALPHA).abs() < 1e-15, "level {}", f.level(3));
        assert_eq!(f.level(0), 0.0);
    }

    #[test]
    fn verdict_words_follow_the_rejected_hypotheses() {
        use Verdict::*;
        let d = Test::Difference;
        assert_eq!(
            Verdict::from_rejections(d, &[true, true], -3.0, 10.0),
            Some(WorseByLessThanDelta)
        );
        assert_eq!(
            Verdict::from_rejections(d, &[true, false], -30.0, 10.0),
            Some(Worse)
        );
        assert_eq!(
            Verdict::from_rejections(d, &[false, true], 3.0, 10.0),
            Some(Equivalent)
        );
        assert_eq!(Verdict::from_rejections(d, &[false, false], 3.0, 10.0), None);
        assert_eq!(
            Verdict::from_rejections(Test::Margin, &[true], -3.0, 10.0),
            Some(Harmless)
        );
        assert_eq!(
            Verdict::from_rejections(Test::Margin, &[true], -30.0, 10.0),
            Some(Harmful)
        );
        assert!(!Inconclusive.decided() && Harmless.decided());
    }
}
