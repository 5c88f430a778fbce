//! `psoc masks record|dump|analyze|calibrate|power`: record mask traces, export them, run the
//! quality battery on a trace or straight on a source, measure its false-failure rates over
//! many seeds, and the bits it needs to detect a source.

use crate::error::{Error, ErrorKind, Result};
use crate::hw::HwModel;
use crate::mask::trace::{self, TraceHeader, TraceReader, TraceWriter};
use crate::mask::{Hardware, Ideal, MaskSource, Replay, StreamId};
use crate::quality;
use clap::{Args as ClapArgs, Subcommand, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Default number of bits `analyze` draws from a source (2^20).
pub const DEFAULT_ANALYZE_BITS: u64 = 1 << 20;
/// Words generated and written at a time while recording.
const CHUNK_WORDS: usize = 1 << 14;

/// Record, export and analyse mask bitstreams.
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: MasksCmd,
}

/// Where bits come from: an architecture's coprocessor, the ideal source or a recorded trace.
/// (Other subcommands can `#[command(flatten)]` this and call [`open_source`].)
#[derive(Debug, Clone, ClapArgs)]
pub struct SourceArgs {
    /// Hardware parameter file whose coprocessor makes the bits.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["ideal", "replay"])]
    pub hw: Option<PathBuf>,
    /// The ideal Bernoulli source (xoshiro256++, p exact to 2^-precision_bits).
    #[arg(long, conflicts_with = "replay")]
    pub ideal: bool,
    /// Replay the bits of a recorded trace (verified before use). Running out of bits is an
    /// error unless --wrap.
    #[arg(long, value_name = "FILE.psmask")]
    pub replay: Option<PathBuf>,
    /// With --replay: start the trace over when its bits run out.
    #[arg(long, requires = "replay")]
    pub wrap: bool,
    /// Keep probability. Required with --ideal, range (0, 1]; with --hw defaults to the file's
    /// own operating point (PCMOS: (0.5, 1) and within vdd_max_v).
    #[arg(long, value_name = "P")]
    pub keep: Option<f64>,
    /// Lanes the ideal stream is laid out in (bit t·L + i = lane i at cycle t). Default 1;
    /// with --hw the architecture's lane count is used.
    #[arg(long, value_name = "L")]
    pub lanes: Option<u32>,
    /// Seed of the bits. Default 1.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Quantization of p for --ideal, bits, range [1, 32]. Default 16.
    #[arg(long, value_name = "K", default_value_t = crate::rng::bernoulli::DEFAULT_PRECISION_BITS)]
    pub precision_bits: u32,
}

impl Default for SourceArgs {
    /// No source chosen; seed 1 and 16-bit precision, as on the command line.
    fn default() -> Self {
        SourceArgs {
            hw: None,
            ideal: false,
            replay: None,
            wrap: false,
            keep: None,
            lanes: None,
            seed: 1,
            precision_bits: crate::rng::bernoulli::DEFAULT_PRECISION_BITS,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DumpFormat {
    /// The payload bytes as stored (bit k in byte k/8, LSB first), for `dieharder -g 201 -f`.
    Raw,
    /// One character 0/1 per bit; one line per cycle (64 bits per line for one lane).
    Ascii,
    /// A VCD waveform: the coprocessor clock and one L-bit `mask` vector per cycle.
    Vcd,
}

#[derive(Debug, Subcommand)]
pub enum MasksCmd {
    /// Record N mask bits of a source into a trace file (.psmask).
    Record {
        #[command(flatten)]
        source: SourceArgs,
        /// Number of bits; a multiple of the lane count. Range [1, 2^40].
        #[arg(long, value_name = "N")]
        bits: u64,
        /// Output trace file.
        #[arg(short = 'o', long = "output", value_name = "FILE.psmask")]
        output: PathBuf,
    },
    /// Export a trace's bits as raw bytes, ASCII or VCD (to stdout, or -o FILE).
    Dump {
        /// Trace file.
        file: PathBuf,
        #[arg(long, value_enum, default_value_t = DumpFormat::Raw)]
        format: DumpFormat,
        /// Output file (written atomically); default stdout.
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Run the statistical battery on a trace or on a source; exit 3 when a test fails.
    Analyze {
        /// Trace file to analyse (instead of --hw / --ideal).
        #[arg(conflicts_with_all = ["hw", "ideal", "replay"])]
        file: Option<PathBuf>,
        #[command(flatten)]
        source: SourceArgs,
        /// Bits to draw from a source (ignored for a trace). Default 2^20, range [1, 2^31].
        #[arg(long, value_name = "N")]
        bits: Option<u64>,
        /// Family-wise significance level (Holm over the tests that run), range (0, 0.5].
        #[arg(long, value_name = "A", default_value_t = 0.01)]
        alpha: f64,
        /// Adjusted p-values below W (and not below alpha) are WEAK. Default 5·alpha, range
        /// [alpha, 1].
        #[arg(long, value_name = "W")]
        weak: Option<f64>,
        /// Print the report as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The battery's false-failure rates over many seeds of a source (normally --ideal):
    /// per test and family-wise, beside the bound α + 3σ. Exit 3 when a rate exceeds it.
    Calibrate(CalibrateArgs),
    /// The bits the battery needs to detect a source: the battery on --seeds streams at
    /// 2^K, 2^(K+1), … bits until it fails at least --power of them or --max-bits is reached.
    Power {
        #[command(flatten)]
        source: SourceArgs,
        /// Streams per size: seeds --seed … --seed + N − 1. Range [1, 1000].
        #[arg(long, value_name = "N", default_value_t = 10)]
        seeds: u64,
        /// Share of the streams that must fail, range (0, 1].
        #[arg(long, value_name = "P", default_value_t = 0.8)]
        power: f64,
        /// First size, bits (rounded up to a multiple of the lanes). Default 2^14.
        #[arg(long, value_name = "N", default_value_t = 1 << 14)]
        from_bits: u64,
        /// Largest size, bits, range [1, 2^31]. Default 2^28.
        #[arg(long, value_name = "N", default_value_t = 1 << 28)]
        max_bits: u64,
        #[arg(long, value_name = "A", default_value_t = 0.01)]
        alpha: f64,
        #[arg(long)]
        json: bool,
    },
}

/// `psoc masks calibrate`'s options.
#[derive(Debug, ClapArgs)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    /// Bits per stream, range [1, 2^31].
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    pub bits: u64,
    /// Streams: seeds --seed … --seed + N − 1. Range [1, 10^5] (every report is kept until the table is made).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub streams: u64,
    #[arg(long, value_name = "A", default_value_t = 0.01)]
    pub alpha: f64,
    /// Threads (the table does not depend on it).
    #[arg(long, value_name = "J", default_value_t = 1)]
    pub jobs: usize,
    #[arg(long)]
    pub json: bool,
    /// Also write the table as JSON to this file (atomically).
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
    /// Also write every stream's p-values (seed, test, p_value, p_holm) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub pvalues: Option<PathBuf>,
}

pub fn run(args: &Args) -> Result<()> {
    match &args.cmd {
        MasksCmd::Record { source, bits, output } => record(source, *bits, output),
        MasksCmd::Dump { file, format, output } => dump(file, *format, output.as_deref()),
        MasksCmd::Analyze {
            file,
            source,
            bits,
            alpha,
            weak,
            json,
        } => analyze(file.as_deref(), source, *bits, *alpha, *weak, *json),
        MasksCmd::Calibrate(args) => calibrate(args),
        MasksCmd::Power {
            source,
            from_bits,
            max_bits,
            alpha,
            json,
            seeds,
            power: share,
        } => power(source, *seeds, *share, *from_bits, *max_bits, *alpha, *json),
    }
}

/// A source opened from the command line, with what a trace header needs to say about it.
pub struct OpenedSource {
    pub source: Box<dyn MaskSource>,
    pub lanes: u32,
    pub header: TraceHeader,
}

/// Open the source named by `a` (bit_count of the header left 0).
pub fn open_source(a: &SourceArgs) -> Result<OpenedSource> {
    if let Some(path) = &a.replay {
        let r = Replay::open(path, a.wrap)?;
        let h = r.header().clone();
        if let Some(l) = a.lanes
            && l != h.lanes
        {
            return Err(Error::bad_input(format!(
                "--lanes: value {l} disagrees with {} (recorded with {} lanes); omit --lanes with --replay",
                path.display(),
                h.lanes
            )));
        }
        if a.keep.is_some() {
            return Err(Error::bad_input(format!(
                "--keep: a replayed trace has its own keep p ({} in {}); to test its bits against another p, use `psoc masks analyze FILE --keep P`",
                h.keep_p,
                path.display()
            )));
        }
        return Ok(OpenedSource {
            lanes: h.lanes,
            header: TraceHeader { bit_count: 0, ..h },
            source: Box::new(r),
        });
    }
    match (&a.hw, a.ideal) {
        (Some(path), _) => {
            let model = HwModel::load(path)?;
            let text = std::fs::read_to_string(path).map_err(|e| Error::io_read(path, e))?;
            let hw = Hardware::new(&model, a.keep, a.seed).map_err(|e| e.in_file(path))?;
            let lanes = hw.lanes();
            if let Some(l) = a.lanes
                && l != lanes
            {
                return Err(Error::bad_input(format!(
                    "--lanes: value {l} disagrees with {} (mask_generator.lanes = {lanes}); omit --lanes with --hw",
                    path.display()
                )));
            }
            let params = serde_json::json!({
                "source": "hardware",
                "hw_file": path.display().to_string(),
                "kind": format!("{:?}", model.mask_generator.kind).to_lowercase(),
                "keep_p_requested": a.keep,
                "coproc_clock_hz": model.mask_generator.clock_hz,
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
        (None, true) => {
            let keep = a
                .keep
                .ok_or_else(|| Error::bad_input("--keep: required with --ideal (range (0, 1])"))?;
            let lanes = a.lanes.unwrap_or(1);
            if !(1..=crate::hw::MAX_LANES).contains(&lanes) {
                return Err(Error::out_of_range(
                    "--lanes",
                    lanes,
                    &format!("[1, {}]", crate::hw::MAX_LANES),
                ));
            }
            let src = Ideal::with_stream(keep, a.precision_bits, a.seed, StreamId::default())
                .map_err(|e| e.context("--ideal"))?;
            let params = serde_json::json!({
                "source": "ideal",
                "generator": "xoshiro256++ x8 lock-step, bit-sliced Bernoulli",
                "precision_bits": a.precision_bits,
                "keep_p_requested": keep,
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
        (None, false) => Err(Error::bad_input(
            "no source: give --hw FILE, --ideal or --replay FILE (or, for analyze, a trace file)",
        )),
    }
}

fn check_bits(bits: u64, lanes: u32, max: u64, what: &str) -> Result<()> {
    if bits == 0 || bits > max {
        return Err(Error::out_of_range(
            "--bits",
            bits,
            &format!("[1, {max}] for {what}"),
        ));
    }
    if !bits.is_multiple_of(u64::from(lanes)) {
        return Err(Error::bad_input(format!(
            "--bits: value {bits} is not a multiple of the lane count {lanes}"
        )));
    }
    Ok(())
}

/// `psoc masks record`.
pub fn record(a: &SourceArgs, bits: u64, output: &Path) -> Result<()> {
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
    eprintln!(
        "{}: {bits} bits, {} lanes, keep p {}, seed {} ({})",
        output.display(),
        s.lanes,
        s.header.keep_p,
        a.seed,
        s.header.arch_name
    );
    if let Some(l) = s.source.ledger() {
        eprintln!(
            "cost: energy {:.6e} J, time {:.6e} s, stall fraction {:.4}",
            l.energy_j(),
            l.time_s(),
            l.stall_fraction()
        );
    }
    Ok(())
}

/// An output that is either stdout or a file written atomically (temp + rename on finish).
enum Out {
    Stdout(std::io::BufWriter<std::io::Stdout>),
    File {
        w: std::io::BufWriter<std::fs::File>,
        tmp: PathBuf,
        dest: PathBuf,
    },
}

impl Out {
    fn open(dest: Option<&Path>) -> Result<Out> {
        match dest {
            None => Ok(Out::Stdout(std::io::BufWriter::new(std::io::stdout()))),
            Some(d) => {
                let name = d
                    .file_name()
                    .ok_or_else(|| Error::bad_input(format!("{}: not a file path", d.display())))?;
                let tmp = d.with_file_name(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id()));
                let f = std::fs::File::create(&tmp).map_err(|e| Error::io_write(&tmp, e))?;
                Ok(Out::File {
                    w: std::io::BufWriter::with_capacity(1 << 16, f),
                    tmp,
                    dest: d.to_path_buf(),
                })
            }
        }
    }

    fn put(&mut self, b: &[u8]) -> Result<()> {
        match self {
            Out::Stdout(w) => w
                .write_all(b)
                .map_err(|e| Error::internal(format!("stdout: {e}"))),
            Out::File { w, tmp, .. } => w.write_all(b).map_err(|e| Error::io_write(tmp, e)),
        }
    }

    fn finish(self) -> Result<()> {
        match self {
            Out::Stdout(mut w) => w.flush().map_err(|e| Error::internal(format!("stdout: {e}"))),
            Out::File { w, tmp, dest } => {
                let f = w.into_inner().map_err(|e| {
                    let _ = std::fs::remove_file(&tmp);
                    Error::io_write(&tmp, e.into_error())
                })?;
                f.sync_all().map_err(|e| Error::io_write(&tmp, e))?;
                std::fs::rename(&tmp, &dest).map_err(|e| {
                    let _ = std::fs::remove_file(&tmp);
                    Error::io_write(&dest, e)
                })
            }
        }
    }

    fn abandon(self) {
        if let Out::File { tmp, .. } = self {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// `psoc masks dump`.
pub fn dump(file: &Path, format: DumpFormat, output: Option<&Path>) -> Result<()> {
    // Verify the whole trace before writing anything, so a damaged trace yields no output.
    trace::verify_trace(file)?;
    let mut r = TraceReader::open(file)?;
    let mut out = Out::open(output)?;
    match dump_into(&mut r, format, &mut out) {
        Ok(()) => out.finish(),
        Err(e) => {
            out.abandon();
            Err(e)
        }
    }
}

fn dump_into(r: &mut TraceReader, format: DumpFormat, out: &mut Out) -> Result<()> {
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

/// `psoc masks analyze`.
pub fn analyze(
    file: Option<&Path>,
    a: &SourceArgs,
    bits: Option<u64>,
    alpha: f64,
    weak: Option<f64>,
    json: bool,
) -> Result<()> {
    if !(alpha > 0.0 && alpha <= 0.5) {
        return Err(Error::out_of_range("--alpha", alpha, "(0, 0.5]"));
    }
    let weak = weak.unwrap_or_else(|| quality::default_weak(alpha));
    if !(weak >= alpha && weak <= 1.0) {
        return Err(Error::out_of_range(
            "--weak",
            weak,
            &format!("[alpha = {alpha}, 1]"),
        ));
    }
    let report = match file {
        Some(path) => {
            // Check the size from the header before reading the bits into memory.
            let h = TraceReader::open(path)?.header().clone();
            if h.bit_count > quality::MAX_BITS {
                return Err(Error::bad_input(format!(
                    "{}: {} bits is more than the battery takes at once ({}); record a shorter trace",
                    path.display(),
                    h.bit_count,
                    quality::MAX_BITS
                )));
            }
            let (h, words) = trace::read_trace(path)?;
            let p = a.keep.unwrap_or(h.keep_p);
            let src = format!("{} ({}, seed {})", path.display(), h.arch_name, h.seed);
            quality::analyze_with(&src, &words, h.bit_count, h.lanes, p, alpha, weak)?
        }
        None => {
            let mut s = open_source(a)?;
            let n = bits.unwrap_or(DEFAULT_ANALYZE_BITS);
            check_bits(n, s.lanes, quality::MAX_BITS, "analyze")?;
            let words = quality::bits::draw(s.source.as_mut(), n)?;
            let src = format!("{} (seed {})", s.header.arch_name, a.seed);
            quality::analyze_with(&src, &words, n, s.lanes, s.source.keep_p(), alpha, weak)?
        }
    };
    if json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::internal(format!("report JSON: {e}")))?;
        println!("{text}");
    } else {
        print!("{}", report.render_text());
    }
    if report.all_passed() {
        Ok(())
    } else {
        Err(Error {
            kind: ErrorKind::TestFailed,
            message: format!(
                "{} of {} tests failed family-wise (Holm) at alpha = {}",
                report.tests_failed, report.tests_run, alpha
            ),
        })
    }
}

/// The battery on `bits` bits of `a`'s source at seed `seed`.
fn battery_at(a: &SourceArgs, seed: u64, bits: u64, alpha: f64) -> Result<quality::Report> {
    let mut a = a.clone();
    a.seed = seed;
    let mut s = open_source(&a)?;
    check_bits(bits, s.lanes, quality::MAX_BITS, "battery")?;
    let words = quality::bits::draw(s.source.as_mut(), bits)?;
    let src = format!("{} (seed {seed})", s.header.arch_name);
    quality::analyze(&src, &words, bits, s.lanes, s.source.keep_p(), alpha)
}

/// `psoc masks calibrate`.
pub fn calibrate(args: &CalibrateArgs) -> Result<()> {
    let CalibrateArgs {
        source: a,
        bits,
        streams,
        alpha,
        jobs,
        json,
        out,
        pvalues,
    } = args;
    let (bits, streams, alpha, jobs, json) = (*bits, *streams, *alpha, *jobs, *json);
    let (out, pvalues) = (out.as_deref(), pvalues.as_deref());
    if !(alpha > 0.0 && alpha <= 0.5) {
        return Err(Error::out_of_range("--alpha", alpha, "(0, 0.5]"));
    }
    if !(1..=100_000).contains(&streams) {
        return Err(Error::out_of_range("--streams", streams, "[1, 100000]"));
    }
    if !(1..=256).contains(&jobs) {
        return Err(Error::out_of_range("--jobs", jobs, "[1, 256]"));
    }
    // Fail on a bad source before starting threads.
    let name = open_source(a)?.header.arch_name;
    let first = a.seed;
    let reports =
        quality::calibration::run_streams(first, streams, jobs, |seed| battery_at(a, seed, bits, alpha))?;
    let table = quality::calibration::tabulate(&name, first, &reports);
    if let Some(p) = pvalues {
        let mut csv = String::from("seed,test,p_value,p_holm\n");
        for (i, r) in reports.iter().enumerate() {
            for t in &r.tests {
                if let (Some(pv), Some(pa)) = (t.p_value, t.p_adjusted) {
                    csv += &format!("{},{},{pv:e},{pa:e}\n", first + i as u64, t.name);
                }
            }
        }
        crate::report::write_atomic(p, csv.as_bytes())?;
    }
    let text = serde_json::to_string_pretty(&table)
        .map_err(|e| Error::internal(format!("calibration JSON: {e}")))?;
    if let Some(p) = out {
        crate::report::write_atomic(p, text.as_bytes())?;
    }
    if json {
        println!("{text}");
    } else {
        print!("{}", table.render_text());
    }
    let over: Vec<&str> = table
        .tests
        .iter()
        .filter(|t| !t.within_bound)
        .map(|t| t.name)
        .collect();
    if table.battery_within_bound && over.is_empty() {
        Ok(())
    } else {
        Err(Error {
            kind: ErrorKind::TestFailed,
            message: format!(
                "false-failure rates above their bounds: {}{}",
                if table.battery_within_bound {
                    ""
                } else {
                    "the battery; "
                },
                over.join(", ")
            ),
        })
    }
}

/// `psoc masks power`.
pub fn power(
    a: &SourceArgs,
    seeds: u64,
    share: f64,
    from: u64,
    max: u64,
    alpha: f64,
    json: bool,
) -> Result<()> {
    if !(alpha > 0.0 && alpha <= 0.5) {
        return Err(Error::out_of_range("--alpha", alpha, "(0, 0.5]"));
    }
    if !(1..=1000).contains(&seeds) {
        return Err(Error::out_of_range("--seeds", seeds, "[1, 1000]"));
    }
    if !(share > 0.0 && share <= 1.0) {
        return Err(Error::out_of_range("--power", share, "(0, 1]"));
    }
    if !(1..=quality::MAX_BITS).contains(&max) || from == 0 || from > max {
        return Err(Error::out_of_range(
            "--from-bits/--max-bits",
            format!("{from}/{max}"),
            &format!("1 ≤ from ≤ max ≤ 2^31 = {}", quality::MAX_BITS),
        ));
    }
    let s = open_source(a)?;
    let lanes = u64::from(s.lanes);
    let mut steps = Vec::new();
    let mut detected = None;
    let mut n = from.div_ceil(lanes) * lanes;
    while n <= max {
        let reports = (0..seeds)
            .map(|i| battery_at(a, a.seed + i, n, alpha))
            .collect::<Result<Vec<_>>>()?;
        let step = quality::calibration::DetectionStep::of(n, &reports);
        if !json {
            let tests: Vec<String> = step
                .failing_tests
                .iter()
                .map(|(t, c)| format!("{t} ({c})"))
                .collect();
            println!(
                "{:>12} bits: {} of {} streams fail  {}",
                n,
                step.failed_streams,
                seeds,
                tests.join(", ")
            );
        }
        let hit = step.share >= share;
        steps.push(step);
        if hit {
            detected = Some(n);
            break;
        }
        n *= 2;
    }
    let d = quality::calibration::Detection {
        source: s.header.arch_name.clone(),
        keep_p: s.source.keep_p(),
        first_seed: a.seed,
        seeds,
        alpha,
        power: share,
        steps,
        detected_at_bits: detected,
    };
    if json {
        let text = serde_json::to_string_pretty(&d).map_err(|e| Error::internal(e.to_string()))?;
        println!("{text}");
    } else {
        match detected {
            Some(b) => println!("detected at {b} bits (≥ {share} of {seeds} streams fail)"),
            None => println!("not detected up to {max} bits"),
        }
    }
    Ok(())
}
