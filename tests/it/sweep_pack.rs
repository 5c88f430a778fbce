//! The packed form of a grid (`psoc sweep pack|unpack`, docs/sweeps.md "The results store"):
//! unpacking gives every folder back byte for byte; `sweep report`, `power`, `pilot` and
//! `status` read the pack exactly as they read the folders; running a packed grid is refused;
//! a pack that lies is refused whole (exit 2, the field named, nothing written).

use crate::common::{bad, ok, psoc};
use std::collections::BTreeMap;
use std::path::Path;

/// Every file under `dir` with its bytes, by relative path.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn copy(from: &Path, to: &Path) {
    for (rel, bytes) in tree(from) {
        let p = to.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

/// A finished 6-run grid (keep {0.8, 1} × seed {1, 2, 3}, DDPG on PointMass, 3 short epochs)
/// planned and run in `t/grid-packed`, with one pending run (its folder holds only config.json).
fn finished_grid(t: &Path) {
    let g = r#"{ "format": "psoc-sweep/1", "name": "packed",
  "base": { "algo": "ddpg", "env": "PointMass", "epochs": 3, "dropout_at": "input", "masks": "ideal",
            "ddpg": { "epoch_length": 200, "min_pool_size": 200, "eval_samples": 200 } },
  "axes": { "keep": [0.8, 1.0], "seed": [1, 2, 3, 4] } }"#;
    std::fs::write(t.join("grid.json"), g).unwrap();
    ok(&psoc(&["sweep", "plan", "grid.json", "--out", "grid-packed"], t));
    ok(&psoc(
        &[
            "sweep",
            "run",
            "grid-packed",
            "--jobs",
            "2",
            "--plain",
            "--only",
            "0,1,2,4,5,6",
        ],
        t,
    ));
}

#[test]
fn a_packed_grid_unpacks_byte_for_byte_and_reports_as_its_folders() {
    let d = tempfile::tempdir().unwrap();
    let t = d.path();
    finished_grid(t);
    copy(&t.join("grid-packed"), &t.join("grid-folders"));
    let before = tree(&t.join("grid-packed"));
    assert!(
        before.keys().any(|k| k.ends_with("policy.json")) && before.contains_key("runs/0003/config.json")
    );

    let s = ok(&psoc(&["sweep", "pack", "grid-packed"], t));
    assert!(s.contains("packed") && s.contains("pack.zst"), "{s}");
    let packed = tree(&t.join("grid-packed"));
    assert!(packed.contains_key("pack.zst"));
    for k in packed.keys() {
        assert!(
            k == "pack.zst" || !(k.ends_with(".json") || k.ends_with(".csv")),
            "{k} left beside the pack"
        );
    }

    // every reader sees the pack as the folders
    for args in [
        vec!["sweep", "report", "DIR", "--control", "keep=1", "--out", "OUT"],
        vec![
            "sweep",
            "report",
            "DIR",
            "--control",
            "keep=1",
            "--metric",
            "auc",
            "--delta",
            "5",
            "--out",
            "OUT",
        ],
        vec![
            "sweep",
            "power",
            "DIR",
            "--control",
            "keep=1",
            "--metric",
            "auc",
            "--delta",
            "5",
            "--out",
            "OUT",
        ],
        vec![
            "sweep",
            "pilot",
            "DIR@keep=1",
            "--protocol",
            "every=1",
            "--out",
            "OUT",
        ],
        vec!["sweep", "status", "DIR", "--json"],
    ] {
        let mut outs = Vec::new();
        for (dir, out) in [("grid-packed", "r-pack"), ("grid-folders", "r-folders")] {
            let _ = std::fs::remove_dir_all(t.join(out));
            let a: Vec<String> = args
                .iter()
                .map(|a| a.replace("DIR", dir).replace("OUT", out))
                .collect();
            let a: Vec<&str> = a.iter().map(String::as_str).collect();
            let stdout = ok(&psoc(&a, t)).replace(out, "OUT").replace(dir, "DIR");
            let files = if t.join(out).exists() {
                tree(&t.join(out))
                    .into_iter()
                    .map(|(k, v)| (k, String::from_utf8_lossy(&v).replace(dir, "DIR")))
                    .collect()
            } else {
                BTreeMap::new()
            };
            outs.push((stdout, files));
        }
        assert!(
            args[1] == "status" || !outs[0].1.is_empty(),
            "{args:?} wrote nothing"
        );
        assert_eq!(outs[0].0, outs[1].0, "{args:?}: stdout");
        assert_eq!(
            outs[0].1.keys().collect::<Vec<_>>(),
            outs[1].1.keys().collect::<Vec<_>>(),
            "{args:?}"
        );
        for (k, v) in &outs[0].1 {
            assert!(
                *v == outs[1].1[k],
                "{args:?}: {k} differs between the pack and the folders"
            );
        }
    }

    // a packed grid is not run, planned or scheduled
    bad(
        &psoc(&["sweep", "run", "grid-packed", "--plain"], t),
        &["packed", "psoc sweep unpack"],
    );
    bad(
        &psoc(&["sweep", "slurm", "grid-packed"], t),
        &["packed", "psoc sweep unpack"],
    );
    bad(
        &psoc(&["sweep", "plan", "grid.json", "--out", "grid-packed"], t),
        &["packed", "psoc sweep unpack"],
    );
    bad(&psoc(&["sweep", "pack", "grid-packed"], t), &["packed already"]);

    let s = ok(&psoc(&["sweep", "unpack", "grid-packed"], t));
    assert!(s.contains("unpacked"), "{s}");
    let after = tree(&t.join("grid-packed"));
    assert_eq!(
        after.keys().collect::<Vec<_>>(),
        before.keys().collect::<Vec<_>>()
    );
    for (k, v) in &before {
        assert!(after[k] == *v, "{k} differs after the round trip");
    }
    // and the grid runs on: the pending run finishes
    ok(&psoc(&["sweep", "run", "grid-packed", "--plain"], t));
    assert!(t.join("grid-packed/runs/0003/done.json").exists());
}

#[test]
fn a_pack_that_lies_is_refused_whole() {
    let d = tempfile::tempdir().unwrap();
    let t = d.path();
    std::fs::create_dir_all(t.join("g")).unwrap();
    let write = |payload: &str| {
        let z = zstd::encode_all(payload.as_bytes(), 3).unwrap();
        std::fs::write(t.join("g/pack.zst"), z).unwrap();
    };
    let body = "{}sweep";
    for (files, needle) in [
        (
            r#"[{"path":"runs.csv","bytes":2},{"path":"../escape.json","bytes":5}]"#,
            "files[1].path",
        ),
        (
            r#"[{"path":"runs.csv","bytes":2},{"path":"/tmp/x/sweep.json","bytes":5}]"#,
            "files[1].path",
        ),
        (
            r#"[{"path":"runs.csv","bytes":2},{"path":"runs/0/../../x","bytes":5}]"#,
            "files[1].path",
        ),
        (
            r#"[{"path":"runs.csv","bytes":2},{"path":"sweep.json","bytes":5000000000}]"#,
            "files[].bytes",
        ),
        (
            r#"[{"path":"runs.csv","bytes":2},{"path":"runs/0/progress.csv","rows":1000000000,"columns":[0]}]"#,
            "do not account",
        ),
    ] {
        write(&format!(
            "psoc-pack/1\n{{\"format\":\"psoc-pack/1\",\"name\":\"g\",\"columns\":[\"Epoch\"],\"files\":{files}}}\n{body}"
        ));
        bad(&psoc(&["sweep", "unpack", "g"], t), &["g/pack.zst", needle]);
        let left: Vec<String> = tree(&t.join("g")).into_keys().collect();
        assert_eq!(left, vec!["pack.zst".to_string()], "{needle}: partial output");
        assert!(!t.join("escape.json").exists());
    }
    std::fs::write(t.join("g/pack.zst"), b"not zstd at all").unwrap();
    bad(&psoc(&["sweep", "unpack", "g"], t), &["g/pack.zst", "zstd"]);
    std::fs::write(
        t.join("g/pack.zst"),
        zstd::encode_all(&b"PK\x03\x04"[..], 3).unwrap(),
    )
    .unwrap();
    bad(
        &psoc(&["sweep", "unpack", "g"], t),
        &["g/pack.zst", "not a psoc-pack/1 pack"],
    );
    assert_eq!(tree(&t.join("g")).len(), 1);
}

/// The tables RESULTS.md, CODESIGN.md and POWER.md quote from the committed grids are generated
/// blocks, and the report files they cite are tied to their commands: each equals what its report
/// (or comparison) makes now from the packed grids, and a drifted number fails.
#[test]
fn the_results_documents_match_their_packed_grids() {
    let root = Path::new(crate::common::ROOT);
    let o = psoc(
        &[
            "sweep",
            "doc",
            "--check-doc",
            "docs/RESULTS.md",
            "--check-doc",
            "docs/CODESIGN.md",
            "--check-doc",
            "docs/POWER.md",
        ],
        root,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = tempfile::tempdir().unwrap();
    let doc = std::fs::read_to_string(root.join("docs/CODESIGN.md")).unwrap();
    // Every report folder under results/ that a document cites is tied to it.
    let docs: String = ["docs/RESULTS.md", "docs/CODESIGN.md", "docs/POWER.md"]
        .iter()
        .map(|f| std::fs::read_to_string(root.join(f)).unwrap())
        .collect();
    for grid in std::fs::read_dir(root.join("results")).unwrap() {
        let grid = grid.unwrap().path();
        let name = grid.file_name().unwrap().to_string_lossy().into_owned();
        for sub in ["report", "report20"] {
            if grid.join(sub).is_dir() && !name.starts_with("decide-") {
                let dir = format!("results/{name}/{sub}");
                assert!(
                    docs.contains(&format!("<!-- psoc sweep doc: files {dir}")),
                    "{dir}: no `files` line ties it to its command"
                );
            }
        }
    }
    let from = "| 195.0 [178.7, 211.3] | control |";
    assert!(doc.contains(from));
    let drifted = d.path().join("drifted.md");
    std::fs::write(
        &drifted,
        doc.replacen(from, "| 195.1 [178.7, 211.3] | control |", 1),
    )
    .unwrap();
    let o = psoc(&["sweep", "doc", "--check-doc", drifted.to_str().unwrap()], root);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--update-doc"));
}

/// `train compare` selects a packed grid's runs by axis values (`GRID@AXIS=VALUE`, `GRID@` for
/// all), alone or in pairs, and writes the report's files with --out; a document's blocks cut
/// rows out of its table, and a `files` line ties committed report files to the command, so a
/// drifted file fails --check-doc and --update-doc writes it back.
#[test]
fn compare_selects_a_packed_grid_and_a_doc_ties_its_report_files() {
    let d = tempfile::tempdir().unwrap();
    let t = d.path();
    finished_grid(t);
    ok(&psoc(&["sweep", "pack", "grid-packed"], t));
    let out = ok(&psoc(
        &[
            "train",
            "compare",
            "none=grid-packed@keep=1",
            "drop=grid-packed@keep=0.8",
            "all=grid-packed@",
        ],
        t,
    ));
    assert!(out.contains("| none | 3 (+1 unfinished) |"), "{out}");
    assert!(out.contains("| all | 6 (+2 unfinished) |"), "{out}");
    let pairs = ok(&psoc(
        &[
            "train",
            "compare",
            "--pairs",
            "a=grid-packed@keep=1",
            "b=grid-packed@keep=0.8",
            "c=grid-packed@keep=0.8",
            "d=grid-packed@keep=1",
        ],
        t,
    ));
    assert!(
        pairs.contains("second setting of each pair against the first"),
        "{pairs}"
    );
    assert_eq!(pairs.matches("| control |").count(), 2, "{pairs}");
    bad(
        &psoc(&["train", "compare", "a=grid-packed@dropout=1"], t),
        &["`dropout` is not an axis", "keep, seed"],
    );
    bad(
        &psoc(
            &[
                "train",
                "compare",
                "--pairs",
                "a=grid-packed@keep=1",
                "b=grid-packed@",
                "c=grid-packed@",
            ],
            t,
        ),
        &["not pairs"],
    );
    bad(
        &psoc(&["train", "compare", "a=grid-packed@keep=0.3"], t),
        &["no finished run"],
    );

    let cmd = "train compare none=grid-packed@keep=1 drop=grid-packed@keep=0.8";
    ok(&psoc(
        &[
            "train",
            "compare",
            "none=grid-packed@keep=1",
            "drop=grid-packed@keep=0.8",
            "--out",
            "rep",
        ],
        t,
    ));
    for f in [
        "report.md",
        "report.csv",
        "report.json",
        "curves_epoch.svg",
        "curves_env_steps.svg",
    ] {
        assert!(t.join("rep").join(f).is_file(), "{f}");
    }
    std::fs::remove_file(t.join("rep/report.csv")).unwrap();
    let doc = format!(
        "# d\n\n<!-- psoc sweep doc: begin report.md#1 rows=2 cols=1,2: {cmd} -->\n<!-- psoc sweep doc: end -->\n\
         <!-- psoc sweep doc: files rep: {cmd} -->\n"
    );
    std::fs::write(t.join("d.md"), &doc).unwrap();
    ok(&psoc(&["sweep", "doc", "--update-doc", "d.md"], t));
    let made = std::fs::read_to_string(t.join("d.md")).unwrap();
    assert!(
        made.contains(
            "\n| setting | n |\n|---|---|\n| drop | 3 (+1 unfinished) |\n\n<!-- psoc sweep doc: end -->"
        ),
        "{made}"
    );
    ok(&psoc(&["sweep", "doc", "--check-doc", "d.md"], t));
    let good = std::fs::read(t.join("rep/report.md")).unwrap();
    std::fs::write(t.join("rep/report.md"), b"# edited by hand\n").unwrap();
    let o = psoc(&["sweep", "doc", "--check-doc", "d.md"], t);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rep/report.md differs"));
    ok(&psoc(&["sweep", "doc", "--update-doc", "d.md"], t));
    assert_eq!(std::fs::read(t.join("rep/report.md")).unwrap(), good);
    // The file the folder does not hold is not written: the folder holds what the doc keeps.
    assert!(!t.join("rep/report.csv").exists());
    std::fs::write(
        t.join("e.md"),
        "<!-- psoc sweep doc: files grid-packed: train compare a=grid-packed@ -->\n",
    )
    .unwrap();
    bad(
        &psoc(&["sweep", "doc", "--check-doc", "e.md"], t),
        &["holds no file the command writes"],
    );
}
