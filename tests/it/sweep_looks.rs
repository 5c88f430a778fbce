//! A grid with a `decision`: seeds taken look by look, each look recorded in looks.json, a
//! decided comparison taking no more seeds, the record re-made identically, an edited record
//! refused; and end to end on Pendulum-v1 (no MuJoCo), `sweep run` running exactly the runs
//! the looks want and `sweep report` writing the decision table.

use crate::common;

use crate::common::{ok, psoc};
use psoc::sweep::exec::{self, DONE_FILE};
use psoc::sweep::looks::{self, Verdict};
use psoc::sweep::plan;
use std::path::Path;

/// keep ∈ {0.8, 0.9, 1.0}, control keep 1, seeds 101… with n0 = 3, step 2, n_max = 5.
fn grid(dir: &Path, epochs: usize, extra_base: &str) -> std::path::PathBuf {
    let g = format!(
        r#"{{ "format": "psoc-sweep/1", "name": "looks",
  "base": {{ "algo": "ddpg", "env": "Pendulum-v1", "epochs": {epochs}, "dropout_at": "input"{extra_base},
            "ddpg": {{ "epoch_length": 200, "min_pool_size": 200 }},
            "evaluation": {{ "every": 1, "episodes": 1 }} }},
  "axes": {{ "keep": [0.8, 0.9, 1.0] }},
  "decision": {{ "metric": "auc", "control": {{ "keep": 1.0 }}, "delta": 50,
                 "seeds": {{ "first": 101, "n0": 3, "step": 2, "n_max": 5, "spending": "obrien-fleming" }} }} }}"#
    );
    let p = dir.join("grid.json");
    std::fs::write(&p, g).unwrap();
    p
}

/// Mark run `r` finished with a constant evaluated return `v` in each of its epochs.
fn fake_done(dir: &Path, v: f64, epochs: usize) {
    let mut s = "Epoch,AverageReturn\n".to_string();
    for e in 0..epochs {
        s += &format!("{e},{v}\n");
    }
    std::fs::write(dir.join("progress.csv"), s).unwrap();
    std::fs::write(dir.join(DONE_FILE), "{}").unwrap();
}

#[test]
fn looks_take_seeds_until_decided_and_the_record_is_checked() {
    let t = tempfile::tempdir().unwrap();
    let g = grid(t.path(), 2, "");
    let sw = t.path().join("sw");
    plan::plan(&g, &sw).unwrap();
    let p = plan::load(&sw).unwrap();
    assert_eq!(p.runs.len(), 15);
    let l = looks::read(&p).unwrap();
    let (next, want) = looks::wanted(&p, &l).unwrap();
    assert_eq!(next, Some(0));
    // Look 0 wants seed ranks 0-2 of each of the three settings (runs 0-2, 5-7, 10-12).
    let wanted: Vec<usize> = (0..15).filter(|&i| want[i]).collect();
    assert_eq!(wanted, vec![0, 1, 2, 5, 6, 7, 10, 11, 12]);
    // keep 0.8 far below the control (decided worse at look 0); keep 0.9 noisy around it.
    let score = |i: usize| -> f64 {
        let r = i % 5;
        match i / 5 {
            0 => -1000.0 - r as f64,
            1 => [-20.0, 60.0, -70.0, 55.0, -30.0][r],
            _ => [0.5, -0.5, 0.0, 1.0, -1.0][r],
        }
    };
    for &i in &wanted[..8] {
        fake_done(&p.run_dir(&p.runs[i]), score(i), 2);
    }
    // Not every wanted run is done: no look yet.
    assert!(looks::take_ready(&p).unwrap().is_empty());
    fake_done(&p.run_dir(&p.runs[12]), score(12), 2);
    let taken = looks::take_ready(&p).unwrap();
    assert_eq!(taken.len(), 1);
    let l0 = &taken[0];
    assert_eq!((l0.look, l0.n, l0.tested.len()), (0, 3, 2));
    assert_eq!(l0.tested[0].decided, Some(Verdict::Worse), "{l0:?}");
    assert_eq!(l0.tested[1].decided, None, "{l0:?}");
    // Look 1 wants ranks 3-4 of keep 0.9 and of the control, none of keep 0.8.
    let l = looks::read(&p).unwrap();
    let (next, want) = looks::wanted(&p, &l).unwrap();
    assert_eq!(next, Some(1));
    let more: Vec<usize> = (0..15).filter(|&i| want[i] && !wanted.contains(&i)).collect();
    assert_eq!(more, vec![8, 9, 13, 14]);
    // Taking looks again with nothing new changes nothing.
    let before = std::fs::read(sw.join(looks::LOOKS_FILE)).unwrap();
    assert!(looks::take_ready(&p).unwrap().is_empty());
    assert_eq!(before, std::fs::read(sw.join(looks::LOOKS_FILE)).unwrap());
    for &i in &more {
        fake_done(&p.run_dir(&p.runs[i]), score(i), 2);
    }
    let taken = looks::take_ready(&p).unwrap();
    assert_eq!(taken.len(), 1);
    // The last look: keep 0.9 ends decided or inconclusive, never open.
    assert!(taken[0].tested[0].decided.is_some());
    let l = looks::read(&p).unwrap();
    assert_eq!(looks::wanted(&p, &l).unwrap().0, None);
    // The report gives a comparison decided at look 0 that look's test — its three seeds
    // against the control's first three — not the control's five seeds of the later look.
    let (settings, control) = psoc::study::report::plan_settings(&p, &[("keep".into(), "1".into())]).unwrap();
    let design = p.decision.clone().unwrap();
    let d = psoc::study::verdicts::decide(&p, &settings, control.unwrap(), &design, 200, 1).unwrap();
    let row = d.rows.iter().find(|r| r.setting == "keep=0.8").unwrap();
    let c = row.vs_control.as_ref().unwrap();
    assert_eq!((c.look, c.n_decided), (Some(0), 3));
    assert_eq!(c.p_superiority, l0.tested[0].p_superiority, "{c:?}");
    assert_eq!(c.diff, l0.tested[0].diff);
    // The record is a function of the runs: deleting it and taking the looks again gives it
    // back byte for byte.
    let full = std::fs::read(sw.join(looks::LOOKS_FILE)).unwrap();
    std::fs::remove_file(sw.join(looks::LOOKS_FILE)).unwrap();
    assert_eq!(looks::take_ready(&p).unwrap().len(), 2);
    assert_eq!(full, std::fs::read(sw.join(looks::LOOKS_FILE)).unwrap());
    // A record of another grid is refused, naming the file and the field.
    let text = String::from_utf8(full).unwrap().replacen(&p.grid_sha256, "00", 1);
    std::fs::write(sw.join(looks::LOOKS_FILE), text).unwrap();
    let e = looks::read(&p).unwrap_err();
    assert!(
        e.message.contains("looks.json") && e.message.contains("grid_sha256"),
        "{e}"
    );
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn sweep_run_runs_what_the_looks_want_and_report_decides() {
    let t = tempfile::tempdir().unwrap();
    grid(t.path(), 2, "");
    ok(&psoc(&["sweep", "plan", "grid.json", "--out", "sw"], t.path()));
    ok(&psoc(&["sweep", "run", "sw", "--jobs", "2", "--plain"], t.path()));
    let sw = t.path().join("sw");
    let p = plan::load(&sw).unwrap();
    let l = looks::read(&p).unwrap();
    assert!(!l.looks.is_empty());
    let (next, want) = looks::wanted(&p, &l).unwrap();
    assert_eq!(
        next, None,
        "sweep run stops only when every comparison is decided or n_max is reached"
    );
    for (i, st) in exec::status(&p).unwrap().iter().enumerate() {
        let done = st.state == exec::State::Done;
        assert_eq!(done, want[i], "run {i}: done {done}, wanted {}", want[i]);
    }
    // The same again changes nothing (every wanted run is done, every look taken).
    let before = std::fs::read(sw.join(looks::LOOKS_FILE)).unwrap();
    ok(&psoc(&["sweep", "run", "sw", "--plain"], t.path()));
    assert_eq!(before, std::fs::read(sw.join(looks::LOOKS_FILE)).unwrap());
    let s = ok(&psoc(&["sweep", "status", "sw"], t.path()));
    assert!(s.contains("looks:") && s.contains("keep=0.8"), "{s}");
    let s = ok(&psoc(
        &["sweep", "report", "sw", "--bootstrap-reps", "2000"],
        t.path(),
    ));
    assert!(s.contains("Primary metric `auc`") && s.contains("verdict"), "{s}");
    let csv = std::fs::read_to_string(sw.join("report/decision.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("p_equivalence"), "{csv}");
    // Three settings × two metrics: with two epochs, final:10 averages every evaluation, as
    // auc does, so the two are one metric here, shown once under both names.
    assert_eq!(csv.lines().count(), 1 + 6, "{csv}");
    assert!(s.contains("auc (= final:10 here)"), "{s}");
    let s = ok(&psoc(&["sweep", "power", "sw"], t.path()));
    assert!(s.contains("n equivalent"), "{s}");
}

#[test]
fn bad_decision_input_exits_2_naming_the_field() {
    let t = tempfile::tempdir().unwrap();
    grid(t.path(), 2, "");
    let text = std::fs::read_to_string(t.path().join("grid.json")).unwrap();
    for (from, to, want) in [
        (r#""delta": 50"#, r#""delta": 0"#, "decision.delta"),
        (r#""n_max": 5"#, r#""n_max": 2"#, "decision.seeds.n_max"),
        (r#""obrien-fleming""#, r#""haybittle-peto""#, "haybittle-peto"),
        (r#""metric": "auc", "#, "", "metric"),
    ] {
        std::fs::write(t.path().join("bad.json"), text.replace(from, to)).unwrap();
        let o = psoc(&["sweep", "plan", "bad.json", "--out", "bad"], t.path());
        common::bad(&o, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(want) && err.contains("bad.json"),
            "`{want}` not in: {err}"
        );
        assert!(!t.path().join("bad").exists(), "no folder on bad input");
    }
}
