//! The process: the SkyWater SKY130 device models of the PyPI package `sky130` (fetched and
//! checked by `scripts/setup-sky130.py` into the git-ignored `third_party/sky130/`), their
//! corners, and the supplies the characterisation accepts.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The model package's version, as pinned in `sky130.sha256` and `scripts/setup-sky130.py`.
pub const PACKAGE_VERSION: &str = "0.15.3";
/// The library file inside the package tree.
pub const LIBRARY_RELATIVE: &str = "sky130_fd_pr/combined_models/sky130.lib.spice";
/// Where the set-up script puts the package tree, relative to the repository root.
pub const DEFAULT_TREE: &str = "third_party/sky130";

/// Lowest supply the characterisation accepts, V: below it the inverter of
/// [`super::netlist::Inverter::inv_1`] takes longer than a microsecond to switch at the slow
/// corner, so its output cannot settle within a sampler period (`docs/circuit.md`).
pub const MIN_SUPPLY_V: f64 = 0.4;
/// Highest supply, V: the SKY130 1.8 V devices' maximum operating voltage (1.95 V).
pub const MAX_SUPPLY_V: f64 = 1.95;

/// A process corner of the SKY130 library (`.lib … tt` and the others): the first letter is
/// the n-channel device, the second the p-channel (typical, slow, fast).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Corner {
    Tt,
    Ss,
    Ff,
    Sf,
    Fs,
}

impl Corner {
    /// Every corner, in the order messages list them.
    pub const ALL: [Corner; 5] = [Corner::Tt, Corner::Ss, Corner::Ff, Corner::Sf, Corner::Fs];

    /// The library section that selects it.
    pub fn lib_section(self) -> &'static str {
        match self {
            Corner::Tt => "tt",
            Corner::Ss => "ss",
            Corner::Ff => "ff",
            Corner::Sf => "sf",
            Corner::Fs => "fs",
        }
    }

    /// The corner named `s` (`tt`, `ss`, `ff`, `sf`, `fs`); an unknown name is an error that
    /// lists the valid ones.
    pub fn parse(s: &str) -> Result<Corner> {
        Corner::ALL
            .into_iter()
            .find(|c| c.lib_section() == s)
            .ok_or_else(|| {
                Error::in_field(
                    "corner",
                    format!(
                        "value {s:?} is not a SKY130 corner; valid: {}",
                        Corner::ALL.map(Corner::lib_section).join(", ")
                    ),
                )
            })
    }
}

/// Check that every supply lies in [[`MIN_SUPPLY_V`], [`MAX_SUPPLY_V`]], naming the first that does not.
pub fn check_supplies(supplies_v: &[f64]) -> Result<()> {
    if supplies_v.is_empty() {
        return Err(Error::in_field("supplies", "no supply given"));
    }
    for &v in supplies_v {
        if !(v.is_finite() && (MIN_SUPPLY_V..=MAX_SUPPLY_V).contains(&v)) {
            return Err(Error::out_of_range(
                "supplies",
                v,
                &format!(
                    "[{MIN_SUPPLY_V}, {MAX_SUPPLY_V}] V (the SKY130 1.8 V devices' operating range, down to \
                     where the switch still settles within a sampler period)"
                ),
            ));
        }
    }
    Ok(())
}

/// The SKY130 library file under the package tree `tree`; a missing file is an error naming
/// the path and how to fetch it.
pub fn library_in(tree: &Path) -> Result<PathBuf> {
    let lib = tree.join(LIBRARY_RELATIVE);
    if lib.is_file() {
        // ngspice runs in the bench's own folder: the netlist names the library absolutely.
        std::fs::canonicalize(&lib).map_err(|e| Error::io_read(&lib, e))
    } else {
        Err(Error::bad_input(format!(
            "SKY130 model library {}: not found; fetch it with `python3 scripts/setup-sky130.py` \
             (PyPI package sky130 {PACKAGE_VERSION}) or give its package tree with --models DIR",
            lib.display()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_and_supplies_are_checked_by_name() {
        for c in Corner::ALL {
            assert_eq!(Corner::parse(c.lib_section()).unwrap(), c);
        }
        let e = Corner::parse("typical").unwrap_err();
        assert!(
            e.message.contains("typical") && e.message.contains("tt, ss, ff, sf, fs"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
        check_supplies(&[0.4, 1.0, 1.95]).unwrap();
        let e = check_supplies(&[0.6, 2.5]).unwrap_err();
        assert!(e.message.contains("supplies") && e.message.contains("2.5"), "{e}");
        assert!(check_supplies(&[0.3]).is_err() && check_supplies(&[]).is_err());
        let e = library_in(Path::new("/nonexistent/sky")).unwrap_err();
        assert!(e.message.contains("/nonexistent/sky/sky130_fd_pr") && e.message.contains("setup-sky130"));
    }
}
