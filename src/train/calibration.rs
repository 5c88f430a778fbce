//! The calibration set of a fixed-point host in `auto` mode during training: the most recent
//! observations the acting path saw (a ring of `host.fixed_point.calibration_samples`), from
//! which every requantization chooses the layers' formats ([`crate::host::formats`]).
//!
//! Before the first epoch nothing has been seen, so the set starts from a calibration rollout:
//! that many steps of uniformly random actions from seeded resets. Random actions, not the
//! initial actor's (whose outputs are near 0), because exploration noise moves the first
//! epoch's states about as much; the set is replaced by real acting observations from then on.
//! The ring is part of the checkpoint, so a resumed run chooses the same formats.

use crate::env::Env;
use crate::error::Result;
use crate::rl::checkpoint::{Reader, Writer};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A ring of the last `capacity` observations of width `dim`.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    dim: usize,
    capacity: usize,
    buf: Vec<f64>,
    /// Next slot to overwrite once the ring is full.
    next: usize,
}

impl Calibration {
    /// An empty ring.
    pub fn new(dim: usize, capacity: usize) -> Calibration {
        Calibration {
            dim,
            capacity,
            buf: Vec::with_capacity(dim * capacity),
            next: 0,
        }
    }

    /// Width of an observation.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Observations the ring holds when full.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Observations held.
    pub fn len(&self) -> usize {
        self.buf.len() / self.dim.max(1)
    }

    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// Add one observation (the oldest leaves a full ring).
    pub fn push(&mut self, obs: &[f64]) {
        debug_assert_eq!(obs.len(), self.dim);
        if self.len() < self.capacity {
            self.buf.extend_from_slice(obs);
        } else {
            let o = self.next * self.dim;
            self.buf[o..o + self.dim].copy_from_slice(obs);
            self.next = (self.next + 1) % self.capacity;
        }
    }

    /// The observations back to back, in ring order (the choice of formats depends only on
    /// the set, not its order).
    pub fn observations(&self) -> &[f64] {
        &self.buf
    }

    /// Fill an empty ring with a calibration rollout on `env`: `capacity` steps of uniform
    /// random actions in the action bounds, the first reset seeded `seed`.
    pub fn fill_by_rollout(&mut self, env: &mut dyn Env, seed: u64) -> Result<()> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (lo, hi) = {
            let (l, h) = env.action_bounds();
            (l.to_vec(), h.to_vec())
        };
        let mut a = vec![0.0; lo.len()];
        let (mut obs, _) = env.reset(Some(seed));
        while self.len() < self.capacity {
            self.push(&obs);
            for ((v, l), h) in a.iter_mut().zip(&lo).zip(&hi) {
                *v = l + (h - l) * rng.random::<f64>();
            }
            let s = env.step(&a)?;
            obs = if s.terminated || s.truncated {
                env.reset(None).0
            } else {
                s.obs
            };
        }
        Ok(())
    }

    /// Append the ring to a checkpoint payload.
    pub fn save(&self, w: &mut Writer) {
        w.u64(self.dim as u64);
        w.u64(self.capacity as u64);
        w.u64(self.next as u64);
        w.f64s(&self.buf);
    }

    /// Read a ring saved by [`Calibration::save`] for observations of width `dim` and a
    /// ring of `capacity` (both must match the run's).
    pub fn load(r: &mut Reader, dim: usize, capacity: usize) -> Result<Calibration> {
        let (d, c, next) = (r.u64()?, r.u64()?, r.u64()?);
        if d != dim as u64 || c != capacity as u64 {
            return Err(r.error(&format!(
                "calibration set of {c} observations of width {d}; this run needs {capacity} of width {dim}"
            )));
        }
        let buf = r.f64s_any()?;
        if buf.len() > dim * capacity || !buf.len().is_multiple_of(dim.max(1)) {
            return Err(r.error(&format!(
                "calibration set holds {} values; at most {capacity} whole observations of width {dim} fit",
                buf.len()
            )));
        }
        if next >= capacity.max(1) as u64 || (buf.len() < dim * capacity && next != 0) {
            return Err(r.error(&format!("calibration ring position {next} out of range")));
        }
        Ok(Calibration {
            dim,
            capacity,
            buf,
            next: next as usize,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_keeps_the_last_observations_and_round_trips() {
        let mut c = Calibration::new(2, 3);
        for k in 0..5 {
            c.push(&[k as f64, -(k as f64)]);
        }
        assert_eq!(c.len(), 3);
        let mut held: Vec<f64> = c.observations().chunks(2).map(|o| o[0]).collect();
        held.sort_by(f64::total_cmp);
        assert_eq!(held, vec![2.0, 3.0, 4.0]);
        let mut w = Writer::new();
        c.save(&mut w);
        let dir = std::env::temp_dir().join(format!("psoc-cal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("c.bin");
        w.write_atomic(&p).unwrap();
        let mut r = Reader::open(&p).unwrap();
        assert_eq!(Calibration::load(&mut r, 2, 3).unwrap(), c);
        let mut r = Reader::open(&p).unwrap();
        assert!(Calibration::load(&mut r, 3, 3).is_err(), "width mismatch");
        std::fs::remove_dir_all(&dir).ok();
    }
}
