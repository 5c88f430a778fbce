//! dieharder on 10⁸ ideal bits at p = ½: no test may report FAILED.
//!
//! The bits are recorded (`psoc masks record --ideal --keep 0.5 --bits 100000000 --seed 1`)
//! and dumped raw (`psoc masks dump --format raw`), which is what `dieharder -g 201 -f`
//! reads. Skipped, with a message, where dieharder is not installed
//! (Debian: `apt-get install dieharder`).
//!
//! Which tests: 10⁸ bits are 12.5 MB, and dieharder reuses ("rewinds") a file that runs out.
//! The tests below need little enough data to be meaningful on 12.5 MB, run with 10
//! p-samples each (about 10 s in all). Left out: sts_serial (102), rgb_minimum_distance (201)
//! and the dab_* / rgb_kstest family (205–209), which recycle the file tens to hundreds of
//! times and report FAILED on any 12.5 MB file — 12.5 MB of /dev/urandom fails them too.
//! WEAK verdicts are allowed: at 10 p-samples each test has a few-percent chance of one.

use crate::common;

use psoc::hw::KeepP;
use psoc::mask::dump::{DumpFormat, dump};
use psoc::mask::open::record;
use psoc::mask::{OpenSpec, SourceSpec};
use std::process::Command;

const TESTS: [u32; 17] = [0, 1, 2, 3, 4, 8, 10, 11, 12, 13, 15, 16, 100, 101, 202, 203, 204];

#[test]
fn dieharder_finds_no_failure_in_ideal_bits() {
    if Command::new("dieharder").arg("-l").output().is_err()
        && common::skip_without("`dieharder` is not installed (apt-get install dieharder)")
    {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("half.psmask");
    let raw = dir.path().join("half.raw");
    let args = OpenSpec {
        keep: Some(KeepP::new(0.5).unwrap()),
        ..OpenSpec::new(SourceSpec::Ideal)
    };
    record(&args, 100_000_000, &trace).unwrap();
    dump(&trace, DumpFormat::Raw, Some(&raw)).unwrap();
    assert_eq!(std::fs::metadata(&raw).unwrap().len(), 12_500_000);
    let mut ran = 0;
    for d in TESTS {
        let out = Command::new("dieharder")
            .args(["-g", "201", "-f"])
            .arg(&raw)
            .args(["-d", &d.to_string(), "-p", "10"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let verdicts: Vec<&str> = text
            .lines()
            .filter(|l| l.contains("PASSED") || l.contains("WEAK") || l.contains("FAILED"))
            .collect();
        assert!(!verdicts.is_empty(), "dieharder -d {d} gave no verdict:\n{text}");
        for v in &verdicts {
            assert!(!v.contains("FAILED"), "dieharder -d {d}: {v}");
        }
        ran += verdicts.len();
    }
    eprintln!("dieharder: {ran} verdicts, none FAILED");
}
