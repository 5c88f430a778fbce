//! The host: a fixed-point MLP engine that runs the quantized copy of the learner's actor.
//!
//! * [`qformat`]: the Q format (word, fraction and accumulator widths, rounding, saturation);
//! * [`tanh`]: the piecewise-linear tanh unit and its maximum error;
//! * [`formats`]: each layer's fraction bits, one format for all (`fixed`) or chosen from the
//!   weights and a calibration set (`auto`);
//! * [`engine`]: [`FixedMlp`]: a network quantized from a float [`Mlp`], its forward pass, its cost in
//!   MACs, cycles and memory reads ([`ForwardCost`]), and the error bound of its outputs;
//! * [`run`]: the `psoc host run` workload (N forward passes with ideal or hardware masks);
//!   [`run_text`]: its text report.
//!
//! Arithmetic (see `docs/host.md`). Weights, biases and activations are W-bit words with F
//! fraction bits. A layer accumulates its bias (shifted to 2F fraction bits) and the exact
//! products w·x in an A-bit accumulator, then narrows to a word (drop F bits with the
//! rounding mode, saturate or wrap) and applies ReLU (exact), tanh (the unit) or nothing.
//! Dropout is an AND of each activation word with its mask bit; the inverted-dropout scale 1/p
//! is folded into the next layer's quantized weights, so the datapath never multiplies by it.
//! Every overflow — input quantization, accumulator, narrowing, weight quantization — is
//! counted in [`Saturations`] (in wrap mode the counts are wrap-arounds); none is silent.
//!
//! Offers the learners and the CLI the quantized actor and its per-forward cost. Depends on
//! `nn` (the float network it quantizes), `mask`, `chip` (the ledger) and `hw`.

pub mod engine;
pub mod formats;
pub mod qformat;
pub mod run;
pub mod run_text;
pub mod tanh;

pub use engine::{FixedMlp, ForwardCost, HostScratch, LayerError, Saturations};
pub use formats::{FormatChoice, LayerFormat};
pub use qformat::QFormat;
pub use tanh::TanhUnit;
