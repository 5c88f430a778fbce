//! Golden traces (`traces/*.psmask`): re-record each with the command in `traces/README.md`
//! and require the same bits and the same header. Pins the value stability of the ideal
//! source, the lane banks and the coprocessor for fixed seeds.

use psoc::mask::SourceSpec;
use psoc::mask::open::record;
use psoc::mask::trace::read_trace;
use std::path::{Path, PathBuf};

/// One golden trace: file stem, --hw file (None for --ideal), --keep, --lanes.
type Golden = (&'static str, Option<&'static str>, Option<f64>, Option<u32>);

const GOLDEN: [Golden; 7] = [
    ("ideal-p0.5-seed1", None, Some(0.5), None),
    ("ideal-p0.8-l32-seed1", None, Some(0.8), Some(32)),
    (
        "pcmos-sa1100-seed1",
        Some("hw-models/pcmos-sa1100.json"),
        None,
        None,
    ),
    (
        "pcmos-sa1100-nonideal-seed1",
        Some("hw-models/pcmos-sa1100-nonideal.json"),
        None,
        None,
    ),
    (
        "pcmos-modern-seed1",
        Some("hw-models/pcmos-modern.json"),
        None,
        None,
    ),
    ("cmos-lfsr-seed1", Some("hw-models/cmos-lfsr.json"), None, None),
    (
        "software-baseline-seed1",
        Some("hw-models/software-baseline.json"),
        None,
        None,
    ),
];

#[test]
fn golden_traces_re_record_bit_identically() {
    let dir = tempfile::tempdir().unwrap();
    for (name, hw, keep, lanes) in GOLDEN {
        let golden = Path::new("traces").join(format!("{name}.psmask"));
        let args = SourceSpec {
            hw: hw.map(PathBuf::from),
            ideal: hw.is_none(),
            keep,
            lanes,
            seed: 1,
            precision_bits: 16,
            ..Default::default()
        };
        let fresh = dir.path().join(format!("{name}.psmask"));
        record(&args, 32768, &fresh).unwrap();
        let (gh, gw) = read_trace(&golden).unwrap_or_else(|e| panic!("{}", e.message));
        let (fh, fw) = read_trace(&fresh).unwrap();
        let differing = gw.iter().zip(&fw).filter(|(a, b)| a != b).count();
        assert_eq!(
            differing,
            0,
            "{name}: {differing} of {} payload words differ from the golden trace; if the change \
             is intended, re-record it (traces/README.md)",
            gw.len()
        );
        assert_eq!(
            gh,
            fh,
            "{name}: header differs (was {} edited?)",
            hw.unwrap_or("the source")
        );
        // And the files are byte-identical (same layout, same checksums).
        assert_eq!(
            std::fs::read(&golden).unwrap(),
            std::fs::read(&fresh).unwrap(),
            "{name}"
        );
    }
}
