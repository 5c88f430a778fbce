//! What a setting's runs were, read back from the `config.json` a finished run wrote: its
//! settings, its resolved dropout positions and the architecture text it ran on (hashed there).
//! The studies ([`super::pareto`], [`super::tolerance`]) work from this record, not from the
//! hardware files as they are now, so a file edited after the runs cannot change a report.

use super::report::Setting;
use crate::error::{Error, Result};
use crate::hw::HwModel;
use crate::mask::SourceSpec;
use crate::train::TrainConfig;
use std::path::Path;

/// One setting's recorded configuration.
#[derive(Debug, Clone)]
pub struct Recorded {
    pub cfg: TrainConfig,
    /// The architecture the runs used: the recorded text, parsed and validated.
    pub model: HwModel,
    /// The architecture's file as the run named it (or the built-in model's name).
    pub model_file: String,
    /// Dropout positions after resolution (0 = input, k = hidden k); empty without dropout.
    pub dropout_positions: Vec<usize>,
}

impl Recorded {
    /// Read the record of `setting` from its first finished run; `None` when none is finished.
    pub fn of(setting: &Setting) -> Result<Option<Recorded>> {
        match setting.runs.first() {
            Some(dir) => Recorded::read(&dir.join("config.json")).map(Some),
            None => Ok(None),
        }
    }

    /// Read a finished run's `config.json`.
    pub fn read(path: &Path) -> Result<Recorded> {
        let origin = path.display().to_string();
        let text = crate::sweep::store::read_to_string(path)?;
        let doc: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::bad_input(format!("{origin}: not valid JSON: {e}")))?;
        let missing = |f: &str| {
            Error::bad_input(format!(
                "{origin}: field `{f}` is missing or has the wrong type (is the run finished? \
                 a run writes it when it starts)"
            ))
        };
        let arch = &doc["architecture"];
        let content = arch["content"]
            .as_str()
            .ok_or_else(|| missing("architecture.content"))?;
        let model_file = arch["file"]
            .as_str()
            .ok_or_else(|| missing("architecture.file"))?
            .to_string();
        let want = arch["sha256"]
            .as_str()
            .ok_or_else(|| missing("architecture.sha256"))?;
        let got = crate::report::sha256_hex(content.as_bytes());
        if got != want {
            return Err(Error::bad_input(format!(
                "{origin}: field `architecture.content` hashes to {got}, not the recorded \
                 architecture.sha256 {want}: the file was edited"
            )));
        }
        let model = HwModel::from_json_str(content, &format!("{origin}: architecture.content"))?;
        let dropout_positions = doc["resolved"]["dropout_positions"]
            .as_array()
            .ok_or_else(|| missing("resolved.dropout_positions"))?
            .iter()
            .map(|v| {
                v.as_u64()
                    .filter(|&k| k <= 64)
                    .map(|k| k as usize)
                    .ok_or_else(|| missing("resolved.dropout_positions"))
            })
            .collect::<Result<Vec<_>>>()?;
        let cfg = TrainConfig::resolve(Some((&text, &origin)), &[])?;
        Ok(Recorded {
            cfg,
            model,
            model_file,
            dropout_positions,
        })
    }

    /// Whether the runs' masks came from the architecture's coprocessor (`hw:` masks).
    pub fn hardware_masks(&self) -> bool {
        matches!(self.cfg.mask_spec(), SourceSpec::Hw(_))
    }

    /// Whether the actor drew mask bits at all.
    pub fn uses_masks(&self) -> bool {
        !self.dropout_positions.is_empty() && self.cfg.keep.get() < 1.0
    }

    /// Widths of the acting network, input to output: the environment's observation and
    /// action sizes around the recorded hidden widths.
    pub fn actor_layers(&self) -> Result<Vec<usize>> {
        let env = crate::env::make_task(&self.cfg.env)?;
        let mut l = vec![env.obs_dim()];
        l.extend_from_slice(self.cfg.actor_hidden());
        l.push(env.action_dim());
        Ok(l)
    }
}
