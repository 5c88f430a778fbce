//! `psoc train compare`: finished runs of several settings set side by side, with the report's
//! statistics, on progress files whose answers are known by hand; and bad input refused.

use crate::common::{bad, psoc};
use std::path::Path;

/// Setting `label` with three seeds: epoch e of seed k returns base + 10·e + k.
fn runs(dir: &Path, label: &str, base: u32) {
    for k in 1..=3u32 {
        let d = dir.join(label).join(format!("seed-{k}"));
        std::fs::create_dir_all(&d).unwrap();
        let mut s = String::from("Epoch,AverageReturn\n");
        for e in 0..4u32 {
            s.push_str(&format!("{e},{}\n", base + 10 * e + k));
        }
        std::fs::write(d.join("progress.csv"), s).unwrap();
    }
}

#[test]
fn settings_are_compared_with_the_reports_numbers() {
    let dir = std::env::temp_dir().join(format!("psoc-test-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    runs(&dir, "a", 100);
    runs(&dir, "b", 200);
    let o = psoc(
        &["train", "compare", "a=a", "b=b", "--last", "2", "--svg", "c.svg"],
        &dir,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The last two epochs (e = 2, 3) average to base + 25 + k: 126, 127, 128 for a. The 95 %
    // interval is ± t(0.975, 2)·1/√3 = ± 2.48; b lies 100 above it.
    assert!(
        out.contains("| a | 3 | 127.0 ± 2.5 [124.5, 129.5] | 126.0, 127.0, 128.0 | control |"),
        "{out}"
    );
    assert!(
        out.contains("| b | 3 | 227.0 ± 2.5 [224.5, 229.5] | 226.0, 227.0, 228.0 | 100.0 |"),
        "{out}"
    );
    let svg = std::fs::read_to_string(dir.join("c.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    // Bad input: no `=`, a folder without runs, a zero window; each exit 2 and named.
    bad(&psoc(&["train", "compare", "x"], &dir), &["`x`", "LABEL=DIR"]);
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    bad(
        &psoc(&["train", "compare", "a=empty"], &dir),
        &["empty", "no progress.csv"],
    );
    bad(
        &psoc(&["train", "compare", "a=a", "--last", "0"], &dir),
        &["--last", "0"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
