//! Export a `.psmask` trace: its payload bytes as stored (for dieharder), one character per bit,
//! or a VCD waveform of the lanes against the coprocessor clock (`docs/traces.md`). The trace is
//! verified whole before anything is written, and a file output appears only when complete.

use super::trace::{self, TraceHeader, TraceReader};
use crate::error::{Error, Result};
use crate::report::files::AtomicFile;
use std::io::Write;
use std::path::Path;

/// What `dump` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DumpFormat {
    /// The payload bytes as stored (bit k in byte k/8, LSB first), for `dieharder -g 201 -f`.
    Raw,
    /// One character 0/1 per bit; one line per cycle (64 bits per line for one lane).
    Ascii,
    /// A VCD waveform: the coprocessor clock and one L-bit `mask` vector per cycle.
    Vcd,
}

/// The names of the formats, as `--format` takes them.
pub const DUMP_FORMATS: [&str; 3] = ["raw", "ascii", "vcd"];

impl std::str::FromStr for DumpFormat {
    type Err = Error;
    fn from_str(s: &str) -> Result<DumpFormat> {
        match s {
            "raw" => Ok(DumpFormat::Raw),
            "ascii" => Ok(DumpFormat::Ascii),
            "vcd" => Ok(DumpFormat::Vcd),
            _ => Err(Error::field("format", s, &DUMP_FORMATS.join(", "))),
        }
    }
}

/// Standard output, or a file that appears at its path only when complete.
enum Sink {
    Stdout(std::io::BufWriter<std::io::Stdout>),
    File {
        w: std::io::BufWriter<std::fs::File>,
        file: AtomicFile,
    },
}

impl Sink {
    fn open(dest: Option<&Path>) -> Result<Sink> {
        match dest {
            None => Ok(Sink::Stdout(std::io::BufWriter::new(std::io::stdout()))),
            Some(d) => {
                if d.file_name().is_none() {
                    return Err(Error::bad_input(format!("{}: not a file path", d.display())));
                }
                let file = AtomicFile::create(d)?;
                Ok(Sink::File {
                    w: file.writer()?,
                    file,
                })
            }
        }
    }

    fn put(&mut self, b: &[u8]) -> Result<()> {
        match self {
            Sink::Stdout(w) => w
                .write_all(b)
                .map_err(|e| Error::internal(format!("stdout: {e}"))),
            Sink::File { w, file } => w.write_all(b).map_err(|e| Error::io_write(file.path(), e)),
        }
    }

    /// Flush; a file is renamed into place. Dropping a sink instead discards a file's output.
    fn finish(self) -> Result<()> {
        match self {
            Sink::Stdout(mut w) => w.flush().map_err(|e| Error::internal(format!("stdout: {e}"))),
            Sink::File { mut w, file } => {
                w.flush().map_err(|e| Error::io_write(file.path(), e))?;
                drop(w);
                file.commit()
            }
        }
    }
}

/// Write the trace `file` in `format` to `output` (standard output when None).
pub fn dump(file: &Path, format: DumpFormat, output: Option<&Path>) -> Result<()> {
    // Verify the whole trace before writing anything, so a damaged trace yields no output.
    trace::verify_trace(file)?;
    let mut r = TraceReader::open(file)?;
    let mut out = Sink::open(output)?;
    // On an error `out` is dropped unfinished, which discards a partial file.
    dump_into(&mut r, format, &mut out)?;
    out.finish()
}

fn dump_into(r: &mut TraceReader, format: DumpFormat, out: &mut Sink) -> Result<()> {
    let h = r.header().clone();
    let lanes = h.lanes as u64;
    let mut buf = vec![0u64; 8192];
    let mut line = Vec::with_capacity(4096);
    // Bits per ASCII line: one cycle, or 64 bits for a single lane.
    let per_line = if lanes == 1 { 64 } else { lanes };
    let mut col = 0u64;
    let mut cycle = 0u64;
    let mut lane = 0u64;
    let mut vec_bits: Vec<u8> = Vec::with_capacity(lanes as usize);
    let period_ps = vcd_period_ps(&h);
    if format == DumpFormat::Vcd {
        let head = format!(
            "$comment psoc mask trace: {} keep_p {} seed {} lanes {} bits {} $end\n\
             $timescale 1 ps $end\n$scope module psoc_masks $end\n\
             $var wire 1 ! clk $end\n$var wire {lanes} \" mask [{}:0] $end\n\
             $upscope $end\n$enddefinitions $end\n#0\n0!\n",
            h.arch_name,
            h.keep_p,
            h.seed,
            h.lanes,
            h.bit_count,
            lanes - 1
        );
        out.put(head.as_bytes())?;
    }
    loop {
        let got = r.read_words(&mut buf)?;
        if got == 0 {
            break;
        }
        match format {
            DumpFormat::Raw => {
                let nbytes = got.div_ceil(8) as usize;
                let mut bytes = Vec::with_capacity(nbytes);
                for w in &buf[..(got.div_ceil(64) as usize)] {
                    bytes.extend_from_slice(&w.to_le_bytes());
                }
                bytes.truncate(nbytes);
                out.put(&bytes)?;
            }
            DumpFormat::Ascii => {
                for k in 0..got {
                    let b = buf[(k / 64) as usize] >> (k % 64) & 1;
                    line.push(b'0' + b as u8);
                    col += 1;
                    if col == per_line {
                        line.push(b'\n');
                        col = 0;
                    }
                    if line.len() >= 4000 {
                        out.put(&line)?;
                        line.clear();
                    }
                }
            }
            DumpFormat::Vcd => {
                for k in 0..got {
                    vec_bits.push(b'0' + (buf[(k / 64) as usize] >> (k % 64) & 1) as u8);
                    lane += 1;
                    if lane == lanes {
                        // Value change at the rising edge of the cycle; MSB (lane L−1) first.
                        let t = cycle * period_ps;
                        let mut s = format!("#{t}\n1!\nb");
                        s.extend(vec_bits.iter().rev().map(|&c| c as char));
                        s.push_str(&format!(" \"\n#{}\n0!\n", t + period_ps / 2));
                        line.extend_from_slice(s.as_bytes());
                        vec_bits.clear();
                        lane = 0;
                        cycle += 1;
                        if line.len() >= 4000 {
                            out.put(&line)?;
                            line.clear();
                        }
                    }
                }
            }
        }
    }
    if format == DumpFormat::Ascii && col != 0 {
        line.push(b'\n');
    }
    if format == DumpFormat::Vcd {
        line.extend_from_slice(format!("#{}\n", cycle * period_ps).as_bytes());
    }
    out.put(&line)
}

/// The VCD clock period: the coprocessor clock recorded in the trace, else 1 ns.
fn vcd_period_ps(h: &TraceHeader) -> u64 {
    let hz = serde_json::from_str::<serde_json::Value>(&h.params_json)
        .ok()
        .and_then(|v| v.get("coproc_clock_hz").and_then(|x| x.as_f64()));
    match hz {
        Some(f) if f > 0.0 && f.is_finite() => ((1e12 / f).round() as u64).max(2),
        _ => 1000,
    }
}
