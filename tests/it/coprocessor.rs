//! The cycle-level coprocessor: accounting invariants, stalls against closed forms, clock
//! gating, the exact bit stream the host sees, and the VCD waveform parsed back.

use crate::common;
use crate::common::psoc_in_root;
use psoc::chip::bank::{LaneBank, LaneEvents};
use psoc::chip::clock::ClockRatio;
use psoc::chip::ledger::{Entry, Ledger};
use psoc::chip::prices::CoprocPrices;
use psoc::chip::soc::Soc;
use psoc::hw::{HwModel, KeepP};
use serde_json::{Value, json};

/// The shipped SA-1100 PCMOS model with fields overridden by `patch` (JSON merge, one level
/// of nesting per key path "a.b.c").
fn model_with(patch: &[(&str, Value)]) -> HwModel {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hw-models/pcmos-sa1100.json"
    ))
    .unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    for (path, val) in patch {
        let mut cur = &mut v;
        let parts: Vec<&str> = path.split('.').collect();
        for p in &parts[..parts.len() - 1] {
            cur = cur.get_mut(*p).unwrap();
        }
        cur[parts[parts.len() - 1]] = val.clone();
    }
    HwModel::from_json_str(&v.to_string(), "test model").unwrap()
}

/// Bit k of the reference stream: a fixed hash of k (SplitMix64 finaliser), so any skipped,
/// repeated or reordered bit is caught.
fn ref_bit(k: u64) -> bool {
    let mut z = k.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) & 1 == 1
}

/// A bank whose output stream (cycle-major, as `LaneBank` defines) is `ref_bit(k)`.
struct PatternBank {
    lanes: usize,
    next_bit: u64,
}

impl LaneBank for PatternBank {
    fn lanes(&self) -> usize {
        self.lanes
    }
    fn fill_words(&mut self, words: &mut [u64]) -> LaneEvents {
        assert_eq!(words.len() * 64 % self.lanes, 0);
        for w in words.iter_mut() {
            let mut v = 0u64;
            for b in 0..64 {
                v |= (ref_bit(self.next_bit) as u64) << b;
                self.next_bit += 1;
            }
            *w = v;
        }
        LaneEvents {
            evaluations: (words.len() * 64) as u64,
            ..Default::default()
        }
    }
}

fn soc_with_pattern(model: &HwModel) -> Soc {
    let lanes = model.mask_generator.coproc().unwrap().lanes as usize;
    let op = psoc::chip::factory::operating_point(model, None).unwrap();
    let prices = CoprocPrices::from_model(model, Some(&op)).unwrap();
    Soc::with_bank(model, Box::new(PatternBank { lanes, next_bit: 0 }), prices, op.p).unwrap()
}

fn get(out: &[u64], i: u64) -> bool {
    (out[(i / 64) as usize] >> (i % 64)) & 1 == 1
}

/// Invariants that must hold after any operation.
fn check_invariants(soc: &Soc, model: &HwModel) {
    let led = soc.ledger();
    let st = soc.stats();
    // Bits are conserved.
    assert_eq!(
        st.bits_produced,
        st.bits_consumed + st.bits_in_fifo + st.bits_held_by_host + st.bits_discarded,
        "{st:?}"
    );
    // The entries sum to the total, and split exactly into host and coprocessor sides.
    let sum: f64 = Entry::ALL.iter().map(|&e| led.get(e).energy_j).sum();
    assert_eq!(sum, led.energy_j());
    let split = led.host_energy_j() + led.coproc_energy_j();
    assert!((split - sum).abs() <= 1e-12 * sum.abs().max(1e-300));
    for e in Entry::ALL {
        let t = led.get(e);
        assert!(t.energy_j >= 0.0 && t.energy_j.is_finite(), "{e:?} {t:?}");
    }
    // Every host cycle is accounted once.
    let host = [
        Entry::HostCompute,
        Entry::HostSoftwareRng,
        Entry::HostStall,
        Entry::HostBusWait,
    ]
    .iter()
    .map(|&e| led.get(e).count)
    .sum::<u64>();
    assert_eq!(host, led.host_cycles);
    if let Some(c) = soc.coprocessor() {
        // The coprocessor has run exactly to the host's time, and every cycle is one of three.
        let due = c.clock_ratio().coproc_cycles_by(led.host_cycles);
        assert_eq!(c.cycles(), due);
        assert_eq!(
            st.coproc_cycles_active + st.coproc_cycles_gated + st.coproc_cycles_discarded,
            due
        );
        assert_eq!(led.get(Entry::CoprocLeakage).count, due);
        assert_eq!(led.get(Entry::ClockGated).count, st.coproc_cycles_gated);
        assert_eq!(led.get(Entry::FifoWrite).count, st.fifo_words_written);
        assert_eq!(led.get(Entry::FifoRead).count, st.fifo_words_read);
        assert_eq!(led.get(Entry::BusTransfer).count, st.fifo_words_read);
        assert_eq!(led.get(Entry::DiscardedBits).count, st.bits_discarded);
        let w = c.word_bits();
        assert!(st.bits_in_fifo <= c.depth_words() * w + w.saturating_sub(1));
        assert!(st.fifo_max_words <= c.depth_words());
        assert!(st.bits_held_by_host < w);
        assert_eq!(
            st.bits_produced,
            (st.coproc_cycles_active + st.coproc_cycles_discarded) * c.lanes()
        );
        let _ = model;
    }
}

#[test]
fn clock_ratio_is_exact() {
    let r = ClockRatio::new(50e6, 206e6).unwrap();
    assert_eq!((r.num, r.den, r.exact), (25, 103, true));
    assert_eq!(r.coproc_cycles_by(206), 50);
    assert_eq!(r.coproc_cycles_by(205), 49);
    assert_eq!(r.host_cycle_of(50), 206);
    assert_eq!(r.host_cycle_of(49), 202); // 49·103/25 = 201.88
    // No drift after 10^15 host cycles.
    assert_eq!(
        r.coproc_cycles_by(206_000_000_000_000_000),
        50_000_000_000_000_000
    );
    let r = ClockRatio::new(1e10, 32768.5).unwrap();
    assert!(r.exact);
    assert_eq!(r.coproc_cycles_by(65537), 20_000_000_000); // 65537 / 32768.5 = 2 exactly
}

#[test]
fn accounting_invariants_hold_across_shapes_and_demands() {
    // Lanes below, equal to and above the bus width; gating on and off; clocks slower and
    // faster than the host; bursts of various sizes.
    let shapes = [
        (8u32, 32u32, 4u32, true, 50e6, 2u32),
        (32, 32, 16, true, 50e6, 2),
        (64, 32, 3, false, 300e6, 0),
        (96, 32, 5, true, 77e6, 1),
        (4, 64, 2, false, 13e6, 3),
        (128, 128, 1, true, 1e9, 0),
    ];
    for (lanes, width, depth, gating, clk, lat) in shapes {
        let m = model_with(&[
            ("mask_generator.lanes", json!(lanes)),
            ("bus.width_bits", json!(width)),
            ("mask_generator.fifo_depth_words", json!(depth)),
            ("mask_generator.clock_gating", json!(gating)),
            ("mask_generator.clock_hz", json!(clk)),
            ("bus.latency_cycles", json!(lat)),
        ]);
        let mut soc = soc_with_pattern(&m);
        let mut out = vec![0u64; 64];
        let mut taken = 0u64;
        for i in 0..400u64 {
            soc.host_compute((i * 37) % 211).unwrap();
            check_invariants(&soc, &m);
            let n = ((i * 53) % 300) as usize;
            soc.take_bits(n, &mut out).unwrap();
            check_invariants(&soc, &m);
            if gating {
                // With gating nothing is lost: the host sees the bank's stream exactly.
                for k in 0..n as u64 {
                    assert_eq!(
                        get(&out, k),
                        ref_bit(taken + k),
                        "shape {lanes}/{width} bit {}",
                        taken + k
                    );
                }
            }
            taken += n as u64;
        }
        assert_eq!(soc.stats().bits_consumed, taken);
    }
}

#[test]
fn without_gating_the_host_sees_the_stream_minus_whole_discarded_cycles() {
    // L = 8 lanes into 32-bit words: discarded cycles are whole cycles of 8 bits, and the
    // bits kept are the stream with those cycles cut out, in order.
    let m = model_with(&[
        ("mask_generator.lanes", json!(8)),
        ("mask_generator.fifo_depth_words", json!(2)),
        ("mask_generator.clock_gating", json!(false)),
    ]);
    let mut soc = soc_with_pattern(&m);
    let mut out = vec![0u64; 1];
    let mut got = Vec::new();
    for _ in 0..200 {
        soc.host_compute(500).unwrap();
        soc.take_bits(32, &mut out).unwrap();
        got.extend((0..32).map(|k| get(&out, k)));
    }
    let st = soc.stats();
    assert!(st.bits_discarded > 0);
    // Match greedily: every received cycle of 8 bits is the next matching cycle of the stream.
    let mut cyc = 0u64;
    for chunk in got.chunks(8) {
        let matches = |c: u64| (0..8).all(|i| ref_bit(c * 8 + i) == chunk[i as usize]);
        let mut tries = 0;
        while !matches(cyc) {
            cyc += 1;
            tries += 1;
            assert!(tries < 10_000, "received cycle not found in the stream");
        }
        cyc += 1;
    }
    check_invariants(&soc, &m);
}

#[test]
fn no_stalls_when_bandwidth_exceeds_demand() {
    // 32 lanes at 50 MHz give 32·50/206 ≈ 7.8 bits per host cycle; the host needs 1.
    let m = model_with(&[]);
    let mut soc = soc_with_pattern(&m);
    psoc::epp::synthetic::drive_demand(&mut soc, 200_000, 1.0, 32).unwrap();
    let led = soc.ledger();
    assert_eq!(led.get(Entry::HostStall).count, 0);
    assert_eq!(soc.stats().stall_events, 0);
    assert_eq!(soc.stats().bits_consumed, 200_000);
    assert!(led.get(Entry::ClockGated).count > 0, "the FIFO fills and gates");
    check_invariants(&soc, &m);
}

/// Host timeline when the lanes cannot keep up: the j-th word (j ≥ 1) is complete at
/// coprocessor cycle j·W/L and visible at host cycle ⌈j·(W/L)·f_h/f_c⌉; the host issues its
/// j-th read H cycles after the previous read's transfer ended and waits for that word, then
/// holds the bus λ cycles. Returns the total stall cycles and the number of stalls.
fn stall_closed_form(words: u64, cycles_per_word: u64, ratio: ClockRatio, h: u64, lat: u64) -> (u64, u64) {
    let mut end = 0u64;
    let (mut stall, mut events) = (0u64, 0u64);
    for j in 1..=words {
        let ready = ratio.host_cycle_of(j * cycles_per_word);
        let ask = end + h;
        stall += ready.saturating_sub(ask);
        events += (ready > ask) as u64;
        end = ask.max(ready) + lat;
    }
    (stall, events)
}

#[test]
fn stalls_match_the_closed_form_when_demand_exceeds_bandwidth() {
    for (lanes, clk, h, lat) in [
        (1u32, 206e6, 5u64, 2u32),
        (2, 150e6, 0, 0),
        (4, 61e6, 3, 1),
        (8, 206e6, 1, 3),
    ] {
        let m = model_with(&[
            ("mask_generator.lanes", json!(lanes)),
            ("mask_generator.clock_hz", json!(clk)),
            ("bus.latency_cycles", json!(lat)),
            ("mask_generator.fifo_depth_words", json!(4)),
        ]);
        let mut soc = soc_with_pattern(&m);
        let words = 500u64;
        let mut out = [0u64; 1];
        for _ in 0..words {
            soc.host_compute(h).unwrap();
            soc.take_bits(32, &mut out).unwrap();
        }
        let ratio = soc.coprocessor().unwrap().clock_ratio();
        let (expect, events) = stall_closed_form(words, 32 / lanes as u64, ratio, h, lat as u64);
        let led = soc.ledger();
        assert!(expect > 0);
        assert_eq!(
            led.get(Entry::HostStall).count,
            expect,
            "lanes {lanes} clock {clk}"
        );
        assert_eq!(led.host_cycles, words * h + expect + words * lat as u64);
        assert_eq!(soc.stats().stall_events, events);
        check_invariants(&soc, &m);
    }
}

#[test]
fn steady_state_stall_per_word_in_closed_form() {
    // f_c = f_h, one lane, 32-bit words: a word every 32 cycles. With H + λ < 32 the host
    // stalls 32 − H on the first word and 32 − H − λ on every later one.
    let (h, lat) = (7u64, 3u32);
    let m = model_with(&[
        ("mask_generator.lanes", json!(1)),
        ("mask_generator.clock_hz", json!(206e6)),
        ("bus.latency_cycles", json!(lat)),
    ]);
    let mut soc = soc_with_pattern(&m);
    let words = 1000u64;
    let mut out = [0u64; 1];
    for _ in 0..words {
        soc.host_compute(h).unwrap();
        soc.take_bits(32, &mut out).unwrap();
    }
    let expect = (32 - h) + (words - 1) * (32 - h - lat as u64);
    assert_eq!(soc.ledger().get(Entry::HostStall).count, expect);
    let sf = soc.ledger().stall_fraction();
    assert!((sf - expect as f64 / (32 * words + lat as u64) as f64).abs() < 1e-12);
}

#[test]
fn a_full_fifo_gates_the_lanes_and_without_gating_discards() {
    // No demand: the FIFO fills with D words in D·W/L cycles, then every cycle is gated.
    for gating in [true, false] {
        let m = model_with(&[
            ("mask_generator.lanes", json!(8)),
            ("mask_generator.fifo_depth_words", json!(5)),
            ("mask_generator.clock_gating", json!(gating)),
        ]);
        let mut soc = soc_with_pattern(&m);
        soc.host_compute(10_000).unwrap();
        let led = soc.ledger();
        let total = soc.coprocessor().unwrap().cycles();
        assert_eq!(total, 10_000 * 50 / 206);
        let fill_cycles = 5 * 32 / 8;
        let st = soc.stats();
        assert_eq!(st.coproc_cycles_active, fill_cycles);
        assert_eq!(st.bits_in_fifo, 5 * 32);
        assert_eq!(led.get(Entry::CoprocLeakage).count, total);
        let p = soc.coprocessor().unwrap().prices().clone();
        if gating {
            assert_eq!(led.get(Entry::ClockGated).count, total - fill_cycles);
            assert_eq!(led.get(Entry::SwitchEval).count, fill_cycles * 8);
            // Noise source off while gated: charged only for the active cycles.
            assert_eq!(led.get(Entry::NoiseSource).count, fill_cycles);
            assert_eq!(st.bits_discarded, 0);
        } else {
            assert_eq!(led.get(Entry::ClockGated).count, 0);
            assert_eq!(st.coproc_cycles_discarded, total - fill_cycles);
            assert_eq!(led.get(Entry::DiscardedBits).count, (total - fill_cycles) * 8);
            assert_eq!(led.get(Entry::SwitchEval).count, total * 8);
            let e = led.get(Entry::SwitchEval).energy_j;
            assert!((e - (total * 8) as f64 * p.switch_energy_j).abs() <= 1e-9 * e);
        }
        check_invariants(&soc, &m);
    }
}

#[test]
fn energies_are_priced_from_the_file() {
    let m = model_with(&[]);
    let mut soc = Soc::new(&m, None, 7).unwrap();
    psoc::epp::synthetic::drive_demand(&mut soc, 100_000, 0.5, 32).unwrap();
    let led = soc.ledger();
    let p = soc.coprocessor().unwrap().prices().clone();
    let pc = m.mask_generator.pcmos().unwrap();
    let vdd = psoc::physics::vdd_for_p(0.8, 0.4);
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    assert!(rel(p.switch_energy_j, pc.capacitance_f * vdd * vdd));
    let evals = led.get(Entry::SwitchEval).count;
    assert!(rel(
        led.get(Entry::SwitchEval).energy_j,
        evals as f64 * pc.capacitance_f * vdd * vdd
    ));
    assert!(rel(
        led.get(Entry::Latch).energy_j,
        evals as f64 * pc.latch_energy_j
    ));
    let nc = led.get(Entry::NoiseSource).count;
    assert!(rel(
        led.get(Entry::NoiseSource).energy_j,
        nc as f64 * pc.noise_source_power_w / 50e6
    ));
    let lc = led.get(Entry::CoprocLeakage).count;
    assert!(rel(
        led.get(Entry::CoprocLeakage).energy_j,
        lc as f64 * 1e-6 / 50e6
    ));
    let bt = led.get(Entry::BusTransfer).count;
    assert!(rel(led.get(Entry::BusTransfer).energy_j, bt as f64 * 2e-11));
    let hc = led.get(Entry::HostCompute).count;
    assert_eq!(hc, 100_000);
    assert!(rel(led.get(Entry::HostCompute).energy_j, hc as f64 * 1.36e-9));
    assert!(rel(
        led.get(Entry::HostBusWait).energy_j,
        (bt * 2) as f64 * 1.36e-9
    ));
    check_invariants(&soc, &m);
}

#[test]
fn static_activity_prices_rising_transitions() {
    let m = model_with(&[
        ("mask_generator.pcmos.activity", json!("static")),
        ("mask_generator.lanes", json!(8)),
    ]);
    let mut soc = soc_with_pattern(&m);
    let mut out = vec![0u64; 2];
    for _ in 0..50 {
        soc.host_compute(300).unwrap();
        soc.take_bits(100, &mut out).unwrap();
    }
    // Count the stream's rising transitions per lane over the cycles that ran (all active
    // here or gated; gated cycles evaluate nothing).
    let st = soc.stats();
    let cycles = st.coproc_cycles_active;
    let mut rising = 0u64;
    for t in 0..cycles {
        for i in 0..8u64 {
            let prev = if t == 0 { false } else { ref_bit((t - 1) * 8 + i) };
            if !prev && ref_bit(t * 8 + i) {
                rising += 1;
            }
        }
    }
    let led = soc.ledger();
    let p = soc.coprocessor().unwrap().prices().clone();
    assert!(p.static_activity);
    let e = led.get(Entry::SwitchEval).energy_j;
    let want = rising as f64 * p.switch_energy_j;
    assert!((e - want).abs() <= 1e-9 * want, "{e} vs {want}");
    assert_eq!(led.get(Entry::SwitchEval).count, cycles * 8);

    // With the real PCMOS banks (fast and exact), whose own transition counts the
    // coprocessor cross-checks batch by batch, a static switch costs about p(1−p) of a
    // dynamic one per evaluation (i.i.d. bits rise with probability (1−p)·p).
    for nonideal in [false, true] {
        let m = model_with(&[
            ("mask_generator.pcmos.activity", json!("static")),
            (
                "mask_generator.pcmos.nonideal.common_mode_fraction",
                json!(if nonideal { 0.2 } else { 0.0 }),
            ),
        ]);
        let mut soc = Soc::new(&m, None, 9).unwrap();
        psoc::epp::synthetic::drive_demand(&mut soc, 200_000, 7.0, 32).unwrap();
        let led = soc.ledger();
        let p = soc.coprocessor().unwrap().prices().switch_energy_j;
        let evals = led.get(Entry::SwitchEval).count as f64;
        let per_eval = led.get(Entry::SwitchEval).energy_j / (evals * p);
        // 1.4 M evaluations: the rising rate 0.8·0.2 = 0.16 has sd ≈ 3e-4 (i.i.d.); ±0.01
        // also covers the small change common-mode noise makes.
        assert!((per_eval - 0.16).abs() < 0.01, "nonideal {nonideal}: {per_eval}");
    }
}

#[test]
fn software_baseline_charges_cycles_per_bit() {
    let m = model_with(&[("host.software_rng.cycles_per_bit", json!(2.5))]);
    let mut soc = Soc::software(&m, 0.8, 3).unwrap();
    let mut out = vec![0u64; 2];
    soc.take_bits(3, &mut out).unwrap(); // ⌈7.5⌉ = 8 cycles
    assert_eq!(soc.ledger().get(Entry::HostSoftwareRng).count, 8);
    soc.take_bits(3, &mut out).unwrap(); // ⌈15⌉ − 8 = 7
    assert_eq!(soc.ledger().get(Entry::HostSoftwareRng).count, 15);
    soc.take_bits(100, &mut out).unwrap();
    assert_eq!(soc.ledger().get(Entry::HostSoftwareRng).count, 265);
    assert_eq!(soc.host_cycles(), 265);
    let e = soc.ledger().energy_j();
    assert!((e - 265.0 * 1.36e-9).abs() < 1e-20);
    check_invariants(&soc, &m);
}

#[test]
fn host_side_energy_without_time_joins_the_ledger() {
    let m = model_with(&[]);
    let mut soc = Soc::new(&m, None, 2).unwrap();
    soc.host_compute(100).unwrap();
    soc.charge_host(Entry::HostMac, 50, 50.0 * 2e-12).unwrap();
    soc.charge_host(Entry::HostMemory, 10, 10.0 * 5e-12).unwrap();
    assert_eq!(soc.ledger().get(Entry::HostMac).count, 50);
    assert_eq!(soc.host_cycles(), 100);
    assert!(soc.charge_host(Entry::HostCompute, 1, 1e-9).is_err());
    assert!(soc.charge_host(Entry::SwitchEval, 1, 1e-9).is_err());
    assert!(soc.charge_host(Entry::HostMac, 1, -1.0).is_err());
    assert!(soc.charge_host(Entry::HostMac, 1, f64::NAN).is_err());
    check_invariants(&soc, &m);
}

#[test]
fn same_seed_same_bits_and_ledger() {
    let m = model_with(&[]);
    let run = |seed| {
        let mut soc = Soc::new(&m, Some(KeepP::new(0.7).unwrap()), seed).unwrap();
        let mut out = vec![0u64; 4];
        let mut all = Vec::new();
        for _ in 0..100 {
            soc.host_compute(90).unwrap();
            soc.take_bits(256, &mut out).unwrap();
            all.extend_from_slice(&out);
        }
        (all, soc.ledger().clone())
    };
    let (a, la) = run(5);
    let (b, lb) = run(5);
    let (c, _) = run(6);
    assert_eq!(a, b);
    assert_eq!(la, lb);
    assert_ne!(a, c);
    let ones: u64 = a.iter().map(|w| w.count_ones() as u64).sum();
    // 25,600 bits at p = 0.7: mean 17,920, sd 73; ±6 sd.
    assert!((ones as f64 - 17_920.0).abs() < 440.0, "{ones}");
}

#[test]
fn a_missing_energy_number_is_an_error() {
    // A model without one cannot be built: the file is refused when it loads.
    for key in ["fifo_read_energy_j", "leakage_power_w"] {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/hw-models/pcmos-sa1100.json"
        ))
        .unwrap();
        let mut v: Value = serde_json::from_str(&text).unwrap();
        v["mask_generator"].as_object_mut().unwrap().remove(key);
        let e = HwModel::from_json_str(&v.to_string(), "test model").unwrap_err();
        assert!(
            e.message.contains(&format!("mask_generator.{key}")) && e.message.contains("required"),
            "{e}"
        );
    }
    // A derived price that is not a finite energy (an operating point changed in code) is an
    // error when the table is built.
    let m = model_with(&[]);
    let op = psoc::chip::factory::operating_point(&m, None).unwrap();
    let mut op2 = op.clone();
    op2.latch_energy_j = f64::NAN;
    assert!(CoprocPrices::from_model(&m, Some(&op2)).is_err());
    // Kind software has no coprocessor prices at all.
    let sw = HwModel::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hw-models/software-baseline.json"
    )))
    .unwrap();
    assert!(CoprocPrices::from_model(&sw, None).is_err());
}

// ------------------------------------------------------------------------------------------
// VCD: write with `psoc simulate --vcd` and parse back.

#[derive(Debug, Default)]
struct Vcd {
    timescale: String,
    /// id → (name, width)
    vars: std::collections::HashMap<String, (String, usize)>,
    /// (time, id, value bits)
    changes: Vec<(u64, String, String)>,
}

fn parse_vcd(text: &str) -> Vcd {
    let mut v = Vcd::default();
    let mut toks = text.split_whitespace().peekable();
    let mut in_defs = true;
    let mut time: Option<u64> = None;
    while let Some(t) = toks.next() {
        if in_defs {
            match t {
                "$timescale" => {
                    let mut s = String::new();
                    for x in toks.by_ref() {
                        if x == "$end" {
                            break;
                        }
                        s += x;
                    }
                    v.timescale = s;
                }
                "$var" => {
                    let kind = toks.next().unwrap();
                    assert!(["wire", "reg", "integer"].contains(&kind), "var type {kind}");
                    let width: usize = toks.next().unwrap().parse().unwrap();
                    let id = toks.next().unwrap().to_string();
                    assert!(id.bytes().all(|b| (33..=126).contains(&b)), "identifier {id:?}");
                    let name = toks.next().unwrap().to_string();
                    let mut rest = toks.next().unwrap();
                    if rest.starts_with('[') {
                        rest = toks.next().unwrap();
                    }
                    assert_eq!(rest, "$end");
                    assert!(v.vars.insert(id, (name, width)).is_none(), "duplicate id");
                }
                "$enddefinitions" => {
                    assert_eq!(toks.next(), Some("$end"));
                    in_defs = false;
                }
                "$comment" | "$version" | "$date" | "$scope" | "$upscope" => {
                    for x in toks.by_ref() {
                        if x == "$end" {
                            break;
                        }
                    }
                }
                other => panic!("unexpected token in header: {other}"),
            }
            continue;
        }
        if let Some(ts) = t.strip_prefix('#') {
            let n: u64 = ts.parse().unwrap();
            if let Some(p) = time {
                assert!(n > p, "time {n} after {p} not increasing");
            }
            time = Some(n);
        } else if t == "$dumpvars" || t == "$end" {
        } else if let Some(bits) = t.strip_prefix('b') {
            let id = toks.next().unwrap().to_string();
            let (_, w) = v.vars.get(&id).expect("undeclared id");
            assert!(bits.len() <= *w && bits.chars().all(|c| "01xz".contains(c)));
            v.changes
                .push((time.expect("change before any time"), id, bits.to_string()));
        } else {
            let (val, id) = t.split_at(1);
            assert!("01xz".contains(val), "scalar value {t}");
            let (_, w) = v.vars.get(id).expect("undeclared id");
            assert_eq!(*w, 1);
            v.changes.push((
                time.expect("change before any time"),
                id.to_string(),
                val.to_string(),
            ));
        }
    }
    assert!(!in_defs, "no $enddefinitions");
    v
}

/// Run `psoc simulate --vcd` on the SA-1100 model, parse the dump and check it against the
/// run's JSON; returns the FIFO levels seen and the number of gated stretches.
fn check_vcd_run(cycles: &str, demand: &str) -> (Vec<u64>, u64, Value) {
    let dir = tempfile::tempdir().unwrap();
    let vcd = dir.path().join("run.vcd");
    let hw = concat!(env!("CARGO_MANIFEST_DIR"), "/hw-models/pcmos-sa1100.json");
    let args = [
        "simulate", "--hw", hw, "--cycles", cycles, "--demand", demand, "--json",
    ];
    let mut with_vcd = args.to_vec();
    with_vcd.extend(["--vcd", vcd.to_str().unwrap()]);
    let out = psoc_in_root(&with_vcd);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = std::fs::read_to_string(&vcd).unwrap();
    let v = parse_vcd(&text);
    assert_eq!(v.timescale, "1ps");
    let id_of = |name: &str| {
        v.vars
            .iter()
            .find(|(_, (n, _))| n == name)
            .map(|(id, _)| id.clone())
            .unwrap_or_else(|| panic!("{name}"))
    };
    for n in [
        "host_clk",
        "cop_clk",
        "gated",
        "stall",
        "bus_valid",
        "fifo_level",
        "lane0",
        "lane7",
    ] {
        id_of(n);
    }
    let rising = |name: &str| {
        let id = id_of(name);
        v.changes
            .iter()
            .filter(|(_, i, val)| *i == id && val == "1")
            .count() as u64
    };
    let host_cycles = j["ledger"]["host_cycles"].as_u64().unwrap();
    assert_eq!(rising("host_clk"), host_cycles);
    assert_eq!(rising("cop_clk"), host_cycles * 50 / 206);
    // One bus_valid pulse per transfer (latency 2 cycles, so pulses never merge here).
    assert_eq!(
        rising("bus_valid"),
        j["stats"]["fifo_words_read"].as_u64().unwrap()
    );
    assert_eq!(rising("stall"), j["stats"]["stall_events"].as_u64().unwrap());
    // The FIFO level stays within [0, depth] and ends at the words left in the FIFO.
    let fid = id_of("fifo_level");
    let levels: Vec<u64> = v
        .changes
        .iter()
        .filter(|(_, i, _)| *i == fid)
        .map(|(_, _, b)| u64::from_str_radix(b, 2).unwrap())
        .collect();
    assert!(levels.iter().all(|&l| l <= 16));
    assert_eq!(
        *levels.last().unwrap(),
        j["stats"]["bits_in_fifo"].as_u64().unwrap() / 32
    );
    // Same run, same bytes.
    let vcd2 = dir.path().join("run2.vcd");
    let mut again = args.to_vec();
    again.extend(["--vcd", vcd2.to_str().unwrap()]);
    assert!(psoc_in_root(&again).status.success());
    assert_eq!(std::fs::read(&vcd).unwrap(), std::fs::read(&vcd2).unwrap());
    // Tracing (cycle by cycle) gives the same counts as the bulk model.
    let plain = psoc_in_root(&args);
    let jp: Value = serde_json::from_slice(&plain.stdout).unwrap();
    assert_eq!(jp["ledger"]["host_cycles"], j["ledger"]["host_cycles"]);
    assert_eq!(jp["stats"], j["stats"]);
    for e in Entry::ALL {
        assert_eq!(
            jp["ledger"]["entries"][e.name()]["count"],
            j["ledger"]["entries"][e.name()]["count"]
        );
    }
    (levels, rising("gated"), j)
}

#[test]
fn vcd_parses_back_and_matches_the_run() {
    // Demand 8 bits per cycle is above the ≈7.8 the lanes give: the host stalls.
    let (_, _, j) = check_vcd_run("3000", "8");
    assert!(j["stats"]["stall_events"].as_u64().unwrap() > 0);
    // Demand 0.5: the FIFO fills and the lanes are gated.
    let (levels, gated, j) = check_vcd_run("3000", "0.5");
    assert!(levels.contains(&16));
    assert!(gated > 0);
    assert!(j["stats"]["coproc_cycles_gated"].as_u64().unwrap() > 0);
}

/// The dump is streamed, so a run longer than any in-memory cap (the old limit was 250,000
/// coprocessor cycles; this run has about 273,000) is traced whole: the same checks,
/// and the last time stamp is the end of the run.
#[test]
fn a_long_run_is_traced_whole() {
    let (_, _, j) = check_vcd_run("1000000", "2");
    let s = &j["stats"];
    let cycles = s["coproc_cycles_active"].as_u64().unwrap()
        + s["coproc_cycles_gated"].as_u64().unwrap()
        + s["coproc_cycles_discarded"].as_u64().unwrap();
    assert!(cycles > 250_000, "{s}");
}

#[test]
fn a_vcd_that_cannot_be_written_leaves_nothing_and_exits_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    // A path whose folder is a file: neither the dump nor a temporary file can be created.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let bad = blocker.join("run.vcd");
    let o = psoc_in_root(&["simulate", "--cycles", "1000", "--vcd", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains(blocker.to_str().unwrap()),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no stray files"
    );
}

#[test]
fn simulate_cli_exit_codes_and_json() {
    let hw = concat!(env!("CARGO_MANIFEST_DIR"), "/hw-models/cmos-lfsr.json");
    let ok = psoc_in_root(&[
        "simulate", "--hw", hw, "--cycles", "50000", "--demand", "0.3", "--json",
    ]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let j: Value = serde_json::from_slice(&ok.stdout).unwrap();
    assert_eq!(j["architecture"], "cmos-lfsr");
    assert_eq!(j["stats"]["bits_consumed"], 15000);
    assert!(j["ledger"]["entries"]["lfsr_step"]["energy_j"].as_f64().unwrap() > 0.0);
    let table = psoc_in_root(&["simulate", "--cycles", "1000"]);
    assert!(table.status.success());
    let s = String::from_utf8(table.stdout).unwrap();
    assert!(s.contains("energy_j") && s.contains("host_compute"));
    for bad in [
        vec!["simulate", "--cycles", "0"],
        vec!["simulate", "--cycles", "100", "--demand", "-1"],
        vec!["simulate", "--cycles", "100", "--demand", "NaN"],
        vec!["simulate", "--cycles", "100", "--keep", "1.5"],
        vec!["simulate", "--cycles", "100", "--hw", "/nonexistent/x.json"],
    ] {
        let o = psoc_in_root(&bad);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{bad:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    }
    let sw = concat!(env!("CARGO_MANIFEST_DIR"), "/hw-models/software-baseline.json");
    let o = psoc_in_root(&["simulate", "--hw", sw, "--cycles", "100", "--vcd", "/tmp/x.vcd"]);
    common::bad(&o, &[]);
}

#[test]
fn ledger_of_a_run_is_never_negative_and_sums() {
    // Real banks (PCMOS fast/exact, LFSR) through the public constructor.
    for f in [
        "pcmos-sa1100.json",
        "cmos-lfsr.json",
        "pcmos-modern.json",
        "pcmos-sa1100-nonideal.json",
    ] {
        let path = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/hw-models")).join(f);
        let m = HwModel::load(&path).unwrap();
        let mut soc = Soc::new(&m, None, 11).unwrap();
        psoc::epp::synthetic::drive_demand(&mut soc, 20_000, 2.0, 32).unwrap();
        check_invariants(&soc, &m);
        let l: &Ledger = soc.ledger();
        assert!(l.energy_j() > 0.0 && l.time_s() > 0.0);
    }
}

/// With a switch delay that binds (pcmos-sa1100-delay at p = 0.7, f_max ≈ 24.8 MHz) the VCD's
/// coprocessor clock runs at the effective clock, not at the file's 50 MHz.
#[test]
fn a_vcd_of_a_delay_limited_run_shows_the_slower_clock() {
    let dir = tempfile::tempdir().unwrap();
    let vcd = dir.path().join("run.vcd");
    let hw = concat!(env!("CARGO_MANIFEST_DIR"), "/hw-models/pcmos-sa1100-delay.json");
    let show = psoc_in_root(&["hw", "show", hw, "--keep", "0.7", "--json"]);
    let r: Value = serde_json::from_slice(&show.stdout).unwrap();
    let f = r["generator"]["clock_hz"].as_f64().unwrap();
    assert!(f < 25e6 && r["pcmos"]["delay"]["clock_limited_by_delay"] == true);
    let out = psoc_in_root(&[
        "simulate",
        "--hw",
        hw,
        "--keep",
        "0.7",
        "--cycles",
        "3000",
        "--demand",
        "8",
        "--json",
        "--vcd",
        vcd.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = parse_vcd(&std::fs::read_to_string(&vcd).unwrap());
    let id = v
        .vars
        .iter()
        .find(|(_, (n, _))| n == "cop_clk")
        .unwrap()
        .0
        .clone();
    let edges: Vec<u64> = v
        .changes
        .iter()
        .filter(|(_, i, val)| *i == id && val == "1")
        .map(|(t, _, _)| *t)
        .collect();
    let host_cycles = j["ledger"]["host_cycles"].as_u64().unwrap();
    let want = (host_cycles as f64 * f / 206e6).floor() as u64;
    assert!(
        edges.len() as u64 + 1 >= want && edges.len() as u64 <= want,
        "{} vs {want}",
        edges.len()
    );
    let s = &j["stats"];
    let cycles = s["coproc_cycles_active"].as_u64().unwrap()
        + s["coproc_cycles_gated"].as_u64().unwrap()
        + s["coproc_cycles_discarded"].as_u64().unwrap();
    assert_eq!(cycles, edges.len() as u64);
    // Edges one coprocessor period apart (to the picosecond rounding).
    let period_ps = 1e12 / f;
    for w in edges.windows(2).skip(1) {
        assert!(
            ((w[1] - w[0]) as f64 - period_ps).abs() <= 1.0,
            "{w:?} vs {period_ps}"
        );
    }
    // The host waits on the slower lanes.
    assert!(s["stall_events"].as_u64().unwrap() > 0);
}
