//! Hyper-encryption in the bounded-storage model (`psoc epp hyperenc`): a one-time pad whose
//! bits are read from a long public random string at positions a short secret key chooses, in
//! the manner of Aumann, Ding and Rabin (Ding & Rabin, "Hyper-encryption and everlasting
//! security", STACS 2002: "Alice and Bob observe α on the fly, and by use of s extract bits from
//! which they create a one-time pad X used to encrypt M as C = X ⊕ M"). The construction below
//! is the simple one of that family, ours in its details.
//!
//! **The workload on the sender's PSOC.** (1) Make the public random string α, n =
//! `string_bits` fair bits (the PSOC as the source of public randomness, the role of Rabin's page
//! servers), storing it a 32-bit word at a time; (2) make the key, k = `taps` positions in α,
//! each log₂ n fair bits; (3) encrypt the M = `message_bits` plaintext bits:
//! X_j = ⊕_{i<k} α[(s_i + j) mod n], C_j = M_j ⊕ X_j. The receiver's decryption (same pad, from α
//! and the key) is the check, not costed.
//!
//! **Fair bits from a switch that cannot make ½.** A PCMOS switch makes p = Φ(Vdd/2σ) > ½ (½
//! needs Vdd = 0). On kind `pcmos` the host debiases by von Neumann's rule: it takes raw bits
//! at p = `raw_p` a bus word at a time, reads them in pairs, keeps the first bit of a pair that
//! differs (01 → 0, 10 → 1) and drops 00 and 11: the output is exactly fair for independent raw
//! bits, at 1/(p(1 − p)) raw bits per fair bit on average (4.17 at p = 0.6) and `pair_cycles`
//! host cycles per pair (ESTIMATE, default 1: a byte of raw bits, four pairs, through a 256-entry
//! table giving the kept bits and their count, about four cycles a byte). An LFSR's comparator makes ½ directly, as does the baseline's
//! software RNG. The raw bits and the debiasing cycles are counted apart from the application's
//! bits and cycles (see [`super::apps`]); the switches are the file's lanes at one p, since α
//! is made as fast as the host can store it.
//!
//! **The host's cycles** (ESTIMATES): [`STORE_WORD_CYCLES`] per 32-bit word of α,
//! [`POSITION_CYCLES`] per key position (assemble, mask to n), per message bit `tap_cycles` per
//! tap (add the offset, wrap, load the word, extract the bit, XOR) and [`BIT_CYCLES`] (load the
//! plaintext bit, XOR, store).
//!
//! **The check.** The decryption, computed tap by tap over the whole message (the encryption
//! goes bit by bit), returns the plaintext; α's fraction of ones is ½ within 5 standard
//! deviations; a key with one position moved by one decrypts with about half the bits wrong.

use super::apps::{App, AppEpp, AppInfo, Column, InstanceRng, Side, check_range, compare};
use super::supplies::{Lanes, Shape, Supplies};
use crate::error::{Error, Result};
use crate::hw::{GenKind, HwModel};
use serde::{Deserialize, Serialize};

pub const MAX_MESSAGE_BITS: u64 = 1 << 24;
pub const MIN_STRING_BITS: u64 = 1 << 6;
pub const MAX_STRING_BITS: u64 = 1 << 26;
pub const MAX_TAPS: u64 = 256;
/// Most message bits × taps (the encryption's inner loop).
pub const MAX_TAP_READS: u64 = 1 << 30;
pub const MAX_CYCLES: u64 = 1 << 20;
pub const MAX_PAIR_CYCLES: u64 = 1 << 10;
/// Host cycles to store a 32-bit word of α (ESTIMATE: the store, the loop).
pub const STORE_WORD_CYCLES: u64 = 2;
/// Host cycles per key position (ESTIMATE: assemble its bits, mask to n, store).
pub const POSITION_CYCLES: u64 = 4;
/// Host cycles per message bit besides its taps (ESTIMATE: load, XOR with the pad bit, store).
pub const BIT_CYCLES: u64 = 3;

/// The settings of `psoc epp hyperenc`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HyperencParams {
    /// M, plaintext bits.
    pub message_bits: u64,
    /// n, bits of the public random string (a power of two).
    pub string_bits: u64,
    /// k, key positions (taps) per pad bit.
    pub taps: u64,
    /// Host cycles per tap per message bit (the flux knob).
    pub tap_cycles: u64,
    /// p of a PCMOS switch's raw bits, debiased by von Neumann's rule (kind `pcmos` only).
    pub raw_p: f64,
    /// Host cycles per raw pair debiased.
    pub pair_cycles: u64,
}

impl Default for HyperencParams {
    fn default() -> Self {
        HyperencParams {
            message_bits: 4096,
            string_bits: 1 << 16,
            taps: 32,
            tap_cycles: 4,
            raw_p: 0.6,
            pair_cycles: 1,
        }
    }
}

impl HyperencParams {
    /// Every flag in its range; errors name the flag, the value and the range.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "message_bits",
            self.message_bits,
            1,
            MAX_MESSAGE_BITS,
            "[1, 2^24]",
        )?;
        if !(MIN_STRING_BITS..=MAX_STRING_BITS).contains(&self.string_bits)
            || !self.string_bits.is_power_of_two()
        {
            return Err(Error::out_of_range(
                "string_bits",
                self.string_bits,
                "a power of two in [2^6, 2^26]",
            ));
        }
        check_range("taps", self.taps, 1, MAX_TAPS, &format!("[1, {MAX_TAPS}]"))?;
        if self.message_bits * self.taps > MAX_TAP_READS {
            return Err(Error::in_field(
                "message_bits",
                format!(
                    "{} × taps {} = {}: valid: at most 2^30 = {MAX_TAP_READS}",
                    self.message_bits,
                    self.taps,
                    self.message_bits * self.taps
                ),
            ));
        }
        check_range("tap_cycles", self.tap_cycles, 0, MAX_CYCLES, "[0, 2^20]")?;
        if !(self.raw_p.is_finite() && self.raw_p > 0.5 && self.raw_p < 1.0) {
            return Err(Error::out_of_range("raw_p", self.raw_p, "(0.5, 1)"));
        }
        check_range("pair_cycles", self.pair_cycles, 0, MAX_PAIR_CYCLES, "[0, 2^10]")
    }

    /// log₂ n: bits per key position.
    pub fn position_bits(&self) -> u32 {
        self.string_bits.trailing_zeros()
    }
}

/// Fair bits for the host: straight from the supply at ½, or von Neumann pairs of raw bits.
struct FairBits<'a> {
    sup: &'a mut Supplies,
    /// The supply's probability (½, or the raw p when debiasing).
    p: f64,
    debias: bool,
    pair_cycles: u64,
    pending: u64,
    npending: u32,
    bits: u64,
    raw_bits: u64,
    debias_cycles: u64,
}

impl FairBits<'_> {
    /// The next `n` ≤ 32 fair bits (bit i of the result first).
    fn take(&mut self, n: u32) -> Result<u64> {
        self.bits += n as u64;
        if !self.debias {
            self.raw_bits += n as u64;
            return self.sup.bits(self.p, n as usize);
        }
        while self.npending < n {
            let raw = self.sup.bits(self.p, 32)?;
            self.raw_bits += 32;
            let c = 16 * self.pair_cycles;
            self.sup.compute(c)?;
            self.debias_cycles += c;
            for k in 0..16 {
                let (a, b) = (raw >> (2 * k) & 1, raw >> (2 * k + 1) & 1);
                if a != b {
                    self.pending |= a << self.npending;
                    self.npending += 1;
                }
            }
        }
        let out = self.pending & ((1u64 << n) - 1);
        self.pending >>= n;
        self.npending -= n;
        Ok(out)
    }
}

/// Bit `i` of a packed string.
fn bit(words: &[u64], i: u64) -> u64 {
    words[(i / 64) as usize] >> (i % 64) & 1
}

/// A side's result.
#[derive(Debug, Clone, Serialize)]
pub struct HyperencOutcome {
    pub message_bits: u64,
    pub string_bits: u64,
    /// Key bits: taps × log₂ n.
    pub key_bits: u64,
    /// The probability of the supply's bits (½, or the raw p debiased).
    pub supply_p: f64,
    /// Fair bits per raw bit (1 without debiasing; p(1 − p) expected with it).
    pub debias_yield: f64,
    pub string_ones_fraction: f64,
    pub pad_ones_fraction: f64,
    /// The decryption returned the plaintext.
    pub round_trip: bool,
    /// Bits wrong when decrypting with the first key position moved by one.
    pub wrong_key_bit_error_rate: f64,
    /// Round trip, α fair and the wrong key's error rate at ½, each within 5 standard
    /// deviations (the last only for M ≥ 64).
    pub passed: bool,
}

fn run(p: &HyperencParams, mut fair: FairBits, plain: &[u64]) -> Result<Side<HyperencOutcome>> {
    let n = p.string_bits;
    let m = p.message_bits;
    // (1) α, a word of 32 fair bits at a time.
    let mut alpha = vec![0u64; n.div_ceil(64) as usize];
    for w in 0..n / 32 {
        let v = fair.take(32)?;
        alpha[(w / 2) as usize] |= v << (32 * (w % 2));
        fair.sup.compute(STORE_WORD_CYCLES)?;
    }
    // (2) the key.
    let b = p.position_bits();
    let mut key = Vec::with_capacity(p.taps as usize);
    for _ in 0..p.taps {
        key.push(fair.take(b)?);
        fair.sup.compute(POSITION_CYCLES)?;
    }
    // (3) encrypt, bit by bit (charged at once: no random bit is asked meanwhile).
    fair.sup.compute(m * (p.taps * p.tap_cycles + BIT_CYCLES))?;
    let words = m.div_ceil(64) as usize;
    let mut cipher = vec![0u64; words];
    let mut pad_ones = 0u64;
    for j in 0..m {
        let x = key.iter().fold(0, |acc, &s| acc ^ bit(&alpha, (s + j) % n));
        pad_ones += x;
        cipher[(j / 64) as usize] |= (bit(plain, j) ^ x) << (j % 64);
    }
    // The receiver: the pad tap by tap, over the whole message.
    let decrypt = |key: &[u64]| {
        let mut pad = vec![0u64; words];
        for &s in key {
            for j in 0..m {
                pad[(j / 64) as usize] ^= bit(&alpha, (s + j) % n) << (j % 64);
            }
        }
        cipher.iter().zip(&pad).map(|(c, x)| c ^ x).collect::<Vec<u64>>()
    };
    let round_trip = decrypt(&key) == plain;
    let mut wrong = key.clone();
    wrong[0] = (wrong[0] + 1) % n;
    let errors: u64 = decrypt(&wrong)
        .iter()
        .zip(plain)
        .map(|(a, b)| (a ^ b).count_ones() as u64)
        .sum();
    let ones: u64 = alpha.iter().map(|w| w.count_ones() as u64).sum();
    let string_ones = ones as f64 / n as f64;
    let ber = errors as f64 / m as f64;
    let fair_ok = (string_ones - 0.5).abs() <= 5.0 * 0.5 / (n as f64).sqrt();
    let ber_ok = m < 64 || (ber - 0.5).abs() <= 5.0 * 0.5 / (m as f64).sqrt();
    let outcome = HyperencOutcome {
        message_bits: m,
        string_bits: n,
        key_bits: p.taps * b as u64,
        supply_p: fair.p,
        debias_yield: fair.bits as f64 / fair.raw_bits as f64,
        string_ones_fraction: string_ones,
        pad_ones_fraction: pad_ones as f64 / m as f64,
        round_trip,
        wrong_key_bit_error_rate: ber,
        passed: round_trip && fair_ok && ber_ok,
    };
    let ledger = fair.sup.ledger();
    Side::new(outcome, fair.bits, fair.raw_bits, fair.debias_cycles, ledger)
}

/// The file's lanes at one p.
const SHAPE: Shape = Shape {
    lanes: Lanes::File,
    what: "raw bit probability",
};

/// Hyper-encryption on one architecture.
pub type HyperencEpp = AppEpp<HyperencParams, HyperencOutcome>;

/// The sender's work on `model` and on its software baseline; the plaintext and the bits from
/// `seed`.
pub fn evaluate(model: &HwModel, p: &HyperencParams, seed: u64) -> Result<HyperencEpp> {
    p.validate()?;
    let mut rng = InstanceRng::new(seed, 2);
    let plain: Vec<u64> = (0..p.message_bits.div_ceil(64))
        .map(|w| {
            let v = rng.next_u64();
            let left = p.message_bits - 64 * w;
            if left >= 64 { v } else { v & ((1u64 << left) - 1) }
        })
        .collect();
    let kind = model.mask_generator.kind();
    let debias = kind == GenKind::Pcmos;
    let pa = if debias { p.raw_p } else { 0.5 };
    let (mut arch, mut base) = Supplies::pair(model, &[pa], &[0.5], seed, SHAPE, "epp hyperenc")?;
    let switches = arch.switches();
    let fair = |sup, p_s, debias| FairBits {
        sup,
        p: p_s,
        debias,
        pair_cycles: p.pair_cycles,
        pending: 0,
        npending: 0,
        bits: 0,
        raw_bits: 0,
        debias_cycles: 0,
    };
    let a = run(p, fair(&mut arch, pa, debias), &plain)?;
    let b = run(p, fair(&mut base, 0.5, false), &plain)?;
    let info = AppInfo {
        workload: "hyperenc",
        params: p.clone(),
        switches,
        probabilities: vec![pa],
    };
    Ok(compare(model, info, a, b))
}

/// `psoc epp hyperenc` for the shared report.
pub struct Hyperenc;

impl App for Hyperenc {
    type Params = HyperencParams;
    type Outcome = HyperencOutcome;
    const NAME: &'static str = "hyperenc";
    const TITLE: &'static str = "hyper-encryption, bounded-storage one-time pad";
    const KNOB: &'static str = "--tap-cycles";
    const SWEEP: &'static [u64] = &[1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000];

    fn knob(p: &HyperencParams) -> u64 {
        p.tap_cycles
    }
    fn set_knob(p: &mut HyperencParams, v: u64) {
        p.tap_cycles = v;
    }
    fn validate(p: &HyperencParams) -> Result<()> {
        p.validate()
    }
    fn evaluate(model: &HwModel, p: &HyperencParams, seed: u64) -> Result<HyperencEpp> {
        evaluate(model, p, seed)
    }
    fn describe(r: &HyperencEpp) -> String {
        let (p, o) = (&r.params, &r.architecture_run.outcome);
        format!(
            "{} message bits, public string of {} bits, key of {} positions ({} bits); PCMOS raw p = {} debiased by von Neumann pairs (--pair-cycles {})",
            p.message_bits, p.string_bits, p.taps, o.key_bits, p.raw_p, p.pair_cycles
        )
    }
    fn columns() -> Vec<Column> {
        vec![
            Column {
                text: "raw bits",
                csv: "raw_bits_per_fair_bit",
            },
            Column {
                text: "α ones",
                csv: "string_ones_fraction",
            },
            Column {
                text: "wrong-key BER",
                csv: "wrong_key_bit_error_rate",
            },
            Column {
                text: "round trip",
                csv: "round_trip",
            },
        ]
    }
    fn cells(o: &HyperencOutcome) -> Vec<(String, String)> {
        let c = |v: f64| crate::report::csv_num(Some(v));
        vec![
            (
                format!("{:.3}/bit", 1.0 / o.debias_yield),
                c(1.0 / o.debias_yield),
            ),
            (
                format!("{:.5}", o.string_ones_fraction),
                c(o.string_ones_fraction),
            ),
            (
                format!("{:.4}", o.wrong_key_bit_error_rate),
                c(o.wrong_key_bit_error_rate),
            ),
            (
                if o.round_trip { "ok" } else { "FAILED" }.to_string(),
                o.round_trip.to_string(),
            ),
        ]
    }
    fn checked(o: &HyperencOutcome) -> bool {
        o.passed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::epp::apps::testing::{self, assert_near_one, gains, shipped};

    fn small() -> HyperencParams {
        HyperencParams {
            message_bits: 1024,
            string_bits: 1 << 12,
            taps: 16,
            ..HyperencParams::default()
        }
    }

    /// Low flux: 10⁴ host cycles per tap make F ≈ 2.6·10⁻⁵ (4288 fair bits over 1.6·10⁸
    /// cycles); eq. 5 is within 5·10⁻⁴ of 1, and eq. 4 too, debiasing included (about 9·10³
    /// cycles). Tolerance 10⁻³ on pcmos-sa1100 and cmos-lfsr.
    #[test]
    fn gains_tend_to_one_at_low_flux() {
        let p = HyperencParams {
            tap_cycles: 10_000,
            ..small()
        };
        for f in ["pcmos-sa1100", "cmos-lfsr"] {
            let r = evaluate(&shipped(f), &p, 4).unwrap();
            assert!(r.flux < 3e-5, "{f}: F = {}", r.flux);
            assert_near_one(&r, 1e-3);
        }
    }

    /// At the default flux (0.122) on cmos-lfsr, which makes ½ directly, eq. 4 is within 3% of
    /// eq. 5 (measured 1.8%: the bus, and the host's short stalls while α is made faster than
    /// 32 lanes at 50 MHz deliver). On PCMOS eq. 4 is far below eq. 5, which leaves out the d
    /// host cycles of debiasing per fair bit; putting them back, as deterministic work that
    /// only the architecture does, gives Γ ≈ (1 + F·c)² / (1 + F·d)² with c = 8, which eq. 4
    /// meets within 6% (measured 5%: the bus, and the raw bits' extra energy).
    #[test]
    fn eq4_against_eq5_at_the_default_flux() {
        let p = HyperencParams::default();
        let r = evaluate(&shipped("cmos-lfsr"), &p, 1).unwrap();
        let (g4, g5) = gains(&r);
        assert!(g4 <= g5 && g4 / g5 > 0.97, "cmos-lfsr: eq.4 {g4}, eq.5 {g5}");
        assert_eq!(r.architecture_run.debias_cycles, 0);
        for f in ["pcmos-sa1100", "pcmos-modern"] {
            let r = evaluate(&shipped(f), &p, 1).unwrap();
            let (g4, g5) = gains(&r);
            let a = &r.architecture_run;
            let (fl, d) = (r.flux, a.debias_cycles as f64 / a.bits as f64);
            let corrected = (1.0 + 8.0 * fl).powi(2) / (1.0 + fl * d).powi(2);
            assert!(g4 < 0.7 * g5, "{f}: eq.4 {g4}, eq.5 {g5}");
            assert!(
                g4 <= corrected && g4 / corrected > 0.94,
                "{f}: eq.4 {g4}, corrected {corrected}"
            );
            assert_eq!(r.switches, 32);
        }
    }

    /// The round trip on every kind of supply and raw p; α balanced (its fraction of ones
    /// within 5 standard deviations of ½: 0.5/√n = 0.0020 for n = 2^16) even from raw bits at
    /// p = 0.9, whose own balance is 0.9; a key with one position moved by one decrypts about
    /// half the bits wrong (within 5·0.5/√M = 0.039 of ½); von Neumann's yield p(1 − p) per raw
    /// bit within 5 standard deviations (0.24 at p = 0.6; 0.09 at p = 0.9). Seed 11.
    #[test]
    fn the_pad_round_trips_and_the_debiased_bits_are_fair() {
        let sd_ones = 0.5 / ((1u64 << 16) as f64).sqrt();
        for (f, raw_p) in [
            ("pcmos-sa1100", 0.6),
            ("pcmos-sa1100", 0.9),
            ("pcmos-modern", 0.75),
            ("cmos-lfsr", 0.6),
            ("software-baseline", 0.6),
        ] {
            let p = HyperencParams {
                raw_p,
                ..HyperencParams::default()
            };
            let r = evaluate(&shipped(f), &p, 11).unwrap();
            for o in [&r.architecture_run.outcome, &r.baseline_run.outcome] {
                assert!(o.round_trip && o.passed, "{f} p = {raw_p}: {o:?}");
                assert!((o.string_ones_fraction - 0.5).abs() < 5.0 * sd_ones, "{f}: {o:?}");
                assert!(
                    (o.wrong_key_bit_error_rate - 0.5).abs() < 5.0 * 0.5 / 64.0,
                    "{f}: {o:?}"
                );
            }
            let a = &r.architecture_run;
            if r.kind == GenKind::Pcmos {
                let want = raw_p * (1.0 - raw_p);
                let pairs = a.raw_bits as f64 / 2.0;
                let q = 2.0 * want;
                let sd = (q * (1.0 - q) / pairs).sqrt() / 2.0;
                assert!(
                    (a.outcome.debias_yield - want).abs() < 5.0 * sd,
                    "{f}: {}",
                    a.outcome.debias_yield
                );
                assert!(a.debias_cycles == a.raw_bits / 2 * p.pair_cycles);
            } else {
                assert_eq!(a.raw_bits, a.bits);
            }
            assert_eq!(a.bits, (1 << 16) + 32 * 16);
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_json() {
        testing::assert_reproducible::<Hyperenc>("pcmos-sa1100", &small());
    }

    #[test]
    fn bad_settings_name_the_flag() {
        testing::assert_refused::<Hyperenc>(vec![
            (
                HyperencParams {
                    string_bits: 3000,
                    ..HyperencParams::default()
                },
                "string_bits",
            ),
            (
                HyperencParams {
                    raw_p: 0.5,
                    ..HyperencParams::default()
                },
                "raw_p",
            ),
            (
                HyperencParams {
                    taps: 0,
                    ..HyperencParams::default()
                },
                "taps",
            ),
            (
                HyperencParams {
                    message_bits: 1 << 25,
                    ..HyperencParams::default()
                },
                "message_bits",
            ),
        ]);
    }
}
