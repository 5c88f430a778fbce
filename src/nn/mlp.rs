//! The learner's float MLP: dense layers, batched forward and backward passes, inverted
//! dropout at chosen positions, an optional extra input joined at one layer (the DDPG critic's
//! action), forward-mode (Jacobian-vector) and reverse-mode (vector-Jacobian) products.
//!
//! Shapes and layout. Batches are row-major: sample s of a `batch × width` buffer is
//! `buf[s·width .. (s+1)·width]`. Layer k computes `y = act(x·Wᵀ + b)` with `W` stored
//! out×in row-major; the flat parameter vector is `W₀, b₀, W₁, b₁, …` in layer order.
//! A forward pass records what the backward pass needs in a [`Tape`] (reused between calls, so
//! the steady state does not allocate); the backward pass uses the very masks of its forward pass.
//!
//! With dropout off ([`Masks::Off`]), or with no dropout configured, the network computes
//! exactly the plain MLP: no multiplication by a mask or a scale happens at all.

use super::dropout::Dropout;
use super::init::Init;
use super::linalg::{self, Backend};
use crate::error::{Error, Result};
use crate::mask::{MaskBits, MaskSource, MaskVec};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::ops::Range;

/// Activation function of a layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// max(0, z).
    Relu,
    /// tanh(z).
    Tanh,
    /// z.
    Linear,
}

impl Activation {
    /// dy/dz written in terms of the output y (so z need not be stored).
    #[inline]
    fn slope_from_output(self, y: f64) -> f64 {
        match self {
            Activation::Relu => {
                if y > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Activation::Tanh => 1.0 - y * y,
            Activation::Linear => 1.0,
        }
    }
}

/// One dense layer of a specification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerSpec {
    /// Output units.
    pub units: usize,
    pub activation: Activation,
    /// Initialisation of the weights.
    pub w_init: Init,
    /// Initialisation of the biases.
    pub b_init: Init,
}

/// An extra input vector joined (concatenated after the running activation) at the input of
/// one layer — the DDPG critic takes the action at its second layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Concat {
    /// Index of the layer whose input gets the extra vector (0 = first layer).
    pub layer: usize,
    /// Width of the extra vector.
    pub dim: usize,
}

/// Shape, activations and initialisation of an MLP.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpSpec {
    /// Width of the input (observation).
    pub input: usize,
    /// The layers in order; the last one is the output layer, the others are hidden.
    pub layers: Vec<LayerSpec>,
    /// Optional extra input joined at one layer.
    pub concat: Option<Concat>,
}

impl MlpSpec {
    /// A chain `input → hidden… → output` with one activation and init for the hidden layers
    /// and biases initialised to zero unless `output_b_init` says otherwise for the output.
    #[allow(clippy::too_many_arguments)]
    pub fn chain(
        input: usize,
        hidden: &[usize],
        output: usize,
        hidden_act: Activation,
        hidden_init: Init,
        output_act: Activation,
        output_w_init: Init,
        output_b_init: Init,
    ) -> MlpSpec {
        let mut layers: Vec<LayerSpec> = hidden
            .iter()
            .map(|&u| LayerSpec {
                units: u,
                activation: hidden_act,
                w_init: hidden_init,
                b_init: Init::Zeros,
            })
            .collect();
        layers.push(LayerSpec {
            units: output,
            activation: output_act,
            w_init: output_w_init,
            b_init: output_b_init,
        });
        MlpSpec {
            input,
            layers,
            concat: None,
        }
    }

    /// rllab's DDPG actor (`DeterministicMLPPolicy`): ReLU hidden layers with HeUniform
    /// weights and zero biases, tanh output with U(±3e-3) weights and biases.
    pub fn ddpg_actor(obs: usize, hidden: &[usize], act: usize) -> MlpSpec {
        MlpSpec::chain(
            obs,
            hidden,
            act,
            Activation::Relu,
            Init::HE_UNIFORM,
            Activation::Tanh,
            Init::DDPG_OUTPUT,
            Init::DDPG_OUTPUT,
        )
    }

    /// rllab's DDPG critic (`ContinuousMLPQFunction`): like the actor but a linear scalar
    /// output, and the action joined at the input of the second layer (`action_merge_layer`
    /// −2 for two hidden layers); with a single hidden layer it joins at the output layer.
    pub fn ddpg_critic(obs: usize, hidden: &[usize], act: usize) -> MlpSpec {
        let mut s = MlpSpec::chain(
            obs,
            hidden,
            1,
            Activation::Relu,
            Init::HE_UNIFORM,
            Activation::Linear,
            Init::DDPG_OUTPUT,
            Init::DDPG_OUTPUT,
        );
        s.concat = Some(Concat {
            layer: hidden.len().min(1),
            dim: act,
        });
        s
    }

    /// rllab's TRPO Gaussian policy mean network: tanh hidden layers, Glorot-uniform weights,
    /// zero biases, linear output (Glorot weights, zero biases).
    pub fn trpo_mean(obs: usize, hidden: &[usize], act: usize) -> MlpSpec {
        MlpSpec::chain(
            obs,
            hidden,
            act,
            Activation::Tanh,
            Init::GLOROT_UNIFORM,
            Activation::Linear,
            Init::GLOROT_UNIFORM,
            Init::Zeros,
        )
    }

    fn validate(&self) -> Result<()> {
        if self.input == 0 || self.layers.is_empty() || self.layers.iter().any(|l| l.units == 0) {
            return Err(Error::bad_input(format!(
                "MLP shape: input {} and every layer width must be at least 1 (layers {:?})",
                self.input,
                self.layers.iter().map(|l| l.units).collect::<Vec<_>>()
            )));
        }
        if let Some(c) = self.concat
            && (c.layer >= self.layers.len() || c.dim == 0)
        {
            return Err(Error::bad_input(format!(
                "MLP concat: layer {} dim {}: the layer must be below {} and the width at least 1",
                c.layer,
                c.dim,
                self.layers.len()
            )));
        }
        Ok(())
    }
}

/// Shape of one layer inside an [`Mlp`].
#[derive(Debug, Clone, PartialEq)]
pub struct LayerShape {
    /// Width of the running activation entering the layer (without the extra input).
    pub n_main: usize,
    /// Full input width (`n_main` plus the extra input's width at the concat layer).
    pub n_in: usize,
    /// Output width.
    pub n_out: usize,
    pub activation: Activation,
    /// Where W (n_out × n_in, row-major) sits in the flat parameter vector.
    pub w: Range<usize>,
    /// Where b (n_out) sits in the flat parameter vector.
    pub b: Range<usize>,
}

/// A float MLP with its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    spec: MlpSpec,
    shapes: Vec<LayerShape>,
    params: Vec<f64>,
    dropout: Option<Dropout>,
    /// Offset of each position's bits inside one sample's mask (usize::MAX if no dropout there).
    mask_offset: Vec<usize>,
    mask_bits: usize,
    backend: Backend,
}

/// Where the dropout masks of a forward pass come from.
pub enum Masks<'a> {
    /// Dropout off: the plain MLP (evaluation, target networks).
    Off,
    /// These masks, laid out as [`super::dropout`] describes (TRPO's stored masks).
    Given(&'a MaskBits),
    /// Fresh masks from a source, one `fill_batch` call per pass; they stay on the tape.
    Draw(&'a mut dyn MaskSource),
}

/// What a backward pass computes beyond what it must to reach the requested gradients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    /// Parameter gradients only: the first layer's input gradient is skipped.
    Params,
    /// Parameter gradients (if asked) and ∂L/∂input and ∂L/∂extra.
    Inputs,
    /// ∂L/∂extra only: the pass stops at the concat layer.
    Extra,
}

/// What a forward pass leaves for the backward pass and the caller. Reuse one tape per
/// network (and per batch size) to avoid allocation.
#[derive(Debug, Clone, Default)]
pub struct Tape {
    batch: usize,
    /// Input of each layer after masking and concatenation, batch × n_in, for the layers
    /// that need a buffer of their own ([`Mlp::owns_input`]: the first layer, a masked layer,
    /// the concat layer); a plain hidden layer reads `ys[k − 1]` in place and leaves its
    /// entry unused, which spares a copy of the activations per layer and pass.
    xs: Vec<Vec<f64>>,
    /// Output of each layer after its activation, batch × n_out.
    ys: Vec<Vec<f64>>,
    masks: MaskVec,
    masked: bool,
    g: Vec<f64>,
    dx: Vec<f64>,
    d_input: Vec<f64>,
    d_extra: Vec<f64>,
    t: Vec<f64>,
    tz: Vec<f64>,
}

impl Tape {
    /// A new empty tape.
    pub fn new() -> Tape {
        Tape::default()
    }

    /// Batch size of the last forward pass.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// Output of the last forward pass, batch × n_out.
    pub fn output(&self) -> &[f64] {
        self.ys.last().map(|v| v.as_slice()).unwrap_or(&[])
    }

    /// Output of layer `k` of the last forward pass (after its activation), batch × units.
    pub fn layer_output(&self, k: usize) -> &[f64] {
        &self.ys[k]
    }

    /// The masks the last forward pass used (empty when dropout was off).
    pub fn masks(&self) -> &MaskBits {
        if self.masked {
            &self.masks
        } else {
            &self.masks[..0]
        }
    }

    /// Whether the last forward pass applied dropout.
    pub fn masked(&self) -> bool {
        self.masked
    }

    /// Gradient w.r.t. the network input (before masking) from the last backward pass with
    /// `input_grad` set, batch × input.
    pub fn input_grad(&self) -> &[f64] {
        &self.d_input
    }

    /// Gradient w.r.t. the extra (concat) input from the last backward pass with `input_grad`
    /// set, batch × concat dim (empty without a concat input).
    pub fn extra_grad(&self) -> &[f64] {
        &self.d_extra
    }
}

impl Mlp {
    /// A network of shape `spec`, initialised from `seed` (same seed → same parameters).
    pub fn new(spec: &MlpSpec, seed: u64) -> Result<Mlp> {
        spec.validate()?;
        let mut shapes = Vec::with_capacity(spec.layers.len());
        let mut off = 0;
        let mut n_main = spec.input;
        for (k, l) in spec.layers.iter().enumerate() {
            let extra = match spec.concat {
                Some(c) if c.layer == k => c.dim,
                _ => 0,
            };
            let n_in = n_main + extra;
            let w = off..off + n_in * l.units;
            let b = w.end..w.end + l.units;
            off = b.end;
            shapes.push(LayerShape {
                n_main,
                n_in,
                n_out: l.units,
                activation: l.activation,
                w,
                b,
            });
            n_main = l.units;
        }
        let mut params = vec![0.0; off];
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for (l, s) in spec.layers.iter().zip(&shapes) {
            l.w_init.fill(&mut params[s.w.clone()], s.n_in, s.n_out, &mut rng);
            l.b_init.fill(&mut params[s.b.clone()], s.n_in, s.n_out, &mut rng);
        }
        Ok(Mlp {
            spec: spec.clone(),
            mask_offset: vec![usize::MAX; shapes.len()],
            shapes,
            params,
            dropout: None,
            mask_bits: 0,
            backend: Backend::Auto,
        })
    }

    /// Configure dropout (`None` removes it). Positions must exist in this network.
    pub fn set_dropout(&mut self, dropout: Option<Dropout>) -> Result<()> {
        self.mask_offset.fill(usize::MAX);
        self.mask_bits = 0;
        if let Some(d) = &dropout {
            d.check_fits(self.shapes.len() - 1)?;
            for &k in d.positions() {
                self.mask_offset[k] = self.mask_bits;
                self.mask_bits += self.shapes[k].n_main;
            }
        }
        self.dropout = dropout;
        Ok(())
    }

    /// The dropout configuration, if any.
    pub fn dropout(&self) -> Option<&Dropout> {
        self.dropout.as_ref()
    }

    /// Mask bits one sample consumes per forward pass with dropout on (0 without dropout).
    pub fn mask_bits_per_sample(&self) -> usize {
        self.mask_bits
    }

    /// Choose the matrix-product implementation (default [`Backend::Auto`]).
    pub fn set_backend(&mut self, backend: Backend) {
        self.backend = backend;
    }

    /// The specification this network was built from.
    pub fn spec(&self) -> &MlpSpec {
        &self.spec
    }

    /// Shapes of the layers, in order.
    pub fn layers(&self) -> &[LayerShape] {
        &self.shapes
    }

    /// Width of the input.
    pub fn input_dim(&self) -> usize {
        self.spec.input
    }

    /// Width of the output.
    pub fn output_dim(&self) -> usize {
        self.shapes.last().map(|s| s.n_out).unwrap_or(0)
    }

    /// Width of the extra (concat) input, 0 if none.
    pub fn extra_dim(&self) -> usize {
        self.spec.concat.map(|c| c.dim).unwrap_or(0)
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// The flat parameter vector (W₀, b₀, W₁, b₁, …).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Mutable access to the flat parameter vector.
    pub fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// Overwrite the parameters from a flat vector of length [`Mlp::n_params`].
    pub fn set_params(&mut self, flat: &[f64]) -> Result<()> {
        if flat.len() != self.params.len() {
            return Err(Error::bad_input(format!(
                "Mlp::set_params: vector of length {} given; the network has {} parameters",
                flat.len(),
                self.params.len()
            )));
        }
        self.params.copy_from_slice(flat);
        Ok(())
    }

    /// Weights (n_out × n_in row-major) and biases of layer `k`.
    pub fn layer_params(&self, k: usize) -> (&[f64], &[f64]) {
        let s = &self.shapes[k];
        (&self.params[s.w.clone()], &self.params[s.b.clone()])
    }

    /// θ ← τ·θ_other + (1 − τ)·θ (DDPG's soft target update). Shapes must match.
    pub fn soft_update_from(&mut self, other: &Mlp, tau: f64) -> Result<()> {
        if other.params.len() != self.params.len() {
            return Err(Error::bad_input(
                "Mlp::soft_update_from: the networks differ in shape",
            ));
        }
        for (a, &b) in self.params.iter_mut().zip(&other.params) {
            *a += tau * (b - *a);
        }
        Ok(())
    }

    /// Add the gradient of `lambda · Σ W²` over every weight (not bias) to `grad` (rllab's
    /// L2 weight decay of the DDPG critic: `qf_weight_decay`).
    pub fn add_weight_decay_grad(&self, lambda: f64, grad: &mut [f64]) {
        for s in &self.shapes {
            for i in s.w.clone() {
                grad[i] += 2.0 * lambda * self.params[i];
            }
        }
    }

    /// Forward pass of `batch` samples: `input` is batch × input, `extra` is batch × concat
    /// dim (empty without a concat input). The output is `tape.output()`.
    pub fn forward(
        &self,
        input: &[f64],
        extra: &[f64],
        batch: usize,
        masks: Masks<'_>,
        tape: &mut Tape,
    ) -> Result<()> {
        let ed = self.extra_dim();
        if input.len() != batch * self.spec.input || extra.len() != batch * ed {
            return Err(Error::bad_input(format!(
                "Mlp::forward: input length {} and extra length {} given; batch {batch} needs {} and {}",
                input.len(),
                extra.len(),
                batch * self.spec.input,
                batch * ed
            )));
        }
        let nl = self.shapes.len();
        tape.batch = batch;
        tape.xs.resize_with(nl, Vec::new);
        tape.ys.resize_with(nl, Vec::new);
        // Resolve the masks first, so that the tape holds them for backward.
        tape.masked = false;
        if self.dropout.is_some() {
            let need = batch * self.mask_bits;
            match masks {
                Masks::Off => {}
                Masks::Given(m) => {
                    if m.len() != need {
                        return Err(Error::bad_input(format!(
                            "Mlp::forward: {} mask bits given; batch {batch} × {} bits per sample needs {need}",
                            m.len(),
                            self.mask_bits
                        )));
                    }
                    tape.masks.clear();
                    tape.masks.extend_from_bitslice(m);
                    tape.masked = true;
                }
                Masks::Draw(src) => {
                    tape.masks.resize(need, false);
                    src.fill_batch(&mut tape.masks, self.mask_bits)?;
                    tape.masked = true;
                }
            }
        }
        let inv_keep = self.dropout.as_ref().map(|d| 1.0 / d.keep.get()).unwrap_or(1.0);
        for k in 0..nl {
            let s = &self.shapes[k];
            let w = &self.params[s.w.clone()];
            let bias = &self.params[s.b.clone()];
            // ys[..k] are the earlier layers' outputs; ys[k] is written here.
            let (done, rest) = tape.ys.split_at_mut(k);
            let y = &mut rest[0];
            y.resize(batch * s.n_out, 0.0);
            if !self.owns_input(k, tape.masked) {
                // A plain hidden layer: its input is the previous output, read in place.
                let x = &done[k - 1];
                linalg::gemm_abt(self.backend, batch, s.n_out, s.n_in, x, w, y);
                add_bias_activate(y, bias, s.activation);
                continue;
            }
            // Build xs[k] = [mask(main), extra]: each value is written once, straight from its
            // source (masked values as `v·inv_keep` or 0, the values a copy and then an
            // in-place mask gave).
            let x = &mut tape.xs[k];
            x.resize(batch * s.n_in, 0.0);
            let main: &[f64] = if k == 0 { input } else { &done[k - 1] };
            let extra_here = matches!(self.spec.concat, Some(c) if c.layer == k);
            let mask_here = tape.masked && self.mask_offset[k] != usize::MAX;
            if !extra_here && !mask_here {
                // n_in = n_main: the rows are contiguous, one copy for the batch.
                x.copy_from_slice(&main[..batch * s.n_in]);
            } else {
                for b in 0..batch {
                    let row = &mut x[b * s.n_in..(b + 1) * s.n_in];
                    let src = &main[b * s.n_main..(b + 1) * s.n_main];
                    if mask_here {
                        let start = b * self.mask_bits + self.mask_offset[k];
                        let bits = &tape.masks[start..start + s.n_main];
                        for ((v, &m), bit) in row.iter_mut().zip(src).zip(bits.iter().by_vals()) {
                            *v = if bit { m * inv_keep } else { 0.0 };
                        }
                    } else {
                        copy_short(&mut row[..s.n_main], src);
                    }
                    if extra_here {
                        copy_short(&mut row[s.n_main..], &extra[b * ed..(b + 1) * ed]);
                    }
                }
            }
            linalg::gemm_abt(self.backend, batch, s.n_out, s.n_in, x, w, y);
            add_bias_activate(y, bias, s.activation);
        }
        Ok(())
    }

    /// Whether layer `k` builds its input in a buffer of its own on the tape (the first
    /// layer, the concat layer, a layer masked in this pass) rather than reading the previous
    /// layer's output in place.
    fn owns_input(&self, k: usize, masked: bool) -> bool {
        k == 0
            || matches!(self.spec.concat, Some(c) if c.layer == k)
            || (masked && self.mask_offset[k] != usize::MAX)
    }

    /// The input layer `k` saw in the last forward pass on `tape` (batch × n_in).
    fn layer_input<'t>(&self, tape: &'t Tape, k: usize) -> &'t [f64] {
        if self.owns_input(k, tape.masked) {
            &tape.xs[k]
        } else {
            &tape.ys[k - 1]
        }
    }

    /// Backward pass through the last forward pass on `tape`: with `d_out` = ∂L/∂output
    /// (batch × n_out), accumulates ∂L/∂θ into `grad` when given (length [`Mlp::n_params`]),
    /// and when `input_grad` is set leaves ∂L/∂input and ∂L/∂extra on the tape. This is also
    /// the vector-Jacobian product vᵀ·∂out/∂θ with v = `d_out`.
    pub fn backward(
        &self,
        tape: &mut Tape,
        d_out: &[f64],
        grad: Option<&mut [f64]>,
        input_grad: bool,
    ) -> Result<()> {
        let want = if input_grad { Want::Inputs } else { Want::Params };
        self.backward_to(tape, d_out, grad, want)
    }

    /// ∂L/∂extra alone (the DDPG actor's gradient through the critic): the backward pass of
    /// [`Mlp::backward`] with no parameter gradient, stopped at the concat layer, so the
    /// layers below it (and ∂L/∂input, left empty on the tape) are not computed. The
    /// gradient [`Tape::extra_grad`] holds is the one `backward(tape, d_out, None, true)`
    /// leaves, bit for bit: the same products in the same order, only fewer of them.
    pub fn backward_extra(&self, tape: &mut Tape, d_out: &[f64]) -> Result<()> {
        if self.spec.concat.is_none() {
            return Err(Error::bad_input(
                "Mlp::backward_extra: the network has no extra (concat) input",
            ));
        }
        self.backward_to(tape, d_out, None, Want::Extra)
    }

    fn backward_to(
        &self,
        tape: &mut Tape,
        d_out: &[f64],
        mut grad: Option<&mut [f64]>,
        want: Want,
    ) -> Result<()> {
        let input_grad = want == Want::Inputs;
        let batch = tape.batch;
        let nl = self.shapes.len();
        if tape.ys.len() != nl || d_out.len() != batch * self.output_dim() {
            return Err(Error::bad_input(format!(
                "Mlp::backward: output gradient of length {} given; the tape's batch {batch} needs {}",
                d_out.len(),
                batch * self.output_dim()
            )));
        }
        if let Some(g) = &grad
            && g.len() != self.params.len()
        {
            return Err(Error::bad_input(format!(
                "Mlp::backward: gradient buffer of length {}; the network has {} parameters",
                g.len(),
                self.params.len()
            )));
        }
        let inv_keep = self.dropout.as_ref().map(|d| 1.0 / d.keep.get()).unwrap_or(1.0);
        let mut g = std::mem::take(&mut tape.g);
        let mut dx = std::mem::take(&mut tape.dx);
        g.clear();
        g.extend_from_slice(d_out);
        for k in (0..nl).rev() {
            if want == Want::Extra && self.spec.concat.is_some_and(|c| c.layer > k) {
                // Below the concat layer: only ∂L/∂input would follow.
                break;
            }
            let s = &self.shapes[k];
            // g becomes ∂L/∂z of layer k.
            scale_by_slope(&mut g, &tape.ys[k], s.activation);
            if let Some(gr) = grad.as_deref_mut() {
                linalg::gemm_atb_acc(
                    self.backend,
                    s.n_out,
                    s.n_in,
                    batch,
                    &g,
                    self.layer_input(tape, k),
                    &mut gr[s.w.clone()],
                );
                let gb = &mut gr[s.b.clone()];
                for row in g.chunks_exact(s.n_out) {
                    for (a, &v) in gb.iter_mut().zip(row) {
                        *a += v;
                    }
                }
            }
            if k == 0 && want == Want::Params {
                break;
            }
            dx.resize(batch * s.n_in, 0.0);
            linalg::gemm_ab(
                self.backend,
                batch,
                s.n_in,
                s.n_out,
                &g,
                &self.params[s.w.clone()],
                &mut dx,
            );
            if tape.masked && self.mask_offset[k] != usize::MAX {
                apply_masks(
                    &mut dx,
                    s.n_in,
                    s.n_main,
                    &tape.masks,
                    self.mask_bits,
                    self.mask_offset[k],
                    inv_keep,
                    batch,
                );
            }
            if s.n_in != s.n_main {
                let ed = s.n_in - s.n_main;
                tape.d_extra.resize(batch * ed, 0.0);
                for b in 0..batch {
                    copy_short(
                        &mut tape.d_extra[b * ed..(b + 1) * ed],
                        &dx[b * s.n_in + s.n_main..(b + 1) * s.n_in],
                    );
                }
            }
            // Next g: the main part of dx (all of it without an extra input: a swap, no copy).
            if s.n_in == s.n_main {
                std::mem::swap(&mut g, &mut dx);
            } else {
                g.resize(batch * s.n_main, 0.0);
                for b in 0..batch {
                    copy_short(
                        &mut g[b * s.n_main..(b + 1) * s.n_main],
                        &dx[b * s.n_in..b * s.n_in + s.n_main],
                    );
                }
            }
        }
        if input_grad {
            tape.d_input.clear();
            tape.d_input.extend_from_slice(&g);
            if self.extra_dim() == 0 {
                tape.d_extra.clear();
            }
        } else if want == Want::Extra {
            tape.d_input.clear();
        }
        tape.g = g;
        tape.dx = dx;
        Ok(())
    }

    /// Jacobian-vector product: the directional derivative of the last forward pass's output
    /// (same inputs, same masks) along the parameter direction `dir`, written to `out`
    /// (batch × n_out).
    pub fn jvp(&self, tape: &mut Tape, dir: &[f64], out: &mut [f64]) -> Result<()> {
        let batch = tape.batch;
        if dir.len() != self.params.len()
            || out.len() != batch * self.output_dim()
            || tape.ys.len() != self.shapes.len()
        {
            return Err(Error::bad_input(format!(
                "Mlp::jvp: direction of length {} (needs {}) and output of length {} (needs {})",
                dir.len(),
                self.params.len(),
                out.len(),
                batch * self.output_dim()
            )));
        }
        let inv_keep = self.dropout.as_ref().map(|d| 1.0 / d.keep.get()).unwrap_or(1.0);
        let mut t = std::mem::take(&mut tape.t); // tangent of layer k's input, batch × n_in
        let mut tz = std::mem::take(&mut tape.tz);
        for (k, s) in self.shapes.iter().enumerate() {
            tz.resize(batch * s.n_out, 0.0);
            // Tangent of z: X·dWᵀ + db (+ tX·Wᵀ beyond the first layer).
            linalg::gemm_abt(
                self.backend,
                batch,
                s.n_out,
                s.n_in,
                self.layer_input(tape, k),
                &dir[s.w.clone()],
                &mut tz,
            );
            if k > 0 {
                let mut tw = std::mem::take(&mut tape.dx);
                tw.resize(batch * s.n_out, 0.0);
                linalg::gemm_abt(
                    self.backend,
                    batch,
                    s.n_out,
                    s.n_in,
                    &t,
                    &self.params[s.w.clone()],
                    &mut tw,
                );
                for (a, &b) in tz.iter_mut().zip(&tw) {
                    *a += b;
                }
                tape.dx = tw;
            }
            let db = &dir[s.b.clone()];
            for (row, yrow) in tz.chunks_exact_mut(s.n_out).zip(tape.ys[k].chunks_exact(s.n_out)) {
                for ((v, &bb), &y) in row.iter_mut().zip(db).zip(yrow) {
                    *v = (*v + bb) * s.activation.slope_from_output(y);
                }
            }
            if k + 1 < self.shapes.len() {
                let nx = &self.shapes[k + 1];
                t.clear();
                t.resize(batch * nx.n_in, 0.0);
                for b in 0..batch {
                    t[b * nx.n_in..b * nx.n_in + nx.n_main]
                        .copy_from_slice(&tz[b * s.n_out..(b + 1) * s.n_out]);
                }
                if tape.masked && self.mask_offset[k + 1] != usize::MAX {
                    apply_masks(
                        &mut t,
                        nx.n_in,
                        nx.n_main,
                        &tape.masks,
                        self.mask_bits,
                        self.mask_offset[k + 1],
                        inv_keep,
                        batch,
                    );
                }
            }
        }
        out.copy_from_slice(&tz);
        tape.t = t;
        tape.tz = tz;
        Ok(())
    }
}

/// `dst ← src` for the short rows of a batch (a layer's width, an action): four values a
/// step, so that the copy stays inline instead of a `memcpy` call per row, whose fixed cost
/// dominated rows of 3 to 35 values (the profile of a DDPG run showed it).
#[inline]
fn copy_short(dst: &mut [f64], src: &[f64]) {
    assert_eq!(dst.len(), src.len());
    let mut d = dst.chunks_exact_mut(4);
    let mut s = src.chunks_exact(4);
    for (d4, s4) in (&mut d).zip(&mut s) {
        let v: [f64; 4] = [s4[0], s4[1], s4[2], s4[3]];
        d4.copy_from_slice(&v);
    }
    for (dv, &sv) in d.into_remainder().iter_mut().zip(s.remainder()) {
        *dv = sv;
    }
}

/// `y ← act(y + bias)` row by row (`bias` one value per column). One loop per activation, so
/// that the choice is made once and not per element.
fn add_bias_activate(y: &mut [f64], bias: &[f64], act: Activation) {
    let rows = y.chunks_exact_mut(bias.len());
    match act {
        Activation::Relu => {
            rows.for_each(|r| r.iter_mut().zip(bias).for_each(|(v, &b)| *v = (*v + b).max(0.0)))
        }
        Activation::Tanh => {
            rows.for_each(|r| r.iter_mut().zip(bias).for_each(|(v, &b)| *v = (*v + b).tanh()))
        }
        Activation::Linear => rows.for_each(|r| r.iter_mut().zip(bias).for_each(|(v, &b)| *v += b)),
    }
}

/// `g ← g · act'(y)` ([`Activation::slope_from_output`]), with the activation a constant in
/// each arm so that the choice is made once per layer and not per element.
fn scale_by_slope(g: &mut [f64], y: &[f64], act: Activation) {
    let pairs = g.iter_mut().zip(y);
    match act {
        Activation::Relu => pairs.for_each(|(g, &y)| *g *= Activation::Relu.slope_from_output(y)),
        Activation::Tanh => pairs.for_each(|(g, &y)| *g *= Activation::Tanh.slope_from_output(y)),
        Activation::Linear => {}
    }
}

/// Multiply the first `n_main` columns of each row of `x` (batch × `width`) by the mask of one
/// position: kept → ×`inv_keep`, dropped → 0. The position's bits of sample b start at
/// `b·bits_per_sample + offset`.
#[allow(clippy::too_many_arguments)]
fn apply_masks(
    x: &mut [f64],
    width: usize,
    n_main: usize,
    masks: &MaskBits,
    bits_per_sample: usize,
    offset: usize,
    inv_keep: f64,
    batch: usize,
) {
    for b in 0..batch {
        let row = &mut x[b * width..b * width + n_main];
        let start = b * bits_per_sample + offset;
        for (v, bit) in row.iter_mut().zip(masks[start..start + n_main].iter().by_vals()) {
            *v = if bit { *v * inv_keep } else { 0.0 };
        }
    }
}
