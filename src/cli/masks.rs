//! `psoc masks record|dump|analyze|calibrate|power`: record mask traces, export them, run the
//! quality battery on a trace or straight on a source, measure its false-failure rates over
//! many seeds, and the bits it needs to detect a source (`psoc::quality::source`).

use clap::builder::TypedValueParser as _;
use clap::{Args as ClapArgs, Subcommand};
use psoc::error::{Error, Result};
use psoc::hw::KeepP;
use psoc::mask::dump::{DUMP_FORMATS, DumpFormat, dump};
use psoc::mask::{OpenSpec, SourceSpec};
use psoc::quality::calibration::DetectionPlan;
use psoc::quality::source::{self, CalibrateSettings, Input};
use psoc::quality::{self, Alpha};
use psoc::report::pretty_json;
use std::path::PathBuf;

/// Where bits come from: an architecture's coprocessor, the ideal source or a recorded trace.
/// (Other subcommands can `#[command(flatten)]` this; [`SourceArgs::spec`] gives the library's
/// [`SourceSpec`].)
#[derive(Debug, Clone, ClapArgs)]
#[command(group(clap::ArgGroup::new("source").args(["hw", "ideal", "replay"]).multiple(false)))]
pub struct SourceArgs {
    /// Hardware parameter file whose coprocessor makes the bits.
    #[arg(long, value_name = "FILE")]
    pub hw: Option<PathBuf>,
    /// The ideal Bernoulli source (xoshiro256++, p exact to 2^-precision_bits).
    #[arg(long)]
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
    pub keep: Option<KeepP>,
    /// Lanes the ideal stream is laid out in (bit t·L + i = lane i at cycle t). Default 1;
    /// with --hw the architecture's lane count is used.
    #[arg(long, value_name = "L")]
    pub lanes: Option<u32>,
    /// Seed of the bits. Default 1.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Quantization of p for --ideal, bits, range [1, 32]. Default 16.
    #[arg(long, value_name = "K", default_value_t = psoc::rng::bernoulli::DEFAULT_PRECISION_BITS)]
    pub precision_bits: u32,
}

impl SourceArgs {
    /// The source these flags name, as the library takes it.
    pub fn spec(&self) -> Result<OpenSpec> {
        let source = match (&self.hw, self.ideal, &self.replay) {
            (Some(f), _, _) => SourceSpec::Hw(f.clone()),
            (None, true, _) => SourceSpec::Ideal,
            (None, false, Some(f)) => SourceSpec::Trace {
                path: f.clone(),
                wrap: self.wrap,
            },
            (None, false, None) => {
                return Err(Error::bad_input(
                    "no source: give --hw FILE, --ideal or --replay FILE (or, for analyze, a trace file)",
                ));
            }
        };
        Ok(OpenSpec {
            keep: self.keep,
            lanes: self.lanes,
            seed: self.seed,
            precision_bits: self.precision_bits,
            ..OpenSpec::new(source)
        })
    }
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
        /// raw, ascii or vcd.
        #[arg(long, default_value = "raw", value_parser = clap::builder::PossibleValuesParser::new(DUMP_FORMATS)
            .try_map(|s| s.parse::<DumpFormat>()))]
        format: DumpFormat,
        /// Output file (written atomically); default stdout.
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Run the statistical battery on a trace or on a source; exit 3 when a test fails.
    Analyze(AnalyzeArgs),
    /// The battery's false-failure rates over many seeds of a source (normally --ideal):
    /// per test and family-wise, beside the bound α + 3σ. Exit 3 when a rate exceeds it.
    Calibrate(CalibrateArgs),
    /// The bits the battery needs to detect a source: the battery on --seeds streams at
    /// 2^K, 2^(K+1), … bits until it fails at least --power of them or --max-bits is reached.
    Power(PowerArgs),
}

#[derive(Debug, ClapArgs)]
pub struct AnalyzeArgs {
    /// Trace file to analyse (instead of --hw / --ideal).
    #[arg(conflicts_with = "source")]
    file: Option<PathBuf>,
    #[command(flatten)]
    source: SourceArgs,
    /// Bits to draw from a source (ignored for a trace). Default 2^20, range [1, 2^31].
    #[arg(long, value_name = "N")]
    bits: Option<u64>,
    /// Family-wise significance level (Holm over the tests that run), range (0, 0.5].
    #[arg(long, value_name = "A", default_value_t = Alpha::constant(0.01))]
    alpha: Alpha,
    /// Adjusted p-values below W (and not below alpha) are WEAK. Default 5·alpha, range
    /// [alpha, 1].
    #[arg(long, value_name = "W")]
    weak: Option<f64>,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, ClapArgs)]
pub struct PowerArgs {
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
    #[arg(long, value_name = "A", default_value_t = Alpha::constant(0.01))]
    alpha: Alpha,
    #[arg(long)]
    json: bool,
}

#[derive(Debug, ClapArgs)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    /// Bits per stream, range [1, 2^31].
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    pub bits: u64,
    /// Streams: seeds --seed … --seed + N − 1. Range [1, 10^5] (every report is kept until the table is made).
    #[arg(long, value_name = "N", default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub streams: u64,
    #[arg(long, value_name = "A", default_value_t = Alpha::constant(0.01))]
    pub alpha: Alpha,
    /// Threads (the table does not depend on it).
    #[arg(long, value_name = "J", default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub jobs: u16,
    #[arg(long)]
    pub json: bool,
    /// Also write the table as JSON to this file (atomically).
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
    /// Also write every stream's p-values (seed, test, p_value, p_holm) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub pvalues: Option<PathBuf>,
}

pub fn run(cmd: &MasksCmd) -> Result<()> {
    match cmd {
        MasksCmd::Record { source, bits, output } => {
            let s = psoc::mask::open::record(&source.spec()?, *bits, output)?;
            eprint!("{}", s.record_text(output, *bits, source.seed));
            Ok(())
        }
        MasksCmd::Dump { file, format, output } => dump(file, *format, output.as_deref()),
        MasksCmd::Analyze(a) => {
            let input = match &a.file {
                Some(path) => Input::Trace(path, a.source.keep),
                None => Input::Source(a.source.spec()?),
            };
            let report = source::analyze_input(input, a.bits, a.alpha, a.weak)?;
            match a.json {
                true => println!("{}", pretty_json(&report)?),
                false => print!("{}", report.render_text()),
            }
            source::verdict(&report)
        }
        MasksCmd::Calibrate(c) => {
            let settings = CalibrateSettings {
                bits: c.bits,
                streams: c.streams,
                alpha: c.alpha,
                jobs: usize::from(c.jobs),
                out: c.out.clone(),
                pvalues: c.pvalues.clone(),
            };
            let (table, text) = source::calibrate(&c.source.spec()?, &settings)?;
            match c.json {
                true => println!("{text}"),
                false => print!("{}", table.render_text()),
            }
            table.verdict()
        }
        MasksCmd::Power(p) => {
            let plan = DetectionPlan {
                first_seed: p.source.seed,
                seeds: p.seeds,
                power: p.power,
                from_bits: p.from_bits,
                max_bits: p.max_bits,
                alpha: p.alpha,
            };
            plan.check()?;
            let show = &mut |step: &quality::calibration::DetectionStep| {
                if !p.json {
                    println!("{}", step.line(p.seeds));
                }
            };
            let d = source::detect_source(&p.source.spec()?, &plan, show)?;
            match p.json {
                true => println!("{}", pretty_json(&d)?),
                false => println!("{}", d.conclusion(p.max_bits)),
            }
            Ok(())
        }
    }
}
