//! The circuit characterisation against ngspice and the SKY130 models: one short point re-run (ss corner)
//! against the recorded characterisation (`docs/validation/circuit/sky130-ss.json`), and bad
//! input refused with exit 2 and no hardware file.
//!
//! Needs ngspice (Debian `ngspice`) and the SKY130 models (`python3 scripts/setup-sky130.py`,
//! which `make test` runs). Where either is missing the tests skip with a message, unless the
//! environment sets `PSOC_REQUIRE_TOOLS=1` (as `.ci/run` does): then their absence fails.

use crate::common::{ROOT, psoc_cmd};
use psoc::circuit::characterize::Plan;
use psoc::circuit::record::Characterization;
use std::path::{Path, PathBuf};

fn models() -> PathBuf {
    Path::new(ROOT).join(psoc::circuit::process::DEFAULT_TREE)
}

/// True when ngspice and the models are there; false (skip) when not and not required; a
/// failure when not and `PSOC_REQUIRE_TOOLS=1`.
fn tools_present(test: &str) -> bool {
    let ng = psoc::circuit::ngspice::Ngspice::locate();
    let lib = psoc::circuit::process::library_in(&models());
    let missing: Vec<String> = [ng.err(), lib.err()]
        .into_iter()
        .flatten()
        .map(|e| e.message)
        .collect();
    if missing.is_empty() {
        return true;
    }
    if std::env::var("PSOC_REQUIRE_TOOLS").is_ok_and(|v| v == "1") {
        panic!("{test}: PSOC_REQUIRE_TOOLS=1 but {}", missing.join("; "));
    }
    eprintln!("{test}: skipped: {}", missing.join("; "));
    false
}

/// The committed evidence of the ss corner (docs/PERFORMANCE.md, "Circuit characterisation").
const RECORDED: &str = "docs/validation/circuit/sky130-ss.json";

fn recorded() -> Characterization {
    Characterization::load(&Path::new(ROOT).join(RECORDED)).unwrap()
}

/// The first `n` bits of a recorded case.
fn prefix_bits(hex: &str, n: usize) -> Vec<u8> {
    hex.chars()
        .flat_map(|c| {
            let v = c.to_digit(16).unwrap();
            (0..4).map(move |i| ((v >> (3 - i)) & 1) as u8)
        })
        .take(n)
        .collect()
}

/// One supply (0.6 V, near threshold), the first 200 samples of each input, re-run with the
/// recorded plan's seed and settings in one static and two noise benches: the sampled output
/// bits equal the recorded ones (the noise is psoc's own seeded waveform, so the same seed
/// gives the same circuit input; the circuit's response near Vdd/2 at a sampling instant could
/// move with the time steps that the other copies of the recorded benches imposed, so at most
/// one bit in 200 may differ), V_M within 0.5 mV, the delay and the switching energy within 2 %.
#[test]
fn one_point_rerun_agrees_with_the_recorded_characterisation() {
    if !tools_present("one_point_rerun_agrees_with_the_recorded_characterisation") {
        return;
    }
    let rec = recorded();
    let vdd = 0.6;
    let want = rec.point(vdd).expect("the recorded characterisation has 0.6 V");
    let mut plan: Plan = rec.plan.clone();
    plan.supplies_v = vec![vdd];
    plan.samples = 200;
    let work = std::env::temp_dir().join(format!("psoc-test-circuit-{}", std::process::id()));
    let started = std::time::Instant::now();
    let ng = psoc::circuit::ngspice::Ngspice::locate().unwrap();
    let lib = psoc::circuit::process::library_in(&models()).unwrap();
    let got = plan.run(&ng, &lib, &work, 2).unwrap();
    let _ = std::fs::remove_dir_all(&work);
    let p = &got.points[0];
    assert!(
        (p.switching_threshold_v - want.switching_threshold_v).abs() < 5e-4,
        "{p:?}"
    );
    assert!(
        (p.delay_s / want.delay_s - 1.0).abs() < 0.02,
        "{} vs {}",
        p.delay_s,
        want.delay_s
    );
    let e = p.switching_energy_j / want.switching_energy_j - 1.0;
    assert!(
        e.abs() < 0.02,
        "{} vs {}",
        p.switching_energy_j,
        want.switching_energy_j
    );
    for (g, w) in p.inputs.iter().zip(&want.inputs) {
        assert_eq!(g.input_bit, w.input_bit);
        let a = prefix_bits(&g.bits_hex, 200);
        let b = prefix_bits(&w.bits_hex, 200);
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert!(differ <= 1, "input {}: {differ} of 200 bits differ", g.input_bit);
    }
    eprintln!("one point re-run in {:.1} s", started.elapsed().as_secs_f64());
}

/// Bad input: exit 2, a message naming what and where, and no hardware file.
#[test]
fn bad_input_is_refused_with_exit_2_and_no_hardware_file() {
    let dir = std::env::temp_dir().join(format!("psoc-test-circuit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let hw = dir.join("out.json");
    let ev = dir.join("ev.json");
    let run = |extra: &[&str], env: Option<(&str, &str)>| {
        let mut c = psoc_cmd();
        c.current_dir(ROOT).args(["hw", "characterize", "--samples", "5"]);
        // A repeated --supplies adds to the list, so the default is given only when the case
        // brings none of its own.
        if !extra.contains(&"--supplies") {
            c.args(["--supplies", "0.6,0.8,1.0,1.8"]);
        }
        c.args([
            "--hw-out",
            hw.to_str().unwrap(),
            "--evidence",
            ev.to_str().unwrap(),
        ]);
        c.args(extra);
        if let Some((k, v)) = env {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        assert!(!hw.exists() && !ev.exists(), "{extra:?}: a file was written");
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (code, err) = run(&["--corner", "typical"], None);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--corner") && err.contains("typical") && err.contains("tt, ss, ff"),
        "{err}"
    );
    let (code, err) = run(&["--supplies", "0.6,2.5"], None);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--supplies") && err.contains("2.5") && err.contains("1.95"),
        "{err}"
    );
    let (code, err) = run(&["--models", "/nonexistent/sky130"], None);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("/nonexistent/sky130/sky130_fd_pr") && err.contains("setup-sky130"),
        "{err}"
    );
    // A model tree whose library ngspice cannot read: a netlist it rejects.
    let fake = dir.join("fake");
    let lib = fake.join(psoc::circuit::process::LIBRARY_RELATIVE);
    std::fs::create_dir_all(lib.parent().unwrap()).unwrap();
    std::fs::write(
        &lib,
        "* not the SKY130 library\n.lib tt\n.model broken nmos level=banana\n.endl tt\n",
    )
    .unwrap();
    if tools_present("bad_input_is_refused_with_exit_2_and_no_hardware_file") {
        let (code, err) = run(&["--models", fake.to_str().unwrap()], None);
        assert_eq!(code, Some(2), "{err}");
        assert!(
            err.contains("ngspice rejected") && err.contains("bench.sp") && err.contains("ngspice.log"),
            "{err}"
        );
    }
    let (code, err) = run(&[], Some(("PSOC_NGSPICE", "/nonexistent/ngspice")));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/nonexistent/ngspice"), "{err}");
    // What a hardware file needs is refused before any simulation: too few supplies for the
    // fits, a template without PCMOS switches (with ngspice missing, so a simulation would fail
    // with another message).
    let no_ng = Some(("PSOC_NGSPICE", "/nonexistent/ngspice"));
    let (code, err) = run(&["--supplies", "0.6,0.8,1.8"], no_ng);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--supplies") && err.contains("3 given") && err.contains("at least 4"),
        "{err}"
    );
    let (code, err) = run(&["--template", "hw-models/cmos-lfsr.json"], no_ng);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--template") && err.contains("cmos-lfsr.json") && err.contains("not a PCMOS"),
        "{err}"
    );
    // A target p beyond the circuit's reach, from the recorded characterisation: the range is
    // named and no hardware file is written.
    let o = psoc_cmd()
        .current_dir(ROOT)
        .args([
            "hw",
            "characterize",
            "--from-evidence",
            RECORDED,
            "--target-p",
            "0.99999",
        ])
        .args(["--hw-out", hw.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--target-p") && err.contains("0.99999") && err.contains("valid:"),
        "{err}"
    );
    assert!(!hw.exists(), "a hardware file was written for an unreachable p");
    let _ = std::fs::remove_dir_all(&dir);
}
