//! TRPO (Schulman et al. 2015) as rllab implements it, with a Gaussian MLP policy whose mean
//! network may use dropout.
//!
//! Policy: `a ~ N(μ_θ(o; m), diag σ²)` with μ an MLP (tanh hidden layers, Glorot init,
//! linear output) and a state-independent `log σ` vector (init `log init_std`). `m` is the
//! dropout mask of the sampled step: it is **stored** (bit-packed, the layout of
//! [`crate::nn::dropout`]) and reused for every later evaluation of that step — the
//! log-likelihoods, the surrogate, the KL and the Fisher-vector products — so the policy is a
//! deterministic function of θ on the batch and KL(θ_old, θ_old) = 0 exactly.
//!
//! Update on a batch of N steps with advantages A (centred and scaled to unit variance):
//! * surrogate `L(θ) = −mean exp(log π_θ(a|o) − log π_old(a|o))·A`, gradient g at θ_old;
//! * `F v` = Hessian of the mean KL at θ_old, exactly: for the mean `Jᵀ diag(1/σ²) J v / N`
//!   (one Jacobian-vector and one vector-Jacobian product of the mean network), for `log σ`
//!   `2 v`; plus damping `reg_coeff·v`;
//! * conjugate gradient (`cg_iters`) for `s ≈ F⁻¹ g`; if `sᵀFs ≤ 0` or anything is not
//!   finite the step is skipped (the parameters stay);
//! * full step `s·√(2δ / sᵀFs)`; backtracking by `backtrack_ratio` up to `max_backtracks`
//!   times, accepting the first candidate whose loss is below the old loss and whose mean KL
//!   is ≤ δ; if none, the old parameters are restored.

use crate::error::{Error, Result};
use crate::mask::MaskVec;
use crate::nn::{Dropout, Masks, Mlp, MlpSpec, Tape};
use crate::rl::checkpoint::{Reader, Writer};

const LOG_2PI: f64 = 1.8378770664093453;

/// TRPO's hyper-parameters; defaults are rllab's (docs/design.md §7).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrpoParams {
    /// Mean-network hidden widths. Default [32, 32].
    pub hidden_sizes: Vec<usize>,
    /// Environment steps per iteration (whole paths, at least this many). Default 5000.
    pub batch_size: usize,
    /// Discount γ. Default 0.99.
    pub discount: f64,
    /// GAE λ. Default 1 (rllab); 0.97 is the usual alternative.
    pub gae_lambda: f64,
    /// Maximum mean KL δ of an accepted step. Default 0.01.
    pub step_size: f64,
    /// Conjugate-gradient iterations. Default 10.
    pub cg_iters: usize,
    /// Damping added to the Fisher-vector product. Default 1e-5.
    pub reg_coeff: f64,
    /// Step shrink factor of the line search. Default 0.8.
    pub backtrack_ratio: f64,
    /// Line-search steps. Default 15.
    pub max_backtracks: usize,
    /// Initial standard deviation of the policy (dimensionless, action units). Default 1.
    pub init_std: f64,
    /// Centre and scale advantages. Default true.
    pub center_adv: bool,
}

impl Default for TrpoParams {
    fn default() -> Self {
        TrpoParams {
            hidden_sizes: vec![32, 32],
            batch_size: 5000,
            discount: 0.99,
            gae_lambda: 1.0,
            step_size: 0.01,
            cg_iters: 10,
            reg_coeff: 1e-5,
            backtrack_ratio: 0.8,
            max_backtracks: 15,
            init_std: 1.0,
            center_adv: true,
        }
    }
}

impl TrpoParams {
    /// Check ranges; errors name the field as `trpo.<field>`.
    pub fn validate(&self) -> Result<()> {
        let f = |name: &str, v: f64, ok: bool, range: &str| -> Result<()> {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(Error::out_of_range(&format!("trpo.{name}"), v, range))
            }
        };
        if self.hidden_sizes.is_empty()
            || self.hidden_sizes.len() > 8
            || self.hidden_sizes.iter().any(|&u| u == 0 || u > 4096)
        {
            return Err(Error::out_of_range(
                "trpo.hidden_sizes",
                format!("{:?}", self.hidden_sizes),
                "1 to 8 layers of 1 to 4096 units",
            ));
        }
        if self.batch_size == 0 || self.batch_size > 100_000_000 {
            return Err(Error::out_of_range(
                "trpo.batch_size",
                self.batch_size,
                "[1, 1e8]",
            ));
        }
        if self.cg_iters == 0 || self.cg_iters > 1000 {
            return Err(Error::out_of_range("trpo.cg_iters", self.cg_iters, "[1, 1000]"));
        }
        if self.max_backtracks > 1000 {
            return Err(Error::out_of_range(
                "trpo.max_backtracks",
                self.max_backtracks,
                "[0, 1000]",
            ));
        }
        f(
            "discount",
            self.discount,
            (0.0..=1.0).contains(&self.discount),
            "[0, 1]",
        )?;
        f(
            "gae_lambda",
            self.gae_lambda,
            (0.0..=1.0).contains(&self.gae_lambda),
            "[0, 1]",
        )?;
        f("step_size", self.step_size, self.step_size > 0.0, "> 0")?;
        f("reg_coeff", self.reg_coeff, self.reg_coeff >= 0.0, ">= 0")?;
        f(
            "backtrack_ratio",
            self.backtrack_ratio,
            self.backtrack_ratio > 0.0 && self.backtrack_ratio < 1.0,
            "(0, 1)",
        )?;
        f("init_std", self.init_std, self.init_std > 0.0, "> 0")
    }
}

/// The Gaussian MLP policy.
#[derive(Debug, Clone)]
pub struct GaussianPolicy {
    pub mean: Mlp,
    pub log_std: Vec<f64>,
}

impl GaussianPolicy {
    /// A policy for `obs_dim` → `act_dim`, initialised from `seed`.
    pub fn new(
        p: &TrpoParams,
        obs_dim: usize,
        act_dim: usize,
        dropout: Option<Dropout>,
        seed: u64,
    ) -> Result<Self> {
        let mut mean = Mlp::new(&MlpSpec::trpo_mean(obs_dim, &p.hidden_sizes, act_dim), seed)?;
        mean.set_dropout(dropout)?;
        Ok(GaussianPolicy {
            mean,
            log_std: vec![p.init_std.ln(); act_dim],
        })
    }

    /// Number of parameters (mean network and log σ).
    pub fn n_params(&self) -> usize {
        self.mean.n_params() + self.log_std.len()
    }

    /// Flat parameters: mean network, then log σ.
    pub fn flat(&self) -> Vec<f64> {
        let mut v = self.mean.params().to_vec();
        v.extend_from_slice(&self.log_std);
        v
    }

    /// Set the flat parameters.
    pub fn set_flat(&mut self, v: &[f64]) -> Result<()> {
        let n = self.mean.n_params();
        if v.len() != self.n_params() {
            return Err(Error::bad_input(format!(
                "GaussianPolicy::set_flat: {} values; {} parameters",
                v.len(),
                self.n_params()
            )));
        }
        self.mean.set_params(&v[..n])?;
        self.log_std.copy_from_slice(&v[n..]);
        Ok(())
    }

    /// Entropy of the action distribution, nats.
    pub fn entropy(&self) -> f64 {
        self.log_std.iter().map(|l| l + 0.5 * (LOG_2PI + 1.0)).sum()
    }
}

/// One iteration's samples, row-major over the N steps.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    pub obs: Vec<f64>,
    /// Sampled actions (before any clipping to the environment's bounds).
    pub actions: Vec<f64>,
    /// Stored dropout masks, N × bits per sample (empty without dropout).
    pub masks: MaskVec,
    pub advantages: Vec<f64>,
}

impl Samples {
    /// Steps held.
    pub fn len(&self) -> usize {
        self.advantages.len()
    }

    /// Whether no step is held.
    pub fn is_empty(&self) -> bool {
        self.advantages.is_empty()
    }
}

/// What an update did (rllab's columns).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UpdateStats {
    pub loss_before: f64,
    pub loss_after: f64,
    pub mean_kl_before: f64,
    pub mean_kl: f64,
    /// Whether the line search accepted a step.
    pub accepted: bool,
    /// Backtracking steps tried (1 = the full step).
    pub backtracks: usize,
    /// sᵀFs of the CG direction (≤ 0 or NaN → step skipped).
    pub shs: f64,
}

/// The TRPO learner.
#[derive(Debug, Clone)]
pub struct Trpo {
    pub params: TrpoParams,
    pub policy: GaussianPolicy,
    tape: Tape,
}

impl Trpo {
    /// A learner; the policy is initialised from `seed`.
    pub fn new(
        params: TrpoParams,
        obs_dim: usize,
        act_dim: usize,
        dropout: Option<Dropout>,
        seed: u64,
    ) -> Result<Trpo> {
        params.validate()?;
        let policy = GaussianPolicy::new(&params, obs_dim, act_dim, dropout, seed)?;
        Ok(Trpo {
            params,
            policy,
            tape: Tape::new(),
        })
    }

    fn masks<'a>(&self, s: &'a Samples) -> Masks<'a> {
        if self.policy.mean.dropout().is_some() {
            Masks::Given(&s.masks[..])
        } else {
            Masks::Off
        }
    }

    /// Log-likelihood of every stored action under the current parameters and stored masks;
    /// also leaves the forward pass on the tape.
    fn log_likelihoods(&mut self, s: &Samples, out: &mut Vec<f64>) -> Result<()> {
        let n = s.len();
        let ad = self.policy.log_std.len();
        let masks = self.masks(s);
        self.policy.mean.forward(&s.obs, &[], n, masks, &mut self.tape)?;
        let mu = self.tape.output();
        let ls = &self.policy.log_std;
        let norm: f64 = ls.iter().sum::<f64>() + 0.5 * ad as f64 * LOG_2PI;
        out.clear();
        for i in 0..n {
            let mut q = 0.0;
            for d in 0..ad {
                let z = (s.actions[i * ad + d] - mu[i * ad + d]) * (-ls[d]).exp();
                q += z * z;
            }
            out.push(-0.5 * q - norm);
        }
        Ok(())
    }

    /// Mean KL(old ‖ current) given the old means and log σ.
    fn mean_kl(&self, old_mu: &[f64], old_ls: &[f64], n: usize) -> f64 {
        let ad = old_ls.len();
        let mu = self.tape.output();
        let ls = &self.policy.log_std;
        let mut kl = 0.0;
        for i in 0..n {
            for d in 0..ad {
                let dm = old_mu[i * ad + d] - mu[i * ad + d];
                let vn = (2.0 * ls[d]).exp();
                kl += ls[d] - old_ls[d] + ((2.0 * old_ls[d]).exp() + dm * dm) / (2.0 * vn) - 0.5;
            }
        }
        kl / n as f64
    }

    /// One TRPO update on `s` (see the module docs).
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0)` is true for NaN: the guards rely on it.
    pub fn update(&mut self, s: &Samples) -> Result<UpdateStats> {
        let n = s.len();
        if n == 0 {
            return Err(Error::bad_input("TRPO update on an empty batch"));
        }
        let ad = self.policy.log_std.len();
        let nm = self.policy.mean.n_params();
        let delta = self.params.step_size;
        let mut logp_old = Vec::new();
        self.log_likelihoods(s, &mut logp_old)?;
        let old_mu = self.tape.output().to_vec();
        let old_ls = self.policy.log_std.clone();
        let old_flat = self.policy.flat();
        let inv_n = 1.0 / n as f64;
        let loss_before = -s.advantages.iter().sum::<f64>() * inv_n;
        // Gradient of the surrogate at θ_old (ratio = 1).
        let mut d_mu = vec![0.0; n * ad];
        let mut g = vec![0.0; nm + ad];
        let inv_var: Vec<f64> = old_ls.iter().map(|l| (-2.0 * l).exp()).collect();
        for i in 0..n {
            let a = s.advantages[i];
            for d in 0..ad {
                let diff = s.actions[i * ad + d] - old_mu[i * ad + d];
                d_mu[i * ad + d] = -inv_n * a * diff * inv_var[d];
                g[nm + d] += -inv_n * a * (diff * diff * inv_var[d] - 1.0);
            }
        }
        self.policy
            .mean
            .backward(&mut self.tape, &d_mu, Some(&mut g[..nm]), false)?;
        // Measured, not assumed: with the stored masks this is exactly 0.
        let mean_kl_before = self.mean_kl(&old_mu, &old_ls, n);
        let mut stats = UpdateStats {
            loss_before,
            loss_after: loss_before,
            mean_kl_before,
            ..Default::default()
        };
        if !g.iter().all(|v| v.is_finite()) {
            return Err(Error::internal("diverged: TRPO surrogate gradient is not finite"));
        }
        // Fisher-vector product at θ_old (the tape holds the θ_old forward pass).
        let reg = self.params.reg_coeff;
        let mut jv = vec![0.0; n * ad];
        let mut fvp = |this: &mut Trpo, v: &[f64], out: &mut [f64]| -> Result<()> {
            this.policy.mean.jvp(&mut this.tape, &v[..nm], &mut jv)?;
            for i in 0..n {
                for d in 0..ad {
                    jv[i * ad + d] *= inv_var[d] * inv_n;
                }
            }
            out.fill(0.0);
            this.policy
                .mean
                .backward(&mut this.tape, &jv, Some(&mut out[..nm]), false)?;
            for d in 0..ad {
                out[nm + d] = 2.0 * v[nm + d];
            }
            for (o, &x) in out.iter_mut().zip(v) {
                *o += reg * x;
            }
            Ok(())
        };
        // Conjugate gradient for F s = g.
        let np = nm + ad;
        let mut x = vec![0.0; np];
        let mut r = g.clone();
        let mut p = g.clone();
        let mut fp = vec![0.0; np];
        let mut rr = dot(&r, &r);
        for _ in 0..self.params.cg_iters {
            // Written so that a NaN residual also stops the iteration.
            if !(rr > 1e-10) {
                break;
            }
            fvp(self, &p, &mut fp)?;
            let alpha = rr / dot(&p, &fp);
            for i in 0..np {
                x[i] += alpha * p[i];
                r[i] -= alpha * fp[i];
            }
            let rr_new = dot(&r, &r);
            let beta = rr_new / rr;
            rr = rr_new;
            for i in 0..np {
                p[i] = r[i] + beta * p[i];
            }
        }
        fvp(self, &x, &mut fp)?;
        let shs = dot(&x, &fp);
        stats.shs = shs;
        if !(shs > 0.0) || !shs.is_finite() || !x.iter().all(|v| v.is_finite()) {
            // Guard: no curvature along the direction (or NaN); keep θ_old.
            return Ok(stats);
        }
        let scale = (2.0 * delta / shs).sqrt();
        let mut cand = vec![0.0; np];
        let mut logp = Vec::new();
        let mut ratio = 1.0;
        for k in 0..=self.params.max_backtracks {
            for i in 0..np {
                cand[i] = old_flat[i] - ratio * scale * x[i];
            }
            self.policy.set_flat(&cand)?;
            self.log_likelihoods(s, &mut logp)?;
            let loss = -(0..n)
                .map(|i| (logp[i] - logp_old[i]).exp() * s.advantages[i])
                .sum::<f64>()
                * inv_n;
            let kl = self.mean_kl(&old_mu, &old_ls, n);
            stats.backtracks = k + 1;
            if loss.is_finite() && kl.is_finite() && loss < loss_before && kl <= delta {
                stats.accepted = true;
                stats.loss_after = loss;
                stats.mean_kl = kl;
                return Ok(stats);
            }
            ratio *= self.params.backtrack_ratio;
        }
        self.policy.set_flat(&old_flat)?;
        Ok(stats)
    }

    /// Write the policy to a checkpoint.
    pub fn save(&self, w: &mut Writer) {
        w.f64s(&self.policy.flat());
    }

    /// Restore what [`Trpo::save`] wrote.
    pub fn load(&mut self, r: &mut Reader) -> Result<()> {
        let v = r.f64s(self.policy.n_params())?;
        self.policy.set_flat(&v)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Generalised advantage estimation over one path: `values` has the path's length plus one
/// (the bootstrap value after the last step: 0 for a terminal end). Writes advantages and
/// bootstrapped discounted returns.
pub fn gae(rewards: &[f64], values: &[f64], gamma: f64, lambda: f64, adv: &mut Vec<f64>, ret: &mut Vec<f64>) {
    let t = rewards.len();
    debug_assert_eq!(values.len(), t + 1);
    let start_a = adv.len();
    let start_r = ret.len();
    adv.resize(start_a + t, 0.0);
    ret.resize(start_r + t, 0.0);
    let mut a = 0.0;
    let mut r = values[t];
    for i in (0..t).rev() {
        let delta = rewards[i] + gamma * values[i + 1] - values[i];
        a = delta + gamma * lambda * a;
        r = rewards[i] + gamma * r;
        adv[start_a + i] = a;
        ret[start_r + i] = r;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hw::KeepP;
    use crate::mask::{Ideal, MaskSource};
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn batch(t: &Trpo, dropout: bool, seed: u64) -> Samples {
        // A contextual bandit: advantage = −(a − 0.5)², actions from the current policy.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let bits = t.policy.mean.mask_bits_per_sample();
        let n = 2000;
        let mut s = Samples::default();
        let mut src = Ideal::new(KeepP::new(0.8).unwrap(), seed).unwrap();
        let mut tape = Tape::new();
        for _ in 0..n {
            let o: f64 = rng.sample(StandardNormal);
            s.obs.push(o);
            let mut m = MaskVec::repeat(false, bits);
            let masks = if dropout {
                src.fill(&mut m).unwrap();
                Masks::Given(&m[..])
            } else {
                Masks::Off
            };
            t.policy.mean.forward(&[o], &[], 1, masks, &mut tape).unwrap();
            let e: f64 = rng.sample(StandardNormal);
            let a = tape.output()[0] + t.policy.log_std[0].exp() * e;
            s.actions.push(a);
            s.masks.extend_from_bitslice(&m);
            s.advantages.push(-(a - 0.5) * (a - 0.5));
        }
        let m = s.advantages.iter().sum::<f64>() / n as f64;
        let sd = (s.advantages.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / n as f64).sqrt();
        for a in &mut s.advantages {
            *a = (*a - m) / (sd + 1e-8);
        }
        s
    }

    #[test]
    fn accepted_steps_improve_the_surrogate_within_the_kl_bound() {
        for dropout in [false, true] {
            let d = if dropout {
                Some(Dropout::new(KeepP::new(0.8).unwrap(), &[1]).unwrap())
            } else {
                None
            };
            let mut t = Trpo::new(
                TrpoParams {
                    hidden_sizes: vec![8, 8],
                    ..Default::default()
                },
                1,
                1,
                d,
                3,
            )
            .unwrap();
            let mut accepted = 0;
            for it in 0..10 {
                let s = batch(&t, dropout, 100 + it);
                let st = t.update(&s).unwrap();
                assert!(
                    st.shs > 0.0,
                    "positive curvature with stored masks, got {}",
                    st.shs
                );
                if st.accepted {
                    accepted += 1;
                    assert!(
                        st.mean_kl <= 0.01 + 1e-12 && st.loss_after < st.loss_before,
                        "{st:?}"
                    );
                }
            }
            assert!(
                accepted >= 8,
                "dropout {dropout}: only {accepted} of 10 steps accepted"
            );
        }
    }

    #[test]
    fn fisher_vector_product_matches_finite_difference_of_kl_gradient() {
        // The KL Hessian at θ_old along v equals F v: check vᵀFv against the second
        // difference of the mean KL, (KL(θ+εv) + KL(θ−εv))/ε² (KL(θ) = 0, gradient 0).
        let d = Some(Dropout::new(KeepP::new(0.8).unwrap(), &[0, 1]).unwrap());
        let mut t = Trpo::new(
            TrpoParams {
                hidden_sizes: vec![6, 5],
                reg_coeff: 0.0,
                ..Default::default()
            },
            1,
            1,
            d,
            9,
        )
        .unwrap();
        let s = batch(&t, true, 4);
        let n = s.len();
        let mut lp = Vec::new();
        t.log_likelihoods(&s, &mut lp).unwrap();
        let old_mu = t.tape.output().to_vec();
        let old_ls = t.policy.log_std.clone();
        let theta = t.policy.flat();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let v: Vec<f64> = (0..theta.len())
            .map(|_| rng.sample::<f64, _>(StandardNormal))
            .collect();
        let eps = 1e-4;
        let mut kl2 = 0.0;
        for sgn in [1.0, -1.0] {
            let c: Vec<f64> = theta.iter().zip(&v).map(|(a, b)| a + sgn * eps * b).collect();
            t.policy.set_flat(&c).unwrap();
            t.log_likelihoods(&s, &mut lp).unwrap();
            kl2 += t.mean_kl(&old_mu, &old_ls, n);
        }
        let fd = kl2 / (eps * eps);
        t.policy.set_flat(&theta).unwrap();
        t.log_likelihoods(&s, &mut lp).unwrap();
        assert_eq!(
            t.mean_kl(&old_mu, &old_ls, n),
            0.0,
            "KL at the old parameters with stored masks"
        );
        // F v via the same code path as update().
        let nm = t.policy.mean.n_params();
        let mut jv = vec![0.0; n];
        t.policy.mean.jvp(&mut t.tape, &v[..nm], &mut jv).unwrap();
        let inv_var = (-2.0 * old_ls[0]).exp();
        let vfv = jv.iter().map(|x| x * x * inv_var).sum::<f64>() / n as f64 + 2.0 * v[nm] * v[nm];
        assert!(
            (vfv - fd).abs() < 1e-3 * vfv.abs().max(1.0),
            "vᵀFv {vfv} vs finite difference {fd}"
        );
    }

    #[test]
    fn gae_with_lambda_one_is_return_minus_value() {
        let (mut a, mut r) = (Vec::new(), Vec::new());
        gae(
            &[1.0, 2.0, 3.0],
            &[0.5, 0.25, 0.125, 4.0],
            0.9,
            1.0,
            &mut a,
            &mut r,
        );
        let r2 = 3.0 + 0.9 * 4.0;
        let r1 = 2.0 + 0.9 * r2;
        let r0 = 1.0 + 0.9 * r1;
        for (x, y) in r.iter().zip([r0, r1, r2]) {
            assert!((x - y).abs() < 1e-12);
        }
        for (x, y) in a.iter().zip([r0 - 0.5, r1 - 0.25, r2 - 0.125]) {
            assert!((x - y).abs() < 1e-12);
        }
    }
}

#[cfg(test)]
mod guard_tests {
    use super::*;

    #[test]
    fn zero_curvature_or_no_improvement_restores_the_parameters() {
        // 1. All-zero advantages: the gradient is 0, CG returns 0, sᵀFs = 0, so the guard
        //    skips the step and θ stays.
        // 2. δ = 1e6 with no backtracking: the single (enormous) candidate step overshoots and
        //    does not lower the surrogate, so the line search rejects it and θ is restored.
        let mut t = Trpo::new(
            TrpoParams {
                hidden_sizes: vec![4],
                ..Default::default()
            },
            1,
            1,
            None,
            2,
        )
        .unwrap();
        let before = t.policy.flat();
        let s = Samples {
            obs: vec![0.1, 0.2, 0.3],
            actions: vec![0.0, 1.0, -1.0],
            masks: MaskVec::new(),
            advantages: vec![0.0; 3],
        };
        let st = t.update(&s).unwrap();
        assert!(!st.accepted && st.shs == 0.0, "{st:?}");
        assert_eq!(t.policy.flat(), before);
        let mut t = Trpo::new(
            TrpoParams {
                hidden_sizes: vec![4],
                step_size: 1e6,
                max_backtracks: 0,
                ..Default::default()
            },
            1,
            1,
            None,
            2,
        )
        .unwrap();
        let s = Samples {
            obs: vec![0.1, 0.2, 0.3],
            actions: vec![0.0, 1.0, -1.0],
            masks: MaskVec::new(),
            advantages: vec![1.0, -1.0, 0.5],
        };
        let st = t.update(&s).unwrap();
        if st.accepted {
            assert!(st.loss_after < st.loss_before);
        } else {
            assert_eq!(t.policy.flat(), before, "a rejected step restores θ");
        }
        assert!(!st.accepted, "a step of KL up to 1e6 overshoots: {st:?}");
    }
}
