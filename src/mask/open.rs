//! Open a mask source from a plain description (what `psoc masks` and the battery's commands
//! take): an architecture's coprocessor, the ideal source, or a recorded trace; with the trace
//! header that says where its bits came from, and the recording of a trace from it.

use super::hardware::Hardware;
use super::ideal::{Ideal, StreamId};
use super::replay::Replay;
use super::source::MaskSource;
pub use super::spec::SourceSpec;
use super::trace::{self, TraceHeader, TraceWriter};
use crate::error::{Error, Result};
use crate::hw::{HwModel, KeepP};
use std::path::Path;

/// Words generated and written at a time while recording.
const CHUNK_WORDS: usize = 1 << 14;

/// A source and the options of opening it (the command line's source flags).
#[derive(Debug, Clone, PartialEq)]
pub struct OpenSpec {
    /// Where the bits come from (a trace's `wrap` rides on it).
    pub source: SourceSpec,
    /// Keep probability: required with the ideal source; with `hw` defaults to the file's own
    /// operating point; refused with a trace (it has its own).
    pub keep: Option<KeepP>,
    /// Lanes the ideal stream is laid out in (bit t·L + i = lane i at cycle t); default 1. With
    /// `hw` or a trace the architecture's (or the recording's) lane count, which a given value
    /// must equal.
    pub lanes: Option<u32>,
    /// Seed of the bits.
    pub seed: u64,
    /// Quantization of p for the ideal source, bits, range [1, 32].
    pub precision_bits: u32,
}

impl OpenSpec {
    /// `source` with every option at its default, as on the command line: seed 1, 16-bit
    /// precision, no keep, no lanes. The fields are public: set the rest after.
    pub fn new(source: SourceSpec) -> OpenSpec {
        OpenSpec {
            source,
            keep: None,
            lanes: None,
            seed: 1,
            precision_bits: crate::rng::bernoulli::DEFAULT_PRECISION_BITS,
        }
    }
}

/// An opened source, with what a trace header needs to say about it.
pub struct OpenedSource {
    pub source: Box<dyn MaskSource>,
    pub lanes: u32,
    pub header: TraceHeader,
}

impl OpenedSource {
    /// What `psoc masks record` says of the `bits` bits at `seed` it wrote into `output`: a
    /// line on the trace, and one on their cost when the source keeps a ledger.
    pub fn record_text(&self, output: &Path, bits: u64, seed: u64) -> String {
        let mut s = format!(
            "{}: {bits} bits, {} lanes, keep p {}, seed {seed} ({})\n",
            output.display(),
            self.lanes,
            self.header.keep_p,
            self.header.arch_name
        );
        if let Some(l) = self.source.ledger() {
            s += &format!(
                "cost: energy {:.6e} J, time {:.6e} s, stall fraction {:.4}\n",
                l.energy_j(),
                l.time_s(),
                l.stall_fraction()
            );
        }
        s
    }
}

/// Open the source `a` names (bit_count of the header left 0).
pub fn open_source(a: &OpenSpec) -> Result<OpenedSource> {
    let hw_path = match &a.source {
        SourceSpec::Trace { path, wrap } => return open_trace(a, path, *wrap),
        SourceSpec::Hw(path) => Some(path),
        SourceSpec::Ideal => None,
    };
    match hw_path {
        Some(path) => {
            let model = HwModel::load(path)?;
            let text = std::fs::read_to_string(path).map_err(|e| Error::io_read(path, e))?;
            let hw = Hardware::new(&model, a.keep, a.seed).map_err(|e| e.in_file(path))?;
            let lanes = hw.lanes();
            if let Some(l) = a.lanes
                && l != lanes
            {
                return Err(Error::in_field(
                    "lanes",
                    format!(
                        "value {l} disagrees with {} (mask_generator.lanes = {lanes}); omit --lanes with --hw",
                        path.display()
                    ),
                ));
            }
            let params = serde_json::json!({
                "source": "hardware",
                "hw_file": path.display().to_string(),
                "kind": format!("{:?}", model.mask_generator.kind()).to_lowercase(),
                "keep_p_requested": a.keep.map(KeepP::get),
                // The clock the coprocessor runs at (with a PCMOS delay model, the operating
                // point's min(clock_hz, f_max(Vdd))); null for the software baseline.
                "coproc_clock_hz": hw.soc().coprocessor().map(|c| c.clock_hz()),
                "host_clock_hz": model.host.clock_hz,
            });
            let header = TraceHeader {
                arch_name: model.name.clone(),
                arch_hash: trace::arch_hash_of(&text),
                keep_p: hw.keep_p(),
                seed: a.seed,
                lanes,
                bit_count: 0,
                params_json: params.to_string(),
            };
            Ok(OpenedSource {
                source: Box::new(hw),
                lanes,
                header,
            })
        }
        None => {
            let keep = a
                .keep
                .ok_or_else(|| Error::in_field("keep", "required with --ideal (range (0, 1])"))?;
            let lanes = a.lanes.unwrap_or(1);
            if !(1..=crate::hw::MAX_LANES).contains(&lanes) {
                return Err(Error::out_of_range(
                    "lanes",
                    lanes,
                    &format!("[1, {}]", crate::hw::MAX_LANES),
                ));
            }
            let src = Ideal::with_stream(keep, a.precision_bits, a.seed, StreamId::default())
                .map_err(|e| e.context("the ideal source"))?;
            let params = serde_json::json!({
                "source": "ideal",
                "generator": "xoshiro256++ x8 lock-step, bit-sliced Bernoulli",
                "precision_bits": a.precision_bits,
                "keep_p_requested": keep.get(),
                "stream_run": 0,
                "stream_index": 0,
            });
            let header = TraceHeader {
                arch_name: "ideal".into(),
                arch_hash: [0; 32],
                keep_p: src.keep_p(),
                seed: a.seed,
                lanes,
                bit_count: 0,
                params_json: params.to_string(),
            };
            Ok(OpenedSource {
                source: Box::new(src),
                lanes,
                header,
            })
        }
    }
}

/// Open the trace at `path` (`a`'s keep and lanes checked against its header).
fn open_trace(a: &OpenSpec, path: &Path, wrap: bool) -> Result<OpenedSource> {
    let r = Replay::open(path, wrap)?;
    let h = r.header().clone();
    if let Some(l) = a.lanes
        && l != h.lanes
    {
        return Err(Error::in_field(
            "lanes",
            format!(
                "value {l} disagrees with {} (recorded with {} lanes); omit --lanes with --replay",
                path.display(),
                h.lanes
            ),
        ));
    }
    if a.keep.is_some() {
        return Err(Error::in_field(
            "keep",
            format!(
                "a replayed trace has its own keep p ({} in {}); to test its bits against another p, use `psoc masks analyze FILE --keep P`",
                h.keep_p,
                path.display()
            ),
        ));
    }
    Ok(OpenedSource {
        lanes: h.lanes,
        header: TraceHeader { bit_count: 0, ..h },
        source: Box::new(r),
    })
}
/// `bits` is in [1, `max`] and a whole number of cycles of `lanes` (`what` names the use).
pub fn check_bits(bits: u64, lanes: u32, max: u64, what: &str) -> Result<()> {
    if bits == 0 || bits > max {
        return Err(Error::out_of_range(
            "bits",
            bits,
            &format!("[1, {max}] for {what}"),
        ));
    }
    if !bits.is_multiple_of(u64::from(lanes)) {
        return Err(Error::in_field(
            "bits",
            format!("value {bits} is not a multiple of the lane count {lanes}"),
        ));
    }
    Ok(())
}

/// Record `bits` bits of the source `a` into the trace `output` (written atomically); returns
/// the source, its ledger holding the cost of the bits drawn.
pub fn record(a: &OpenSpec, bits: u64, output: &Path) -> Result<OpenedSource> {
    let mut s = open_source(a)?;
    check_bits(bits, s.lanes, trace::MAX_BITS, "a trace")?;
    s.header.bit_count = bits;
    let mut w = TraceWriter::create(output, &s.header)?;
    let mut chunk = vec![0u64; CHUNK_WORDS];
    let mut left = bits;
    while left > 0 {
        let n = left.min(CHUNK_WORDS as u64 * 64);
        let nw = n.div_ceil(64) as usize;
        let v = bitvec::slice::BitSlice::<u64, bitvec::order::Lsb0>::from_slice_mut(&mut chunk[..nw]);
        s.source.fill(&mut v[..n as usize])?;
        w.write_bits(&chunk[..nw], n)?;
        left -= n;
    }
    w.finish()?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The options of a source start at the command line's defaults.
    #[test]
    fn options_start_at_the_defaults() {
        let o = OpenSpec::new(SourceSpec::Ideal);
        assert_eq!((o.seed, o.keep, o.lanes), (1, None, None));
        assert_eq!(o.precision_bits, crate::rng::bernoulli::DEFAULT_PRECISION_BITS);
    }
}
