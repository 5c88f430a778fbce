//! Per-layer fixed-point formats: how many fraction bits each layer's weights, input words,
//! pre-activations and outputs carry, and how they are chosen (`host.fixed_point.mode`).
//!
//! * `fixed`: every word has the file's `frac_bits` (one Q format for the whole network).
//! * `auto`: per layer, from the layer's weights and from a calibration set of observations.
//!   Weights (after folding 1/p) and biases get the most fraction bits whose words still hold
//!   the largest of them. Activations get the most fraction bits whose words hold the largest
//!   value any dropout mask can produce on any calibration observation, plus
//!   `headroom_bits` integer bits for observations beyond the set. "Any mask" is an interval
//!   bound propagated per observation (a masked unit lies between 0 and its value), so the
//!   choice does not depend on which masks the calibration happened to draw. The accumulator
//!   constrains the weights' fraction bits too: the largest partial sum, |b| + Σ|ŵ·x| over the
//!   same intervals, must fit it. Derivation and the measured errors are in `docs/host.md`.

use crate::error::{Error, Result};
use crate::hw::{FixedPointParams, FormatMode};
use crate::nn::Activation;
use serde::Serialize;

/// The fraction bits of one layer's words. The accumulator holds products at
/// `in_frac + w_frac` fraction bits; narrowing drops `acc_frac() − z_frac` of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct LayerFormat {
    /// Fraction bits of the layer's input words (the previous layer's `y_frac`).
    pub in_frac: u32,
    /// Fraction bits of the layer's weight and bias words.
    pub w_frac: u32,
    /// Fraction bits of the narrowed pre-activation (the tanh unit's input).
    pub z_frac: u32,
    /// Fraction bits of the layer's output words (after the activation).
    pub y_frac: u32,
}

impl LayerFormat {
    /// Fraction bits of the accumulator.
    pub fn acc_frac(&self) -> u32 {
        self.in_frac + self.w_frac
    }

    /// Bits dropped when narrowing the accumulator to the pre-activation word.
    pub fn narrow_shift(&self) -> u32 {
        self.acc_frac() - self.z_frac
    }
}

/// The ranges behind an `auto` choice of one layer (real units; 0 in `fixed` mode).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LayerRanges {
    /// Largest |weight| or |bias| after folding 1/p.
    pub weight_max: f64,
    /// Largest |input| over the calibration set and every mask.
    pub input_max: f64,
    /// Largest |pre-activation| over the calibration set and every mask.
    pub preactivation_max: f64,
    /// Largest partial sum |b| + Σ|ŵ·x| over the calibration set and every mask.
    pub partial_sum_max: f64,
}

/// The formats of a whole network and where they came from (logged at each requantization).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FormatChoice {
    pub mode: FormatMode,
    /// Observations the choice was calibrated on (0 in `fixed` mode).
    pub calibration_samples: usize,
    pub layers: Vec<LayerFormat>,
    pub ranges: Vec<LayerRanges>,
}

/// What the format choice needs to know of a layer: its shape, activation, whether its input
/// is masked, and its float weights (n_out × n_in, row-major) and biases after folding 1/p.
#[derive(Debug, Clone, Copy)]
pub struct FloatLayer<'a> {
    pub n_in: usize,
    pub n_out: usize,
    pub activation: Activation,
    pub masked: bool,
    pub w: &'a [f64],
    pub b: &'a [f64],
}

/// Choose the formats of `layers` by `fp.mode`. `calibration` holds whole observations of the
/// first layer's width, back to back; `auto` needs at least one.
pub fn choose(layers: &[FloatLayer<'_>], fp: &FixedPointParams, calibration: &[f64]) -> Result<FormatChoice> {
    match fp.mode {
        FormatMode::Fixed => Ok(fixed(layers.len(), fp.frac_bits)),
        FormatMode::Auto => auto(layers, fp, calibration),
    }
}

/// One format, `frac` fraction bits, for every word of `n_layers` layers.
pub fn fixed(n_layers: usize, frac: u32) -> FormatChoice {
    let f = LayerFormat {
        in_frac: frac,
        w_frac: frac,
        z_frac: frac,
        y_frac: frac,
    };
    FormatChoice {
        mode: FormatMode::Fixed,
        calibration_samples: 0,
        layers: vec![f; n_layers],
        ranges: vec![LayerRanges::default(); n_layers],
    }
}

/// The largest f in [0, max_frac] with m·2^f ≤ limit (0 when none is; saturations then show).
fn frac_for(m: f64, limit: f64, max_frac: u32) -> u32 {
    (0..=max_frac)
        .rev()
        .find(|&f| m * (f as f64).exp2() <= limit)
        .unwrap_or(0)
}

fn auto(layers: &[FloatLayer<'_>], fp: &FixedPointParams, calibration: &[f64]) -> Result<FormatChoice> {
    let d = layers.first().map(|l| l.n_in).unwrap_or(0);
    if d == 0 || calibration.is_empty() || !calibration.len().is_multiple_of(d) {
        return Err(Error::bad_input(format!(
            "host.fixed_point.mode = auto needs a calibration set of whole observations of width {d}; got {} values",
            calibration.len()
        )));
    }
    if let Some(v) = calibration.iter().find(|v| !v.is_finite()) {
        return Err(Error::bad_input(format!(
            "host calibration set: observation value {v} is not finite"
        )));
    }
    let n = calibration.len() / d;
    let w_bits = fp.word_bits;
    let word_max = ((1u64 << (w_bits - 1)) - 1) as f64;
    let acc_max = ((1u128 << (fp.acc_bits - 1)) - 1) as f64;
    let head = (fp.headroom_bits as f64).exp2();

    // Per-observation intervals [lo, hi] of each layer's input, propagated layer by layer.
    let mut lo: Vec<Vec<f64>> = calibration.chunks_exact(d).map(|x| x.to_vec()).collect();
    let mut hi = lo.clone();
    let input_max = calibration.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut in_frac = frac_for(input_max * head, word_max, w_bits - 1);
    let mut out = Vec::with_capacity(layers.len());
    let mut ranges = Vec::with_capacity(layers.len());
    for l in layers {
        let mut r = LayerRanges {
            weight_max: l.w.iter().chain(l.b).fold(0.0f64, |m, v| m.max(v.abs())),
            ..Default::default()
        };
        let mut next_lo = Vec::with_capacity(n);
        let mut next_hi = Vec::with_capacity(n);
        for (xl, xh) in lo.iter_mut().zip(hi.iter_mut()) {
            if l.masked {
                // A dropped unit reads 0: the interval widens to include it.
                for (a, b) in xl.iter_mut().zip(xh.iter_mut()) {
                    *a = a.min(0.0);
                    *b = b.max(0.0);
                }
            }
            for (a, b) in xl.iter().zip(xh.iter()) {
                r.input_max = r.input_max.max(a.abs()).max(b.abs());
            }
            let mut yl = vec![0.0; l.n_out];
            let mut yh = vec![0.0; l.n_out];
            for j in 0..l.n_out {
                let row = &l.w[j * l.n_in..(j + 1) * l.n_in];
                let (mut zl, mut zh, mut part) = (l.b[j], l.b[j], l.b[j].abs());
                for ((&w, &a), &b) in row.iter().zip(xl.iter()).zip(xh.iter()) {
                    let (p, q) = (w * a, w * b);
                    zl += p.min(q);
                    zh += p.max(q);
                    part += p.abs().max(q.abs());
                }
                r.preactivation_max = r.preactivation_max.max(zl.abs()).max(zh.abs());
                r.partial_sum_max = r.partial_sum_max.max(part);
                (yl[j], yh[j]) = match l.activation {
                    Activation::Relu => (zl.max(0.0), zh.max(0.0)),
                    Activation::Tanh => (zl.tanh(), zh.tanh()),
                    Activation::Linear => (zl, zh),
                };
            }
            next_lo.push(yl);
            next_hi.push(yh);
        }
        let w_word = frac_for(r.weight_max, word_max, w_bits - 1);
        // Partial sums at in_frac + w_frac fraction bits must fit the accumulator.
        let acc_room = frac_for(r.partial_sum_max * head, acc_max, 127).saturating_sub(in_frac);
        let w_frac = w_word.min(acc_room);
        let z_frac = frac_for(r.preactivation_max * head, word_max, w_bits - 1).min(in_frac + w_frac);
        let y_frac = match l.activation {
            // |tanh| ≤ 1 whatever the input: no calibration or headroom needed.
            Activation::Tanh => frac_for(1.0, word_max, w_bits - 1),
            _ => z_frac,
        };
        out.push(LayerFormat {
            in_frac,
            w_frac,
            z_frac,
            y_frac,
        });
        ranges.push(r);
        in_frac = y_frac;
        lo = next_lo;
        hi = next_hi;
    }
    Ok(FormatChoice {
        mode: FormatMode::Auto,
        calibration_samples: n,
        layers: out,
        ranges,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frac_for_picks_the_largest_fitting_fraction() {
        // 16-bit words: 32767 is the largest word.
        assert_eq!(frac_for(1.0, 32767.0, 15), 14);
        assert_eq!(frac_for(0.9999, 32767.0, 15), 15);
        assert_eq!(frac_for(10.0, 32767.0, 15), 11);
        assert_eq!(frac_for(0.0, 32767.0, 15), 15);
        assert_eq!(frac_for(1e9, 32767.0, 15), 0);
    }

    #[test]
    fn auto_intervals_cover_every_mask() {
        // One input layer 2 → 1, w = (1, −2), b = 0.5, masked: x = (3, 1) gives z in
        // [0.5 − 2, 0.5 + 3] = [−1.5, 3.5] over the four masks; partial sums ≤ 0.5 + 3 + 2.
        let fp = FixedPointParams {
            word_bits: 16,
            frac_bits: 10,
            acc_bits: 32,
            rounding: crate::hw::Rounding::NearestEven,
            saturate: true,
            tanh_segments: 64,
            mode: FormatMode::Auto,
            headroom_bits: 0,
            calibration_samples: 1,
        };
        let l = FloatLayer {
            n_in: 2,
            n_out: 1,
            activation: Activation::Linear,
            masked: true,
            w: &[1.0, -2.0],
            b: &[0.5],
        };
        let c = choose(&[l], &fp, &[3.0, 1.0]).unwrap();
        let r = c.ranges[0];
        assert_eq!(r.preactivation_max, 3.5);
        assert_eq!(r.partial_sum_max, 5.5);
        assert_eq!(r.input_max, 3.0);
        assert_eq!(r.weight_max, 2.0);
        let f = c.layers[0];
        assert_eq!(f.in_frac, 13); // 3·2^13 = 24576 ≤ 32767
        assert_eq!(f.w_frac, 13); // 2·2^13 = 16384; 2^14 would make 32768
        assert_eq!(f.z_frac, 13); // 3.5·2^13 = 28672
        assert!(choose(&[l], &fp, &[]).is_err(), "auto without calibration");
        assert!(choose(&[l], &fp, &[1.0, f64::NAN]).is_err());
        let mut fx = fp.clone();
        fx.mode = FormatMode::Fixed;
        assert_eq!(choose(&[l], &fx, &[]).unwrap().layers[0].w_frac, 10);
    }
}
