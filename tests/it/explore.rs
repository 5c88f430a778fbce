//! `psoc explore` end to end on a short DDPG run of the built-in Pendulum-v1 (no MuJoCo):
//! correlated switches show in the lag-1 autocorrelation of the action perturbation and the
//! swap test rejects; a second ideal stream is not told from the reference; the same seed
//! gives the same bytes; bad input exits with code 2 and names what is wrong.
//!
//! The run: DDPG, actor (32, 32), keep 0.8 at `hidden1`, seed 1, 3 epochs of 1,000 steps
//! (updates from step 500). Dropout at `hidden1` puts 32 mask bits in each step, one whole word
//! of the 32-lane PCMOS array: unit j always reads lane j, and consecutive steps read
//! consecutive evaluations of it, so a lane's AR(1) correlation reaches the lag-1
//! autocorrelation of Δa directly. (At the input, Pendulum's 3 bits a step would put a lane's
//! next evaluation 10–11 steps later: `explore::lanes::lane_sharing`.)

use crate::common::{bad, ok, psoc_in_root};
use psoc::train::{self, Reporter, TrainConfig};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The trained run, made once for all tests of this file.
fn run_dir() -> &'static Path {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, p) = DIR.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let run = d.path().join("run");
        let cfg = TrainConfig::resolve(
            None,
            &[
                ("algo", json!("ddpg")),
                ("env", json!("Pendulum-v1")),
                ("seed", json!(1)),
                ("epochs", json!(3)),
                ("keep", json!(0.8)),
                ("dropout_at", json!("hidden1")),
                ("host", json!("float")),
                ("ddpg.min_pool_size", json!(500)),
                ("ddpg.eval_samples", json!(200)),
            ],
        )
        .unwrap();
        train::start(&cfg, &run, &Reporter::quiet()).unwrap();
        (d, run)
    });
    p
}

fn json_of(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

const CORR: &str = "hw:tests/data/hw/sa1100-corr-2mhz.json";

#[test]
fn correlated_switches_show_at_lag_one_and_a_second_ideal_stream_does_not() {
    // Seed 1, N = 10,000 steps (50 episodes of 200), B = 499 swaps, α = 0.05 per family.
    let out = tempfile::tempdir().unwrap();
    let o = out.path().to_str().unwrap();
    let run = run_dir().to_str().unwrap();
    let table = ok(&psoc_in_root(&[
        "explore",
        run,
        "--masks",
        CORR,
        "--masks",
        "ideal",
        "--steps",
        "10000",
        "--permutations",
        "499",
        "--seed",
        "1",
        "--out",
        o,
        "--quiet",
    ]));
    assert!(
        table.contains("| source |") && table.contains("sa1100-corr-2mhz"),
        "{table}"
    );
    let ex = json_of(&out.path().join("explore.json"));
    assert_eq!(ex["path"]["steps"], 10000);
    assert_eq!(ex["run"]["mask_bits_per_step"], 32);
    let ideal_r1 = ex["ideal"]["dims"][0]["acf"][0].as_f64().unwrap();
    let corr = &ex["sources"][0];
    let r1 = corr["dims"][0]["acf"][0].as_f64().unwrap();
    let c = &corr["comparison"];
    let null_sd = c["dims"][0]["acf_null_sd"][0].as_f64().unwrap();
    assert!(
        r1 - ideal_r1 > 0.1 && r1 - ideal_r1 > 10.0 * null_sd,
        "lag-1 autocorrelation {r1} against ideal {ideal_r1} (null sd {null_sd})"
    );
    assert_eq!(c["dims"][0]["acf_differs"][0], true, "{c}");
    assert_eq!(c["acf_differs"], true);
    assert_eq!(
        (c["permutations"].as_u64(), c["steps"].as_u64()),
        (Some(499), Some(10000))
    );
    // The masks' own noise (source against its twin): lag-1 autocorrelation like a slow
    // process, rejected; the lane geometry says why: every unit reads its own lane one
    // evaluation later.
    let t = &corr["temporal"];
    let m1 = t["acf"][0][0].as_f64().unwrap();
    assert!(m1 > 0.3, "mask-noise lag-1 autocorrelation {m1}");
    assert_eq!(t["differs"][0][0], true, "{t}");
    assert_eq!(corr["lane_sharing"][0]["lag"], 1);
    assert_eq!(corr["lane_sharing"][0]["unit_pairs"], 32);
    // The second ideal stream: same law, so neither family rejects (this seed, this N).
    let c0 = &ex["sources"][1]["comparison"];
    assert_eq!(c0["acf_differs"], false, "{c0}");
    assert_eq!(c0["var_differs"], false, "{c0}");
    let t0 = &ex["sources"][1]["temporal"];
    assert_eq!(t0["any_differs"], false, "{t0}");
    assert!(t0["acf"][0][0].as_f64().unwrap().abs() < 0.05);
    // Files: the Markdown report and the CSV with one row per source and dimension (+ 2 OU).
    let md = std::fs::read_to_string(out.path().join("explore.md")).unwrap();
    assert!(md.contains("paired swap test") && md.contains("B = 499"), "{md}");
    let csv = std::fs::read_to_string(out.path().join("explore.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 + 2);
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains("delta_a_var_action_units_sq")
    );
}

#[test]
fn same_seed_gives_the_same_bytes() {
    let run = run_dir().to_str().unwrap();
    let dirs: Vec<_> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    for (d, seed) in dirs.iter().zip(["7", "7", "8"]) {
        ok(&psoc_in_root(&[
            "explore",
            run,
            "--masks",
            CORR,
            "--steps",
            "2000",
            "--permutations",
            "99",
            "--seed",
            seed,
            "--out",
            d.path().to_str().unwrap(),
            "--quiet",
        ]));
    }
    for f in ["explore.md", "explore.csv", "explore.json"] {
        let a = std::fs::read(dirs[0].path().join(f)).unwrap();
        assert_eq!(
            a,
            std::fs::read(dirs[1].path().join(f)).unwrap(),
            "{f} differs for one seed"
        );
        assert_ne!(
            a,
            std::fs::read(dirs[2].path().join(f)).unwrap(),
            "{f} ignores the seed"
        );
    }
}

/// A copy of the run with its files edited by `edit(config settings, policy)`.
fn edited_run(edit: impl Fn(&mut Value, &mut Value)) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    let mut cfg = json_of(&run_dir().join("config.json"));
    let mut pol = json_of(&run_dir().join("policy.json"));
    edit(&mut cfg["settings"], &mut pol);
    std::fs::write(d.path().join("config.json"), cfg.to_string()).unwrap();
    std::fs::write(d.path().join("policy.json"), pol.to_string()).unwrap();
    d
}

#[test]
fn bad_input_is_refused_with_exit_code_2() {
    let run = run_dir().to_str().unwrap();
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("x");
    let o = o.to_str().unwrap();
    // No policy.json.
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(run_dir().join("config.json"), d.path().join("config.json")).unwrap();
    bad(
        &psoc_in_root(&[
            "explore",
            d.path().to_str().unwrap(),
            "--masks",
            "ideal",
            "--out",
            o,
        ]),
        &["policy.json", "cannot read"],
    );
    // A mask spec that does not load: a missing file, a malformed spec.
    bad(
        &psoc_in_root(&["explore", run, "--masks", "hw:no/such/arch.json", "--out", o]),
        &["no/such/arch.json"],
    );
    bad(
        &psoc_in_root(&[
            "explore", run, "--masks", "ideal", "--masks", "hardware", "--out", o,
        ]),
        &["hardware", "ideal, hw:FILE, trace:FILE"],
    );
    // A keep probability the PCMOS array cannot make (p ≤ ½).
    let low = edited_run(|c, p| {
        c["keep"] = json!(0.4);
        p["dropout"]["keep"] = json!(0.4);
    });
    bad(
        &psoc_in_root(&[
            "explore",
            low.path().to_str().unwrap(),
            "--masks",
            "hw:hw-models/pcmos-sa1100.json",
            "--out",
            o,
        ]),
        &["keep 0.4", "pcmos-sa1100"],
    );
    // A policy.json that does not match its config.json.
    let other = edited_run(|_, p| p["dropout"]["keep"] = json!(0.5));
    bad(
        &psoc_in_root(&[
            "explore",
            other.path().to_str().unwrap(),
            "--masks",
            "ideal",
            "--out",
            o,
        ]),
        &["policy.json", "dropout"],
    );
    // A run without dropout has no masks to measure.
    let none = edited_run(|c, _| c["keep"] = json!(1.0));
    bad(
        &psoc_in_root(&[
            "explore",
            none.path().to_str().unwrap(),
            "--masks",
            "ideal",
            "--out",
            o,
        ]),
        &["config.json", "keep", "no dropout"],
    );
    // N = 0 and N absurdly large; B out of range.
    bad(
        &psoc_in_root(&["explore", run, "--masks", "ideal", "--steps", "0", "--out", o]),
        &["--steps", "0", "[100, 1000000]"],
    );
    bad(
        &psoc_in_root(&[
            "explore",
            run,
            "--masks",
            "ideal",
            "--steps",
            "1000000000000",
            "--out",
            o,
        ]),
        &["--steps", "1000000000000"],
    );
    bad(
        &psoc_in_root(&[
            "explore",
            run,
            "--masks",
            "ideal",
            "--permutations",
            "5",
            "--out",
            o,
        ]),
        &["--permutations"],
    );
    assert!(!Path::new(o).exists(), "nothing is written on bad input");
}
