//! The learning algorithms, with rllab's defaults (docs/design.md §7).
//!
//! * [`ddpg`]: DDPG with dropout in the actor; [`replay`]: its replay pool; [`ou`]: its
//!   Ornstein–Uhlenbeck exploration noise;
//! * [`trpo`]: TRPO with stored masks; [`baseline`]: its linear feature baseline;
//! * [`checkpoint`]: the versioned binary container the algorithms save their state into.
//!
//! Offers the run driver (`train`) learners that update from transitions and save and load
//! their state. Depends on `nn` and `mask`; knows nothing of environments or run folders.

pub mod baseline;
pub mod checkpoint;
pub mod ddpg;
pub mod ou;
pub mod replay;
pub mod trpo;
