//! The pilot analysis (`psoc sweep pilot`): on finished grids, what each candidate evaluation
//! protocol and metric would have cost and how widely it would have spread across seeds —
//! the numbers a confirmatory design is chosen on (`docs/POWER.md`).
//!
//! A committed run evaluated every epoch on rllab's protocol, so a cheaper protocol can be
//! replayed on it without running anything:
//! * **epochs** (`every`, `last`): keep only the evaluations the protocol would have made;
//! * **episodes** (`episodes = k`): an evaluation of k episodes instead of the N_j recorded
//!   has a mean with variance σ_j²/k instead of σ_j²/N_j (σ_j the spread of that
//!   evaluation's episode returns, its `StdReturn`). The run's score, a mean of J
//!   evaluations, gains (1/J²)·Σ_j σ_j²·(1/k − 1/N_j); N_j is the recorded `EvalNumTrajs`
//!   where the run has it and taken as infinite otherwise (then the added variance is an
//!   upper bound). The episodes of one evaluation are independent given the policy, so
//!   this is exact for the variance; it adds the variance to the seeds' spread rather
//!   than simulating it, so the seeds' mean is unchanged.
//!
//! Per grid facet (a grid, or one value of its `--by` axis) and candidate it reports the
//! pooled standard deviation of the score across seeds (over the facet's settings), the
//! control's mean, their ratio, the seeds per arm a decision at δ (a fraction of the
//! control's mean) needs, and the cost of one run in environment steps.

use super::report::{Setting, facets, plan_settings};
use crate::error::{Error, Result};
use crate::report::{csv_line, csv_num};
use crate::stats::{self, mean_sd};
use crate::sweep::metric::{Metric, evaluations};
use crate::sweep::plan::Plan;
use crate::train::column as col;
use serde::Serialize;
use std::path::Path;

/// A candidate evaluation protocol, replayed on runs evaluated every epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Protocol {
    /// Evaluate after epochs k, 2k, … (0: none of these).
    pub every: usize,
    /// And after each of the last m epochs.
    pub last: usize,
    /// Episodes per evaluation (None: as recorded, or as `steps` gives).
    pub episodes: Option<usize>,
    /// Whole episodes until at least this many steps per evaluation (None: as recorded).
    pub steps: Option<usize>,
}

impl Protocol {
    /// Parse `every=K,last=M,episodes=E` or `every=K,last=M,steps=S` (any subset; defaults
    /// every=1, last=0, the evaluation size as recorded).
    pub fn parse(s: &str) -> Result<Protocol> {
        let mut p = Protocol {
            every: 1,
            last: 0,
            episodes: None,
            steps: None,
        };
        for part in s.split(',').filter(|x| !x.is_empty()) {
            let bad = || {
                Error::in_field(
                    "protocol",
                    format!(
                        "`{s}`: `{part}` is not valid; valid: every=K, last=M, episodes=E or steps=S (whole numbers, E and S ≥ 1)"
                    ),
                )
            };
            let (k, v) = part.split_once('=').ok_or_else(bad)?;
            let v: usize = v.trim().parse().map_err(|_| bad())?;
            match k.trim() {
                "every" => p.every = v,
                "last" => p.last = v,
                "episodes" if v >= 1 => p.episodes = Some(v),
                "steps" if v >= 1 => p.steps = Some(v),
                _ => return Err(bad()),
            }
        }
        if p.episodes.is_some() && p.steps.is_some() {
            return Err(Error::in_field(
                "protocol",
                format!("`{s}`: give episodes or steps, not both"),
            ));
        }
        if p.every == 0 && p.last == 0 {
            return Err(Error::in_field(
                "protocol",
                format!("`{s}`: evaluates no epoch; give every ≥ 1 or last ≥ 1"),
            ));
        }
        Ok(p)
    }

    /// Whether epoch `epoch` (from 1) of `epochs` is evaluated (as `train::Evaluation`).
    pub fn evaluates(&self, epoch: usize, epochs: usize) -> bool {
        (self.every > 0 && epoch.is_multiple_of(self.every)) || epoch + self.last > epochs
    }

    /// The protocol as text.
    pub fn label(&self) -> String {
        let mut s = format!("every={}", self.every);
        if self.last > 0 {
            s += &format!(",last={}", self.last);
        }
        if let Some(e) = self.episodes {
            s += &format!(",episodes={e}");
        }
        if let Some(n) = self.steps {
            s += &format!(",steps={n}");
        }
        s
    }
}

/// rllab's evaluation size, `ddpg.eval_samples`: the committed runs evaluated whole paths until
/// at least this many steps.
const RLLAB_EVAL_STEPS: f64 = 10_000.0;

impl std::str::FromStr for Protocol {
    type Err = Error;
    /// As [`Protocol::parse`]; what the command line's `--protocol` takes.
    fn from_str(s: &str) -> Result<Protocol> {
        Protocol::parse(s)
    }
}

/// The factor f such that a protocol's smaller evaluation adds f·σ_j² to the variance of one
/// evaluation's mean (σ_j the spread of its recorded episode returns; `trajs` the recorded
/// episodes, `steps` their steps, where recorded). `episodes = k`: 1/k − 1/N_j. `steps = S`:
/// the evaluation takes about S/L_j episodes of mean length L_j; with L_j recorded that is
/// exact up to the overshoot, without it N_j ≥ 10,000/L_max and k_j ≈ N_j·S/10,000, so
/// f = (10,000/S − 1)/N_j ≤ (10,000/S − 1)·L_max/10,000, the bound used.
fn extra_variance_factor(
    p: &Protocol,
    trajs: Option<f64>,
    steps: Option<f64>,
    max_episode_steps: f64,
) -> f64 {
    let n_rec = trajs.unwrap_or(f64::INFINITY);
    match (p.episodes, p.steps) {
        (Some(k), _) => (1.0 / k as f64 - 1.0 / n_rec).max(0.0),
        (None, Some(s)) => match (trajs, steps) {
            (Some(n), Some(st)) if n > 0.0 && st > 0.0 => {
                let k = (s as f64 / (st / n)).ceil().max(1.0);
                (1.0 / k - 1.0 / n).max(0.0)
            }
            _ => ((RLLAB_EVAL_STEPS / s as f64 - 1.0) * max_episode_steps / RLLAB_EVAL_STEPS).max(0.0),
        },
        (None, None) => 0.0,
    }
}

/// What the pilot knows of one run under one protocol and metric.
struct Scored {
    score: f64,
    /// Variance the protocol's fewer episodes add to the score.
    added_var: f64,
    /// Evaluation steps the protocol takes; and whether that is an upper bound.
    eval_steps: f64,
    eval_steps_bound: bool,
    train_steps: f64,
}

/// One run's curve columns.
struct Curve {
    value: Vec<f64>,
    sd: Option<Vec<f64>>,
    trajs: Option<Vec<f64>>,
    eval_steps: Option<Vec<f64>>,
    env_steps: f64,
    /// Whether the column is an evaluation (else it costs no evaluation steps).
    evaluated: bool,
}

fn read_curve(dir: &Path, column: &str) -> Result<Curve> {
    let t = crate::sweep::state::RunTable::read(dir)?;
    let get = |name: &str| t.column(name);
    let value = t.require(column)?;
    let h = &t.header;
    let prefix = column.strip_suffix(col::AVERAGE_RETURN).unwrap_or("");
    // TRPO's AverageReturn is its sampled paths' (the header has TRPO's NumTrajs).
    let sampled = column == col::AVERAGE_RETURN && h.iter().any(|c| c == col::NUM_TRAJS);
    Ok(Curve {
        evaluated: !sampled,
        value,
        sd: get(&column.replacen("Average", "Std", 1)),
        trajs: get(&format!("{prefix}{}", col::EVAL_NUM_TRAJS)).or_else(|| get(col::EVAL_NUM_TRAJS)),
        eval_steps: get(col::EVAL_ENV_STEPS),
        env_steps: get(col::ENV_STEPS)
            .and_then(|v| v.last().copied())
            .unwrap_or(f64::NAN),
    })
}

fn score(c: &Curve, p: &Protocol, m: Metric, max_episode_steps: f64) -> Result<Scored> {
    let epochs = c.value.len();
    let kept: Vec<f64> = c
        .value
        .iter()
        .enumerate()
        .map(|(i, v)| if p.evaluates(i + 1, epochs) { *v } else { f64::NAN })
        .collect();
    let ev = evaluations(&kept);
    let s = m.score(&ev, epochs);
    let used = m.count(&ev, epochs);
    // The evaluations the score averages are the last `used` of `ev` for every metric.
    let used_epochs: Vec<usize> = ev[ev.len() - used..].iter().map(|(e, _)| e - 1).collect();
    let mut added = 0.0;
    if p.episodes.is_some() || p.steps.is_some() {
        let sd = c.sd.as_ref().ok_or_else(|| {
            Error::in_field(
                "protocol",
                format!(
                    "{}: the runs have no spread column for `episodes` or `steps`",
                    p.label()
                ),
            )
        })?;
        for &i in &used_epochs {
            let trajs = c.trajs.as_ref().map(|t| t[i]);
            added += sd[i]
                * sd[i]
                * extra_variance_factor(p, trajs, c.eval_steps.as_ref().map(|v| v[i]), max_episode_steps);
        }
        if used > 0 {
            added /= (used * used) as f64;
        }
    }
    // The protocol's evaluation cost: every evaluation it makes, not only those the
    // metric uses. Runs whose column is not an evaluation (TRPO's sampled AverageReturn)
    // cost nothing beyond training.
    let evaluated: Vec<usize> = (0..epochs).filter(|&i| p.evaluates(i + 1, epochs)).collect();
    let (mut steps, mut bound) = (0.0, false);
    for &i in evaluated.iter().filter(|_| c.evaluated) {
        let recorded = c.eval_steps.as_ref().map(|v| v[i]);
        let trajs = c.trajs.as_ref().map(|v| v[i]);
        steps += match (p.episodes, p.steps, recorded, trajs) {
            (Some(k), _, Some(s), Some(n)) if n > 0.0 => s / n * k as f64,
            (Some(k), _, _, _) => {
                bound = true;
                k as f64 * max_episode_steps
            }
            (None, Some(n), Some(s), Some(t)) if t > 0.0 => {
                // Whole episodes until ≥ n steps: overshoot by at most one episode.
                n as f64 + s / t
            }
            (None, Some(n), _, _) => {
                bound = true;
                n as f64 + max_episode_steps
            }
            (None, None, Some(s), _) => s,
            (None, None, None, _) => {
                bound = true;
                RLLAB_EVAL_STEPS + max_episode_steps
            }
        };
    }
    Ok(Scored {
        score: s,
        added_var: added,
        eval_steps: steps,
        eval_steps_bound: bound,
        train_steps: c.env_steps,
    })
}

/// One facet × candidate row.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub facet: String,
    pub protocol: String,
    pub metric: String,
    pub settings: usize,
    pub runs: usize,
    pub control_mean: f64,
    /// Pooled standard deviation of the score across seeds (settings pooled, n − 1 weights),
    /// with the variance fewer episodes add.
    pub pooled_sd: f64,
    /// pooled_sd / |control_mean|.
    pub relative_sd: f64,
    /// Seeds per arm for 80% power to tell a difference of δ (two-sided α).
    pub n_superiority: Option<usize>,
    /// Seeds per arm for 80% power to show equivalence within ±δ when the true difference is 0.
    pub n_equivalence: Option<usize>,
    /// Mean environment steps of one run: training, and evaluation under the protocol.
    pub train_steps: f64,
    pub eval_steps: f64,
    /// Whether eval_steps is an upper bound (episode lengths not recorded).
    pub eval_steps_bound: bool,
    /// Environment steps one arm needs for the equivalence decision: n_equivalence × run cost.
    pub arm_cost_steps: Option<f64>,
}

/// The pilot's table.
#[derive(Debug, Clone, Serialize)]
pub struct Pilot {
    pub column: String,
    /// δ as a fraction of the control's mean.
    pub delta_fraction: f64,
    pub alpha: f64,
    pub power: f64,
    pub max_episode_steps: f64,
    pub rows: Vec<Row>,
}

/// A grid to read: its folder, its control and optionally the axis it is faceted by.
#[derive(Debug, Clone)]
pub struct Source {
    pub dir: std::path::PathBuf,
    pub plan: Plan,
    pub control: Vec<(String, String)>,
    pub by: Option<String>,
}

impl Source {
    /// A grid given as `DIR@AXIS=VALUE[,…][@BY]`: its folder, its control and optionally the
    /// axis it is faceted by; its plan loaded.
    pub fn parse(g: &str) -> Result<Source> {
        let mut parts = g.split('@');
        let dir = std::path::PathBuf::from(parts.next().unwrap_or_default());
        let control = parts
            .next()
            .ok_or_else(|| Error::bad_input(format!("`{g}`: give the control as DIR@AXIS=VALUE[@BY]")))?;
        let by = parts.next().map(str::to_string);
        let plan = crate::sweep::plan::load(&dir)?;
        let control = control
            .split(',')
            .map(|kv| {
                crate::sweep::grid::axis_value(kv).map_err(|e| e.context(format!("`{g}`: the control")))
            })
            .collect::<Result<_>>()?;
        Ok(Source {
            dir,
            plan,
            control,
            by,
        })
    }
}

/// The candidate protocols when none is given: rllab's (every=1) and a set of cheaper ones.
pub const DEFAULT_PROTOCOLS: [&str; 10] = [
    "every=1",
    "every=1,steps=1000",
    "every=2,steps=1000",
    "every=5",
    "every=5,steps=1000",
    "every=5,episodes=2",
    "every=10",
    "every=10,steps=1000",
    "every=10,last=10",
    "every=10,last=10,steps=1000",
];

/// What `psoc sweep pilot` is asked.
#[derive(Debug, Clone)]
pub struct PilotSettings {
    /// Finished grids, each as [`Source::parse`] reads it.
    pub grids: Vec<String>,
    /// Candidate protocols; none: [`DEFAULT_PROTOCOLS`].
    pub protocols: Vec<Protocol>,
    /// Candidate metrics; none: final:10, auc and auc-half.
    pub metrics: Vec<Metric>,
    /// The progress.csv column scored.
    pub column: String,
    /// δ as a fraction of the control's mean.
    pub delta_fraction: f64,
    /// Longest episode, for cost bounds where episode lengths were not recorded.
    pub max_episode_steps: f64,
    /// Where pilot.md, pilot.csv and pilot.json go.
    pub out: Option<std::path::PathBuf>,
}

impl PilotSettings {
    /// Analyse the grids at the report's α and power, hand the Markdown to `say`, then write
    /// the files.
    pub fn run(&self, say: &mut dyn FnMut(&str)) -> Result<()> {
        use super::output::Study as _;
        let protocols: Vec<Protocol> = match self.protocols.is_empty() {
            true => DEFAULT_PROTOCOLS
                .iter()
                .map(|p| Protocol::parse(p))
                .collect::<Result<_>>()?,
            false => self.protocols.clone(),
        };
        let metrics = match self.metrics.is_empty() {
            true => vec![Metric::Final(10), Metric::Auc, Metric::AucHalf],
            false => self.metrics.clone(),
        };
        let sources = self
            .grids
            .iter()
            .map(|g| Source::parse(g))
            .collect::<Result<Vec<_>>>()?;
        let (alpha, power) = (super::report::ALPHA, super::report::POWER);
        let (fraction, steps) = (self.delta_fraction, self.max_episode_steps);
        let r = analyze(
            &sources,
            &protocols,
            &metrics,
            &self.column,
            fraction,
            alpha,
            power,
            steps,
        )?;
        say(&r.markdown());
        if let Some(o) = &self.out {
            r.write(o, "Pilot")?;
        }
        Ok(())
    }
}

/// The largest seeds per arm a pilot looks for.
pub const N_CAP: usize = 10_000;

/// Run the pilot analysis.
#[allow(clippy::too_many_arguments)]
pub fn analyze(
    sources: &[Source],
    protocols: &[Protocol],
    metrics: &[Metric],
    column: &str,
    delta_fraction: f64,
    alpha: f64,
    power: f64,
    max_episode_steps: f64,
) -> Result<Pilot> {
    if !(delta_fraction > 0.0 && delta_fraction.is_finite()) {
        return Err(Error::out_of_range("delta_fraction", delta_fraction, "> 0"));
    }
    let mut rows = Vec::new();
    for src in sources {
        for (fname, sub) in facets(&src.plan, src.by.as_deref())? {
            let (settings, ctrl) = plan_settings(&sub, &src.control)?;
            let Some(ctrl) = ctrl else {
                return Err(Error::bad_input(format!(
                    "{}: no control given",
                    src.dir.display()
                )));
            };
            let curves: Vec<Vec<Curve>> = settings
                .iter()
                .map(|s: &Setting| s.runs.iter().map(|r| read_curve(r, column)).collect())
                .collect::<Result<_>>()?;
            let name = src
                .dir
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            let facet = if fname.is_empty() {
                name
            } else {
                format!("{name} {fname}")
            };
            for p in protocols {
                for &m in metrics {
                    rows.push(row(
                        &facet,
                        &curves,
                        ctrl,
                        p,
                        m,
                        delta_fraction,
                        alpha,
                        power,
                        max_episode_steps,
                    )?);
                }
            }
        }
    }
    Ok(Pilot {
        column: column.to_string(),
        delta_fraction,
        alpha,
        power,
        max_episode_steps,
        rows,
    })
}

#[allow(clippy::too_many_arguments)]
fn row(
    facet: &str,
    curves: &[Vec<Curve>],
    ctrl: usize,
    p: &Protocol,
    m: Metric,
    delta_fraction: f64,
    alpha: f64,
    power: f64,
    max_episode_steps: f64,
) -> Result<Row> {
    let (mut ss, mut dof, mut added, mut runs) = (0.0, 0usize, 0.0, 0usize);
    let (mut train, mut eval, mut bound) = (0.0, 0.0, false);
    let mut control_mean = f64::NAN;
    for (i, set) in curves.iter().enumerate() {
        let scored: Vec<Scored> = set
            .iter()
            .map(|c| score(c, p, m, max_episode_steps))
            .collect::<Result<_>>()?;
        let v: Vec<f64> = scored.iter().map(|s| s.score).filter(|x| x.is_finite()).collect();
        let (mean, sd, n) = mean_sd(&v);
        if i == ctrl {
            control_mean = mean;
        }
        if n >= 2 {
            ss += sd * sd * (n - 1) as f64;
            dof += n - 1;
        }
        for s in &scored {
            added += s.added_var;
            train += s.train_steps;
            eval += s.eval_steps;
            bound |= s.eval_steps_bound;
        }
        runs += scored.len();
    }
    let pooled_sd = if dof > 0 && runs > 0 {
        (ss / dof as f64 + added / runs as f64).sqrt()
    } else {
        f64::NAN
    };
    let delta = delta_fraction * control_mean.abs();
    let n_sup = stats::n_for_superiority(pooled_sd, delta, alpha, power, N_CAP);
    let n_eq = stats::n_for_equivalence(pooled_sd, delta, alpha, power, N_CAP);
    let (train_steps, eval_steps) = (train / runs.max(1) as f64, eval / runs.max(1) as f64);
    Ok(Row {
        facet: facet.to_string(),
        protocol: p.label(),
        metric: m.to_string(),
        settings: curves.len(),
        runs,
        control_mean,
        pooled_sd,
        relative_sd: pooled_sd / control_mean.abs(),
        n_superiority: n_sup,
        n_equivalence: n_eq,
        train_steps,
        eval_steps,
        eval_steps_bound: bound,
        arm_cost_steps: n_eq.map(|n| n as f64 * (train_steps + eval_steps)),
    })
}

impl Pilot {
    /// The Markdown table.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Pilot of `{}`: per facet and candidate, the pooled spread of the per-run score across seeds \
             (fewer episodes' variance added), relative to the control's mean; seeds per arm for 80% power \
             at δ = {}% of the control's mean (superiority two-sided at α = {}; equivalence by TOST at α = {} \
             with a true difference of 0); one run's environment steps (training + evaluation; ≤ = an upper \
             bound, episode lengths not recorded, {} steps each).\n\n",
            self.column,
            self.delta_fraction * 100.0,
            self.alpha,
            self.alpha,
            self.max_episode_steps
        );
        s += "| facet | protocol | metric | runs | control mean | pooled sd | sd / mean | n (better/worse) | n (equivalent) | train steps | eval steps | steps per arm (equivalence) |\n";
        s += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        let n = |x: Option<usize>| x.map_or(format!("> {N_CAP}"), |v| v.to_string());
        for r in &self.rows {
            s += &format!(
                "| {} | {} | {} | {} | {:.1} | {:.1} | {:.3} | {} | {} | {:.0} | {}{:.0} | {} |\n",
                r.facet,
                r.protocol,
                r.metric,
                r.runs,
                r.control_mean,
                r.pooled_sd,
                r.relative_sd,
                n(r.n_superiority),
                n(r.n_equivalence),
                r.train_steps,
                if r.eval_steps_bound { "≤ " } else { "" },
                r.eval_steps,
                r.arm_cost_steps
                    .map_or("–".into(), |c| crate::report::eng_sig(c, "", 3)),
            );
        }
        s
    }

    /// The CSV twin.
    pub fn csv(&self) -> String {
        let mut s = csv_line(&[
            "facet",
            "protocol",
            "metric",
            "settings",
            "runs",
            "control_mean",
            "pooled_sd",
            "relative_sd",
            "n_superiority",
            "n_equivalence",
            "train_env_steps",
            "eval_env_steps",
            "eval_env_steps_upper_bound",
            "arm_cost_env_steps",
        ]);
        for r in &self.rows {
            let o = |x: Option<f64>| csv_num(x.filter(|v| !v.is_nan()));
            s += &csv_line(&[
                r.facet.clone(),
                r.protocol.clone(),
                r.metric.clone(),
                r.settings.to_string(),
                r.runs.to_string(),
                o(Some(r.control_mean)),
                o(Some(r.pooled_sd)),
                o(Some(r.relative_sd)),
                r.n_superiority.map_or(String::new(), |v| v.to_string()),
                r.n_equivalence.map_or(String::new(), |v| v.to_string()),
                o(Some(r.train_steps)),
                o(Some(r.eval_steps)),
                r.eval_steps_bound.to_string(),
                o(r.arm_cost_steps),
            ]);
        }
        s
    }
}

/// The pilot as `sweep pilot --out` writes it: `pilot.md`, `pilot.csv`, `pilot.json`, no figure.
impl super::output::Study for Pilot {
    fn stem(&self) -> &'static str {
        "pilot"
    }
    fn markdown(&self) -> String {
        Pilot::markdown(self)
    }
    fn csv(&self) -> String {
        Pilot::csv(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocols_parse_and_select_epochs() {
        let p = Protocol::parse("every=10,last=5,episodes=3").unwrap();
        assert_eq!((p.every, p.last, p.episodes), (10, 5, Some(3)));
        let on: Vec<usize> = (1..=30).filter(|&e| p.evaluates(e, 30)).collect();
        assert_eq!(on, vec![10, 20, 26, 27, 28, 29, 30]);
        assert_eq!(p.label(), "every=10,last=5,episodes=3");
        for bad in ["every=x", "episodes=0", "often=2", "every=0"] {
            let e = Protocol::parse(bad).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad}");
        }
    }

    #[test]
    fn fewer_episodes_add_their_variance() {
        // Four evaluations of recorded N = 10 episodes with spread 20: k = 2 episodes adds
        // 20²·(1/2 − 1/10)/J for the mean of J = 2 used evaluations (final:2) = 400·0.4/2 = 80.
        let c = Curve {
            value: vec![1.0, 2.0, 3.0, 4.0],
            sd: Some(vec![20.0; 4]),
            trajs: Some(vec![10.0; 4]),
            eval_steps: Some(vec![5000.0; 4]),
            env_steps: 4000.0,
            evaluated: true,
        };
        let p = Protocol::parse("every=1,episodes=2").unwrap();
        let s = score(&c, &p, Metric::Final(2), 1000.0).unwrap();
        assert_eq!(s.score, 3.5);
        assert!((s.added_var - 80.0).abs() < 1e-9, "{}", s.added_var);
        // Cost: 4 evaluations × 2 episodes × 500 steps each.
        assert_eq!(s.eval_steps, 4000.0);
        assert!(!s.eval_steps_bound);
        // steps = 1000 with recorded episodes of 500 steps: 2 episodes, the same variance;
        // cost 1000 + one episode's overshoot per evaluation.
        let p = Protocol::parse("every=1,steps=1000").unwrap();
        let s = score(&c, &p, Metric::Final(2), 1000.0).unwrap();
        assert!((s.added_var - 80.0).abs() < 1e-9, "{}", s.added_var);
        assert_eq!(s.eval_steps, 4.0 * 1500.0);
        assert!(Protocol::parse("episodes=2,steps=10").is_err());
    }
}
