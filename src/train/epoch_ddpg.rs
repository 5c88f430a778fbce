//! One DDPG epoch of a run (rllab's `DDPG.train` loop body): `epoch_length` environment steps
//! acting with OU noise through the acting path, a learner update per step once the pool is
//! warm, the host's re-quantization every `requantize_every` updates, then the evaluation and
//! the epoch's progress row ([`DdpgRow`]).

use super::rows::{ActingStats, DdpgRow, DdpgStats, EvalCounts};
use super::run::{Learner, Run, derive_seed, stats, stream};
use crate::error::{Error, Result};
use crate::hw::KeepP;
use crate::mask::SourceSpec;
use crate::mask::{Ideal, MaskSource, StreamId};
use crate::rl::ddpg::{UpdateStats, check_all_finite, scale_action, weight_sq};
use crate::rl::ou::OuNoise;
use crate::rl::replay::Batch;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

impl Run {
    pub(super) fn ddpg_epoch(&mut self) -> Result<DdpgRow> {
        let e = self.epoch as u64;
        let seed = self.cfg.seed;
        let Learner::Ddpg { ddpg, .. } = &self.learner else {
            unreachable!()
        };
        let actor = ddpg.actor.clone();
        let mut acting = self.acting(&actor, e)?;
        let learn_src: Box<dyn MaskSource> = match &self.plan.spec {
            SourceSpec::Trace { .. } => Box::new(Ideal::with_stream(
                self.cfg.keep,
                16,
                seed,
                StreamId {
                    run: e,
                    index: stream::LEARN_MASKS,
                },
            )?),
            _ if self.dropout.is_none() => Box::new(Ideal::new(KeepP::ONE, 0)?),
            _ => self.source(e, stream::LEARN_MASKS)?,
        };
        if let Learner::Ddpg { learn_masks, .. } = &mut self.learner {
            *learn_masks = Some(learn_src);
        }
        let p = self.cfg.ddpg.clone();
        let (lo, hi) = {
            let (l, h) = self.env.action_bounds();
            (l.to_vec(), h.to_vec())
        };
        let ad = self.env.action_dim();
        let mut ou = OuNoise::new(p.ou, ad);
        let mut rng_ou = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, e, stream::OU));
        let mut rng_mb = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, e, stream::MINIBATCH));
        let (mut obs, _) = self.env.reset(Some(derive_seed(seed, e, stream::ENV)));
        acting.begin_episode();
        let mut a = vec![0.0; ad];
        let mut a_env = vec![0.0; ad];
        let mut batch = Batch::default();
        let mut st = UpdateStats::default();
        let mut es_returns = Vec::new();
        let mut ep_ret = 0.0;
        let mut action_sum = 0.0;
        let requant = self.cfg.requantize_every as u64;
        for _ in 0..p.epoch_length {
            let Learner::Ddpg {
                ddpg,
                pool,
                learn_masks,
            } = &mut self.learner
            else {
                unreachable!()
            };
            acting.act(&ddpg.actor, &obs, &mut a)?;
            check_all_finite("actor action", &a)?;
            if p.ou_noise {
                let n = ou.sample(&mut rng_ou);
                for (x, nv) in a.iter_mut().zip(n) {
                    *x = (*x + nv).clamp(-1.0, 1.0);
                }
            }
            action_sum += a.iter().sum::<f64>() / ad as f64;
            scale_action(&a, &lo, &hi, &mut a_env);
            let s = self.env.step(&a_env)?;
            self.env_steps += 1;
            pool.add(&obs, &a, s.reward, &s.obs, s.terminated);
            ep_ret += s.reward;
            if pool.len() >= p.min_pool_size {
                for _ in 0..p.n_updates_per_sample {
                    pool.sample(p.batch_size, &mut rng_mb, &mut batch);
                    ddpg.update(&batch, learn_masks.as_deref_mut().unwrap(), &mut st)?;
                    self.updates += 1;
                    if requant > 0 && self.updates.is_multiple_of(requant) {
                        acting.sync(&ddpg.actor, self.updates)?;
                    }
                }
            }
            if s.terminated || s.truncated {
                es_returns.push(ep_ret);
                ep_ret = 0.0;
                obs = self.env.reset(None).0;
                ou.reset();
                acting.begin_episode();
            } else {
                obs = s.obs;
            }
        }
        let Learner::Ddpg { ddpg, .. } = &self.learner else {
            unreachable!()
        };
        if !ddpg.params_finite() {
            return Err(Error::internal("diverged: a network parameter is not finite"));
        }
        let actor = ddpg.actor.clone();
        let (pn, qn) = (weight_sq(&ddpg.actor).sqrt(), weight_sq(&ddpg.critic).sqrt());
        let ledger = acting.ledger();
        let sat = acting.saturations().total();
        self.end_acting(acting);
        let ev = self.evaluate(&actor, e, p.discount)?;
        let (m, sd, mx, mn) = stats(&ev.returns);
        let (em, esd, emx, emn) = stats(&es_returns);
        let n = st.n.max(1) as f64;
        let ns = st.samples.max(1) as f64;
        let nan_if = |v: f64| if st.n == 0 { f64::NAN } else { v };
        let epoch = self.epoch as u64;
        Ok(DdpgRow {
            stats: DdpgStats {
                epoch,
                iteration: epoch,
                average_return: m,
                std_return: sd,
                max_return: mx,
                min_return: mn,
                average_discounted_return: stats(&ev.discounted).0,
                average_es_return: em,
                std_es_return: esd,
                max_es_return: emx,
                min_es_return: emn,
                num_es_trajs: es_returns.len() as u64,
                average_q_loss: nan_if(st.qf_loss_sum / n),
                average_policy_surr: nan_if(st.policy_surr_sum / n),
                average_q: nan_if(st.q_sum / ns),
                average_abs_q: nan_if(st.abs_q_sum / ns),
                average_y: nan_if(st.y_sum / ns),
                average_abs_y: nan_if(st.abs_y_sum / ns),
                average_abs_qy_diff: nan_if(st.abs_qy_diff_sum / ns),
                average_action: action_sum / p.epoch_length as f64,
                policy_reg_param_norm: pn,
                qfun_reg_param_norm: qn,
            },
            acting: ActingStats::new(self.env_steps, &ledger, sat),
            eval: EvalCounts::new(ev.returns.len(), ev.steps),
        })
    }
}
