//! `psoc masks record|dump|analyze|calibrate|power`: record mask traces, export them, run the
//! quality battery on a trace or straight on a source, measure its false-failure rates over
//! many seeds, and the bits it needs to detect a source.

use clap::builder::TypedValueParser as _;
use clap::{Args as ClapArgs, Subcommand};
use psoc::error::{Error, ErrorKind, Result};
use psoc::hw::KeepP;
use psoc::mask::dump::{DUMP_FORMATS, DumpFormat, dump};
use psoc::mask::open::{check_bits, open_source};
use psoc::mask::{OpenSpec, SourceSpec};
use psoc::quality;
use std::path::{Path, PathBuf};

/// Default number of bits `analyze` draws from a source (2^20).
pub const DEFAULT_ANALYZE_BITS: u64 = 1 << 20;

/// Record, export and analyse mask bitstreams.
#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: MasksCmd,
}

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

/// `psoc masks record`: the trace, and a line each for what was written and what it cost.
fn record(a: &SourceArgs, bits: u64, output: &Path) -> Result<()> {
    let s = psoc::mask::open::record(&a.spec()?, bits, output)?;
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
    Analyze {
        /// Trace file to analyse (instead of --hw / --ideal).
        #[arg(conflicts_with = "source")]
        file: Option<PathBuf>,
        #[command(flatten)]
        source: SourceArgs,
        /// Bits to draw from a source (ignored for a trace). Default 2^20, range [1, 2^31].
        #[arg(long, value_name = "N")]
        bits: Option<u64>,
        /// Family-wise significance level (Holm over the tests that run), range (0, 0.5].
        #[arg(long, value_name = "A", default_value_t = quality::Alpha::constant(0.01))]
        alpha: quality::Alpha,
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
        #[arg(long, value_name = "A", default_value_t = quality::Alpha::constant(0.01))]
        alpha: quality::Alpha,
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
    #[arg(long, value_name = "N", default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub streams: u64,
    #[arg(long, value_name = "A", default_value_t = quality::Alpha::constant(0.01))]
    pub alpha: quality::Alpha,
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

/// `psoc masks analyze`.
pub fn analyze(
    file: Option<&Path>,
    a: &SourceArgs,
    bits: Option<u64>,
    alpha: quality::Alpha,
    weak: Option<f64>,
    json: bool,
) -> Result<()> {
    let (level, alpha) = (alpha.into(), alpha.get());
    let weak = weak.unwrap_or_else(|| quality::default_weak(alpha));
    if !(weak >= alpha && weak <= 1.0) {
        return Err(Error::out_of_range(
            "--weak",
            weak,
            &format!("[alpha = {alpha}, 1]"),
        ));
    }
    let report = match file {
        Some(path) => quality::analyze_trace(path, a.keep, level, weak)?,
        None => {
            let mut s = open_source(&a.spec()?)?;
            let n = bits.unwrap_or(DEFAULT_ANALYZE_BITS);
            check_bits(n, s.lanes, quality::MAX_BITS, "analyze")?;
            let words = quality::bits::draw(s.source.as_mut(), n)?;
            let src = format!("{} (seed {})", s.header.arch_name, a.seed);
            quality::analyze_with(&src, &words, n, s.lanes, s.source.keep_p(), level, weak)?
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
            field: None,
            kind: ErrorKind::TestFailed,
            message: format!(
                "{} of {} tests failed family-wise (Holm) at alpha = {}",
                report.tests_failed, report.tests_run, alpha
            ),
        })
    }
}

/// The battery on `bits` bits of `a`'s source at seed `seed`.
fn battery_at(a: &SourceArgs, seed: u64, bits: u64, alpha: quality::Alpha) -> Result<quality::Report> {
    let mut a = a.clone();
    a.seed = seed;
    let mut s = open_source(&a.spec()?)?;
    check_bits(bits, s.lanes, quality::MAX_BITS, "battery")?;
    let words = quality::bits::draw(s.source.as_mut(), bits)?;
    let src = format!("{} (seed {seed})", s.header.arch_name);
    quality::analyze(&src, &words, bits, s.lanes, s.source.keep_p(), alpha.into())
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
    let (bits, streams, alpha, jobs, json) = (*bits, *streams, *alpha, usize::from(*jobs), *json);
    let (out, pvalues) = (out.as_deref(), pvalues.as_deref());
    // Fail on a bad source before starting threads.
    let name = open_source(&a.spec()?)?.header.arch_name;
    let first = a.seed;
    let reports =
        quality::calibration::run_streams(first, streams, jobs, |seed| battery_at(a, seed, bits, alpha))?;
    let table = quality::calibration::tabulate(&name, first, &reports);
    if let Some(p) = pvalues {
        let csv = quality::calibration::pvalues_csv(first, &reports);
        psoc::report::write_atomic(p, csv.as_bytes())?;
    }
    let text = serde_json::to_string_pretty(&table)
        .map_err(|e| Error::internal(format!("calibration JSON: {e}")))?;
    if let Some(p) = out {
        psoc::report::write_atomic(p, text.as_bytes())?;
    }
    if json {
        println!("{text}");
    } else {
        print!("{}", table.render_text());
    }
    table.verdict()
}

/// `psoc masks power`.
pub fn power(
    a: &SourceArgs,
    seeds: u64,
    share: f64,
    from: u64,
    max: u64,
    alpha: quality::Alpha,
    json: bool,
) -> Result<()> {
    let plan = quality::calibration::DetectionPlan {
        first_seed: a.seed,
        seeds,
        power: share,
        from_bits: from,
        max_bits: max,
        alpha: alpha.get(),
    };
    plan.check()?;
    let s = open_source(&a.spec()?)?;
    let mut show = |step: &quality::calibration::DetectionStep| {
        if !json {
            let tests: Vec<String> = step
                .failing_tests
                .iter()
                .map(|(t, c)| format!("{t} ({c})"))
                .collect();
            println!(
                "{:>12} bits: {} of {} streams fail  {}",
                step.bits,
                step.failed_streams,
                seeds,
                tests.join(", ")
            );
        }
    };
    let battery = |seed, n| battery_at(a, seed, n, alpha);
    let d = quality::calibration::detect(
        &s.header.arch_name,
        s.source.keep_p(),
        s.lanes,
        &plan,
        battery,
        &mut show,
    )?;
    let detected = d.detected_at_bits;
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
