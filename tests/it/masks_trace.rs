//! Trace files end to end: record → dump raw → re-read gives the same bits; every corruption
//! is detected with a message naming it; replay serves the recorded bits, and running out of
//! them is an error unless wrapping; the CLI's exit codes.

use crate::common;
use crate::common::psoc_cmd;
use psoc::hw::KeepP;
use psoc::mask::dump::{DumpFormat, dump};
use psoc::mask::open::record;
use psoc::mask::trace::{self, TraceHeader, read_trace, verify_trace};
use psoc::mask::{Ideal, MaskSource, MaskVec, Replay};
use psoc::mask::{OpenSpec, SourceSpec};
use std::path::{Path, PathBuf};

fn ideal_args(keep: f64, seed: u64, lanes: Option<u32>) -> OpenSpec {
    OpenSpec {
        keep: Some(KeepP::new(keep).unwrap()),
        lanes,
        seed,
        ..OpenSpec::new(SourceSpec::Ideal)
    }
}

fn bits_of(words: &[u64], n: u64) -> Vec<bool> {
    (0..n)
        .map(|k| words[(k / 64) as usize] >> (k % 64) & 1 == 1)
        .collect()
}

#[test]
fn record_dump_raw_reread_gives_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("a.psmask");
    // An odd length (not a multiple of 8 or 64), 3 lanes.
    let n = 3 * 4099u64;
    record(&ideal_args(0.8, 5, Some(3)), n, &t).unwrap();
    let (h, words) = read_trace(&t).unwrap();
    assert_eq!((h.bit_count, h.lanes, h.seed), (n, 3, 5));
    assert_eq!(h.keep_p, 52429.0 / 65536.0);
    // The recorded bits are the source's bits.
    let mut src = Ideal::new(KeepP::new(0.8).unwrap(), 5).unwrap();
    let mut v = MaskVec::repeat(false, n as usize);
    src.fill(&mut v).unwrap();
    assert_eq!(bits_of(&words, n), v.iter().by_vals().collect::<Vec<_>>());
    // Raw dump: exactly the payload bytes.
    let raw = dir.path().join("a.raw");
    dump(&t, DumpFormat::Raw, Some(&raw)).unwrap();
    let bytes = std::fs::read(&raw).unwrap();
    assert_eq!(bytes.len() as u64, n.div_ceil(8));
    let back: Vec<bool> = (0..n)
        .map(|k| bytes[(k / 8) as usize] >> (k % 8) & 1 == 1)
        .collect();
    assert_eq!(back, bits_of(&words, n));
    // ASCII dump: one line per cycle of 3 bits.
    let asc = dir.path().join("a.txt");
    dump(&t, DumpFormat::Ascii, Some(&asc)).unwrap();
    let text = std::fs::read_to_string(&asc).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len() as u64, n / 3);
    let joined: Vec<bool> = lines.concat().bytes().map(|c| c == b'1').collect();
    assert_eq!(joined, bits_of(&words, n));
    // VCD dump: a header and one vector value per cycle, lane L−1 first.
    let vcd = dir.path().join("a.vcd");
    dump(&t, DumpFormat::Vcd, Some(&vcd)).unwrap();
    let text = std::fs::read_to_string(&vcd).unwrap();
    assert!(text.contains("$enddefinitions $end"));
    let vals: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with('b'))
        .map(|l| l[1..].split(' ').next().unwrap())
        .collect();
    assert_eq!(vals.len() as u64, n / 3);
    let first: String = bits_of(&words, 3)
        .iter()
        .rev()
        .map(|&b| if b { '1' } else { '0' })
        .collect();
    assert_eq!(vals[0], first);
}

#[test]
fn replay_serves_the_trace_and_runs_out_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("r.psmask");
    record(&ideal_args(0.7, 9, None), 1000, &t).unwrap();
    let (_, words) = read_trace(&t).unwrap();
    let want = bits_of(&words, 1000);
    let mut r = Replay::open(&t, false).unwrap();
    assert_eq!(
        r.keep_p(),
        Ideal::new(KeepP::new(0.7).unwrap(), 9).unwrap().keep_p()
    );
    let mut got = Vec::new();
    for len in [1usize, 63, 200, 736] {
        let mut v = MaskVec::repeat(false, len);
        r.fill(&mut v).unwrap();
        got.extend(v.iter().by_vals());
    }
    assert_eq!(got, want);
    let mut one = MaskVec::repeat(false, 1);
    let e = r.fill(&mut one).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.message.contains("out of mask bits") && e.message.contains("1000"),
        "{}",
        e.message
    );
    assert!(e.message.contains("--wrap"), "{}", e.message);
    // With wrap the trace starts over.
    let mut w = Replay::open(&t, true).unwrap();
    let mut v = MaskVec::repeat(false, 2500);
    w.fill(&mut v).unwrap();
    let got: Vec<bool> = v.iter().by_vals().collect();
    assert_eq!(&got[..1000], &want[..]);
    assert_eq!(&got[1000..2000], &want[..]);
    assert_eq!(&got[2000..], &want[..500]);
    assert_eq!(w.wraps(), 2);
}

fn write_sample(dir: &Path) -> (PathBuf, Vec<u8>) {
    let t = dir.join("c.psmask");
    record(&ideal_args(0.5, 3, Some(2)), 2 * 300, &t).unwrap();
    let bytes = std::fs::read(&t).unwrap();
    (t, bytes)
}

#[test]
fn every_single_byte_corruption_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let (_, good) = write_sample(dir.path());
    let bad = dir.path().join("bad.psmask");
    // Every byte position (header, payload, both checksums), three kinds of damage each.
    for pos in 0..good.len() {
        for flip in [0x01u8, 0x80, 0xff] {
            let mut b = good.clone();
            b[pos] ^= flip;
            std::fs::write(&bad, &b).unwrap();
            let e = verify_trace(&bad)
                .err()
                .unwrap_or_else(|| panic!("byte {pos} xor {flip:#04x} of {} not detected", good.len()));
            assert_eq!(e.exit_code(), 2, "byte {pos}: {}", e.message);
            assert!(e.message.contains("bad.psmask"), "names the file: {}", e.message);
            // Replay refuses it too, before serving any bit.
            assert!(Replay::open(&bad, true).is_err());
        }
    }
}

#[test]
fn structural_damage_has_specific_messages() {
    let dir = tempfile::tempdir().unwrap();
    let (_, good) = write_sample(dir.path());
    let bad = dir.path().join("bad.psmask");
    let check = |bytes: &[u8], want: &str| {
        std::fs::write(&bad, bytes).unwrap();
        let e = verify_trace(&bad).unwrap_err();
        assert!(e.message.contains(want), "want {want:?}: {}", e.message);
    };
    // Wrong magic, wrong version.
    let mut b = good.clone();
    b[0] = b'X';
    check(&b, "not a psoc mask trace");
    let mut b = good.clone();
    b[8] = 2;
    check(&b, "unsupported trace format version 2");
    // Truncated anywhere: in the preamble, the header, the payload, the checksum.
    for cut in [0usize, 5, 16, 40, good.len() - 50, good.len() - 1] {
        check(&good[..cut], "truncated");
    }
    // Oversized: bytes after the checksum.
    let mut b = good.clone();
    b.extend_from_slice(&[0, 0, 0]);
    check(&b, "oversized");
    // A header length field far beyond the file is refused before any allocation.
    let mut b = good.clone();
    b[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    check(&b, "header length");
    let mut b = good.clone();
    b[12..16].copy_from_slice(&60_000u32.to_le_bytes());
    check(&b, "truncated");
    // Payload damage (one bit in the middle): the checksum catches it.
    let mut b = good.clone();
    let mid = good.len() - 40;
    b[mid] ^= 0x10;
    check(&b, "checksum mismatch");
}

#[test]
fn a_header_claiming_a_huge_payload_is_rejected_by_size() {
    // A well-formed header (valid header CRC) declaring 2^40 bits, on a file of 100 bytes.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.psmask");
    let h = TraceHeader {
        arch_name: "ideal".into(),
        arch_hash: [0; 32],
        keep_p: 0.5,
        seed: 0,
        lanes: 1,
        bit_count: 64,
        params_json: "{}".into(),
    };
    trace::write_trace(&p, &h, &[0x1234]).unwrap();
    let mut b = std::fs::read(&p).unwrap();
    // bit_count sits at body offset 52 (see docs/traces.md); re-seal the header CRC.
    b[16 + 52..16 + 60].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let hl = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    let crc = crc32fast::hash(&b[..16 + hl]);
    b[16 + hl..20 + hl].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    let e = verify_trace(&p).unwrap_err();
    assert!(
        e.message.contains("truncated") && e.message.contains("1099511627776"),
        "{}",
        e.message
    );
}

#[test]
fn cli_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("x.psmask");
    let st = psoc_cmd()
        .args([
            "masks", "record", "--ideal", "--keep", "0.8", "--bits", "65536", "--seed", "1", "-o",
        ])
        .arg(&t)
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    // Analysed against its own p: passes (exit 0). Against a wrong p: the binomial test
    // fails (exit 3) and says so.
    let ok = psoc_cmd().args(["masks", "analyze"]).arg(&t).output().unwrap();
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    let bad = psoc_cmd()
        .args(["masks", "analyze", "--keep", "0.75", "--json"])
        .arg(&t)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&bad.stdout).unwrap();
    assert_eq!(v["verdict"], "fail");
    let bin = v["tests"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "binomial")
        .unwrap();
    assert_eq!(bin["verdict"], "fail");
    // Bad input: exit 2 with a message naming the problem.
    for args in [
        vec!["masks", "analyze", "--ideal"],
        vec!["masks", "analyze", "--ideal", "--keep", "1.5"],
        vec![
            "masks",
            "record",
            "--ideal",
            "--keep",
            "0.8",
            "--bits",
            "10",
            "--lanes",
            "3",
            "-o",
            "/dev/null/x",
        ],
        vec![
            "masks",
            "analyze",
            "--hw",
            "hw-models/pcmos-sa1100.json",
            "--keep",
            "0.3",
        ],
        vec!["masks", "dump", "/nonexistent.psmask"],
    ] {
        let o = psoc_cmd().args(&args).output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            String::from_utf8_lossy(&o.stderr).starts_with("error: "),
            "{args:?}"
        );
    }
    // A damaged trace: exit 2, nothing written by dump.
    let mut b = std::fs::read(&t).unwrap();
    let n = b.len();
    b[n - 10] ^= 1;
    std::fs::write(&t, &b).unwrap();
    let out = dir.path().join("dump.raw");
    let o = psoc_cmd()
        .args(["masks", "dump"])
        .arg(&t)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    common::bad(&o, &[]);
    assert!(!out.exists());
}

#[test]
fn cli_replay_source_and_wrap() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("w.psmask");
    let st = psoc_cmd()
        .args([
            "masks", "record", "--ideal", "--keep", "0.5", "--bits", "4096", "-o",
        ])
        .arg(&t)
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    // Copying a trace through --replay gives the same bits.
    let c = dir.path().join("copy.psmask");
    let st = psoc_cmd()
        .args(["masks", "record", "--replay"])
        .arg(&t)
        .args(["--bits", "4096", "-o"])
        .arg(&c)
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    assert_eq!(read_trace(&t).unwrap().1, read_trace(&c).unwrap().1);
    // Asking for more bits than the trace holds: a clear error, unless --wrap.
    let o = psoc_cmd()
        .args(["masks", "record", "--replay"])
        .arg(&t)
        .args(["--bits", "5000", "-o"])
        .arg(dir.path().join("long.psmask"))
        .output()
        .unwrap();
    common::bad(&o, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("out of mask bits") && err.contains("--wrap"),
        "{err}"
    );
    assert!(!dir.path().join("long.psmask").exists(), "no partial output");
    let long = dir.path().join("long2.psmask");
    let st = psoc_cmd()
        .args(["masks", "record", "--wrap", "--replay"])
        .arg(&t)
        .args(["--bits", "5000", "-o"])
        .arg(&long)
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    let a = bits_of(&read_trace(&t).unwrap().1, 4096);
    let b = bits_of(&read_trace(&long).unwrap().1, 5000);
    assert_eq!(&b[..4096], &a[..]);
    assert_eq!(&b[4096..], &a[..904]);
}
