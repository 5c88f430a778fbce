//! The fixed-point MLP engine: a network quantized from a float [`Mlp`](crate::nn::Mlp), its forward
//! pass with dropout as an AND of activation and mask bit, its cost, and the error bound of its outputs.

use super::formats::{self, FloatLayer, FormatChoice, LayerFormat};
use super::qformat::QFormat;
use super::tanh::TanhUnit;
use crate::chip::ledger::{Entry, Ledger};
use crate::error::{Error, Result};
use crate::hw::HostParams;
use crate::mask::MaskBits;
use crate::nn::{Activation, Dropout, Mlp};
use bitvec::field::BitField;
use serde::Serialize;

/// Overflow events, by where they happened. In saturating formats they are saturations,
/// in wrapping formats wrap-arounds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Saturations {
    /// Input values outside the word range when quantized.
    pub input: u64,
    /// Partial sums outside the accumulator range.
    pub accumulator: u64,
    /// Accumulator values outside the word range when narrowed.
    pub output: u64,
    /// Weights or biases (after folding 1/p) outside the word range when quantized; counted
    /// once, when the network is quantized.
    pub weight: u64,
}

impl Saturations {
    /// All events.
    pub fn total(&self) -> u64 {
        self.input + self.accumulator + self.output + self.weight
    }
}

/// What one forward pass costs on the host (independent of the data).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ForwardCost {
    /// Multiply-accumulates of the dense layers plus one per tanh evaluation (interpolation).
    pub macs: u64,
    /// Cycles the MAC units are busy: Σ over layers ⌈MACs·cycles_per_mac / units⌉ (a layer
    /// waits for the previous one).
    pub mac_cycles: u64,
    /// Memory reads: weights, biases and the input vector, ⌈bytes / bytes_per_read⌉.
    pub memory_reads: u64,
    /// Cycles the reads occupy beyond their issue cycle: reads × read_cycles.
    pub memory_cycles: u64,
    /// One cycle per output unit for narrowing and activation.
    pub activation_cycles: u64,
    /// One cycle per masked unit for the AND with its mask bit.
    pub mask_cycles: u64,
    /// Mask bits consumed.
    pub mask_bits: u64,
    /// Total host cycles (the sum of the cycle fields).
    pub cycles: u64,
    /// Energy of the cycles, J (cycles × host.energy_per_cycle_j).
    pub compute_energy_j: f64,
    /// Datapath energy of the MACs, J (macs × host.mac.energy_per_mac_j).
    pub mac_energy_j: f64,
    /// Energy of the memory reads, J (reads × host.memory.energy_per_read_j).
    pub memory_energy_j: f64,
}

impl ForwardCost {
    /// Post one forward pass into `ledger`: cycles (HostCompute), MACs, memory reads, and
    /// advance its time by the cycles.
    #[inline]
    pub fn post(&self, ledger: &mut Ledger) {
        self.post_cycles(ledger);
        self.post_datapath(ledger);
    }

    /// Post only the compute cycles and their time.
    #[inline]
    pub fn post_cycles(&self, ledger: &mut Ledger) {
        ledger.add(Entry::HostCompute, self.cycles, self.compute_energy_j);
        ledger.advance_host(self.cycles);
    }

    /// Post only the MAC and memory entries (when the cycles and time go through a mask
    /// source that models the host's time base; see [`crate::mask::MaskSource::host_compute`]).
    #[inline]
    pub fn post_datapath(&self, ledger: &mut Ledger) {
        ledger.add(Entry::HostMac, self.macs, self.mac_energy_j);
        ledger.add(Entry::HostMemory, self.memory_reads, self.memory_energy_j);
    }
}

/// Columns per block of the tracked accumulation: the proof costs one pass over the outputs
/// per block, so longer blocks are cheaper but fail sooner near the accumulator's edge.
const TRACK_BLOCK: usize = 8;

/// One quantized layer.
#[derive(Debug, Clone, PartialEq)]
struct FixedLayer {
    n_in: usize,
    n_out: usize,
    activation: Activation,
    /// Fraction bits of this layer's words.
    fmt: LayerFormat,
    /// The tanh unit from the pre-activation format to the output format (tanh layers).
    tanh: Option<TanhUnit>,
    /// Words, n_out × n_in row-major, 1/p folded into masked input columns.
    w: Vec<i32>,
    /// The same words transposed (n_in × n_out), for the column-at-a-time fast path.
    wt: Vec<i32>,
    /// Biases at the accumulator's fraction bits.
    b: Vec<i64>,
    /// The float weights and biases after folding (the reference of the error bound).
    wf: Vec<f64>,
    bf: Vec<f64>,
    /// Σ_i |ŵ_ji| of each row, real units (for the error bound).
    w_abs_row: Vec<f64>,
    /// No partial sum can leave the accumulator for any input words: skip per-MAC checks.
    fast: bool,
    /// Moreover every partial sum fits an i32: accumulate in 32-bit lanes (twice as many per
    /// vector); the result is the same integer.
    fast32: bool,
    /// Not `fast`, but no i64 sum of the products can overflow: accumulate column-wise in
    /// i64 in blocks of [`TRACK_BLOCK`] columns, prove before each block that no partial sum
    /// can leave the accumulator's range inside it, and redo the layer on the checked path
    /// only when the proof fails (same integers as the checked path either way).
    tracked: bool,
    /// max_j |w_ji| of each input column i (for the per-block proof).
    col_max: Vec<i64>,
    /// `tracked` in 32-bit lanes: the accumulator is at most 32 bits (so a proven partial
    /// sum fits an i32), products of ≤ 16-bit words fit an i32, and so do the biases.
    tracked32: bool,
    /// Biases as i32 (valid when `fast32`).
    b32: Vec<i32>,
    /// Offset of this layer's input mask inside one forward's mask bits, if masked.
    mask_offset: Option<usize>,
}

/// Reusable buffers of a forward pass.
#[derive(Debug, Clone, Default)]
pub struct HostScratch {
    a: Vec<i32>,
    b: Vec<i32>,
    acc: Vec<i64>,
    acc32: Vec<i32>,
}

/// A fixed-point MLP quantized from a float network.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedMlp {
    /// Word and accumulator widths, rounding, overflow rule; fraction bits of the input.
    fmt: QFormat,
    formats: FormatChoice,
    layers: Vec<FixedLayer>,
    input: usize,
    keep: Option<f64>,
    mask_bits: usize,
    cost: ForwardCost,
    weight_saturations: u64,
}

impl FixedMlp {
    /// Quantize `net` for the host `host` in `fixed` mode (one Q format); see
    /// [`FixedMlp::quantize`]. A host in `auto` mode needs a calibration set: this is an
    /// error then.
    pub fn from_float(net: &Mlp, host: &HostParams, dropout: Option<&Dropout>) -> Result<FixedMlp> {
        FixedMlp::quantize(net, host, dropout, &[])
    }

    /// Quantize `net` for the host `host`, with dropout `dropout` (its positions must exist
    /// in `net`; `None` = no dropout), in the host's format mode: `fixed` ignores
    /// `calibration`; `auto` chooses each layer's formats from the weights and from the
    /// observations in `calibration` (whole input vectors back to back; see
    /// [`super::formats`]). Weights are rounded to nearest offline; 1/p is folded into the
    /// weights that read a masked position. Networks with a concat input are not actors and
    /// are rejected.
    pub fn quantize(
        net: &Mlp,
        host: &HostParams,
        dropout: Option<&Dropout>,
        calibration: &[f64],
    ) -> Result<FixedMlp> {
        if net.extra_dim() != 0 {
            return Err(Error::bad_input(
                "host engine: networks with a concat input (critics) are not run on the host",
            ));
        }
        let base = QFormat::from_params(&host.fixed_point)?;
        if let Some(d) = dropout {
            d.check_fits(net.layers().len() - 1)?;
        }
        // The float weights after folding 1/p into the columns that read a masked position.
        let folded: Vec<(bool, Vec<f64>, Vec<f64>)> = (0..net.layers().len())
            .map(|k| {
                let masked = dropout.is_some_and(|d| d.positions().contains(&k));
                let scale = match (masked, dropout) {
                    (true, Some(d)) => 1.0 / d.keep.get(),
                    _ => 1.0,
                };
                let (wsrc, bsrc) = net.layer_params(k);
                (masked, wsrc.iter().map(|w| w * scale).collect(), bsrc.to_vec())
            })
            .collect();
        let float_layers: Vec<FloatLayer<'_>> = net
            .layers()
            .iter()
            .zip(&folded)
            .map(|(s, (masked, w, b))| FloatLayer {
                n_in: s.n_in,
                n_out: s.n_out,
                activation: s.activation,
                masked: *masked,
                w,
                b,
            })
            .collect();
        let choice = formats::choose(&float_layers, &host.fixed_point, calibration)?;
        let fmt = base.with_frac(choice.layers.first().map(|f| f.in_frac).unwrap_or(base.frac_bits));
        let mut layers = Vec::with_capacity(net.layers().len());
        let mut mask_bits = 0usize;
        let mut weight_saturations = 0u64;
        // Largest input word magnitude of each layer (for the fast-path proof).
        let mut in_max = 1u128 << (fmt.word_bits - 1);
        for ((s, (masked, wf, bf)), lf) in net.layers().iter().zip(folded).zip(&choice.layers) {
            let wfmt = base.with_frac(lf.w_frac).with_nearest();
            let lsb = wfmt.lsb();
            let mut w = Vec::with_capacity(wf.len());
            for &v in &wf {
                let q = wfmt.quantize(v);
                weight_saturations += q.overflowed as u64;
                w.push(q.value as i32);
            }
            let mut b = Vec::with_capacity(bf.len());
            for &v in &bf {
                let q = wfmt.quantize(v);
                weight_saturations += q.overflowed as u64;
                b.push(q.value << lf.in_frac);
            }
            let tanh = match s.activation {
                Activation::Tanh => Some(TanhUnit::between(
                    base.with_frac(lf.z_frac),
                    base.with_frac(lf.y_frac),
                    host.fixed_point.tanh_segments,
                )?),
                _ => None,
            };
            let w_abs_row: Vec<f64> = w
                .chunks_exact(s.n_in)
                .map(|r| r.iter().map(|&q| (q as f64).abs() * lsb).sum())
                .collect();
            let row_bounds: Vec<u128> = w
                .chunks_exact(s.n_in)
                .zip(&b)
                .map(|(r, &bb)| {
                    r.iter()
                        .map(|&q| (q as i64).unsigned_abs() as u128 * in_max)
                        .sum::<u128>()
                        + bb.unsigned_abs() as u128
                })
                .collect();
            let worst = row_bounds.iter().copied().max().unwrap_or(0);
            let fast = worst <= fmt.acc_max() as u128;
            let fast32 = fast && worst <= i32::MAX as u128;
            let biases_fit32 = b.iter().all(|&v| v.unsigned_abs() <= fmt.acc_max() as u64);
            let biggest_product = 1u128 << (2 * fmt.word_bits - 2);
            let tracked =
                !fast && (s.n_in as u128 + 1) * biggest_product + (fmt.acc_max() as u128) <= i64::MAX as u128;
            let tracked32 = tracked && fmt.acc_bits <= 32 && fmt.word_bits <= 16 && biases_fit32;
            let b32: Vec<i32> = if fast32 || tracked32 {
                b.iter().map(|&v| v as i32).collect()
            } else {
                Vec::new()
            };
            let mask_offset = if masked {
                let o = mask_bits;
                mask_bits += s.n_in;
                Some(o)
            } else {
                None
            };
            in_max = match &tanh {
                Some(t) => (t.eval(fmt.word_max()) as u128).max(1),
                None => 1u128 << (fmt.word_bits - 1),
            };
            let col_max: Vec<i64> = (0..s.n_in)
                .map(|i| {
                    w.chunks_exact(s.n_in)
                        .map(|r| (r[i] as i64).abs())
                        .max()
                        .unwrap_or(0)
                })
                .collect();
            let mut wt = vec![0i32; w.len()];
            for (j, row) in w.chunks_exact(s.n_in).enumerate() {
                for (i, &q) in row.iter().enumerate() {
                    wt[i * s.n_out + j] = q;
                }
            }
            layers.push(FixedLayer {
                n_in: s.n_in,
                n_out: s.n_out,
                activation: s.activation,
                fmt: *lf,
                tanh,
                w,
                wt,
                b,
                wf,
                bf,
                w_abs_row,
                fast,
                fast32,
                tracked,
                col_max,
                tracked32,
                b32,
                mask_offset,
            });
        }
        let cost = cost_of(&layers, net.input_dim(), host, &fmt, mask_bits);
        Ok(FixedMlp {
            fmt,
            formats: choice,
            layers,
            input: net.input_dim(),
            keep: dropout.map(|d| d.keep.get()),
            mask_bits,
            cost,
            weight_saturations,
        })
    }

    /// The Q format of the input words (word and accumulator widths, rounding, overflow rule
    /// are those of every layer).
    pub fn format(&self) -> &QFormat {
        &self.fmt
    }

    /// Every layer's fraction bits and the ranges they were chosen from.
    pub fn formats(&self) -> &FormatChoice {
        &self.formats
    }

    /// The largest error bound of the network's tanh units, output units (0 without tanh).
    pub fn tanh_max_error(&self) -> f64 {
        self.layers
            .iter()
            .filter_map(|l| l.tanh.as_ref().map(|t| t.max_error_bound()))
            .fold(0.0, f64::max)
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.input
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.layers.last().map(|l| l.n_out).unwrap_or(0)
    }

    /// Mask bits one forward pass consumes (0 without dropout); layout as in [`crate::nn::dropout`].
    pub fn mask_bits(&self) -> usize {
        self.mask_bits
    }

    /// The cost of one forward pass.
    pub fn cost(&self) -> &ForwardCost {
        &self.cost
    }

    /// Weights and biases that overflowed the word when quantized (included in every
    /// [`Saturations`] this network reports through [`FixedMlp::new_saturations`]).
    pub fn weight_saturations(&self) -> u64 {
        self.weight_saturations
    }

    /// A counter set starting with this network's weight saturations.
    pub fn new_saturations(&self) -> Saturations {
        Saturations {
            weight: self.weight_saturations,
            ..Default::default()
        }
    }

    /// Whether every layer runs on the no-overflow fast path.
    pub fn all_layers_fast(&self) -> bool {
        self.layers.iter().all(|l| l.fast)
    }

    fn check_io(&self, x: &[f64], masks: Option<&MaskBits>, out: &[f64]) -> Result<()> {
        let got = masks.map(|m| m.len()).unwrap_or(0);
        if x.len() != self.input || out.len() != self.output_dim() || got != self.mask_bits {
            return Err(Error::bad_input(format!(
                "FixedMlp::forward: input {} (needs {}), output {} (needs {}), mask bits {got} (needs {})",
                x.len(),
                self.input,
                out.len(),
                self.output_dim(),
                self.mask_bits
            )));
        }
        Ok(())
    }

    /// One forward pass: quantize `x`, run the layers with `masks` (exactly
    /// [`FixedMlp::mask_bits`] bits; `None` without dropout), write the dequantized outputs to
    /// `out`, count overflows into `sat`. Costs nothing by itself: post [`FixedMlp::cost`]
    /// into a ledger (see [`FixedMlp::forward_accounted`]).
    pub fn forward(
        &self,
        x: &[f64],
        masks: Option<&MaskBits>,
        scratch: &mut HostScratch,
        out: &mut [f64],
        sat: &mut Saturations,
    ) -> Result<()> {
        self.check_io(x, masks, out)?;
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 was just detected on this CPU.
                unsafe { self.forward_avx2(x, masks, scratch, out, sat) };
                return Ok(());
            }
        }
        self.forward_impl(x, masks, scratch, out, sat, |_, _| {});
        Ok(())
    }

    /// [`FixedMlp::forward_impl`] compiled for AVX2 (vectorised i32×i32→i64 products).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn forward_avx2(
        &self,
        x: &[f64],
        masks: Option<&MaskBits>,
        scratch: &mut HostScratch,
        out: &mut [f64],
        sat: &mut Saturations,
    ) {
        self.forward_impl(x, masks, scratch, out, sat, |_, _| {})
    }

    /// The forward pass; `on_layer(k, y)` sees layer k's output words (a no-op closure
    /// compiles away on the acting path; [`FixedMlp::layer_errors`] measures with it).
    #[inline(always)]
    fn forward_impl<F: FnMut(usize, &[i32])>(
        &self,
        x: &[f64],
        masks: Option<&MaskBits>,
        scratch: &mut HostScratch,
        out: &mut [f64],
        sat: &mut Saturations,
        mut on_layer: F,
    ) {
        let mut a = std::mem::take(&mut scratch.a);
        let mut b = std::mem::take(&mut scratch.b);
        a.clear();
        for &v in x {
            let q = self.fmt.quantize(v);
            sat.input += q.overflowed as u64;
            a.push(q.value as i32);
        }
        for (k, l) in self.layers.iter().enumerate() {
            if let (Some(off), Some(m)) = (l.mask_offset, masks) {
                and_mask(&mut a, &m[off..off + l.n_in]);
            }
            b.clear();
            b.resize(l.n_out, 0);
            self.layer(l, &a, &mut b, &mut scratch.acc, &mut scratch.acc32, sat);
            on_layer(k, &b);
            std::mem::swap(&mut a, &mut b);
        }
        let lsb = self.out_lsb();
        for (o, &q) in out.iter_mut().zip(&a) {
            *o = q as f64 * lsb;
        }
        scratch.a = a;
        scratch.b = b;
    }

    /// [`FixedMlp::forward`] and post its cost into `ledger` (time advances).
    pub fn forward_accounted(
        &self,
        x: &[f64],
        masks: Option<&MaskBits>,
        scratch: &mut HostScratch,
        out: &mut [f64],
        sat: &mut Saturations,
        ledger: &mut Ledger,
    ) -> Result<()> {
        self.forward(x, masks, scratch, out, sat)?;
        self.cost.post(ledger);
        Ok(())
    }

    #[inline(always)]
    fn layer(
        &self,
        l: &FixedLayer,
        a: &[i32],
        out: &mut [i32],
        acc: &mut Vec<i64>,
        acc32: &mut Vec<i32>,
        sat: &mut Saturations,
    ) {
        let fmt = &self.fmt;
        let summed = if l.fast32 {
            // As below, in 32-bit lanes: every partial sum is proven to fit an i32.
            acc32.clear();
            acc32.extend_from_slice(&l.b32);
            // No skip of zero inputs: the test would mispredict on ReLU zeros and dropped
            // units (about half of them), which costs more than the column it saves.
            for (&xi, col) in a.iter().zip(l.wt.chunks_exact(l.n_out)) {
                for (s, &w) in acc32.iter_mut().zip(col) {
                    *s += w * xi;
                }
            }
            acc.clear();
            acc.extend(acc32.iter().map(|&v| v as i64));
            true
        } else if l.fast {
            acc.clear();
            acc.extend_from_slice(&l.b);
            // No partial sum can overflow: accumulate one input column at a time into every
            // output (vectorised, no horizontal sums). Each output still sums its terms in
            // input order, as the checked path does.
            for (&xi, col) in a.iter().zip(l.wt.chunks_exact(l.n_out)) {
                for (s, &w) in acc.iter_mut().zip(col) {
                    *s += w as i64 * xi as i64;
                }
            }
            true
        } else if l.tracked32 {
            acc32.clear();
            acc32.extend_from_slice(&l.b32);
            let proven = tracked_blocks(l, a, fmt.acc_max() as i64, acc32, |s| s as i64, |x, w| x * w);
            acc.clear();
            acc.extend(acc32.iter().map(|&v| v as i64));
            proven
        } else if l.tracked {
            acc.clear();
            acc.extend_from_slice(&l.b);
            tracked_blocks(l, a, fmt.acc_max() as i64, acc, |s| s, |x, w| x as i64 * w as i64)
        } else {
            false
        };
        if !summed {
            acc.clear();
            acc.extend_from_slice(&l.b);
            // Sequential accumulation with the accumulator's overflow rule at every step.
            for (j, s) in acc.iter_mut().enumerate() {
                let row = &l.w[j * l.n_in..(j + 1) * l.n_in];
                let mut v = *s;
                for (&w, &x) in row.iter().zip(a) {
                    let f = fmt.fit_acc(v as i128 + w as i128 * x as i128);
                    sat.accumulator += f.overflowed as u64;
                    v = f.value;
                }
                *s = v;
            }
        }
        let shift = l.fmt.narrow_shift();
        for (o, &s) in out.iter_mut().zip(acc.iter()) {
            let n = fmt.narrow_by(s, shift);
            sat.output += n.overflowed as u64;
            *o = match (l.activation, &l.tanh) {
                (Activation::Relu, _) => n.value.max(0),
                (Activation::Tanh, Some(t)) => t.eval(n.value),
                _ => n.value,
            } as i32;
        }
    }

    /// One LSB of the output words, real units.
    fn out_lsb(&self) -> f64 {
        let f = self
            .layers
            .last()
            .map(|l| l.fmt.y_frac)
            .unwrap_or(self.fmt.frac_bits);
        self.fmt.with_frac(f).lsb()
    }

    /// The float reference of this network (the folded float weights, the same masks) on
    /// input `x`, written to `out`, and a bound on max_j |fixed_j − float_j| of
    /// [`FixedMlp::forward`]'s outputs, valid when that forward pass counted no overflow.
    /// Derivation in `docs/host.md`: with e the ∞-norm error of a layer's input and x its
    /// float input, each pre-activation errs by at most ‖ŵ_j‖₁·e + ½LSB·(‖x‖₁ + 1) + e_round;
    /// ReLU and linear pass it on, tanh adds the unit's error.
    pub fn error_bound(&self, x: &[f64], masks: Option<&MaskBits>, out: &mut [f64]) -> Result<f64> {
        self.check_io(x, masks, out)?;
        let (acts, bounds) = self.reference(x, masks);
        out.copy_from_slice(acts.last().map(|v| &v[..]).unwrap_or(x));
        Ok(bounds.last().copied().unwrap_or(self.fmt.rounding_error()))
    }

    /// Per layer, the largest |fixed − float| of the layer's outputs on input `x` with
    /// `masks`, measured, beside the bound of [`FixedMlp::error_bound`] for that layer (the
    /// bound holds when the pass counted no overflow; the returned flag says whether it did).
    pub fn layer_errors(&self, x: &[f64], masks: Option<&MaskBits>) -> Result<(Vec<LayerError>, bool)> {
        let mut out = vec![0.0; self.output_dim()];
        self.check_io(x, masks, &out)?;
        let (acts, bounds) = self.reference(x, masks);
        let mut sat = Saturations::default();
        let mut errs = Vec::with_capacity(self.layers.len());
        let mut scratch = HostScratch::default();
        self.forward_impl(x, masks, &mut scratch, &mut out, &mut sat, |k, y| {
            let lsb = self.fmt.with_frac(self.layers[k].fmt.y_frac).lsb();
            let measured = y
                .iter()
                .zip(&acts[k])
                .map(|(&q, f)| (q as f64 * lsb - f).abs())
                .fold(0.0, f64::max);
            errs.push(LayerError {
                measured,
                bound: bounds[k],
            });
        });
        Ok((errs, sat.total() > 0))
    }

    /// The float activations of every layer (folded float weights, the same masks) and the
    /// error bound of every layer's outputs.
    fn reference(&self, x: &[f64], masks: Option<&MaskBits>) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut act: Vec<f64> = x.to_vec();
        let mut e = self.fmt.rounding_error(); // input quantization
        let mut acts = Vec::with_capacity(self.layers.len());
        let mut bounds = Vec::with_capacity(self.layers.len());
        for l in &self.layers {
            // Weights and biases were rounded to nearest at w_frac; narrowing rounds at z_frac.
            let half_lsb = 0.5 * self.fmt.with_frac(l.fmt.w_frac).lsb();
            let e_round = self.fmt.with_frac(l.fmt.z_frac).rounding_error();
            if let (Some(off), Some(m)) = (l.mask_offset, masks) {
                for (v, bit) in act.iter_mut().zip(m[off..off + l.n_in].iter().by_vals()) {
                    if !bit {
                        *v = 0.0;
                    }
                }
            }
            let x1: f64 = act.iter().map(|v| v.abs()).sum();
            let mut next = vec![0.0; l.n_out];
            let mut e_next = 0.0f64;
            for j in 0..l.n_out {
                let z: f64 = l.bf[j]
                    + l.wf[j * l.n_in..(j + 1) * l.n_in]
                        .iter()
                        .zip(&act)
                        .map(|(w, v)| w * v)
                        .sum::<f64>();
                let mut ej = l.w_abs_row[j] * e + half_lsb * (x1 + 1.0) + e_round;
                next[j] = match (l.activation, &l.tanh) {
                    (Activation::Relu, _) => z.max(0.0),
                    (Activation::Tanh, Some(t)) => {
                        // tanh is 1-Lipschitz: the input's error passes at most unchanged.
                        ej += t.max_error_bound();
                        z.tanh()
                    }
                    _ => z,
                };
                e_next = e_next.max(ej);
            }
            acts.push(next.clone());
            bounds.push(e_next);
            act = next;
            e = e_next;
        }
        (acts, bounds)
    }

    /// The keep probability folded into the weights, if dropout is on.
    pub fn keep(&self) -> Option<f64> {
        self.keep
    }
}

/// One layer's output error: measured against the float network, and its derived bound
/// (real units).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LayerError {
    pub measured: f64,
    pub bound: f64,
}

impl QFormat {
    /// The same format with round-to-nearest (offline weight quantization).
    fn with_nearest(&self) -> QFormat {
        QFormat {
            rounding: crate::hw::Rounding::NearestEven,
            ..*self
        }
    }

    /// The same widths and rules with `frac` fraction bits (a per-layer format).
    pub(crate) fn with_frac(&self, frac: u32) -> QFormat {
        QFormat {
            frac_bits: frac,
            ..*self
        }
    }
}

/// The tracked accumulation of layer `l` on input words `a` into `acc` (holding the biases),
/// block by block. Inside a block a partial sum moves by at most m = Σ max_j|w_ji|·|x_i|
/// over the block's columns, so |s| ≤ `max` − m before the block proves that none leaves the
/// accumulator's range inside it. Returns false (and stops) when a proof fails; while they
/// hold, the lane type cannot overflow and the sums are the checked path's.
#[inline(always)]
fn tracked_blocks<T: Copy + std::ops::AddAssign>(
    l: &FixedLayer,
    a: &[i32],
    max: i64,
    acc: &mut [T],
    wide: impl Fn(T) -> i64,
    mul: impl Fn(i32, i32) -> T,
) -> bool {
    for ((xs, cols), cm) in a
        .chunks(TRACK_BLOCK)
        .zip(l.wt.chunks(TRACK_BLOCK * l.n_out))
        .zip(l.col_max.chunks(TRACK_BLOCK))
    {
        let m: i64 = xs.iter().zip(cm).map(|(&x, &c)| (x as i64).abs() * c).sum();
        let lim = max - m;
        if acc.iter().any(|&s| wide(s).abs() > lim) {
            return false;
        }
        for (&xi, col) in xs.iter().zip(cols.chunks_exact(l.n_out)) {
            for (s, &w) in acc.iter_mut().zip(col) {
                *s += mul(xi, w);
            }
        }
    }
    true
}

/// AND every word of `a` with its mask bit (bit 0 → word 0).
#[inline]
fn and_mask(a: &mut [i32], m: &MaskBits) {
    for (chunk, bits) in a.chunks_mut(64).zip(m.chunks(64)) {
        let w: u64 = bits.load_le();
        for (i, v) in chunk.iter_mut().enumerate() {
            *v &= -(((w >> i) & 1) as i32);
        }
    }
}

fn cost_of(
    layers: &[FixedLayer],
    input: usize,
    host: &HostParams,
    fmt: &QFormat,
    mask_bits: usize,
) -> ForwardCost {
    let word_bytes = fmt.word_bits.div_ceil(8) as u64;
    let mut c = ForwardCost {
        mask_bits: mask_bits as u64,
        ..Default::default()
    };
    let mut words = input as u64;
    for l in layers {
        let mut macs = (l.n_in * l.n_out) as u64;
        if l.activation == Activation::Tanh {
            macs += l.n_out as u64;
        }
        c.macs += macs;
        c.mac_cycles += (macs as f64 * host.mac.cycles_per_mac / host.mac.units as f64).ceil() as u64;
        words += (l.n_in * l.n_out + l.n_out) as u64;
        c.activation_cycles += l.n_out as u64;
        if l.mask_offset.is_some() {
            c.mask_cycles += l.n_in as u64;
        }
    }
    c.memory_reads = (words * word_bytes).div_ceil(host.memory.bytes_per_read as u64);
    c.memory_cycles = c.memory_reads * host.memory.read_cycles as u64;
    c.cycles = c.mac_cycles + c.memory_cycles + c.activation_cycles + c.mask_cycles;
    c.compute_energy_j = c.cycles as f64 * host.energy_per_cycle_j;
    c.mac_energy_j = c.macs as f64 * host.mac.energy_per_mac_j;
    c.memory_energy_j = c.memory_reads as f64 * host.memory.energy_per_read_j;
    c
}
