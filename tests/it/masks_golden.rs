//! Golden traces (`traces/*.psmask`): re-record each with the command in `traces/README.md`
//! and require the same bits and the same header. Pins the value stability of the ideal
//! source, the lane banks and the coprocessor for fixed seeds.

use psoc::hw::KeepP;
use psoc::mask::open::record;
use psoc::mask::trace::read_trace;
use psoc::mask::{OpenSpec, SourceSpec};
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
        let source = hw.map_or(SourceSpec::Ideal, |h| SourceSpec::Hw(PathBuf::from(h)));
        let args = OpenSpec {
            keep: keep.map(|k| KeepP::new(k).unwrap()),
            lanes,
            ..OpenSpec::new(source)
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

/// A delay model changes when bits arrive, never which bits: the delay file's trace has the
/// golden pcmos-sa1100 payload at the file's own p = 0.8 (where the 50 MHz design clock binds)
/// and pcmos-sa1100's payload at p = 0.7 (where f_max ≈ 24.8 MHz does); its header records
/// the clock the coprocessor ran at.
#[test]
fn a_delay_model_moves_the_clock_but_not_the_bits() {
    let dir = tempfile::tempdir().unwrap();
    let rec = |hw: &str, keep: Option<f64>, name: &str| {
        let args = OpenSpec {
            keep: keep.map(|k| KeepP::new(k).unwrap()),
            ..OpenSpec::new(SourceSpec::Hw(PathBuf::from(hw)))
        };
        let out = dir.path().join(name);
        record(&args, 32768, &out).unwrap();
        read_trace(&out).unwrap()
    };
    let clock = |h: &psoc::mask::trace::TraceHeader| -> f64 {
        let v: serde_json::Value = serde_json::from_str(&h.params_json).unwrap();
        v["coproc_clock_hz"].as_f64().unwrap()
    };
    let (_, golden) = read_trace(Path::new("traces/pcmos-sa1100-seed1.psmask")).unwrap();
    let (h, w) = rec("hw-models/pcmos-sa1100-delay.json", None, "d.psmask");
    assert_eq!(w, golden);
    assert_eq!(clock(&h), 50e6);
    let (h, w) = rec("hw-models/pcmos-sa1100-delay.json", Some(0.7), "d07.psmask");
    let (h0, w0) = rec("hw-models/pcmos-sa1100.json", Some(0.7), "p07.psmask");
    assert_eq!(w, w0);
    assert_eq!(clock(&h0), 50e6);
    assert!(clock(&h) < 25e6 && clock(&h) > 24e6, "{}", clock(&h));
}
