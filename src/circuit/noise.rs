//! The noise the circuit sees: a Gaussian waveform that psoc draws from its own seeded noise
//! model and ngspice plays back exactly — as a piecewise-linear voltage source (`PWL`, the
//! default) or through XSPICE's `filesource` reading the same points from a file — so that
//! the same seed gives the same circuit input, and the switch model can be shown the very same
//! samples.
//!
//! The waveform is white Gaussian noise of RMS σ held for `hold_s` between draws (a
//! zero-order hold, each change a linear ramp of `hold_s`/100): its one-sided noise bandwidth
//! is 1/(2·hold_s), as for ngspice's own `TRNOISE` with that step, and samples taken once per
//! hold are independent. Draws come
//! from [`crate::rng::NormalStream`], the stream the simulator's exact mode uses, seeded per
//! waveform from the characterisation's seed and the waveform's index
//! ([`crate::rng::seed::mix64`]).

use crate::rng::NormalStream;
use std::fmt::Write as _;

/// One noise waveform: `values_v[k]` is reached at `start_s + k·hold_s + lead_s + ramp_s`
/// (after a linear ramp from the previous value) and held until the next change; before the
/// first value the noise is 0.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldNoise {
    /// RMS of the draws, V.
    pub sigma_v: f64,
    /// Time each value is held, s; the noise bandwidth is 1/(2·hold_s).
    pub hold_s: f64,
    /// Time of the first hold interval's nominal start, s.
    pub start_s: f64,
    /// How far each value's change lies after its interval's nominal start, s (so that a
    /// sampler reading at the nominal boundaries reads the end of a hold, never an edge).
    pub lead_s: f64,
    /// Duration of the linear ramp of each change, s.
    pub ramp_s: f64,
    /// The held values, V.
    pub values_v: Vec<f64>,
}

impl HeldNoise {
    /// `samples` values of N(0, σ²) drawn from the stream seeded `seed`.
    pub fn draw(seed: u64, sigma_v: f64, hold_s: f64, start_s: f64, samples: usize) -> HeldNoise {
        let mut values_v = vec![0.0; samples];
        NormalStream::new(seed).fill(&mut values_v);
        for v in &mut values_v {
            *v *= sigma_v;
        }
        HeldNoise {
            sigma_v,
            hold_s,
            start_s,
            lead_s: hold_s / 20.0,
            ramp_s: hold_s / 100.0,
            values_v,
        }
    }

    /// The seed of waveform `index` of a characterisation seeded `seed`.
    pub fn seed_for(seed: u64, index: u64) -> u64 {
        crate::rng::seed::mix64(seed ^ crate::rng::seed::mix64(index.wrapping_add(0x5eed_c1c7)))
    }

    /// One-sided noise bandwidth of the held waveform, Hz: 1/(2·hold_s).
    pub fn bandwidth_hz(&self) -> f64 {
        0.5 / self.hold_s
    }

    /// The time at which a sampler reads value `k`: the end of its hold interval, s.
    pub fn sample_time_s(&self, k: usize) -> f64 {
        self.start_s + (k as f64 + 1.0) * self.hold_s
    }

    /// The time the waveform ends (the last sample is read), s.
    pub fn end_s(&self) -> f64 {
        self.sample_time_s(self.values_v.len().saturating_sub(1))
    }

    /// How long the waveform's last value is held, s: two hold intervals past the last
    /// sample, beyond the end of any bench that reads it ([`super::netlist::Bench::stop_s`]
    /// stops one interval after it).
    pub fn held_until_s(&self) -> f64 {
        self.end_s() + 2.0 * self.hold_s
    }

    /// The corners of the waveform, (time s, value V), from (0, 0): each change a ramp from
    /// the previous value at its start to the new one at its end, and a last corner that holds
    /// the last value until [`HeldNoise::held_until_s`]. Without it the source had no data
    /// after the last ramp: the last sample read whatever ngspice made of the time past its
    /// file (it differed with unrelated model files), and some transients gave up there.
    pub fn points(&self) -> Vec<(f64, f64)> {
        let mut pts = Vec::with_capacity(2 * self.values_v.len() + 2);
        pts.push((0.0, 0.0));
        let mut prev = 0.0;
        for (k, &v) in self.values_v.iter().enumerate() {
            let t = self.start_s + k as f64 * self.hold_s + self.lead_s;
            pts.push((t, prev));
            pts.push((t + self.ramp_s, v));
            prev = v;
        }
        if !self.values_v.is_empty() {
            pts.push((self.held_until_s(), prev));
        }
        pts
    }

    /// The file `filesource` plays (with `amplstep=false`: linear between lines), one
    /// `time value` line per corner of [`HeldNoise::points`], in full precision.
    pub fn filesource_text(&self) -> String {
        let mut s = String::with_capacity(48 * (2 * self.values_v.len() + 1));
        for (t, v) in self.points() {
            let _ = writeln!(s, "{t:e} {v:e}");
        }
        s
    }

    /// The same corners as the value list of a `PWL(…)` source, eight pairs to a netlist line
    /// (continuation lines start with `+`).
    pub fn pwl_text(&self) -> String {
        let mut s = String::from("PWL(");
        for (i, (t, v)) in self.points().into_iter().enumerate() {
            if i > 0 && i % 8 == 0 {
                s.push_str("\n+ ");
            } else if i > 0 {
                s.push(' ');
            }
            let _ = write!(s, "{t:e} {v:e}");
        }
        s.push(')');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Same seed, same waveform; its RMS is σ within sampling error: for n = 20000 draws the
    /// sample variance's relative standard error is √(2/n) = 1 %, so |s/σ − 1| < 3 % holds at
    /// about 4.6 standard errors of s (two-sided α ≈ 4e-6).
    #[test]
    fn a_seed_gives_one_waveform_of_the_stated_rms() {
        let a = HeldNoise::draw(7, 0.3, 1e-7, 1e-6, 20_000);
        let b = HeldNoise::draw(7, 0.3, 1e-7, 1e-6, 20_000);
        assert_eq!(a, b);
        let c = HeldNoise::draw(8, 0.3, 1e-7, 1e-6, 20_000);
        assert_ne!(a.values_v, c.values_v);
        let rms = (a.values_v.iter().map(|v| v * v).sum::<f64>() / 20_000.0).sqrt();
        assert!((rms / 0.3 - 1.0).abs() < 0.03, "{rms}");
        assert_eq!(a.bandwidth_hz(), 5e6);
        // A shorter waveform of the same seed is the longer one's beginning (what a short
        // re-run of a recorded point relies on).
        let short = HeldNoise::draw(7, 0.3, 1e-7, 1e-6, 333);
        assert_eq!(short.values_v[..], a.values_v[..333]);
        assert_ne!(HeldNoise::seed_for(1, 0), HeldNoise::seed_for(1, 1));
    }

    #[test]
    fn the_file_holds_each_value_over_its_interval_and_round_trips() {
        let n = HeldNoise::draw(3, 0.2, 1e-7, 4e-7, 5);
        let text = n.filesource_text();
        let lines: Vec<(f64, f64)> = text
            .lines()
            .map(|l| {
                let mut it = l.split_whitespace().map(|x| x.parse::<f64>().unwrap());
                (it.next().unwrap(), it.next().unwrap())
            })
            .collect();
        assert_eq!(lines.len(), 12);
        assert_eq!(lines[0], (0.0, 0.0));
        for k in 0..5 {
            let (t0, v0) = lines[2 * k + 1];
            let (t1, v1) = lines[2 * k + 2];
            assert_eq!(v1, n.values_v[k], "values are written exactly");
            assert_eq!(v0, if k == 0 { 0.0 } else { n.values_v[k - 1] });
            // The change lies inside interval k, well before the sample that reads it.
            assert!(t0 > 4e-7 + k as f64 * 1e-7 && t1 < n.sample_time_s(k) - 0.9e-7);
        }
        assert!((n.end_s() - 9e-7).abs() < 1e-18);
        // The last value is held past the last sample and past the end of the bench.
        assert_eq!(lines[11], (n.held_until_s(), n.values_v[4]));
        assert!(n.held_until_s() > n.end_s() + n.hold_s);
        let pwl = n.pwl_text();
        assert!(pwl.starts_with("PWL(0e0 0e0 ") && pwl.ends_with(')'));
        assert_eq!(
            pwl.matches("\n+ ").count(),
            1,
            "12 corners: one continuation line"
        );
        let nums: Vec<f64> = pwl
            .trim_start_matches("PWL(")
            .trim_end_matches(')')
            .split_whitespace()
            .filter(|w| *w != "+")
            .map(|w| w.parse().unwrap())
            .collect();
        let flat: Vec<f64> = n.points().iter().flat_map(|&(t, v)| [t, v]).collect();
        assert_eq!(nums, flat);
    }
}
