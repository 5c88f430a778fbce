//! An exact standard-normal sampler fast enough to draw the noise of every switch at every
//! cycle: the ziggurat of Marsaglia & Tsang (J. Stat. Softw. 5(8), 2000) with 256 layers,
//! run in batches.
//!
//! Each candidate takes one uniform word w: layer i = w mod 256, u ∈ [−1, 1) from the top 52
//! bits of w (2⁻⁵¹ grid), x = u·X_i. A batch pass accepts the candidates that lie inside their layer's
//! rectangle (|x| < X_{i+1}, about 99% of them); a second pass finishes the rest exactly
//! (the wedge test against e^{−x²/2}, the tail beyond r by Marsaglia's exponential method,
//! a fresh candidate after a rejection), taking further uniforms from a separate stream.
//! Every output is an independent exact N(0, 1) draw (up to the 2⁻⁵¹ grid of u).
//!
//! Streams from one seed: candidate words come from [`crate::rng::bernoulli::UniformWords`]
//! (`seed`); the finishing pass uses xoshiro256++ `seed_from_u64(seed)` advanced by 8 jumps
//! of 2^128, a stream disjoint from the 8 lock-step streams.
//!
//! Kept rather than `rand_distr::StandardNormal` (also a ziggurat): batched over the eight
//! lock-step streams it draws 610 M samples/s against rand_distr's 366 M/s, one at a time on
//! xoshiro256++ (`cargo bench --features bench --bench lanes -- normal`, 2026-12-16, docs/PERFORMANCE.md).

use crate::rng::bernoulli::UniformWords;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::OnceLock;

/// Start of the tail, r, of the 256-layer normal ziggurat.
const R: f64 = 3.654_152_885_361_009;
/// Area of each layer, v.
const V: f64 = 4.928_673_233_99e-3;
/// Candidates per batch.
const BATCH: usize = 256;

/// Layer edges X_0 > X_1 = r > … > X_255 > X_256 = 0 and f(X_i) = e^{−X_i²/2}.
pub(crate) struct Tables {
    pub(crate) x: [f64; 257],
    pub(crate) f: [f64; 257],
}

fn pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp()
}

/// The tables, computed once: X_0 = v/f(r) (the base strip's width, which includes the
/// tail), X_1 = r, X_{i+1} = f⁻¹(v/X_i + f(X_i)), X_256 = 0.
pub(crate) fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut x = [0.0; 257];
        let mut f = [0.0; 257];
        x[0] = V / pdf(R);
        x[1] = R;
        for i in 1..255 {
            x[i + 1] = (-2.0 * (V / x[i] + pdf(x[i])).ln()).sqrt();
        }
        x[256] = 0.0;
        for i in 0..257 {
            f[i] = pdf(x[i]);
        }
        Tables { x, f }
    })
}

/// A seeded stream of independent N(0, 1) draws.
#[derive(Clone)]
pub struct NormalStream {
    words: UniformWords,
    slow: Xoshiro256PlusPlus,
    wbuf: [u64; BATCH],
    t: &'static Tables,
}

impl NormalStream {
    /// A stream seeded from `seed` (see the module docs).
    pub fn new(seed: u64) -> Self {
        let mut slow = Xoshiro256PlusPlus::seed_from_u64(seed);
        for _ in 0..crate::rng::bernoulli::STREAMS {
            slow.jump();
        }
        NormalStream {
            words: UniformWords::new(seed),
            slow,
            wbuf: [0; BATCH],
            t: tables(),
        }
    }

    /// Overwrite `out` with the next draws of the stream.
    pub fn fill(&mut self, out: &mut [f64]) {
        for chunk in out.chunks_mut(BATCH) {
            let words = &mut self.wbuf[..chunk.len()];
            self.words.fill(words);
            let rejected = rectangle_pass(&self.t.x, words, chunk);
            if rejected > 0 {
                // Blocks of 8 are screened with a branch-free test; few hold a NaN.
                for (b, block) in chunk.chunks_mut(8).enumerate() {
                    if block.iter().fold(false, |a, v| a | v.is_nan()) {
                        for (j, v) in block.iter_mut().enumerate() {
                            if v.is_nan() {
                                *v = self.finish(self.wbuf[8 * b + j]);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Draw one value (slower than [`Self::fill`]; for set-up and tests).
    pub fn sample(&mut self) -> f64 {
        let mut one = [0.0];
        self.fill(&mut one);
        one[0]
    }

    /// Finish a candidate word rejected by the rectangle test.
    #[cold]
    fn finish(&mut self, mut w: u64) -> f64 {
        let t = self.t;
        loop {
            let i = (w & 0xff) as usize;
            let u = candidate_u(w);
            let c = u * t.x[i];
            if c.abs() < t.x[i + 1] {
                return c;
            }
            if i == 0 {
                // Tail beyond r: x = r + e with e ~ Exp(r) thinned by e^{−e²/2}.
                loop {
                    let e = -open01(&mut self.slow).ln() / R;
                    let y = -open01(&mut self.slow).ln();
                    if 2.0 * y >= e * e {
                        return if u < 0.0 { -(R + e) } else { R + e };
                    }
                }
            }
            let y = t.f[i] + open01(&mut self.slow) * (t.f[i + 1] - t.f[i]);
            if y < pdf(c) {
                return c;
            }
            w = self.slow.next_u64();
        }
    }
}

/// The candidate's uniform u ∈ [−1, 1) on a 2⁻⁵¹ grid from the top 52 bits of `w`: a
/// double in [1, 2) built from them as mantissa, doubled, minus 3 (all exact). Integer
/// and exact float operations only, so it vectorises and is identical on every path.
#[inline(always)]
fn candidate_u(w: u64) -> f64 {
    f64::from_bits(0x3ff0_0000_0000_0000 | (w >> 12)) * 2.0 - 3.0
}

/// The rectangle test on a batch of candidates: accepted values go to `out`, rejected
/// ones are marked NaN. Returns the number rejected.
#[inline(always)]
fn rectangle_kernel(x: &[f64; 257], words: &[u64], out: &mut [f64]) -> usize {
    let mut rejected = 0usize;
    for (o, &w) in out.iter_mut().zip(words) {
        let i = (w & 0xff) as usize;
        let c = candidate_u(w) * x[i];
        let ok = c.abs() < x[i + 1];
        rejected += (!ok) as usize;
        *o = if ok { c } else { f64::NAN };
    }
    rejected
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq")]
fn rectangle_avx512(x: &[f64; 257], words: &[u64], out: &mut [f64]) -> usize {
    rectangle_kernel(x, words, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rectangle_avx2(x: &[f64; 257], words: &[u64], out: &mut [f64]) -> usize {
    rectangle_kernel(x, words, out)
}

/// The rectangle test on the widest vector unit the CPU has (same results on all).
fn rectangle_pass(x: &[f64; 257], words: &[u64], out: &mut [f64]) -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq")
        {
            // SAFETY: the CPU has just been checked to support the enabled features.
            return unsafe { rectangle_avx512(x, words, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: as above.
            return unsafe { rectangle_avx2(x, words, out) };
        }
    }
    rectangle_kernel(x, words, out)
}

/// The rectangle test on a chosen path (0 portable, 1 AVX2, 2 AVX-512); `None` when the
/// CPU lacks the path. For the path-equality test.
#[cfg(test)]
pub(crate) fn rectangle_kernel_for_tests(
    x: &[f64; 257],
    words: &[u64],
    out: &mut [f64],
    path: u32,
) -> Option<usize> {
    match path {
        0 => Some(rectangle_kernel(x, words, out)),
        #[cfg(target_arch = "x86_64")]
        1 if std::arch::is_x86_feature_detected!("avx2") => {
            // SAFETY: feature checked in the guard.
            Some(unsafe { rectangle_avx2(x, words, out) })
        }
        #[cfg(target_arch = "x86_64")]
        2 if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq") =>
        {
            // SAFETY: features checked in the guard.
            Some(unsafe { rectangle_avx512(x, words, out) })
        }
        _ => None,
    }
}

/// Uniform in the open interval (0, 1), 53-bit grid.
fn open01(rng: &mut Xoshiro256PlusPlus) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::phi;

    #[test]
    fn ziggurat_layers_have_equal_area() {
        let t = tables();
        let v = t.x[0] * t.f[1]; // the base strip's area v = X_0·f(r)
        assert!((v - 4.928_673_233_99e-3).abs() < 1e-15);
        for i in 1..255 {
            assert!(t.x[i + 1] < t.x[i], "layer {i} edges not decreasing");
            let area = t.x[i] * (t.f[i + 1] - t.f[i]);
            assert!((area / v - 1.0).abs() < 1e-9, "layer {i}: area {area}");
        }
        // The top layer closes at the mode: X_255·(1 − f(X_255)) = v to the 12 digits of v.
        let top = t.x[255] * (1.0 - t.f[255]);
        assert!((top / v - 1.0).abs() < 1e-6, "top layer area {top}");
    }

    #[test]
    fn normal_stream_is_standard_normal() {
        // Kolmogorov–Smirnov test against Φ: seed 1, n = 1,000,000 draws, α = 0.001
        // (critical √n·D = 1.949). Also the tail beyond r = 3.654 (the ziggurat's special
        // path): two-sided exact binomial test of the count, α = 0.001.
        let n = 1_000_000usize;
        let mut s = NormalStream::new(1);
        let mut z = vec![0.0; n];
        s.fill(&mut z[..1000]);
        s.fill(&mut z[1000..1001]);
        s.fill(&mut z[1001..]);
        let tail = z.iter().filter(|x| x.abs() > 3.654_152_885_361_009).count() as u64;
        z.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let mut d: f64 = 0.0;
        for (i, &x) in z.iter().enumerate() {
            let f = phi(x);
            d = d
                .max((f - i as f64 / n as f64).abs())
                .max(((i + 1) as f64 / n as f64 - f).abs());
        }
        assert!(
            d * (n as f64).sqrt() < 1.949,
            "KS √n·D = {}",
            d * (n as f64).sqrt()
        );
        // Second moment: Var(x²) = 2, so the mean of x² has SE √(2/n); |z| < 3.29 (α = 0.001).
        let m2 = z.iter().map(|x| x * x).sum::<f64>() / n as f64;
        let z2 = (m2 - 1.0) / (2.0 / n as f64).sqrt();
        assert!(z2.abs() < 3.29, "mean of x² = {m2}, z = {z2}");
        // χ² over 1000 equiprobable bins (edges Φ⁻¹(j/1000)), df 999, α = 0.001: sensitive
        // to the local excess a broken wedge test leaves near each layer edge.
        let bins = 1000usize;
        let mut counts = vec![0u64; bins];
        for &x in &z {
            counts[((phi(x) * bins as f64) as usize).min(bins - 1)] += 1;
        }
        let e = n as f64 / bins as f64;
        let chi2: f64 = counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
        let pv = 1.0
            - statrs::distribution::ContinuousCDF::cdf(
                &statrs::distribution::ChiSquared::new((bins - 1) as f64).unwrap(),
                chi2,
            );
        assert!(pv > 0.001, "binned χ² = {chi2}, p-value {pv}");
        let p_tail = 2.0 * phi(-3.654_152_885_361_009);
        let pv = binomial_two_sided(tail, n as u64, p_tail);
        assert!(
            pv > 0.001,
            "tail count {tail}, expected {}, p-value {pv}",
            p_tail * n as f64
        );
    }

    /// Two-sided exact binomial p-value of `k` successes in `n` trials at probability `p`.
    fn binomial_two_sided(k: u64, n: u64, p: f64) -> f64 {
        use statrs::distribution::{Binomial, DiscreteCDF};
        let b = Binomial::new(p, n).unwrap();
        let lo = b.cdf(k);
        let hi = if k == 0 { 1.0 } else { 1.0 - b.cdf(k - 1) };
        (2.0 * lo.min(hi)).min(1.0)
    }
}
