//! EPP: eq. 4 (measured) against eq. 5 (predicted), and the `psoc epp` command.

use crate::common;
use crate::common::{ok, psoc_cmd, psoc_in_root};
use psoc::chip::ledger::Entry;
use psoc::epp::{self, Workload};
use psoc::hw::{HwModel, KeepP};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn hw_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("hw-models").join(name)
}

fn model_with(file: &str, patch: &[(&str, Value)]) -> HwModel {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(hw_path(file)).unwrap()).unwrap();
    for (path, val) in patch {
        let parts: Vec<&str> = path.split('.').collect();
        let mut cur = &mut v;
        for p in &parts[..parts.len() - 1] {
            cur = cur.get_mut(*p).unwrap();
        }
        cur[parts[parts.len() - 1]] = val.clone();
    }
    HwModel::from_json_str(&v.to_string(), file).unwrap()
}

/// An LFSR coprocessor that costs nothing and never delays the host: zero energies, zero bus
/// latency, and a clock so fast that a request's bits are ready long before it is made.
fn free_coprocessor() -> HwModel {
    model_with(
        "cmos-lfsr.json",
        &[
            ("mask_generator.clock_hz", json!(1e11)),
            ("mask_generator.fifo_write_energy_j", json!(0.0)),
            ("mask_generator.fifo_read_energy_j", json!(0.0)),
            ("mask_generator.leakage_power_w", json!(0.0)),
            ("mask_generator.lfsr.energy_per_step_j", json!(0.0)),
            ("mask_generator.lfsr.comparator_energy_j", json!(0.0)),
            ("bus.latency_cycles", json!(0)),
            ("bus.energy_per_transfer_j", json!(0.0)),
        ],
    )
}

#[test]
fn eq4_equals_eq5_when_the_coprocessor_is_free() {
    let m = free_coprocessor();
    for (r, b, h) in [
        (1000u64, 32u64, 2000u64),
        (10, 1, 1),
        (300, 100, 7),
        (50, 512, 100_000),
        (2000, 17, 64),
    ] {
        let w = Workload {
            requests: r,
            bits_per_request: b,
            host_cycles_per_request: h,
        };
        let res = epp::evaluate(&m, &w, None, 3).unwrap();
        let g4 = res.gamma_eq4.unwrap();
        let g5 = res.gamma_eq5.unwrap();
        assert!(
            (g4 - g5).abs() <= 1e-12 * g5,
            "R={r} B={b} H={h}: eq4 {g4} eq5 {g5}"
        );
        assert_eq!(res.ledger.get(Entry::HostStall).count, 0);
        assert_eq!(res.ledger.coproc_energy_j(), 0.0);
        assert!(g5 > 1.0);
    }
}

#[test]
fn eq5_reduces_to_one_plus_fc_squared_with_constant_cycle_energy() {
    // SA-1100 model: software RNG cycles cost the same as other cycles (1.36 nJ), c = 8.
    let m = HwModel::load(&hw_path("pcmos-sa1100.json")).unwrap();
    assert_eq!(m.host.software_rng.energy_per_cycle_j, m.host.energy_per_cycle_j);
    let c = m.host.software_rng.cycles_per_bit;
    for f in [1e-4, 0.016, 0.5, 1.0, 3.0] {
        let (g, t) = epp::predicted_gamma(&m.host, f);
        let want = (1.0 + f * c).powi(2);
        assert!((g.unwrap() - want).abs() <= 1e-12 * want);
        assert_eq!(t.flux, f);
    }
    // E_cycle,host = 0: eq. 5 is undefined, reported as absent.
    let z = model_with("pcmos-sa1100.json", &[("host.energy_per_cycle_j", json!(0.0))]);
    assert!(epp::predicted_gamma(&z.host, 0.1).0.is_none());
}

#[test]
fn real_coprocessors_fall_short_of_eq5() {
    // The coprocessor's energy and the bus latency make measured Γ lower than predicted.
    let w = Workload::default();
    for f in ["cmos-lfsr.json", "pcmos-sa1100.json", "pcmos-modern.json"] {
        let m = HwModel::load(&hw_path(f)).unwrap();
        let r = epp::evaluate(&m, &w, None, 1).unwrap();
        let (g4, g5) = (r.gamma_eq4.unwrap(), r.gamma_eq5.unwrap());
        assert!(g4 < g5, "{f}: eq4 {g4} eq5 {g5}");
        assert!(
            g4 > 1.0,
            "{f}: the coprocessor should still pay off at flux 0.016 ({g4})"
        );
        // The baseline ledger has no coprocessor entries; the architecture no software RNG.
        assert_eq!(r.baseline_ledger.coproc_energy_j(), 0.0);
        assert_eq!(r.ledger.get(Entry::HostSoftwareRng).count, 0);
        assert_eq!(r.stats.bits_consumed, w.requests * w.bits_per_request);
    }
    // The software architecture is its own baseline.
    let m = HwModel::load(&hw_path("software-baseline.json")).unwrap();
    let r = epp::evaluate(&m, &w, None, 1).unwrap();
    assert_eq!(r.gamma_eq4, Some(1.0));
    assert_eq!(r.gamma_eq5, Some(1.0));
}

#[test]
fn a_slow_coprocessor_stalls_and_loses_its_gain() {
    // One lane at 1 MHz gives 1/206 bit per host cycle; the workload needs 32 bits per 32
    // cycles (F = 1). The host stalls most of the time and Γ drops below 1.
    let m = model_with(
        "pcmos-sa1100.json",
        &[
            ("mask_generator.lanes", json!(1)),
            ("mask_generator.clock_hz", json!(1e6)),
        ],
    );
    let w = Workload {
        requests: 100,
        bits_per_request: 32,
        host_cycles_per_request: 32,
    };
    let r = epp::evaluate(&m, &w, None, 1).unwrap();
    assert!(r.ledger.stall_fraction() > 0.9, "{}", r.ledger.stall_fraction());
    assert!(r.gamma_eq4.unwrap() < 1.0);
    assert!(r.gamma_eq5.unwrap() > 10.0);
}

/// pcmos-sa1100-delay with its delay block removed: the same architecture at a fixed clock.
fn without_delay(m: &HwModel) -> HwModel {
    let mut m = m.clone();
    m.mask_generator.pcmos_mut().unwrap().delay = None;
    m.validate().unwrap();
    m
}

#[test]
fn a_switch_delay_that_binds_slows_the_clock_and_stalls_the_host_more() {
    let slow = HwModel::load(&hw_path("pcmos-sa1100-delay.json")).unwrap();
    let fixed = without_delay(&slow);
    // 32 bits per host cycle of work plus the 2-cycle bus transfer: a word every 14.6 ns,
    // faster than 32 lanes make one at 50 MHz (20 ns), so the host stalls on both, and far
    // more where the delay sets the clock (40 ns a word).
    let w = Workload {
        requests: 2000,
        bits_per_request: 32,
        host_cycles_per_request: 1,
    };
    // p = 0.7: Vdd = 0.42 V, below V_t; f_max ≈ 24.8 MHz < 50 MHz.
    let a = epp::evaluate(&slow, &w, Some(KeepP::new(0.7).unwrap()), 1).unwrap();
    let b = epp::evaluate(&fixed, &w, Some(KeepP::new(0.7).unwrap()), 1).unwrap();
    let stall = |r: &epp::EppResult| r.ledger.get(Entry::HostStall).count;
    assert!(
        stall(&a) > stall(&b) + stall(&b) / 2,
        "{} vs {}",
        stall(&a),
        stall(&b)
    );
    assert!(a.ledger.time_s() > 1.5 * b.ledger.time_s());
    assert!(a.ledger.energy_j() > b.ledger.energy_j());
    assert!(a.ledger.epp_js() > 2.0 * b.ledger.epp_js());
    assert!(a.gamma_eq4.unwrap() < b.gamma_eq4.unwrap());
    // The baseline (the host alone) is the same: only the coprocessor's clock changed.
    assert_eq!(a.baseline_ledger.energy_j(), b.baseline_ledger.energy_j());
    // Fewer bits per second for the same noise-source power: more energy per evaluation.
    let per_eval = |r: &epp::EppResult| {
        r.ledger.get(Entry::NoiseSource).energy_j / r.ledger.get(Entry::SwitchEval).count as f64
    };
    assert!(per_eval(&a) > 1.9 * per_eval(&b));
    // p = 0.8: f_max ≈ 780 MHz, the 50 MHz design clock binds, and nothing changes at all.
    let a = epp::evaluate(&slow, &w, Some(KeepP::new(0.8).unwrap()), 1).unwrap();
    let b = epp::evaluate(&fixed, &w, Some(KeepP::new(0.8).unwrap()), 1).unwrap();
    assert_eq!(a.ledger.energy_j(), b.ledger.energy_j());
    assert_eq!(a.ledger.host_cycles, b.ledger.host_cycles);
    assert_eq!(stall(&a), stall(&b));
    assert_eq!(a.stats, b.stats);
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn epp_cli_writes_tables_json_csv_and_resolved_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let files = [
        "software-baseline.json",
        "cmos-lfsr.json",
        "pcmos-sa1100.json",
        "pcmos-modern.json",
    ];
    let mut args: Vec<String> = vec!["epp".into(), "synthetic".into()];
    for f in files {
        args.push("--hw".into());
        args.push(hw_path(f).display().to_string());
    }
    args.extend(["--requests", "200", "--out", out.to_str().unwrap()].map(String::from));
    let o = psoc_in_root(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    for col in [
        "energy_j",
        "time_s",
        "epp_js",
        "gamma_eq4",
        "gamma_eq5",
        "flux",
        "stall_fraction",
    ] {
        assert!(text.contains(col), "table lacks {col}");
    }
    assert!(text.contains("host_compute") && text.contains("switch_eval"));

    let j: Value = serde_json::from_str(&std::fs::read_to_string(out.join("epp.json")).unwrap()).unwrap();
    let archs = j["architectures"].as_array().unwrap();
    assert_eq!(archs.len(), 4);
    for a in archs {
        for k in [
            "energy_j",
            "time_s",
            "epp_js",
            "gamma_eq4",
            "gamma_eq5",
            "flux",
            "stall_fraction",
        ] {
            assert!(a[k].is_number(), "{k} in {a}");
        }
        assert!(
            a["ledger"]["entries"]["host_compute"]["energy_j"]
                .as_f64()
                .unwrap()
                > 0.0
        );
        let g4 = a["gamma_eq4"].as_f64().unwrap();
        let e = a["energy_j"].as_f64().unwrap() * a["time_s"].as_f64().unwrap();
        let eb = a["baseline_energy_j"].as_f64().unwrap() * a["baseline_time_s"].as_f64().unwrap();
        assert!((g4 - eb / e).abs() <= 1e-12 * g4);
    }
    assert_eq!(j["workload"]["requests"], 200);

    let csv = std::fs::read_to_string(out.join("epp.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5);
    let head: Vec<&str> = lines[0].split(',').collect();
    assert!(
        head.iter().all(|h| !h.is_empty() && !h.contains(' ')),
        "{}",
        lines[0]
    );
    assert!(head.contains(&"gamma_eq4") && head.contains(&"switch_eval_energy_j"));
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), head.len(), "{l}");
    }
    // CSV and JSON agree to the last digit.
    let gi = head.iter().position(|h| *h == "gamma_eq4").unwrap();
    let g: f64 = lines[2].split(',').nth(gi).unwrap().parse().unwrap();
    assert_eq!(g, archs[1]["gamma_eq4"].as_f64().unwrap());

    let cfg: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("config.json")).unwrap()).unwrap();
    assert_eq!(cfg["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(cfg["seed"], 1);
    assert_eq!(cfg["settings"]["workload"]["bits_per_request"], 32);
    for (i, f) in files.iter().enumerate() {
        let want = sha256_hex(&std::fs::read(hw_path(f)).unwrap());
        assert_eq!(cfg["hw_files"][i]["sha256"], want.as_str());
        let name = cfg["hw_files"][i]["architecture"].as_str().unwrap();
        let r: Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("resolved").join(format!("{name}.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(r["resolved"]["name"], name);
        assert!(r["resolved"]["host"]["software_rng_energy_per_bit_j"].is_number());
    }
    // No temporary files left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.contains(".tmp"), "{n}");
    }
}

#[test]
fn epp_cli_default_model_and_json_output() {
    let o = psoc_in_root(&["epp", "synthetic", "--json", "--requests", "50"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["architectures"].as_array().unwrap().len(), 1);
    assert_eq!(j["architectures"][0]["architecture"], "pcmos-sa1100");
}

#[test]
fn epp_cli_rejects_bad_input_with_exit_2() {
    let dup = hw_path("pcmos-sa1100.json").display().to_string();
    let cases: Vec<Vec<&str>> = vec![
        vec!["epp", "synthetic", "--requests", "0"],
        vec!["epp", "synthetic", "--bits", "0"],
        vec!["epp", "synthetic", "--host-cycles", "0"],
        vec!["epp", "synthetic", "--bits", "999999999999"],
        vec!["epp", "synthetic", "--hw", "/nonexistent/model.json"],
        vec!["epp", "synthetic", "--keep", "0.3"],
        vec!["epp", "synthetic", "--keep", "0.99999999"],
        vec!["epp", "synthetic", "--hw", &dup, "--hw", &dup],
        vec!["epp", "synthetic", "--sweep-flux", "--host-cycles", "5"],
        vec!["epp", "synthetic", "--sweep-flux", "--flux-min", "0"],
        vec!["epp", "synthetic", "--sweep-flux", "--flux-min", "1e-300"],
        vec![
            "epp",
            "synthetic",
            "--sweep-flux",
            "--flux-min",
            "1",
            "--flux-max",
            "0.1",
        ],
        // Flags of the flux sweep without it, flags of another workload, no workload at all.
        vec!["epp", "synthetic", "--flux-min", "0.01"],
        vec!["epp", "synthetic", "--layers", "3,4,1"],
    ];
    // No workload: the usage, naming the three, and exit 2.
    let o = psoc_in_root(&["epp"]);
    let err = String::from_utf8_lossy(&o.stderr);
    common::bad(&o, &[]);
    for w in ["synthetic", "actor", "bayesnet"] {
        assert!(err.contains(w), "{err}");
    }
    for c in cases {
        let o = psoc_in_root(&c);
        let err = String::from_utf8_lossy(&o.stderr);
        common::bad(&o, &[]);
        assert!(err.starts_with("error: "), "{c:?}: {err}");
        assert!(!err.contains("panicked"), "{c:?}: {err}");
    }
}

#[test]
fn sweep_flux_writes_csv_and_svg_over_two_decades() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = psoc_in_root(&[
        "epp",
        "synthetic",
        "--sweep-flux",
        "--hw",
        hw_path("pcmos-sa1100.json").to_str().unwrap(),
        "--hw",
        hw_path("software-baseline.json").to_str().unwrap(),
        "--requests",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("gamma_vs_flux.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let fi = head.iter().position(|h| *h == "flux").unwrap();
    let g4 = head.iter().position(|h| *h == "gamma_eq4").unwrap();
    let g5 = head.iter().position(|h| *h == "gamma_eq5").unwrap();
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
    let pcmos: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == "pcmos-sa1100").collect();
    let fl: Vec<f64> = pcmos.iter().map(|r| r[fi].parse().unwrap()).collect();
    let (lo, hi) = (
        fl.iter().cloned().fold(f64::INFINITY, f64::min),
        fl.iter().cloned().fold(0.0, f64::max),
    );
    assert!(hi / lo >= 100.0, "flux spans {lo}..{hi}");
    // Γ rises with flux, and measured stays at or below predicted.
    let mut prev = 0.0;
    for r in &pcmos {
        let (a, b): (f64, f64) = (r[g4].parse().unwrap(), r[g5].parse().unwrap());
        assert!(a <= b * (1.0 + 1e-12) && a >= prev * 0.999, "{r:?}");
        prev = a;
    }
    for r in rows.iter().filter(|r| r[0] == "software-baseline") {
        assert_eq!(r[g4], "1");
    }
    let svg = std::fs::read_to_string(out.join("gamma_vs_flux.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("<circle") && svg.contains("<polyline"));
    assert!(svg.contains("pcmos-sa1100 measured"));
    assert!(out.join("gamma_vs_flux.json").exists() && out.join("config.json").exists());
}

/// The actor workload: Γ by eq. 4 beside eq. 5 for the shipped architectures; with a free
/// coprocessor that never stalls they agree closely (the gap is the coprocessor's energy and
/// the bus); `--from-run` reads a run's actor; `--sweep-keep` marks the keep rates PCMOS cannot
/// serve; bad options exit 2 naming the option.
#[test]
fn actor_workload_cli() {
    let d = tempfile::tempdir().unwrap();
    let hw: Vec<String> = [
        "software-baseline.json",
        "cmos-lfsr.json",
        "pcmos-sa1100.json",
        "pcmos-modern.json",
    ]
    .iter()
    .map(|f| hw_path(f).display().to_string())
    .collect();
    let mut args = vec![
        "epp",
        "actor",
        "--forwards",
        "3000",
        "--json",
        "--sweep-keep",
        "0.5,0.8",
    ];
    for h in &hw {
        args.extend(["--hw", h.as_str()]);
    }
    args.extend(["--out", d.path().to_str().unwrap()]);
    let o = psoc_in_root(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rs = j["results"].as_array().unwrap();
    assert_eq!(rs.len(), 4);
    for r in rs {
        assert_eq!(r["mask_bits_per_forward"], 11, "input dropout of 11 observations");
        let (g4, g5) = (r["gamma_eq4"].as_f64().unwrap(), r["gamma_eq5"].as_f64().unwrap());
        // Within 1%: at this small flux the coprocessor's own cost is a small correction.
        assert!(
            (g4 / g5 - 1.0).abs() < 0.01,
            "{}: eq.4 {g4} vs eq.5 {g5}",
            r["architecture"]
        );
    }
    assert_eq!(
        rs[0]["gamma_eq4"], 1.0,
        "the software baseline is its own baseline"
    );
    // PCMOS cannot make p = 1/2; LFSR comparators can.
    let sw = j["keep_sweep"].as_array().unwrap();
    let find = |a: &str, k: f64| {
        sw.iter()
            .find(|x| x["architecture"] == a && x["keep_asked"] == k)
            .unwrap()
            .clone()
    };
    assert_eq!(find("pcmos-sa1100", 0.5)["servable"], false);
    assert_eq!(find("pcmos-sa1100", 0.8)["servable"], true);
    for f in [
        "actor.json",
        "actor.csv",
        "config.json",
        "keep_sweep.csv",
        "keep_sweep_gamma.svg",
        "keep_sweep_energy_per_bit.svg",
    ] {
        assert!(d.path().join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(d.path().join("actor.csv")).unwrap();
    assert!(csv.starts_with(
        "architecture,kind,keep_p,mask_bits_per_forward,host_cycles_per_forward,flux_bits_per_cycle,gamma_eq4"
    ));

    // --from-run: a Pendulum-v1 run's actor is 3 -> 32,32 -> 1 with dropout at hidden1.
    let runp = d.path().join("run");
    let t = psoc_in_root(&[
        "train",
        "--env",
        "Pendulum-v1",
        "--epochs",
        "1",
        "--epoch-length",
        "100",
        "--min-pool-size",
        "100",
        "--eval-samples",
        "100",
        "--keep",
        "0.9",
        "--dropout-at",
        "hidden1",
        "--plain",
        "--out",
        runp.to_str().unwrap(),
    ]);
    assert!(t.status.success(), "{}", String::from_utf8_lossy(&t.stderr));
    let o = psoc_in_root(&[
        "epp",
        "actor",
        "--from-run",
        runp.to_str().unwrap(),
        "--forwards",
        "1000",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["workload"]["layers"], json!([3, 32, 32, 1]));
    assert_eq!(j["workload"]["dropout_at"], json!([1]));
    assert_eq!(j["workload"]["keep"], 0.9);
    assert_eq!(j["results"][0]["mask_bits_per_forward"], 32);

    for (bad, name) in [
        (vec!["epp", "actor", "--layers", "11,0,3"], "--layers"),
        (vec!["epp", "actor", "--keep", "1.5"], "--keep"),
        (vec!["epp", "actor", "--dropout-at", "hidden7"], "hidden7"),
        (vec!["epp", "actor", "--sweep-keep", "0.8,x"], "--sweep-keep"),
        (vec!["epp", "actor", "--sweep-flux"], "--sweep-flux"),
        (vec!["epp", "synthetic", "--forwards", "10"], "--forwards"),
        (vec!["epp", "actor", "--from-run", "x", "--keep", "0.8"], "--keep"),
        (
            vec!["epp", "actor", "--from-run", "x", "--layers", "3,4,1"],
            "--layers",
        ),
        (
            vec!["epp", "actor", "--from-run", "/nonexistent-run"],
            "nonexistent-run",
        ),
    ] {
        let o = psoc_in_root(&bad);
        let e = String::from_utf8_lossy(&o.stderr);
        common::bad(&o, &[]);
        assert!(e.contains(name), "{bad:?}: {e}");
    }
}

/// `psoc demo` (what `make run` ends with) writes one report with its figures; Pendulum-v1
/// keeps the test free of MuJoCo.
#[test]
fn demo_writes_the_whole_story() {
    let d = tempfile::tempdir().unwrap();
    let o = psoc_cmd()
        .args([
            "demo",
            "--env",
            "Pendulum-v1",
            "--epochs",
            "2",
            "--out",
            d.path().to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("report.md"));
    let r = std::fs::read_to_string(d.path().join("report.md")).unwrap();
    for part in [
        "## 1. EPP of the dropout actor",
        "## 2. Γ against flux",
        "## 3. Learning with hardware masks",
        "| pcmos-sa1100 |",
    ] {
        assert!(r.contains(part), "{part} missing from report.md");
    }
    for f in [
        "gamma_vs_flux.svg",
        "train_returns.svg",
        "epp_actor.json",
        "train/pcmos/progress.csv",
    ] {
        assert!(d.path().join(f).exists(), "{f}");
    }
}

/// The Bayesian-network workload: posterior beside exact enumeration, Γ over flux as the
/// Figure-5 curve, and an architecture that cannot make one of the network's probabilities
/// reported as such (pcmos-modern cannot reach Vdd for q = 0.999) while the others run.
#[test]
fn bayesnet_workload_cli() {
    let d = tempfile::tempdir().unwrap();
    let net = concat!(env!("CARGO_MANIFEST_DIR"), "/bayesnets/burglary.json");
    let (sa, modern) = (hw_path("pcmos-sa1100.json"), hw_path("pcmos-modern.json"));
    let o = psoc_in_root(&[
        "epp",
        "bayesnet",
        "--net",
        net,
        "--hw",
        sa.to_str().unwrap(),
        "--hw",
        modern.to_str().unwrap(),
        "--sweep-flux",
        "--samples",
        "5000",
        "--json",
        "--out",
        d.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("0.999"));
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((j["exact_posterior"].as_f64().unwrap() - 0.043438).abs() < 1e-6);
    assert_eq!(j["cannot_serve"][0]["architecture"], "pcmos-modern");
    let rs = j["results"].as_array().unwrap();
    assert_eq!(
        rs.len(),
        13,
        "one point per node-cycle setting, pcmos-sa1100 only"
    );
    // Γ grows with flux, and eq. 4 stays within 8% of eq. 5 at every point (the gap, largest at
    // the highest flux, is the bus: about 2 host cycles per 32-bit word).
    let g: Vec<f64> = rs.iter().map(|r| r["gamma_eq4"].as_f64().unwrap()).collect();
    assert!(g.windows(2).all(|w| w[0] > w[1]), "{g:?}");
    for r in rs {
        let (g4, g5) = (r["gamma_eq4"].as_f64().unwrap(), r["gamma_eq5"].as_f64().unwrap());
        assert!(g4 <= g5 && g4 / g5 > 0.92, "{r}");
    }
    for f in [
        "bayesnet.json",
        "bayesnet.csv",
        "bayesnet_gamma_vs_flux.svg",
        "config.json",
    ] {
        assert!(d.path().join(f).exists(), "{f}");
    }
    for (bad, name) in [
        (vec!["epp", "bayesnet", "--net", net, "--keep", "0.8"], "--keep"),
        (
            vec!["epp", "bayesnet", "--net", net, "--samples", "0"],
            "--samples",
        ),
        (
            vec!["epp", "bayesnet", "--net", "/nonexistent.json"],
            "nonexistent",
        ),
        (vec!["epp", "synthetic", "--net", net], "--net"),
    ] {
        let o = psoc_in_root(&bad);
        let e = String::from_utf8_lossy(&o.stderr);
        common::bad(&o, &[]);
        assert!(e.contains(name), "{bad:?}: {e}");
    }
}

/// The PSOC papers' applications through the CLI: each writes its JSON, CSV, config.json and
/// resolved/ (and, with --sweep-flux, its SVG), passes its own check on every shipped
/// architecture, prints the same JSON for the same seed, and refuses bad flags with exit 2,
/// naming the flag.
#[test]
fn application_workloads_cli() {
    let hw: Vec<String> = [
        "software-baseline.json",
        "cmos-lfsr.json",
        "pcmos-sa1100.json",
        "pcmos-modern.json",
    ]
    .iter()
    .map(|f| hw_path(f).display().to_string())
    .collect();
    let small: [(&str, Vec<&str>); 3] = [
        ("rnn", vec!["--neurons", "24", "--restarts", "10"]),
        ("pca", vec!["--size", "16", "--steps", "20"]),
        (
            "hyperenc",
            vec!["--message-bits", "256", "--string-bits", "4096", "--taps", "8"],
        ),
    ];
    for (w, flags) in &small {
        let d = tempfile::tempdir().unwrap();
        let mut args = vec!["epp", *w, "--json", "--seed", "3"];
        args.extend(flags.iter().copied());
        for h in &hw {
            args.extend(["--hw", h.as_str()]);
        }
        let o = psoc_in_root(&args);
        assert!(o.status.success(), "{w}: {}", String::from_utf8_lossy(&o.stderr));
        let again = psoc_in_root(&args);
        assert_eq!(
            o.stdout, again.stdout,
            "{w}: the same seed must print the same JSON"
        );
        let j: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["workload"], *w);
        let rs = j["results"].as_array().unwrap();
        assert_eq!(rs.len(), 4, "{w}: every shipped architecture serves it");
        for r in rs {
            let (g4, g5) = (r["gamma_eq4"].as_f64().unwrap(), r["gamma_eq5"].as_f64().unwrap());
            assert!(g4 > 0.0 && g5 >= 1.0, "{w}: {r}");
            assert!(r["flux"].as_f64().unwrap() > 0.0);
            for side in ["architecture_run", "baseline_run"] {
                assert!(
                    r[side]["ledger"]["entries"]["host_compute"]["count"]
                        .as_u64()
                        .unwrap()
                        > 0
                );
            }
        }
        assert_eq!(rs[0]["gamma_eq4"], 1.0, "{w}: software is its own baseline");

        // --out: the files, one CSV row per architecture, the record; the text says `ok`.
        let mut args: Vec<&str> = vec!["epp", *w, "--out", d.path().to_str().unwrap()];
        args.extend(flags.iter().copied());
        for h in &hw {
            args.extend(["--hw", h.as_str()]);
        }
        let text = ok(&psoc_in_root(&args));
        assert!(text.contains("Γ eq.4") && !text.contains("FAILED"), "{w}: {text}");
        for f in [format!("{w}.json"), format!("{w}.csv"), "config.json".into()] {
            assert!(d.path().join(&f).exists(), "{w}: {f}");
        }
        let csv = std::fs::read_to_string(d.path().join(format!("{w}.csv"))).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 5, "{w}");
        let head: Vec<&str> = lines[0].split(',').collect();
        for l in &lines[1..] {
            assert_eq!(l.split(',').count(), head.len(), "{w}: {l}");
            assert!(l.contains(",true,true,"), "{w}: both sides checked: {l}");
        }
        let cfg: Value =
            serde_json::from_str(&std::fs::read_to_string(d.path().join("config.json")).unwrap()).unwrap();
        assert_eq!(cfg["command"], format!("epp {w}"));
        assert_eq!(cfg["settings"]["workload"], *w);
        assert_eq!(cfg["hw_files"].as_array().unwrap().len(), 4);
        assert!(d.path().join("resolved").join("pcmos-modern.json").exists());
        for e in std::fs::read_dir(d.path()).unwrap() {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!n.contains(".tmp"), "{n}");
        }
    }

    // A sweep writes the figure, and Γ falls towards 1 as the knob grows.
    let d = tempfile::tempdir().unwrap();
    let o = psoc_in_root(&[
        "epp",
        "pca",
        "--sweep-flux",
        "--size",
        "8",
        "--steps",
        "10",
        "--json",
        "--out",
        d.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let g: Vec<f64> = j["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["gamma_eq5"].as_f64().unwrap())
        .collect();
    assert_eq!(g.len(), 13);
    assert!(g.windows(2).all(|w| w[0] > w[1]) && g[12] < 1.01, "{g:?}");
    let svg = std::fs::read_to_string(d.path().join("pca_gamma_vs_flux.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("pcmos-sa1100 measured"));

    // Bad flags: exit 2, the flag named.
    for (bad, name) in [
        (vec!["epp", "rnn", "--neurons", "0"], "--neurons"),
        (vec!["epp", "rnn", "--neurons", "5000"], "--neurons"),
        (vec!["epp", "rnn", "--degree", "65"], "--degree"),
        (vec!["epp", "rnn", "--levels", "7"], "--levels"),
        (vec!["epp", "rnn", "--fire-rate", "-1"], "--fire-rate"),
        (
            vec!["epp", "rnn", "--restarts", "1000000", "--neurons", "4096"],
            "--restarts",
        ),
        (vec!["epp", "rnn", "--max-sweeps", "0"], "--max-sweeps"),
        (
            vec!["epp", "rnn", "--sweep-flux", "--edge-cycles", "3"],
            "--edge-cycles",
        ),
        (vec!["epp", "rnn", "--keep", "0.8"], "--keep"),
        (vec!["epp", "pca", "--size", "2000"], "--size"),
        (
            vec!["epp", "pca", "--size", "1024", "--steps", "1000"],
            "× steps 1000",
        ),
        (vec!["epp", "pca", "--steps", "0"], "--steps"),
        (vec!["epp", "pca", "--noise", "0.5"], "--noise"),
        (vec!["epp", "pca", "--noise", "-0.1"], "--noise"),
        (vec!["epp", "pca", "--cell-cycles", "x"], "--cell-cycles"),
        (vec!["epp", "hyperenc", "--message-bits", "0"], "--message-bits"),
        (vec!["epp", "hyperenc", "--string-bits", "1000"], "--string-bits"),
        (
            vec!["epp", "hyperenc", "--string-bits", "134217728"],
            "--string-bits",
        ),
        (vec!["epp", "hyperenc", "--taps", "257"], "--taps"),
        (vec!["epp", "hyperenc", "--raw-p", "0.5"], "--raw-p"),
        (vec!["epp", "hyperenc", "--pair-cycles", "2000"], "--pair-cycles"),
        (vec!["epp", "hyperenc", "--net", "x"], "--net"),
    ] {
        let o = psoc_in_root(&bad);
        let e = String::from_utf8_lossy(&o.stderr);
        common::bad(&o, &[]);
        assert!(
            e.starts_with("error: ") && !e.contains("panicked"),
            "{bad:?}: {e}"
        );
        assert!(e.contains(name), "{bad:?}: {e}");
    }
    let o = psoc_in_root(&["epp"]);
    let err = String::from_utf8_lossy(&o.stderr);
    for w in ["rnn", "pca", "hyperenc"] {
        assert!(err.contains(w), "{err}");
    }
}

/// `psoc epp versus`: one synthetic point and the three applications on both architectures,
/// the gains the ratio of the two sides' EPPs, the files written; a software architecture and
/// a flux out of range are refused with exit 2.
#[test]
fn versus_compares_both_levels() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let o = psoc_in_root(&[
        "epp",
        "versus",
        "--flux",
        "1",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let v: Value = serde_json::from_str(&common::ok(&o)).unwrap();
    assert_eq!(v["competitor"], json!("cmos-prng"));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "one synthetic point and three applications");
    for r in rows {
        for level in ["system", "coprocessor"] {
            let a = r["architecture"][level]["epp_js"].as_f64().unwrap();
            let c = r["competitor"][level]["epp_js"].as_f64().unwrap();
            let g = r[format!("gain_{level}")].as_f64().unwrap();
            assert!((g - c / a).abs() <= 1e-12 * g, "{}: {level}", r["workload"]);
        }
    }
    assert!(rows[0]["gain_coprocessor"].as_f64().unwrap() > 5.0);
    for f in [
        "versus.txt",
        "versus.json",
        "versus.csv",
        "config.json",
        "resolved/cmos-prng.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let sw = hw_path("software-baseline.json");
    common::bad(
        &psoc_in_root(&["epp", "versus", "--hw", sw.to_str().unwrap()]),
        &["software-baseline", "no coprocessor"],
    );
    common::bad(
        &psoc_in_root(&["epp", "versus", "--flux", "100"]),
        &["--flux", "100", "[1e-6, 32]"],
    );
}
