//! The architectures an EPP report compares, and the record it leaves next to its results:
//! each file's resolved view (`resolved/NAME.json`) and the run's `config.json` (the command,
//! seed, keep p, the workload's settings and every file's SHA-256).

use crate::chip::resolved;
use crate::error::{Error, Result};
use crate::hw::{GenKind, HwModel, KeepP};
use crate::report;
use serde_json::json;
use std::path::{Path, PathBuf};

/// One architecture of a report: its model, the file's text (hashed into the record) and
/// where it came from (the path, or the embedded default's name).
pub struct Architecture {
    pub model: HwModel,
    pub text: String,
    pub origin: String,
}

/// Load `files` in order, or the embedded default model when none is given. Two files with
/// the same architecture name are an error (their results would share a row name and a
/// `resolved/` file).
pub fn load_architectures(files: &[PathBuf]) -> Result<Vec<Architecture>> {
    let mut out: Vec<Architecture> = Vec::new();
    if files.is_empty() {
        let (model, text, origin) = HwModel::load_or_default(None)?;
        out.push(Architecture { model, text, origin });
    }
    for f in files {
        let (model, text, origin) = HwModel::load_or_default(Some(f))?;
        if let Some(prev) = out.iter().find(|a| a.model.name == model.name) {
            return Err(Error::bad_input(format!(
                "{origin}: field `name`: value {:?} is also the name of {}; valid: one architecture name per --hw file",
                model.name, prev.origin
            )));
        }
        out.push(Architecture { model, text, origin });
    }
    Ok(out)
}

impl Architecture {
    /// SHA-256 of the file's text, hex.
    pub fn sha256(&self) -> String {
        report::sha256_hex(self.text.as_bytes())
    }
}

/// A name made safe for a file name (ASCII letters, digits, `.`, `_`, `-`).
pub fn file_stem(name: &str) -> String {
    let s = report::safe_name(name, ".");
    if s.is_empty() || s.starts_with('.') {
        format!("_{s}")
    } else {
        s
    }
}

/// The keep p an architecture's resolved view is computed at (as [`crate::chip::soc::Soc::new`]
/// runs it): PCMOS keeps the file's own operating point unless one is asked for; the LFSR and
/// the software generator run at the asked p or the default.
fn resolved_keep(model: &HwModel, keep: Option<KeepP>) -> Result<Option<f64>> {
    Ok(match model.mask_generator.kind() {
        GenKind::Pcmos => keep.map(KeepP::get),
        _ => Some(crate::chip::coprocessor::resolve_keep_p(model, keep)?),
    })
}

/// What a report ran: the command (`epp synthetic`, `epp actor`, …), the seed, the keep p asked
/// for (`None`: each file's own) and the workload's settings.
pub struct RunRecord<'a> {
    pub command: &'a str,
    pub seed: u64,
    pub keep_p: Option<KeepP>,
    pub settings: serde_json::Value,
}

/// Write `out/resolved/NAME.json` for every architecture and `out/config.json` (the fully
/// resolved configuration of the report), each atomically.
pub fn write_record(out: &Path, archs: &[Architecture], record: &RunRecord) -> Result<()> {
    for arch in archs {
        let keep = resolved_keep(&arch.model, record.keep_p)?;
        let view = resolved::resolve(&arch.model, keep).map_err(|e| e.context(&arch.origin))?;
        let v = json!({
            "hw_file": arch.origin,
            "sha256": arch.sha256(),
            "keep_p_asked": keep,
            "resolved": view,
        });
        report::write_json(
            &out.join("resolved")
                .join(format!("{}.json", file_stem(&arch.model.name))),
            &v,
        )?;
    }
    let files: Vec<_> = archs
        .iter()
        .map(|x| {
            json!({
                "architecture": x.model.name,
                "hw_file": x.origin,
                "sha256": x.sha256(),
            })
        })
        .collect();
    let config = json!({
        "program": "psoc",
        "version": env!("CARGO_PKG_VERSION"),
        "command": record.command,
        "seed": record.seed,
        "keep_p": record.keep_p,
        "settings": record.settings,
        "hw_files": files,
    });
    report::write_json(&out.join("config.json"), &config)
}
