//! The learner's float networks: a batched MLP with inverted dropout at chosen positions,
//! rllab's initialisations, Adam and gradient clipping.
//!
//! * [`mlp`]: the network, its forward / backward / Jacobian-vector passes and flat parameters;
//! * [`dropout`]: dropout positions (`input`, `hidden1`, …), keep probability, mask layout;
//! * [`init`]: HeUniform, Glorot uniform, U(±a);
//! * [`adam`]: the optimiser and gradient-norm clipping;
//! * [`linalg`]: the matrix products, tight loops, nalgebra or the direct kernel, chosen by
//!   measurement;
//! * [`direct`]: the direct kernel, nalgebra's (matrixmultiply's) rounding without packing.

pub mod adam;
pub mod direct;
pub mod dropout;
pub mod init;
pub mod linalg;
pub mod mlp;

pub use adam::{Adam, clip_grad_norm};
pub use dropout::{Dropout, DropoutAt, parse_positions, position_name};
pub use init::Init;
pub use mlp::{Activation, Concat, LayerShape, LayerSpec, Masks, Mlp, MlpSpec, Tape};
