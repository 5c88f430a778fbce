//! rllab's `LinearFeatureBaseline`: a ridge regression of discounted returns on hand-made
//! features of the observation and the time step.
//!
//! Features of step t of a path with observation o (o clipped to ±10 element-wise),
//! `a = t/100`: `[o, o², a, a², a³, 1]`, so `2·obs_dim + 4` values. Fitting solves
//! `(FᵀF + c·I) w = Fᵀ R` with c = 1e-5; when that gives a non-finite w (an ill-conditioned
//! F), c is multiplied by 10, up to five times, as rllab does. An unfitted baseline predicts 0.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// The baseline (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearFeatureBaseline {
    obs_dim: usize,
    /// Ridge coefficient c. Default 1e-5.
    pub reg_coeff: f64,
    coeffs: Option<Vec<f64>>,
}

impl LinearFeatureBaseline {
    /// An unfitted baseline for observations of `obs_dim` values.
    pub fn new(obs_dim: usize) -> LinearFeatureBaseline {
        LinearFeatureBaseline {
            obs_dim,
            reg_coeff: 1e-5,
            coeffs: None,
        }
    }

    /// Number of features per step.
    pub fn n_features(&self) -> usize {
        2 * self.obs_dim + 4
    }

    fn features(&self, obs: &[f64], t: usize, out: &mut [f64]) {
        let od = self.obs_dim;
        for i in 0..od {
            let o = obs[i].clamp(-10.0, 10.0);
            out[i] = o;
            out[od + i] = o * o;
        }
        let a = t as f64 / 100.0;
        out[2 * od] = a;
        out[2 * od + 1] = a * a;
        out[2 * od + 2] = a * a * a;
        out[2 * od + 3] = 1.0;
    }

    /// Predicted value of each observation of one path (`obs` is len × obs_dim, row t is
    /// time step `t0 + t`).
    pub fn predict(&self, obs: &[f64], t0: usize, out: &mut Vec<f64>) {
        out.clear();
        let n = obs.len() / self.obs_dim.max(1);
        let Some(w) = &self.coeffs else {
            out.resize(n, 0.0);
            return;
        };
        let mut f = vec![0.0; self.n_features()];
        for t in 0..n {
            self.features(&obs[t * self.obs_dim..(t + 1) * self.obs_dim], t0 + t, &mut f);
            out.push(f.iter().zip(w).map(|(a, b)| a * b).sum());
        }
    }

    /// Fit to paths: each item is (observations len × obs_dim, returns len).
    pub fn fit<'a>(&mut self, paths: impl Iterator<Item = (&'a [f64], &'a [f64])>) -> Result<()> {
        let nf = self.n_features();
        let mut ftf = DMatrix::<f64>::zeros(nf, nf);
        let mut ftr = DVector::<f64>::zeros(nf);
        let mut f = vec![0.0; nf];
        for (obs, ret) in paths {
            for (t, &r) in ret.iter().enumerate() {
                self.features(&obs[t * self.obs_dim..(t + 1) * self.obs_dim], t, &mut f);
                for i in 0..nf {
                    ftr[i] += f[i] * r;
                    for j in 0..nf {
                        ftf[(i, j)] += f[i] * f[j];
                    }
                }
            }
        }
        let mut c = self.reg_coeff;
        for _ in 0..5 {
            let mut a = ftf.clone();
            for i in 0..nf {
                a[(i, i)] += c;
            }
            if let Some(sol) = a.lu().solve(&ftr)
                && sol.iter().all(|v| v.is_finite())
            {
                self.coeffs = Some(sol.iter().copied().collect());
                return Ok(());
            }
            c *= 10.0;
        }
        Err(Error::internal(
            "LinearFeatureBaseline: the ridge regression has no finite solution",
        ))
    }

    /// The fitted coefficients (None before the first fit).
    pub fn coeffs(&self) -> Option<&[f64]> {
        self.coeffs.as_deref()
    }

    /// Restore coefficients (from a checkpoint); the length must be [`Self::n_features`].
    pub fn set_coeffs(&mut self, c: Option<Vec<f64>>) -> Result<()> {
        if let Some(v) = &c
            && v.len() != self.n_features()
        {
            return Err(Error::bad_input(format!(
                "baseline: {} coefficients given; {} features",
                v.len(),
                self.n_features()
            )));
        }
        self.coeffs = c;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_function_in_its_feature_span() {
        // R = 2·o − 0.5·o² + 3·a + 1 (a = t/100) lies in the span; the fit must reproduce it.
        let obs: Vec<f64> = (0..300).map(|t| ((t * 37 % 101) as f64 / 50.0) - 1.0).collect();
        let ret: Vec<f64> = obs
            .iter()
            .enumerate()
            .map(|(t, &o)| 2.0 * o - 0.5 * o * o + 3.0 * t as f64 / 100.0 + 1.0)
            .collect();
        let mut b = LinearFeatureBaseline::new(1);
        let mut p = Vec::new();
        b.predict(&obs, 0, &mut p);
        assert!(p.iter().all(|&v| v == 0.0), "unfitted predicts 0");
        b.fit(std::iter::once((&obs[..], &ret[..]))).unwrap();
        b.predict(&obs, 0, &mut p);
        for (x, y) in p.iter().zip(&ret) {
            assert!((x - y).abs() < 1e-4, "{x} vs {y}");
        }
    }
}
