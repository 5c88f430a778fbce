//! The acting path: the actor network run for one observation at a time, where the hardware
//! would run it — the quantized copy on the fixed-point host (`--host fixed`) or the float
//! network (`--host float`) — with its dropout masks from the run's mask source, and
//! everything it costs accounted in a ledger.
//!
//! Accounting. `fixed` + `hw:` masks: the host and the coprocessor share one time base (the
//! hardware source's [`crate::chip::soc::Soc`]): each forward pass takes its mask bits
//! (stalling on an empty FIFO) and then hands its cycles to the source
//! ([`MaskSource::host_compute`]), whose coprocessor refills meanwhile; MACs and memory reads
//! are posted beside. `fixed` + ideal or trace masks: only the host's forward cost (the bits
//! are free). `float` + `hw:` masks: only what the masks cost. `float` otherwise: nothing
//! (energy and time are reported as 0).

use super::calibration::Calibration;
use super::config::{HostKind, TrainConfig};
use super::hostlog::{HostEpoch, Requantization};
use crate::chip::ledger::Ledger;
use crate::error::{Error, Result};
use crate::host::{FixedMlp, HostScratch, LayerError, Saturations};
use crate::hw::{HostParams, HwModel};
use crate::mask::SourceSpec;
use crate::mask::{MaskBits, MaskSource, MaskVec};
use crate::nn::{Masks, Mlp, Tape};

enum Supply {
    /// No dropout: no bits are needed.
    None,
    /// A mask source (ideal, trace, or an architecture's coprocessor).
    Source(Box<dyn MaskSource>),
}

/// The acting path of one epoch (see the module docs).
pub struct Acting {
    kind: HostKind,
    bits: usize,
    per_episode: bool,
    have_episode_mask: bool,
    host: HostParams,
    fixed: Option<FixedMlp>,
    supply: Supply,
    mask: MaskVec,
    tape: Tape,
    scratch: HostScratch,
    sat: Saturations,
    /// Host-side entries the mask source does not account.
    ledger: Ledger,
    forwards: u64,
    bits_drawn: u64,
    /// The calibration set (`auto` formats on the fixed host only).
    calibration: Option<Calibration>,
    requantizations: Vec<Requantization>,
    error_samples: u64,
    layer_errors: Vec<LayerError>,
}

/// Every this many forward passes on the fixed host, one is also run against the float
/// network to measure each layer's error (about 3 forward passes' worth of work).
const ERROR_SAMPLE_STRIDE: u64 = 50;

impl Acting {
    /// The acting path for an actor `net` (its dropout decides the mask width) with masks
    /// from `source` (None without dropout). `calibration` is the host's calibration set
    /// (needed, non-empty, by a fixed host in `auto` mode) and `updates` the learner updates
    /// so far (for the log).
    pub fn new(
        cfg: &TrainConfig,
        model: &HwModel,
        net: &Mlp,
        source: Option<Box<dyn MaskSource>>,
        calibration: Option<Calibration>,
        updates: u64,
    ) -> Result<Acting> {
        let bits = net.mask_bits_per_sample();
        let supply = match (bits, source) {
            (0, _) => Supply::None,
            (_, Some(src)) => Supply::Source(src),
            (_, None) => return Err(Error::internal("acting path: dropout without a mask source")),
        };
        let mut a = Acting {
            kind: cfg.host_kind(),
            bits,
            per_episode: cfg.per_episode_masks,
            have_episode_mask: false,
            host: model.host.clone(),
            fixed: None,
            supply,
            mask: MaskVec::repeat(false, bits),
            tape: Tape::new(),
            scratch: HostScratch::default(),
            sat: Saturations::default(),
            ledger: Ledger::new(1.0 / model.host.clock_hz),
            forwards: 0,
            bits_drawn: 0,
            calibration,
            requantizations: Vec::new(),
            error_samples: 0,
            layer_errors: Vec::new(),
        };
        a.sync(net, updates)?;
        Ok(a)
    }

    /// Re-quantize the host's copy from the learner's float network, choosing its formats
    /// anew in `auto` mode from the calibration set (no-op on the float path).
    pub fn sync(&mut self, net: &Mlp, updates: u64) -> Result<()> {
        if self.kind == HostKind::Fixed {
            let cal = self.calibration.as_ref().map(|c| c.observations()).unwrap_or(&[]);
            let f = FixedMlp::quantize(net, &self.host, net.dropout(), cal)?;
            self.sat.weight += f.weight_saturations();
            self.requantizations.push(Requantization {
                after_updates: updates,
                formats: f.formats().clone(),
            });
            self.fixed = Some(f);
        }
        Ok(())
    }

    /// An episode starts: with per-episode masks, the next forward pass draws a new mask.
    pub fn begin_episode(&mut self) {
        self.have_episode_mask = false;
    }

    fn draw(&mut self) -> Result<()> {
        self.bits_drawn += self.bits as u64;
        match &mut self.supply {
            Supply::None => {}
            Supply::Source(s) => s.fill(&mut self.mask)?,
        }
        Ok(())
    }

    /// The actor's output for `obs` with dropout on (a fresh mask, or the episode's), into
    /// `out`. The mask used is [`Acting::last_mask`] afterwards.
    pub fn act(&mut self, net: &Mlp, obs: &[f64], out: &mut [f64]) -> Result<()> {
        if self.bits > 0 && !(self.per_episode && self.have_episode_mask) {
            self.draw()?;
            self.have_episode_mask = true;
        }
        let masked = self.bits > 0;
        match (&self.fixed, self.kind) {
            (Some(f), HostKind::Fixed) => {
                let m = masked.then_some(&self.mask[..]);
                if let Some(c) = &mut self.calibration {
                    c.push(obs);
                }
                if self.forwards.is_multiple_of(ERROR_SAMPLE_STRIDE) {
                    let (errs, overflowed) = f.layer_errors(obs, m)?;
                    // The bound holds only without overflow; those passes show as counts.
                    if !overflowed {
                        self.error_samples += 1;
                        self.layer_errors.resize(errs.len(), LayerError::default());
                        for (acc, e) in self.layer_errors.iter_mut().zip(errs) {
                            acc.measured = acc.measured.max(e.measured);
                            acc.bound = acc.bound.max(e.bound);
                        }
                    }
                }
                f.forward(obs, m, &mut self.scratch, out, &mut self.sat)?;
                let cost = *f.cost();
                cost.post_datapath(&mut self.ledger);
                let timed = match &mut self.supply {
                    Supply::Source(s) => s.host_compute(cost.cycles)?,
                    Supply::None => false,
                };
                if !timed {
                    cost.post_cycles(&mut self.ledger);
                }
            }
            _ => {
                let m = if masked {
                    Masks::Given(&self.mask[..])
                } else {
                    Masks::Off
                };
                net.forward(obs, &[], 1, m, &mut self.tape)?;
                out.copy_from_slice(self.tape.output());
            }
        }
        self.forwards += 1;
        Ok(())
    }

    /// The mask of the last forward pass (empty without dropout).
    pub fn last_mask(&self) -> &MaskBits {
        &self.mask[..]
    }

    /// Energy and time of the acting path so far.
    pub fn ledger(&self) -> Ledger {
        let mut l = match &self.supply {
            Supply::Source(s) => s
                .ledger()
                .cloned()
                .unwrap_or_else(|| Ledger::new(self.ledger.host_period_s)),
            Supply::None => Ledger::new(self.ledger.host_period_s),
        };
        l.merge(&self.ledger);
        l
    }

    /// Overflow events of the fixed-point host so far.
    pub fn saturations(&self) -> Saturations {
        self.sat
    }

    /// Forward passes run.
    pub fn forwards(&self) -> u64 {
        self.forwards
    }

    /// Mask bits taken from the source so far.
    pub fn bits_drawn(&self) -> u64 {
        self.bits_drawn
    }

    /// What the fixed host did this epoch (None on the float path).
    pub fn host_epoch(&self, epoch: usize) -> Option<HostEpoch> {
        (self.kind == HostKind::Fixed).then(|| HostEpoch {
            epoch,
            forwards: self.forwards,
            saturations: self.sat,
            requantizations: self.requantizations.clone(),
            error_samples: self.error_samples,
            layer_errors: self.layer_errors.clone(),
        })
    }

    /// Give back the mask source (to continue a trace across epochs) and the calibration
    /// set (to carry into the next epoch).
    pub fn into_parts(self) -> (Option<Box<dyn MaskSource>>, Option<Calibration>) {
        let src = match self.supply {
            Supply::Source(s) => Some(s),
            Supply::None => None,
        };
        (src, self.calibration)
    }
}

/// What the mask setting resolves to for a run.
pub struct MaskPlan {
    pub spec: SourceSpec,
    /// The architecture (host section for `fixed`; the coprocessor for `hw:`).
    pub model: HwModel,
    /// The architecture file's text and a name for it (for config.json).
    pub model_text: String,
    pub model_name: String,
}

impl MaskPlan {
    /// Load the architecture the run needs.
    pub fn new(cfg: &TrainConfig) -> Result<MaskPlan> {
        let spec = cfg.mask_spec();
        let path = match &spec {
            SourceSpec::Hw(p) => Some(p.clone()),
            _ => cfg.hw.clone(),
        };
        let (model, model_text, model_name) = HwModel::load_or_default(path.as_deref())?;
        Ok(MaskPlan {
            spec,
            model,
            model_text,
            model_name,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hw::KeepP;
    use crate::mask::Ideal;
    use crate::nn::{Dropout, MlpSpec};

    fn net() -> Mlp {
        let mut m = Mlp::new(&MlpSpec::ddpg_actor(32, &[16, 16], 2), 3).unwrap();
        m.set_dropout(Some(Dropout::new(KeepP::new(0.8).unwrap(), &[0]).unwrap()))
            .unwrap();
        m
    }

    fn masks_of(cfg: &TrainConfig, steps_per_episode: usize, episodes: usize) -> Vec<Vec<MaskVec>> {
        let model = HwModel::default_model();
        let n = net();
        let src: Box<dyn MaskSource> = Box::new(Ideal::new(KeepP::new(0.8).unwrap(), 9).unwrap());
        let mut a = Acting::new(cfg, &model, &n, Some(src), None, 0).unwrap();
        let obs = vec![0.5; 32];
        let mut out = vec![0.0; 2];
        (0..episodes)
            .map(|_| {
                a.begin_episode();
                (0..steps_per_episode)
                    .map(|_| {
                        a.act(&n, &obs, &mut out).unwrap();
                        a.last_mask().to_bitvec()
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn fresh_masks_per_step_or_one_per_episode() {
        // 32 mask bits at p = 0.8: two independent masks coincide with probability
        // (0.8² + 0.2²)^32 ≈ 4e-6, so "differ" checks fail only on a real bug (seed 9 fixed).
        let mut cfg = TrainConfig::default();
        let per_step = masks_of(&cfg, 3, 2);
        assert_ne!(per_step[0][0], per_step[0][1]);
        assert_ne!(per_step[0][1], per_step[0][2]);
        cfg.per_episode_masks = true;
        let per_ep = masks_of(&cfg, 3, 2);
        for ep in &per_ep {
            assert!(ep.iter().all(|m| *m == ep[0]), "one mask per episode");
        }
        assert_ne!(per_ep[0][0], per_ep[1][0], "a new episode draws a new mask");
    }

    #[test]
    fn fixed_host_acts_like_the_float_network_within_quantization_error() {
        let model = HwModel::default_model();
        let n = net();
        let mut cfg = TrainConfig::default();
        let mut outs = Vec::new();
        let observations: Vec<Vec<f64>> = (0..20)
            .map(|k| {
                (0..32)
                    .map(|i| ((i * 7 + k * 3) % 11) as f64 / 5.0 - 1.0)
                    .collect()
            })
            .collect();
        let mut cal = Calibration::new(32, 20);
        for o in &observations {
            cal.push(o);
        }
        for host in [HostKind::Float, HostKind::Fixed] {
            cfg.host = Some(host);
            let src: Box<dyn MaskSource> = Box::new(Ideal::new(KeepP::new(0.8).unwrap(), 4).unwrap());
            let mut a = Acting::new(&cfg, &model, &n, Some(src), Some(cal.clone()), 0).unwrap();
            let mut o = Vec::new();
            for obs in &observations {
                let mut out = vec![0.0; 2];
                a.act(&n, obs, &mut out).unwrap();
                o.extend(out);
            }
            let l = a.ledger();
            if host == HostKind::Fixed {
                assert!(
                    l.energy_j() > 0.0 && l.time_s() > 0.0,
                    "the fixed host accounts its forwards"
                );
            } else {
                assert_eq!(l.energy_j(), 0.0, "the float path with ideal masks costs nothing");
            }
            outs.push(o);
        }
        // Same masks (same seed), so the outputs differ only by the fixed-point error; the
        // default host's 16-bit words in `auto` formats, calibrated on these observations,
        // make that a few LSB of its formats (about 1e-3).
        let err = outs[0]
            .iter()
            .zip(&outs[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 0.02, "fixed vs float max difference {err}");
        assert!(
            outs[0].iter().any(|v| v.abs() > 1e-3),
            "the outputs are not all ~0"
        );
    }
}
