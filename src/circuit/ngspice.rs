//! ngspice as a batch-mode process: one `ngspice -b bench.sp` per bench, in a folder of its own
//! holding the netlist, the noise files and a `.spiceinit` with the settings the SKY130 models
//! need (`set ngbehavior=hsa`: HSPICE-compatible parameter syntax and the 1e-6 scale the models
//! assume; `set ng_nomodcheck`: skip the model-parameter check that rejects them).
//!
//! Why processes and not the shared library: a process per bench runs on its own core with
//! nothing shared (libngspice keeps one circuit per loaded library, so two benches in one
//! address space would need two copies of it), a crash or a hang of the simulator cannot take
//! psoc with it, the netlist and log that a failure names are files a user can rerun by hand
//! with the same command, and no C bindings or unsafe code enter the crate. The price — loading
//! the SKY130 library once per process, 10–14 s of CPU here — is paid once per bench, and a bench
//! holds every measurement of its supplies.

use super::netlist::{BenchFiles, NETLIST_FILE};
use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The settings file ngspice reads from the folder it runs in.
pub const SPICEINIT: &str = "set ngbehavior=hsa\nset ng_nomodcheck\n";

/// Environment variable that names the ngspice program (default: `ngspice` on PATH).
pub const PROGRAM_ENV: &str = "PSOC_NGSPICE";

/// The ngspice program.
#[derive(Debug, Clone)]
pub struct Ngspice {
    pub program: PathBuf,
}

/// What one run left: the `name = value` measures it printed and the text files it wrote.
#[derive(Debug, Clone, Default)]
pub struct RunOutput {
    /// Measures by (lower-case) name.
    pub measures: BTreeMap<String, f64>,
    /// The folder the run used (netlist, noise files, `ngspice.log`, the data files).
    pub dir: PathBuf,
    /// Wall time of the process, s.
    pub wall_s: f64,
}

impl Ngspice {
    /// `$PSOC_NGSPICE`, or `ngspice` found on PATH; missing is an error saying how to install it.
    pub fn locate() -> Result<Ngspice> {
        if let Some(p) = std::env::var_os(PROGRAM_ENV) {
            let p = PathBuf::from(p);
            return if p.is_file() {
                Ok(Ngspice { program: p })
            } else {
                Err(Error::bad_input(format!(
                    "ngspice: {PROGRAM_ENV}={} names no file; install ngspice (Debian: apt-get install ngspice) or fix the variable",
                    p.display()
                )))
            };
        }
        let path = std::env::var_os("PATH").unwrap_or_default();
        for dir in std::env::split_paths(&path) {
            let p = dir.join("ngspice");
            if p.is_file() {
                return Ok(Ngspice { program: p });
            }
        }
        Err(Error::bad_input(
            "ngspice: not found on PATH; install it (Debian: apt-get install ngspice) or name the program with PSOC_NGSPICE",
        ))
    }

    /// The version line the program prints (`ngspice-39`).
    pub fn version(&self) -> Result<String> {
        let out = Command::new(&self.program)
            .arg("--version")
            .output()
            .map_err(|e| Error::bad_input(format!("ngspice: cannot run {}: {e}", self.program.display())))?;
        let text = String::from_utf8_lossy(&out.stdout);
        text.lines()
            .find_map(|l| {
                l.split_whitespace()
                    .find(|w| w.starts_with("ngspice-"))
                    .map(str::to_string)
            })
            .ok_or_else(|| {
                Error::bad_input(format!(
                    "ngspice: {} --version printed no `ngspice-N` line; is it ngspice?",
                    self.program.display()
                ))
            })
    }

    /// Write `files` into the new folder `dir` and run ngspice there in batch mode. A failure
    /// (the program missing, a non-zero exit, an `Error` line in its output: a netlist it
    /// rejects, a measure it could not take) is an error naming the netlist and its log, and
    /// the folder is kept for a rerun by hand.
    pub fn run(&self, dir: &Path, files: &BenchFiles) -> Result<RunOutput> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io_write(dir, e))?;
        let write = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| Error::io_write(&p, e))
        };
        write(".spiceinit", SPICEINIT)?;
        write(NETLIST_FILE, &files.netlist)?;
        for (name, text) in &files.noise_files {
            write(name, text)?;
        }
        let start = std::time::Instant::now();
        let out = Command::new(&self.program)
            .arg("-b")
            .arg(NETLIST_FILE)
            .current_dir(dir)
            .output()
            .map_err(|e| Error::bad_input(format!("ngspice: cannot run {}: {e}", self.program.display())))?;
        let wall_s = start.elapsed().as_secs_f64();
        let mut log = String::from_utf8_lossy(&out.stdout).into_owned();
        log.push_str(&String::from_utf8_lossy(&out.stderr));
        write("ngspice.log", &log)?;
        let netlist = dir.join(NETLIST_FILE);
        let errors: Vec<&str> = log
            .lines()
            .filter(|l| {
                let t = l.trim_start().to_ascii_lowercase();
                t.starts_with("error") || t.contains("fatal") || t.contains(" failed!")
            })
            .take(3)
            .collect();
        // ngspice gives up a transient it cannot converge ("Timestep too small", "tran
        // simulation(s) aborted") with exit 0 and no error line, and still writes the data it
        // has: the samples past that instant would be read as zeros. Such a bench is a failure.
        if let Some(abort) = transient_abort(&log) {
            return Err(Error::bad_input(format!(
                "ngspice aborted the transient of {} ({abort}); its data stop there. Its log is {}",
                netlist.display(),
                dir.join("ngspice.log").display()
            )));
        }
        if !out.status.success() || !errors.is_empty() {
            return Err(Error::bad_input(format!(
                "ngspice rejected {} (exit {}): {}; its log is {}",
                netlist.display(),
                out.status.code().map_or("signal".to_string(), |c| c.to_string()),
                if errors.is_empty() {
                    "no error line".to_string()
                } else {
                    errors.join(" | ")
                },
                dir.join("ngspice.log").display()
            )));
        }
        Ok(RunOutput {
            measures: parse_measures(&log),
            dir: dir.to_path_buf(),
            wall_s,
        })
    }
}

/// The line in which ngspice reports that it gave up a transient analysis, if it did.
pub fn transient_abort(log: &str) -> Option<String> {
    let lower = |l: &str| l.to_ascii_lowercase();
    let gave_up = log
        .lines()
        .any(|l| lower(l).contains("simulation(s) aborted") || lower(l).contains("timestep too small"));
    gave_up.then(|| {
        log.lines()
            .find(|l| lower(l).contains("timestep too small"))
            .or_else(|| log.lines().find(|l| lower(l).contains("aborted")))
            .map_or_else(String::new, |l| l.trim().to_string())
    })
}

/// The `name = value …` lines of `.measure` results (names lower-case, values the first
/// number after `=`).
pub fn parse_measures(log: &str) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    for line in log.lines() {
        let Some((name, rest)) = line.split_once('=') else {
            continue;
        };
        let name = name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(v) = rest.split_whitespace().next().and_then(|w| w.parse::<f64>().ok()) {
            m.insert(name.to_ascii_lowercase(), v);
        }
    }
    m
}

/// A `wrdata` file written with `wr_singlescale` and `wr_vecnames`: the column names of its
/// header line and its rows of numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Read `path`; a missing file or a malformed line is an error naming the file and line.
    pub fn read(path: &Path) -> Result<Table> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io_read(path, e))?;
        Table::parse(&text).map_err(|e| e.in_file(path))
    }

    /// Parse the text of a `wrdata` file.
    pub fn parse(text: &str) -> Result<Table> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let names: Vec<String> = lines
            .next()
            .ok_or_else(|| Error::bad_input("wrdata file: empty"))?
            .split_whitespace()
            .map(str::to_ascii_lowercase)
            .collect();
        let mut rows = Vec::new();
        for (n, l) in lines.enumerate() {
            let row: std::result::Result<Vec<f64>, _> = l.split_whitespace().map(str::parse::<f64>).collect();
            match row {
                Ok(r) if r.len() == names.len() => rows.push(r),
                _ => {
                    return Err(Error::bad_input(format!(
                        "wrdata file line {}: expected {} numbers, found {l:?}",
                        n + 2,
                        names.len()
                    )));
                }
            }
        }
        Ok(Table { names, rows })
    }

    /// Index of the column named `name`.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            Error::bad_input(format!("wrdata file: no column {name:?} among {:?}", self.names))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_aborted_transient_is_found_in_the_log() {
        // The lines ngspice-39 printed when a noise bench's transient gave up here.
        let log = "Warning: singular matrix:  check node m.xn1.xmp.msky130_fd_pr__pfet_01v8#drain\n\
                   doAnalyses: TRAN:  Timestep too small; time = 2.03032e-05, timestep = 2.5e-20: cause unrecorded.\n\
                   tran simulation(s) aborted\n";
        let a = transient_abort(log).unwrap();
        assert!(
            a.contains("Timestep too small") && a.contains("2.03032e-05"),
            "{a}"
        );
        assert_eq!(
            transient_abort("No. of Data Rows : 1194\nngspice-39 done\n"),
            None
        );
        assert!(
            transient_abort("tran simulation(s) aborted\n")
                .unwrap()
                .contains("aborted")
        );
    }

    #[test]
    fn measures_and_tables_are_read_from_ngspice_text() {
        let log = "Doing analysis\n\
                   tphl0               =  2.182496e-10 targ=  1.335490e-09 trig=  1.010000e-09\n\
                   q1                  =  -6.28839e-16 from=  5.00000e-10 to=  2.00500e-07\n\
                   Reference value :  0.00000e+00\n";
        let m = parse_measures(log);
        assert_eq!(m.len(), 2);
        assert_eq!(m["tphl0"], 2.182496e-10);
        assert_eq!(m["q1"], -6.28839e-16);
        let t = Table::parse(" time v(o0) v(o1)\n 0.0 0.6 0.0\n 1e-7 0.59 0.01\n").unwrap();
        assert_eq!(t.names, ["time", "v(o0)", "v(o1)"]);
        assert_eq!(t.rows[1], [1e-7, 0.59, 0.01]);
        assert_eq!(t.column("v(o1)").unwrap(), 2);
        assert!(t.column("v(o2)").is_err());
        let e = Table::parse("time v(o0)\n0 1 2\n").unwrap_err();
        assert!(e.message.contains("line 2"), "{e}");
    }

    #[test]
    fn a_missing_program_is_named() {
        let ng = Ngspice {
            program: PathBuf::from("/nonexistent/ngspice"),
        };
        let e = ng.version().unwrap_err();
        assert!(e.message.contains("/nonexistent/ngspice"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }
}
