//! One TRPO iteration of a run (rllab's `BatchPolopt.train` loop body): sample whole paths to
//! `batch_size` steps with the acting masks stored, fit the baseline, take the natural-gradient
//! step with the stored masks replayed, then the optional deterministic evaluation and the
//! iteration's progress row ([`TrpoRow`]).

use super::rows::{ActingStats, EvalCounts, TrpoEvalReturns, TrpoRow, TrpoStats};
use super::run::{Learner, Run, derive_seed, stats, stream};
use crate::error::{Error, Result};
use crate::rl::ddpg::{check_all_finite, scale_action};
use crate::rl::trpo::{Samples, gae};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

impl Run {
    pub(super) fn trpo_epoch(&mut self) -> Result<TrpoRow> {
        let e = self.epoch as u64;
        let seed = self.cfg.seed;
        let Learner::Trpo { trpo, .. } = &self.learner else {
            unreachable!()
        };
        let net = trpo.policy.mean.clone();
        let log_std = trpo.policy.log_std.clone();
        let p = self.cfg.trpo.clone();
        let mut acting = self.acting(&net, e)?;
        let (lo, hi) = {
            let (l, h) = self.env.action_bounds();
            (l.to_vec(), h.to_vec())
        };
        let (od, ad) = (self.env.obs_dim(), self.env.action_dim());
        let bits = net.mask_bits_per_sample();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, e, stream::ACT_NOISE));
        let mut samples = Samples::default();
        let mut mu = vec![0.0; ad];
        let mut a = vec![0.0; ad];
        let mut a_env = vec![0.0; ad];
        // Per path: start index, rewards, bootstrap observation (None when terminal).
        let mut paths: Vec<(usize, Vec<f64>, Option<Vec<f64>>)> = Vec::new();
        let mut steps = 0;
        let mut first = true;
        let mut action_sum = 0.0;
        while steps < p.batch_size {
            let (mut obs, _) = self.env.reset(if first {
                Some(derive_seed(seed, e, stream::ENV))
            } else {
                None
            });
            first = false;
            acting.begin_episode();
            let start = samples.obs.len() / od;
            let mut rewards = Vec::new();
            let boot = loop {
                acting.act(&net, &obs, &mut mu)?;
                check_all_finite("policy mean", &mu)?;
                for d in 0..ad {
                    let eps: f64 = rng.sample(StandardNormal);
                    a[d] = mu[d] + log_std[d].exp() * eps;
                }
                action_sum += a.iter().sum::<f64>() / ad as f64;
                samples.obs.extend_from_slice(&obs);
                samples.actions.extend_from_slice(&a);
                if bits > 0 {
                    samples.masks.extend_from_bitslice(acting.last_mask());
                }
                // rllab's normalized env: scale from [−1, 1] and clip to the bounds.
                for d in 0..ad {
                    a[d] = a[d].clamp(-1.0, 1.0);
                }
                scale_action(&a, &lo, &hi, &mut a_env);
                let s = self.env.step(&a_env)?;
                steps += 1;
                rewards.push(s.reward);
                if s.terminated {
                    break None;
                }
                if s.truncated {
                    break Some(s.obs);
                }
                obs = s.obs;
            };
            paths.push((start, rewards, boot));
        }
        self.env_steps += steps as u64;
        let ledger = acting.ledger();
        let sat = acting.saturations().total();
        self.end_acting(acting);
        let Learner::Trpo { trpo, baseline } = &mut self.learner else {
            unreachable!()
        };
        // Advantages (GAE) with the baseline fitted on earlier iterations.
        let mut rets_all = Vec::new();
        let mut preds_all = Vec::new();
        let mut undisc = Vec::new();
        let mut disc = Vec::new();
        let mut v = Vec::new();
        for (start, rewards, boot) in &paths {
            let t = rewards.len();
            let o = &samples.obs[start * od..(start + t) * od];
            let mut ob = o.to_vec();
            if let Some(b) = boot {
                ob.extend_from_slice(b);
            }
            baseline.predict(&ob, 0, &mut v);
            if boot.is_none() {
                v.push(0.0);
            }
            preds_all.extend_from_slice(&v[..t]);
            gae(
                rewards,
                &v,
                p.discount,
                p.gae_lambda,
                &mut samples.advantages,
                &mut rets_all,
            );
            undisc.push(rewards.iter().sum::<f64>());
            disc.push(rewards.iter().rev().fold(0.0, |acc, r| r + p.discount * acc));
        }
        let ev = explained_variance(&preds_all, &rets_all);
        {
            let mut it = Vec::new();
            for (start, rewards, _) in &paths {
                let t = rewards.len();
                it.push((
                    &samples.obs[start * od..(start + t) * od],
                    &rets_all[*start..start + t],
                ));
            }
            baseline.fit(it.into_iter())?;
        }
        if p.center_adv {
            let (m, sd, _, _) = stats(&samples.advantages);
            for x in &mut samples.advantages {
                *x = (*x - m) / (sd + 1e-8);
            }
        }
        let us = trpo.update(&samples)?;
        if !trpo.policy.flat().iter().all(|x| x.is_finite()) {
            return Err(Error::internal("diverged: a policy parameter is not finite"));
        }
        let (m, sd, mx, mn) = stats(&undisc);
        let ent = trpo.policy.entropy();
        let avg_std = trpo.policy.log_std.iter().map(|l| l.exp()).sum::<f64>() / ad as f64;
        let us_accepted = us.accepted;
        let policy = trpo.policy.mean.clone();
        let eval = self.evaluate(&policy, e, p.discount)?;
        let (em, esd, _, _) = stats(&eval.returns);
        Ok(TrpoRow {
            stats: TrpoStats {
                iteration: self.epoch as u64,
                average_return: m,
                std_return: sd,
                max_return: mx,
                min_return: mn,
                average_discounted_return: stats(&disc).0,
                num_trajs: paths.len() as u64,
                explained_variance: ev,
                entropy: ent,
                perplexity: ent.exp(),
                average_policy_std: avg_std,
                loss_before: us.loss_before,
                loss_after: us.loss_after,
                mean_kl_before: us.mean_kl_before,
                mean_kl: us.mean_kl,
                d_loss: us.loss_before - us.loss_after,
                line_search_accepted: us_accepted as u8,
                line_search_steps: us.backtracks as u64,
                average_action: action_sum / steps as f64,
            },
            acting: ActingStats::new(self.env_steps, &ledger, sat),
            eval_returns: TrpoEvalReturns {
                eval_average_return: em,
                eval_std_return: esd,
            },
            eval: EvalCounts::new(eval.returns.len(), eval.steps),
        })
    }
}

/// 1 − Var(returns − predictions)/Var(returns) (rllab's `explained_variance_1d`; 1 when
/// the returns are constant and predicted exactly, 0 when they are constant but not).
fn explained_variance(pred: &[f64], y: &[f64]) -> f64 {
    let (_, sy, _, _) = stats(y);
    let d: Vec<f64> = y.iter().zip(pred).map(|(a, b)| a - b).collect();
    let (_, sd, _, _) = stats(&d);
    if sy * sy < 1e-8 {
        if sd * sd < 1e-8 { 1.0 } else { 0.0 }
    } else {
        1.0 - (sd * sd) / (sy * sy)
    }
}
