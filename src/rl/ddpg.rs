//! DDPG (Lillicrap et al. 2016) as rllab implements it, with dropout in the actor as an
//! auxiliary exploration mechanism.
//!
//! One update on a minibatch (rllab's `do_training`, in its order):
//! 1. targets `y = scale_reward·r + γ·(1 − terminal)·Q′(o′, μ′(o′))`, with the target actor
//!    μ′ run **without dropout** (inverted scaling keeps its expected activations);
//! 2. critic step: Adam on `mean (Q(o, a) − y)² + qf_weight_decay·Σ W²`;
//! 3. actor step: Adam on the surrogate `−mean Q(o, μ(o))` through the updated critic, where
//!    μ(o) uses a **fresh dropout mask per sample** (the critic never drops);
//! 4. soft target updates `θ′ ← τ·θ + (1 − τ)·θ′` of both networks.
//!
//! Actions live in [−1, 1] (the actor's tanh range); [`scale_action`] maps them to the
//! environment's bounds, as rllab's `normalize` wrapper does.

use crate::error::{Error, Result};
use crate::mask::MaskSource;
use crate::nn::{Adam, Dropout, Masks, Mlp, MlpSpec, Tape, clip_grad_norm};
use crate::rl::checkpoint::{Reader, Writer};
use crate::rl::ou::OuParams;
use crate::rl::replay::Batch;

/// DDPG's hyper-parameters; defaults are rllab's (docs/design.md §7).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DdpgParams {
    /// Actor hidden layer widths. Default [32, 32].
    pub policy_hidden_sizes: Vec<usize>,
    /// Critic hidden layer widths (the action joins at the second layer). Default [32, 32].
    pub qf_hidden_sizes: Vec<usize>,
    /// Minibatch size, transitions. Default 32.
    pub batch_size: usize,
    /// Environment steps per epoch. Default 1000.
    pub epoch_length: usize,
    /// Transitions in the pool before updates start. Default 10000.
    pub min_pool_size: usize,
    /// Capacity of the replay pool, transitions. Default 1000000.
    pub replay_pool_size: usize,
    /// Discount γ. Default 0.99.
    pub discount: f64,
    /// Soft target update rate τ. Default 0.001.
    pub soft_target_tau: f64,
    /// Critic Adam learning rate. Default 1e-3.
    pub qf_learning_rate: f64,
    /// Actor Adam learning rate. Default 1e-4.
    pub policy_learning_rate: f64,
    /// L2 coefficient on critic weights. Default 0.
    pub qf_weight_decay: f64,
    /// L2 coefficient on actor weights. Default 0.
    pub policy_weight_decay: f64,
    /// Updates per environment step once the pool is warm. Default 1.
    pub n_updates_per_sample: usize,
    /// Reward multiplier. Default 1.
    pub scale_reward: f64,
    /// Gradient-norm clip of both networks (0 = off). Default 0.
    pub grad_clip_norm: f64,
    /// Add OU noise to acting actions. Default true.
    pub ou_noise: bool,
    /// OU process parameters.
    pub ou: OuParams,
    /// Evaluation per epoch: whole noise-free, dropout-off paths until at least this many
    /// steps (0 = no evaluation). Default 10000.
    pub eval_samples: usize,
}

impl Default for DdpgParams {
    fn default() -> Self {
        DdpgParams {
            policy_hidden_sizes: vec![32, 32],
            qf_hidden_sizes: vec![32, 32],
            batch_size: 32,
            epoch_length: 1000,
            min_pool_size: 10_000,
            replay_pool_size: 1_000_000,
            discount: 0.99,
            soft_target_tau: 1e-3,
            qf_learning_rate: 1e-3,
            policy_learning_rate: 1e-4,
            qf_weight_decay: 0.0,
            policy_weight_decay: 0.0,
            n_updates_per_sample: 1,
            scale_reward: 1.0,
            grad_clip_norm: 0.0,
            ou_noise: true,
            ou: OuParams::default(),
            eval_samples: 10_000,
        }
    }
}

impl DdpgParams {
    /// Check ranges; errors name the field as `ddpg.<field>`.
    pub fn validate(&self) -> Result<()> {
        let pos = |f: &str, v: usize| -> Result<()> {
            if v == 0 {
                Err(Error::out_of_range(&format!("ddpg.{f}"), v, ">= 1"))
            } else {
                Ok(())
            }
        };
        pos("batch_size", self.batch_size)?;
        pos("epoch_length", self.epoch_length)?;
        pos("replay_pool_size", self.replay_pool_size)?;
        pos("n_updates_per_sample", self.n_updates_per_sample)?;
        for (f, v) in [
            ("policy_hidden_sizes", &self.policy_hidden_sizes),
            ("qf_hidden_sizes", &self.qf_hidden_sizes),
        ] {
            if v.is_empty() || v.len() > 8 || v.iter().any(|&u| u == 0 || u > 4096) {
                return Err(Error::out_of_range(
                    &format!("ddpg.{f}"),
                    format!("{v:?}"),
                    "1 to 8 layers of 1 to 4096 units",
                ));
            }
        }
        let unit = |f: &str, v: f64, lo_open: bool| -> Result<()> {
            let ok = v.is_finite() && v <= 1.0 && if lo_open { v > 0.0 } else { v >= 0.0 };
            if ok {
                Ok(())
            } else {
                Err(Error::out_of_range(
                    &format!("ddpg.{f}"),
                    v,
                    if lo_open { "(0, 1]" } else { "[0, 1]" },
                ))
            }
        };
        unit("discount", self.discount, false)?;
        unit("soft_target_tau", self.soft_target_tau, true)?;
        for (f, v) in [
            ("qf_learning_rate", self.qf_learning_rate),
            ("policy_learning_rate", self.policy_learning_rate),
            ("qf_weight_decay", self.qf_weight_decay),
            ("policy_weight_decay", self.policy_weight_decay),
            ("scale_reward", self.scale_reward),
            ("grad_clip_norm", self.grad_clip_norm),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::out_of_range(
                    &format!("ddpg.{f}"),
                    v,
                    "a finite number >= 0",
                ));
            }
        }
        if self.replay_pool_size > 1_000_000_000 {
            // Sampling indexes with 32-bit multiply-shift; memory runs out long before anyway.
            return Err(Error::out_of_range(
                "ddpg.replay_pool_size",
                self.replay_pool_size,
                "[1, 1e9]",
            ));
        }
        if self.min_pool_size > self.replay_pool_size {
            return Err(Error::out_of_range(
                "ddpg.min_pool_size",
                self.min_pool_size,
                &format!("<= ddpg.replay_pool_size ({})", self.replay_pool_size),
            ));
        }
        self.ou.validate("ddpg.ou")
    }
}

/// Map an action in [−1, 1] to the bounds `[low, high]` (identity for Hopper's ±1).
pub fn scale_action(a: &[f64], low: &[f64], high: &[f64], out: &mut [f64]) {
    for i in 0..a.len() {
        let (l, h) = (low[i], high[i]);
        out[i] = if l.is_finite() && h.is_finite() {
            l + (a[i] + 1.0) * 0.5 * (h - l)
        } else {
            a[i]
        };
    }
}

/// Statistics of the updates of one epoch (rllab's column meanings).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UpdateStats {
    pub n: usize,
    pub qf_loss_sum: f64,
    pub policy_surr_sum: f64,
    pub q_sum: f64,
    pub abs_q_sum: f64,
    pub y_sum: f64,
    pub abs_y_sum: f64,
    pub abs_qy_diff_sum: f64,
    /// Number of minibatch samples behind the q/y sums.
    pub samples: usize,
}

/// The DDPG learner: actor, critic, their targets and optimisers.
#[derive(Debug, Clone)]
pub struct Ddpg {
    pub params: DdpgParams,
    pub actor: Mlp,
    pub critic: Mlp,
    pub target_actor: Mlp,
    pub target_critic: Mlp,
    actor_opt: Adam,
    critic_opt: Adam,
    t_actor: Tape,
    t_critic: Tape,
    t_target: Tape,
    grad_a: Vec<f64>,
    grad_q: Vec<f64>,
    buf: Vec<f64>,
    y: Vec<f64>,
}

impl Ddpg {
    /// A learner for `obs_dim` → `act_dim` with dropout `dropout` in the actor (None = off);
    /// networks initialised from `seed` (actor from `seed`, critic from `seed + 1`).
    pub fn new(
        params: DdpgParams,
        obs_dim: usize,
        act_dim: usize,
        dropout: Option<Dropout>,
        seed: u64,
    ) -> Result<Ddpg> {
        params.validate()?;
        let mut actor = Mlp::new(
            &MlpSpec::ddpg_actor(obs_dim, &params.policy_hidden_sizes, act_dim),
            seed,
        )?;
        actor.set_dropout(dropout)?;
        let critic = Mlp::new(
            &MlpSpec::ddpg_critic(obs_dim, &params.qf_hidden_sizes, act_dim),
            seed.wrapping_add(1),
        )?;
        let actor_opt = Adam::new(actor.n_params(), params.policy_learning_rate);
        let critic_opt = Adam::new(critic.n_params(), params.qf_learning_rate);
        Ok(Ddpg {
            target_actor: actor.clone(),
            target_critic: critic.clone(),
            grad_a: vec![0.0; actor.n_params()],
            grad_q: vec![0.0; critic.n_params()],
            actor,
            critic,
            actor_opt,
            critic_opt,
            params,
            t_actor: Tape::new(),
            t_critic: Tape::new(),
            t_target: Tape::new(),
            buf: Vec::new(),
            y: Vec::new(),
        })
    }

    /// One update on `batch` (see the module docs). `masks` gives the actor's per-sample
    /// dropout masks (ignored when the actor has no dropout). Returns an error if a loss or
    /// a gradient is not finite (divergence).
    pub fn update(
        &mut self,
        batch: &Batch,
        masks: &mut dyn MaskSource,
        stats: &mut UpdateStats,
    ) -> Result<()> {
        let p = &self.params;
        let n = batch.rew.len();
        let inv_n = 1.0 / n as f64;
        // 1. Targets.
        self.target_actor
            .forward(&batch.next_obs, &[], n, Masks::Off, &mut self.t_target)?;
        self.buf.clear();
        self.buf.extend_from_slice(self.t_target.output());
        self.target_critic
            .forward(&batch.next_obs, &self.buf, n, Masks::Off, &mut self.t_target)?;
        self.y.clear();
        for i in 0..n {
            let q_next = self.t_target.output()[i];
            self.y
                .push(p.scale_reward * batch.rew[i] + p.discount * (1.0 - batch.terminal[i]) * q_next);
        }
        // 2. Critic.
        self.critic
            .forward(&batch.obs, &batch.act, n, Masks::Off, &mut self.t_critic)?;
        let mut loss = 0.0;
        self.buf.clear();
        for i in 0..n {
            let q = self.t_critic.output()[i];
            let d = q - self.y[i];
            loss += d * d;
            self.buf.push(2.0 * d * inv_n);
            stats.q_sum += q;
            stats.abs_q_sum += q.abs();
            stats.y_sum += self.y[i];
            stats.abs_y_sum += self.y[i].abs();
            stats.abs_qy_diff_sum += d.abs();
        }
        loss *= inv_n;
        self.grad_q.fill(0.0);
        self.critic
            .backward(&mut self.t_critic, &self.buf, Some(&mut self.grad_q), false)?;
        if p.qf_weight_decay != 0.0 {
            loss += p.qf_weight_decay * weight_sq(&self.critic);
            self.critic
                .add_weight_decay_grad(p.qf_weight_decay, &mut self.grad_q);
        }
        if p.grad_clip_norm > 0.0 {
            clip_grad_norm(&mut self.grad_q, p.grad_clip_norm);
        }
        check_finite("critic loss", loss)?;
        check_all_finite("critic gradient", &self.grad_q)?;
        self.critic_opt.step(self.critic.params_mut(), &self.grad_q)?;
        // 3. Actor through the updated critic, fresh masks per sample.
        let masks = if self.actor.dropout().is_some() {
            Masks::Draw(masks)
        } else {
            Masks::Off
        };
        self.actor.forward(&batch.obs, &[], n, masks, &mut self.t_actor)?;
        self.buf.clear();
        self.buf.extend_from_slice(self.t_actor.output());
        self.critic
            .forward(&batch.obs, &self.buf, n, Masks::Off, &mut self.t_critic)?;
        let surr = -self.t_critic.output().iter().sum::<f64>() * inv_n;
        self.buf.clear();
        self.buf.resize(n, -inv_n);
        self.critic.backward_extra(&mut self.t_critic, &self.buf)?;
        self.buf.clear();
        self.buf.extend_from_slice(self.t_critic.extra_grad());
        self.grad_a.fill(0.0);
        self.actor
            .backward(&mut self.t_actor, &self.buf, Some(&mut self.grad_a), false)?;
        let mut surr_total = surr;
        if p.policy_weight_decay != 0.0 {
            surr_total += p.policy_weight_decay * weight_sq(&self.actor);
            self.actor
                .add_weight_decay_grad(p.policy_weight_decay, &mut self.grad_a);
        }
        if p.grad_clip_norm > 0.0 {
            clip_grad_norm(&mut self.grad_a, p.grad_clip_norm);
        }
        check_finite("policy surrogate", surr_total)?;
        check_all_finite("actor gradient", &self.grad_a)?;
        self.actor_opt.step(self.actor.params_mut(), &self.grad_a)?;
        // 4. Targets.
        self.target_critic
            .soft_update_from(&self.critic, p.soft_target_tau)?;
        self.target_actor
            .soft_update_from(&self.actor, p.soft_target_tau)?;
        stats.n += 1;
        stats.samples += n;
        stats.qf_loss_sum += loss;
        stats.policy_surr_sum += surr_total;
        Ok(())
    }

    /// Every parameter of the four networks is finite.
    pub fn params_finite(&self) -> bool {
        [&self.actor, &self.critic, &self.target_actor, &self.target_critic]
            .iter()
            .all(|m| m.params().iter().all(|v| v.is_finite()))
    }

    /// Write networks and optimiser states to a checkpoint.
    pub fn save(&self, w: &mut Writer) {
        for m in [&self.actor, &self.critic, &self.target_actor, &self.target_critic] {
            w.f64s(m.params());
        }
        for o in [&self.actor_opt, &self.critic_opt] {
            let (m, v, t) = o.state();
            w.f64s(m);
            w.f64s(v);
            w.u64(t);
        }
    }

    /// Restore what [`Ddpg::save`] wrote (same shapes).
    pub fn load(&mut self, r: &mut Reader) -> Result<()> {
        for m in [
            &mut self.actor,
            &mut self.critic,
            &mut self.target_actor,
            &mut self.target_critic,
        ] {
            let v = r.f64s(m.n_params())?;
            m.set_params(&v)?;
        }
        for o in [&mut self.actor_opt, &mut self.critic_opt] {
            let n = o.state().0.len();
            let m = r.f64s(n)?;
            let v = r.f64s(n)?;
            let t = r.u64()?;
            o.set_state(&m, &v, t)?;
        }
        Ok(())
    }
}

/// Σ W² over the weights (not biases) of a network.
pub fn weight_sq(m: &Mlp) -> f64 {
    m.layers()
        .iter()
        .map(|s| m.params()[s.w.clone()].iter().map(|w| w * w).sum::<f64>())
        .sum()
}

/// Divergence check of one scalar.
pub fn check_finite(what: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::internal(format!("diverged: {what} is {v}")))
    }
}

/// Divergence check of a vector.
pub fn check_all_finite(what: &str, v: &[f64]) -> Result<()> {
    // One pass without an early exit, which vectorises (twice per update over ~1,500
    // gradients); the position is looked for only once something is off.
    if v.iter().fold(true, |ok, x| ok & x.is_finite()) {
        return Ok(());
    }
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::internal(format!("diverged: {what}[{i}] is {}", v[i]))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hw::KeepP;
    use crate::mask::Ideal;
    use crate::rl::replay::ReplayPool;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn learns_a_contextual_bandit() {
        // Terminal transitions with r = 1 − (a − o/2)², o ~ U(±1), a ~ U(±1): the critic must
        // learn Q(o, a) ≈ r and the actor μ(o) ≈ o/2. Seed 5, 8,000 updates of batch 64; the
        // actor starts far off (output bias 1 → a ≈ 0.76), so a broken update fails.
        let params = DdpgParams {
            batch_size: 64,
            policy_learning_rate: 1e-3,
            soft_target_tau: 0.01,
            ..Default::default()
        };
        let mut d = Ddpg::new(params, 1, 1, None, 5).unwrap();
        let mut pool = ReplayPool::new(1, 1, 10_000).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let u = |rng: &mut Xoshiro256PlusPlus| crate::nn::init::unit_f64(rng) * 2.0 - 1.0;
        for _ in 0..5000 {
            let (o, a) = (u(&mut rng), u(&mut rng));
            pool.add(&[o], &[a], 1.0 - (a - 0.5 * o).powi(2), &[o], true);
        }
        let mut src = Ideal::new(KeepP::new(1.0).unwrap(), 1).unwrap();
        let mut b = Batch::default();
        let mut st = UpdateStats::default();
        let n = d.actor.n_params();
        d.actor.params_mut()[n - 1] = 1.0;
        for _ in 0..8000 {
            pool.sample(64, &mut rng, &mut b);
            d.update(&b, &mut src, &mut st).unwrap();
        }
        let mut tape = Tape::new();
        let (os, acts) = ([0.8, 0.0, -0.6, 0.4], [0.4, -0.5, 0.5, -0.9]);
        d.critic.forward(&os, &acts, 4, Masks::Off, &mut tape).unwrap();
        let q = tape.output().to_vec();
        for i in 0..4 {
            let want = 1.0 - (acts[i] - 0.5 * os[i]).powi(2);
            assert!((q[i] - want).abs() < 0.15, "Q{i} {} vs {want}: {q:?}", q[i]);
        }
        d.actor.forward(&os, &[], 4, Masks::Off, &mut tape).unwrap();
        for i in 0..4 {
            assert!(
                (tape.output()[i] - 0.5 * os[i]).abs() < 0.2,
                "μ({}) = {}; all {:?}",
                os[i],
                tape.output()[i],
                tape.output()
            );
        }
    }
}
