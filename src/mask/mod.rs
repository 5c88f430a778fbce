//! The bits: dropout-mask sources, the one extension point between the hardware and the
//! learning side, and the `.psmask` trace format.
//!
//! * [`source`]: the [`MaskSource`] trait and the bit-packed mask types;
//! * [`ideal`]: independent Bernoulli(p) bits, streams placed by xoshiro jumps ([`StreamId`]);
//! * [`hardware`]: bits from the simulated coprocessor, whose ledger records their cost;
//! * [`replay`]: bits read back from a recorded trace;
//! * [`spec`]: where bits come from, one value ([`SourceSpec`]: `ideal`, `hw:FILE`, `trace:FILE`);
//! * [`open`]: a source opened with its options ([`OpenSpec`]), its trace header, and the
//!   recording of a trace; [`dump`]: a trace exported as bytes, characters or VCD;
//! * [`trace`]: the `.psmask` file format (header and payload CRCs, lengths checked before any
//!   allocation; `docs/traces.md`).
//!
//! Offers the host, the learners and the battery masks without their knowing where the bits
//! come from. Depends on `chip`, `hw`, `rng` and the `report` leaf.

pub mod dump;
pub mod hardware;
pub mod ideal;
pub mod open;
pub mod replay;
pub mod source;
pub mod spec;
pub mod trace;

pub use hardware::Hardware;
pub use ideal::{Ideal, StreamId};
pub use open::{OpenSpec, OpenedSource, open_source};
pub use replay::Replay;
pub use source::{MaskBits, MaskSource, MaskVec};
pub use spec::SourceSpec;
