//! Running a planned sweep (`psoc sweep run`): every run that is not finished, N at a time,
//! each under its lock, each from its checkpoint when it has one, and the state of each run
//! as the files in its folder tell it (`psoc sweep status`).
//!
//! A run folder's state: `done.json` (finished: epochs, env steps, final return), or
//! `failed.json` (the error that stopped it), or a live `run.lock` (running), else pending
//! (with the epochs its progress.csv holds, kept by its checkpoint).

use super::lock::{self, Attempt, Owner};
use super::plan::{Plan, Run};
pub use super::state::{DONE_FILE, FAILED_FILE, State, epochs_done, state};
use crate::error::{Error, Result};
use crate::report::write_json;
use crate::train::{self, Reporter};
use serde::Serialize;
use serde_json::json;
use std::sync::Mutex;

/// Options of `psoc sweep run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Runs at a time (threads).
    pub jobs: usize,
    /// Only these run indices (all when `None`).
    pub only: Option<Vec<usize>>,
    /// Run failed runs again (else they are skipped).
    pub retry_failed: bool,
    /// Plain lines instead of progress bars.
    pub plain: bool,
}

/// What one `sweep run` did.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Outcome {
    /// Runs this call finished.
    pub finished: Vec<usize>,
    /// Runs this call tried and that failed (with their errors in their folders).
    pub failed: Vec<usize>,
    /// Runs skipped: already done, failed before, or running elsewhere.
    pub skipped: Vec<usize>,
}

fn run_one(plan: &Plan, r: &Run, opt: &RunOptions, rep: &Reporter) -> Result<Option<bool>> {
    let dir = plan.run_dir(r);
    let l = match lock::try_lock(&dir)? {
        Attempt::Taken(l) => l,
        Attempt::Busy(Owner { host, pid, .. }) => {
            if !rep.quiet {
                eprintln!("run {}: running elsewhere ({host}, pid {pid}); skipped", r.index);
            }
            return Ok(None);
        }
    };
    // Decide under the lock: another runner may have finished or failed it meanwhile.
    match state(&dir) {
        State::Done => return Ok(None),
        State::Failed { .. } if !opt.retry_failed => return Ok(None),
        _ => {}
    }
    let _ = std::fs::remove_file(dir.join(FAILED_FILE));
    let outputs = train::Outputs {
        tensorboard: plan.tensorboard,
        exp_name: Some(exp_name(plan, r)),
    };
    let res = train::start_or_resume(&r.config, &dir, rep, &outputs);
    let ok = match res {
        Ok(s) => {
            write_json(
                &dir.join(DONE_FILE),
                &json!({ "epochs": s.epochs, "env_steps": s.env_steps, "final_return": s.final_return }),
            )?;
            true
        }
        Err(e) => {
            write_json(
                &dir.join(FAILED_FILE),
                &json!({ "error": e.message, "exit_code": e.exit_code(), "epochs_done": epochs_done(&dir) }),
            )?;
            if !rep.quiet {
                eprintln!(
                    "run {} failed: {}",
                    r.index,
                    e.message.lines().next().unwrap_or("")
                );
            }
            false
        }
    };
    drop(l);
    Ok(Some(ok))
}

/// A sweep run's name in its `variant.json`: the sweep's name and the run's folder,
/// `fig7-ddpg_0003` (rllab's `PREFIX_NNNN` form).
pub fn exp_name(plan: &Plan, r: &Run) -> String {
    let id = r.folder.rsplit('/').next().unwrap_or(&r.folder);
    format!("{}_{id}", plan.name)
}

/// One line on a look just taken: how many of its open comparisons it closed, by verdict (the
/// last look closes every one, most often as inconclusive, which is not a decision).
fn look_summary(l: &super::looks::Look) -> String {
    use super::looks::Verdict;
    let count = |v: Verdict| l.tested.iter().filter(|t| t.decided == Some(v)).count();
    let closed = l.tested.iter().filter(|t| t.decided.is_some()).count();
    format!(
        "look {} taken ({} seeds per setting): {closed} of {} open comparisons closed ({} better, {} worse, {} equivalent, {} inconclusive)",
        l.look,
        l.n,
        l.tested.len(),
        count(Verdict::Better),
        count(Verdict::Worse),
        count(Verdict::Equivalent),
        count(Verdict::Inconclusive)
    )
}

/// Run the runs of `plan` that are not finished, `opt.jobs` at a time. Each run's result is
/// the same whatever the number of jobs or runners, since every run is deterministic and runs
/// once. A grid with a `decision` runs look by look ([`super::looks`]): the runs its next look
/// wants, then the look, then the runs the following look wants, until every comparison is
/// decided or the last look is taken; the runs no look wants are left pending.
pub fn run(plan: &Plan, opt: &RunOptions) -> Result<Outcome> {
    if opt.jobs == 0 {
        return Err(Error::out_of_range("jobs", 0, ">= 1"));
    }
    super::store::refuse_packed(&plan.dir, "run")?;
    if plan.design.is_some() {
        return run_design(plan, opt);
    }
    if plan.decision.is_none() {
        return run_pass(plan, opt, None);
    }
    let mut total = Outcome::default();
    loop {
        let (_, want) = super::looks::wanted(plan, &super::looks::read(plan)?)?;
        let out = run_pass(plan, opt, Some(&want))?;
        let progressed = !out.finished.is_empty();
        total.finished.extend(out.finished);
        total.failed.extend(out.failed);
        total.skipped = out.skipped;
        let taken = super::looks::take_ready(plan)?;
        for l in &taken {
            eprintln!("{}", look_summary(l));
        }
        if taken.is_empty() && !progressed {
            break;
        }
    }
    total.finished.sort_unstable();
    total.failed.sort_unstable();
    Ok(total)
}

/// One pass over the runs: those not finished (and, for a decision grid, wanted now).
fn run_pass(plan: &Plan, opt: &RunOptions, wanted: Option<&[bool]>) -> Result<Outcome> {
    if let Some(only) = &opt.only
        && let Some(&bad) = only.iter().find(|&&i| i >= plan.runs.len())
    {
        return Err(Error::out_of_range(
            "--only",
            bad,
            &format!("[0, {}]", plan.runs.len() - 1),
        ));
    }
    let mut queue = std::collections::VecDeque::new();
    let mut out = Outcome::default();
    for r in &plan.runs {
        if opt.only.as_ref().is_some_and(|o| !o.contains(&r.index)) {
            continue;
        }
        if wanted.is_some_and(|w| !w[r.index]) {
            continue;
        }
        match state(&plan.run_dir(r)) {
            State::Done | State::Running { .. } => out.skipped.push(r.index),
            State::Failed { .. } if !opt.retry_failed => out.skipped.push(r.index),
            _ => queue.push_back(r),
        }
    }
    let tty = !opt.plain && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let group = tty.then(indicatif::MultiProgress::new);
    let queue = Mutex::new(queue);
    let result = Mutex::new((out, None::<Error>));
    std::thread::scope(|s| {
        for _ in 0..opt.jobs.max(1) {
            s.spawn(|| {
                loop {
                    let Some(r) = queue.lock().unwrap().pop_front() else {
                        break;
                    };
                    let label = format!("run {}", r.index);
                    let rep = match &group {
                        Some(g) => Reporter::in_group(&label, g),
                        None => Reporter::plain(&label),
                    };
                    let res = run_one(plan, r, opt, &rep);
                    let mut g = result.lock().unwrap();
                    match res {
                        Ok(Some(true)) => g.0.finished.push(r.index),
                        Ok(Some(false)) => g.0.failed.push(r.index),
                        Ok(None) => g.0.skipped.push(r.index),
                        // Only the sweep's own bookkeeping fails here (a marker that cannot be
                        // written): stop taking runs.
                        Err(e) => {
                            g.1.get_or_insert(e);
                            queue.lock().unwrap().clear();
                        }
                    }
                }
            });
        }
    });
    let (mut out, err) = result.into_inner().unwrap();
    if let Some(e) = err {
        return Err(e);
    }
    out.finished.sort_unstable();
    out.failed.sort_unstable();
    out.skipped.sort_unstable();
    Ok(out)
}

/// One line of `psoc sweep status`.
#[derive(Debug, Clone, Serialize)]
pub struct RunStatus {
    pub index: usize,
    pub folder: String,
    #[serde(flatten)]
    pub state: State,
    pub epochs_done: usize,
    pub epochs: usize,
    /// Decision grids: whether a look wants the run (by now or earlier); a pending run that
    /// is not wanted waits for a later look, or is not needed since its setting is decided.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wanted: Option<bool>,
}

/// A design grid, look by look ([`super::decide`]), as [`run`] does a decision grid.
fn run_design(plan: &Plan, opt: &RunOptions) -> Result<Outcome> {
    let mut total = Outcome::default();
    loop {
        let (_, want) = super::decide::wanted(plan, &super::decide::read(plan)?)?;
        let out = run_pass(plan, opt, Some(&want))?;
        let progressed = !out.finished.is_empty();
        total.finished.extend(out.finished);
        total.failed.extend(out.failed);
        total.skipped = out.skipped;
        let taken = super::decide::take_ready(plan)?;
        for l in &taken {
            eprintln!("{}", super::decide::summary(l));
        }
        if taken.is_empty() && !progressed {
            break;
        }
    }
    total.finished.sort_unstable();
    total.failed.sort_unstable();
    Ok(total)
}

/// The state of every run of `plan`.
pub fn status(plan: &Plan) -> Result<Vec<RunStatus>> {
    let wanted = match (&plan.decision, &plan.design) {
        (_, Some(_)) => Some(super::decide::wanted(plan, &super::decide::read(plan)?)?.1),
        (None, None) => None,
        (Some(_), None) => Some(super::looks::wanted(plan, &super::looks::read(plan)?)?.1),
    };
    Ok(plan
        .runs
        .iter()
        .map(|r| {
            let dir = plan.run_dir(r);
            RunStatus {
                index: r.index,
                folder: r.folder.clone(),
                state: state(&dir),
                epochs_done: epochs_done(&dir),
                epochs: r.config.epochs,
                wanted: wanted.as_ref().map(|w| w[r.index]),
            }
        })
        .collect())
}

impl Outcome {
    /// The line `psoc sweep run` prints on the grid in `dir`, and an error naming the runs that
    /// failed (their errors are in their folders).
    pub fn summary(&self, dir: &std::path::Path) -> (String, Result<()>) {
        let line = format!(
            "{}: {} finished, {} failed, {} skipped (done, failed before, or running elsewhere)",
            dir.display(),
            self.finished.len(),
            self.failed.len(),
            self.skipped.len()
        );
        let res = match self.failed.is_empty() {
            true => Ok(()),
            false => Err(Error::internal(format!(
                "runs {:?} failed; their errors are in their failed.json (`psoc sweep status {}`)",
                self.failed,
                dir.display()
            ))),
        };
        (line, res)
    }
}

/// What `psoc sweep status` prints of `plan`: every run's state and epochs with the totals, as
/// a table (and a decision or design grid's looks) or as JSON.
pub fn status_text(plan: &Plan, json: bool) -> Result<String> {
    let st = status(plan)?;
    let count = |name: &str| st.iter().filter(|s| s.state.name() == name).count();
    let ed: usize = st.iter().map(|s| s.epochs_done).sum();
    let et: usize = st.iter().map(|s| s.epochs).sum();
    if json {
        let v = json!({
            "sweep": plan.name,
            "runs": st,
            "totals": { "runs": st.len(), "pending": count("pending"), "running": count("running"),
                        "done": count("done"), "failed": count("failed"), "epochs_done": ed, "epochs": et },
        });
        return Ok(crate::report::pretty_json(&v)? + "\n");
    }
    let rows: Vec<Vec<String>> = st
        .iter()
        .map(|s| {
            let note = match &s.state {
                State::Failed { error } => error.lines().next().unwrap_or("").to_string(),
                State::Running { host, pid } => format!("{host}, pid {pid}"),
                State::Pending if s.wanted == Some(false) => {
                    "not wanted yet (a later look) or not needed (its setting is decided)".into()
                }
                _ => String::new(),
            };
            let epochs = format!("{}/{}", s.epochs_done, s.epochs);
            vec![
                s.index.to_string(),
                s.folder.clone(),
                s.state.name().to_string(),
                epochs,
                note,
            ]
        })
        .collect();
    let mut text = crate::report::render_table(&["index", "folder", "state", "epochs", "note"], &rows);
    text += &format!(
        "{} runs: {} done, {} running, {} pending, {} failed; {ed} of {et} epochs done\n",
        st.len(),
        count("done"),
        count("running"),
        count("pending"),
        count("failed")
    );
    if plan.decision.is_some() {
        text += &super::looks::summary(plan)?;
    }
    if plan.design.is_some() {
        text += &super::decide::status_text(plan)?;
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::super::looks::{Look, Tested, Verdict};
    use super::look_summary;

    /// The line on a look counts each verdict apart, so a last look that closes every
    /// comparison as inconclusive does not read as if it had decided them.
    #[test]
    fn look_summary_counts_each_verdict() {
        let t = |decided| Tested {
            setting: "a=1".into(),
            n: 30,
            n_control: 30,
            fraction: 1.0,
            mean: 1.0,
            control_mean: 1.0,
            diff: 0.0,
            se: 1.0,
            df: 58.0,
            p_superiority: 1.0,
            p_equivalence: 1.0,
            decided,
        };
        let l = Look {
            look: 2,
            n: 30,
            tested: vec![
                t(Some(Verdict::Inconclusive)),
                t(Some(Verdict::Inconclusive)),
                t(Some(Verdict::Worse)),
                t(None),
            ],
        };
        assert_eq!(
            look_summary(&l),
            "look 2 taken (30 seeds per setting): 3 of 4 open comparisons closed (0 better, 1 worse, 0 equivalent, 2 inconclusive)"
        );
    }
}
