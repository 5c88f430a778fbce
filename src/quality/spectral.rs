//! The discrete Fourier transform (spectral) test, NIST SP 800-22 rev. 1a §2.6, on blocks:
//! periodic features — a short period, a repeating pattern — put peaks in the spectrum.
//!
//! Each block of [`DFT_BLOCK_BITS`] bits is mapped to x_j = (b_j − p)/√(p(1 − p)) (at p = ½
//! NIST's ±1), transformed, and the moduli |X_k|, k < m/2, below T = √(ln(1/0.05)·m) are
//! counted: 95 % of them for an i.i.d. sequence. The counts are summed over blocks and
//! compared with the null's mean and variance, d = (ΣN₁ − B·μ)/√(B·σ²), two-sided normal.
//! NIST's closed-form variance has been revised once and disputed since; here μ and σ² are
//! simulated at every p ([`super::null`]), which also covers p ≠ ½.

use super::bits::Bits;
use super::null::{self, NullKind};
use super::verdict::TestResult;
use crate::physics::erfc;
use realfft::{RealFftPlanner, RealToComplex};
use serde_json::json;
use std::sync::Arc;

/// Bits per transformed block m (a power of two for the FFT).
pub const DFT_BLOCK_BITS: usize = 1 << 14;
/// The spectral test reads at most this many bits of a stream (64 blocks).
pub const DFT_MAX_BITS: u64 = 1 << 20;

/// A reusable transform of one block at keep probability p.
pub struct Spectrum {
    fft: Arc<dyn RealToComplex<f64>>,
    input: Vec<f64>,
    output: Vec<realfft::num_complex::Complex<f64>>,
    /// x for a 1 bit and for a 0 bit.
    one: f64,
    zero: f64,
    /// T², the squared threshold.
    threshold_sq: f64,
}

impl Spectrum {
    pub fn new(p: f64) -> Spectrum {
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(DFT_BLOCK_BITS);
        let s = (p * (1.0 - p)).sqrt();
        Spectrum {
            input: fft.make_input_vec(),
            output: fft.make_output_vec(),
            fft,
            one: (1.0 - p) / s,
            zero: -p / s,
            threshold_sq: (20.0f64).ln() * DFT_BLOCK_BITS as f64,
        }
    }

    /// N₁ of one block (`DFT_BLOCK_BITS / 64` words).
    pub fn below_threshold(&mut self, block: &[u64]) -> u64 {
        let step = self.one - self.zero;
        for (xs, &w) in self.input.chunks_exact_mut(64).zip(block) {
            for (j, x) in xs.iter_mut().enumerate() {
                *x = self.zero + step * ((w >> j) & 1) as f64;
            }
        }
        self.fft
            .process(&mut self.input, &mut self.output)
            .expect("buffers made by the plan");
        self.output[..DFT_BLOCK_BITS / 2]
            .iter()
            .filter(|c| c.norm_sqr() < self.threshold_sq)
            .count() as u64
    }
}

/// Σ N₁ and the number of blocks over the whole blocks among the first `max_bits` of `s`.
pub fn dft_counts(s: Bits<'_>, p: f64, max_bits: u64) -> (u64, u64) {
    let blocks = (s.len.min(max_bits) / DFT_BLOCK_BITS as u64) as usize;
    if blocks == 0 {
        return (0, 0);
    }
    let w = DFT_BLOCK_BITS / 64;
    let mut sp = Spectrum::new(p);
    let n1 = (0..blocks)
        .map(|k| sp.below_threshold(&s.words[k * w..(k + 1) * w]))
        .sum();
    (n1, blocks as u64)
}

/// Mean and variance of N₁ per block at keep probability `p`, simulated once
/// ([`null::SIM_SPECTRA`] blocks).
pub fn spectral_null(p: f64) -> Vec<f64> {
    null::simulated(NullKind::Spectral, p, |src| {
        let mut buf = vec![0u64; DFT_BLOCK_BITS / 64];
        let mut sp = Spectrum::new(p);
        let (mut s1, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..null::SIM_SPECTRA {
            src.fill(&mut buf);
            let n1 = sp.below_threshold(&buf) as f64;
            s1 += n1;
            s2 += n1 * n1;
        }
        let n = null::SIM_SPECTRA as f64;
        let mean = s1 / n;
        vec![mean, (s2 - n * mean * mean) / (n - 1.0)]
    })
}

/// The spectral test on pooled counts.
pub fn dft_test(name: &'static str, n1: u64, blocks: u64, p: f64, alpha: f64) -> TestResult {
    if blocks == 0 {
        return TestResult::skipped(name, "needs a block of 2^14 bits");
    }
    let nul = spectral_null(p);
    let (mu, var) = (nul[0], nul[1]);
    let b = blocks as f64;
    let d = (n1 as f64 - b * mu) / (b * var).sqrt();
    let pv = erfc(d.abs() / std::f64::consts::SQRT_2);
    TestResult::ran(
        name,
        "d",
        d,
        None,
        pv,
        alpha,
        format!(
            "{blocks} blocks of {DFT_BLOCK_BITS} bits: {n1} moduli below T, expected {:.1} ± {:.1}",
            b * mu,
            (b * var).sqrt()
        ),
        json!({ "blocks": blocks, "block_bits": DFT_BLOCK_BITS, "n1": n1, "null_mean_per_block": mu, "null_var_per_block": var, "null_source": "simulated" }),
    )
}
