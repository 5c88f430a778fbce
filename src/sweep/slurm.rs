//! A planned sweep as a Slurm job array (`psoc sweep slurm`): one array task per run not yet
//! done, each running `psoc sweep run DIR --only INDEX`, so a requeued or preempted task
//! resumes from its checkpoint and the results equal a local `sweep run`.

use super::plan::Plan;
use super::state::{State, state};
use crate::error::{Error, Result};
use crate::report::write_atomic;
use std::path::{Path, PathBuf};

/// Options of the job script.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// `HH:MM:SS` (or any time Slurm accepts: `D-HH:MM:SS`, `MM`).
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    /// At most this many tasks at once (`%K`).
    pub max_parallel: Option<u32>,
    /// Extra `#SBATCH` arguments, as given (`--mem=4G`).
    pub sbatch_args: Vec<String>,
}

/// Indices as Slurm's `--array` list: `0-3,5,7-9`.
fn array_list(idx: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && idx[j + 1] == idx[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            idx[i].to_string()
        } else {
            format!("{}-{}", idx[i], idx[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

fn check_time(t: &str) -> Result<()> {
    let ok = !t.is_empty()
        && t.chars().all(|c| c.is_ascii_digit() || c == ':' || c == '-')
        && t.split(['-', ':']).all(|p| !p.is_empty() && p.len() <= 3);
    if ok {
        Ok(())
    } else {
        Err(Error::in_field(
            "time",
            format!("`{t}` is not valid; valid: HH:MM:SS, D-HH:MM:SS or minutes"),
        ))
    }
}

fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-=:,+%@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Write `DIR/slurm/array.sbatch` for the runs of `plan` not yet done; `None` when every run
/// is done. `exe` is the psoc binary the tasks run.
pub fn write_script(plan: &Plan, opt: &SlurmOptions, exe: &Path) -> Result<Option<(PathBuf, Vec<usize>)>> {
    super::store::refuse_packed(&plan.dir, "run")?;
    if let Some(t) = &opt.time {
        check_time(t)?;
    }
    if opt.cpus_per_task == Some(0) {
        return Err(Error::out_of_range("cpus_per_task", 0, ">= 1"));
    }
    if opt.max_parallel == Some(0) {
        return Err(Error::out_of_range("max_parallel", 0, ">= 1"));
    }
    for a in &opt.sbatch_args {
        if !a.starts_with('-') || a.contains('\n') {
            return Err(Error::in_field(
                "sbatch_arg",
                format!("`{a}` is not valid; valid: one sbatch option such as --mem=4G"),
            ));
        }
    }
    // A decision grid: take the looks whose runs are done, then only the runs the next look
    // wants (submit again after the array, for the look after it).
    let wanted = match plan.decision {
        None if plan.design.is_some() => {
            super::decide::take_ready(plan)?;
            Some(super::decide::wanted(plan, &super::decide::read(plan)?)?.1)
        }
        None => None,
        Some(_) => {
            super::looks::take_ready(plan)?;
            Some(super::looks::wanted(plan, &super::looks::read(plan)?)?.1)
        }
    };
    let todo: Vec<usize> = plan
        .runs
        .iter()
        .filter(|r| state(&plan.run_dir(r)) != State::Done)
        .filter(|r| wanted.as_ref().is_none_or(|w| w[r.index]))
        .map(|r| r.index)
        .collect();
    if todo.is_empty() {
        return Ok(None);
    }
    let dir = &plan.dir;
    let logs = dir.join("slurm");
    let mut s = String::from("#!/bin/bash\n");
    s += &format!(
        "# psoc sweep `{}`: {} of {} runs not yet done.\n",
        plan.name,
        todo.len(),
        plan.runs.len()
    );
    s += "# Each task runs one run; a requeued task resumes it from its checkpoint.\n";
    let name = crate::report::safe_name(&plan.name, "");
    s += &format!("#SBATCH --job-name=psoc-{name}\n");
    let mut array = array_list(&todo);
    if let Some(k) = opt.max_parallel {
        array += &format!("%{k}");
    }
    s += &format!("#SBATCH --array={array}\n");
    s += &format!("#SBATCH --output={}/%A_%a.out\n", logs.display());
    s += "#SBATCH --requeue\n";
    s += &format!("#SBATCH --cpus-per-task={}\n", opt.cpus_per_task.unwrap_or(1));
    if let Some(p) = &opt.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &opt.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    for a in &opt.sbatch_args {
        s += &format!("#SBATCH {a}\n");
    }
    s += "set -eu\n";
    s += &format!("cd {}\n", shell_quote(&plan.base_dir.display().to_string()));
    s += &format!(
        "exec {} sweep run {} --only \"$SLURM_ARRAY_TASK_ID\" --plain\n",
        shell_quote(&exe.display().to_string()),
        shell_quote(&dir.display().to_string())
    );
    let path = logs.join("array.sbatch");
    write_atomic(&path, s.as_bytes())?;
    Ok(Some((path, todo)))
}

/// `psoc sweep slurm` on the grid in `dir` (its `plan`): the script written, and with
/// `submit` handed to sbatch; returns the lines to print (the script, its tasks, the job id).
pub fn prepare(dir: &Path, plan: &Plan, opt: &SlurmOptions, exe: &Path, submit_it: bool) -> Result<String> {
    match write_script(plan, opt, exe)? {
        None => Ok(format!(
            "{}: every run is done; no job to submit\n",
            dir.display()
        )),
        Some((script, todo)) => {
            let mut s = format!("{}: {} tasks\n", script.display(), todo.len());
            if submit_it {
                s += &format!("{}\n", submit(&script)?);
            }
            Ok(s)
        }
    }
}

/// Submit the script with `sbatch --parsable`; the array job's id.
pub fn submit(script: &Path) -> Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| {
            Error::bad_input(format!(
                "sbatch: cannot run it ({e}); is Slurm installed and SLURM_CONF set?"
            ))
        })?;
    if !out.status.success() {
        return Err(Error::bad_input(format!(
            "sbatch {}: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let id = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .to_string();
    if id.is_empty() {
        return Err(Error::internal("sbatch printed no job id"));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_compress_ranges() {
        assert_eq!(array_list(&[0, 1, 2, 3, 5, 7, 8, 9]), "0-3,5,7-9");
        assert_eq!(array_list(&[4]), "4");
        assert!(check_time("01:30:00").is_ok() && check_time("2-00:00:00").is_ok());
        assert!(check_time("1h").is_err() && check_time("").is_err());
        assert_eq!(shell_quote("/a b/c"), "'/a b/c'");
    }
}
