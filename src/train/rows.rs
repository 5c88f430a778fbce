//! The rows of `progress.csv`, one type per algorithm: rllab's statistics of the epoch, then
//! psoc's acting-path columns and the evaluation's size, which both algorithms share.
//!
//! The header of the file is the rows' own field names (serde's renames where rllab's column
//! is not snake_case), written by the csv crate ([`super::progress::header_of`]), so a column
//! cannot drift from its value. The csv crate writes no header for a struct nested in a struct
//! (nor for `#[serde(flatten)]`, which serializes as a map), but it does for a tuple of flat
//! structs: each algorithm's row serializes as the tuple of its parts, in column order.
//!
//! Counts are integers (the csv crate writes them as `{}` writes an integral `f64`); every
//! other value goes through [`super::progress::fmt_value`] (shortest round-trip text, `nan`)
//! by `#[serde(serialize_with = "value")]`.

use super::config::Algo;
use super::progress::{self, value};
use crate::chip::Ledger;
use crate::error::Result;
use serde::{Serialize, Serializer};

/// rllab's statistics of one DDPG epoch (`DDPG.train`'s log): the evaluation's returns (NaN
/// in an epoch without one), the exploration episodes that ended in the epoch, and the means
/// of the learner's update statistics over the epoch's updates (NaN without updates).
#[derive(Debug, Clone, Default, Serialize)]
#[serde(rename_all = "PascalCase")]
pub struct DdpgStats {
    /// Epochs finished before this one (from 0).
    pub epoch: u64,
    /// The same as `epoch` (rllab logs both).
    pub iteration: u64,
    /// Undiscounted return of the evaluation paths: mean, standard deviation, max, min.
    #[serde(serialize_with = "value")]
    pub average_return: f64,
    #[serde(serialize_with = "value")]
    pub std_return: f64,
    #[serde(serialize_with = "value")]
    pub max_return: f64,
    #[serde(serialize_with = "value")]
    pub min_return: f64,
    /// Mean discounted return of the evaluation paths.
    #[serde(serialize_with = "value")]
    pub average_discounted_return: f64,
    /// Undiscounted return of the exploration (OU-noise) episodes that ended in the epoch.
    #[serde(serialize_with = "value")]
    pub average_es_return: f64,
    #[serde(serialize_with = "value")]
    pub std_es_return: f64,
    #[serde(serialize_with = "value")]
    pub max_es_return: f64,
    #[serde(serialize_with = "value")]
    pub min_es_return: f64,
    /// Exploration episodes that ended in the epoch.
    pub num_es_trajs: u64,
    /// Critic loss, mean over updates.
    #[serde(serialize_with = "value")]
    pub average_q_loss: f64,
    /// Actor surrogate −Q(s, μ(s)), mean over updates.
    #[serde(serialize_with = "value")]
    pub average_policy_surr: f64,
    /// Q, |Q|, the target y, |y| and |Q − y|, means over the minibatch samples.
    #[serde(serialize_with = "value")]
    pub average_q: f64,
    #[serde(serialize_with = "value")]
    pub average_abs_q: f64,
    #[serde(serialize_with = "value")]
    pub average_y: f64,
    #[serde(serialize_with = "value")]
    pub average_abs_y: f64,
    #[serde(rename = "AverageAbsQYDiff", serialize_with = "value")]
    pub average_abs_qy_diff: f64,
    /// Mean action component in [−1, 1] over the epoch's steps (after the noise).
    #[serde(serialize_with = "value")]
    pub average_action: f64,
    /// L2 norms of the actor's and the critic's weights.
    #[serde(serialize_with = "value")]
    pub policy_reg_param_norm: f64,
    #[serde(rename = "QFunRegParamNorm", serialize_with = "value")]
    pub qfun_reg_param_norm: f64,
}

/// rllab's statistics of one TRPO iteration (`BatchPolopt.train`'s log): the sampled paths'
/// returns, the baseline's fit and the natural-gradient step.
#[derive(Debug, Clone, Default, Serialize)]
#[serde(rename_all = "PascalCase")]
pub struct TrpoStats {
    /// Iterations finished before this one (from 0).
    pub iteration: u64,
    /// Undiscounted return of the sampled paths: mean, standard deviation, max, min.
    #[serde(serialize_with = "value")]
    pub average_return: f64,
    #[serde(serialize_with = "value")]
    pub std_return: f64,
    #[serde(serialize_with = "value")]
    pub max_return: f64,
    #[serde(serialize_with = "value")]
    pub min_return: f64,
    /// Mean discounted return of the sampled paths.
    #[serde(serialize_with = "value")]
    pub average_discounted_return: f64,
    /// Paths sampled.
    pub num_trajs: u64,
    /// 1 − Var(returns − baseline)/Var(returns) of the baseline fitted before the iteration.
    #[serde(serialize_with = "value")]
    pub explained_variance: f64,
    /// Entropy of the Gaussian policy after the step, nats; and its exponential.
    #[serde(serialize_with = "value")]
    pub entropy: f64,
    #[serde(serialize_with = "value")]
    pub perplexity: f64,
    /// Mean standard deviation of the policy's action components.
    #[serde(serialize_with = "value")]
    pub average_policy_std: f64,
    /// Surrogate loss before and after the step.
    #[serde(serialize_with = "value")]
    pub loss_before: f64,
    #[serde(serialize_with = "value")]
    pub loss_after: f64,
    /// Mean KL divergence between the old and the new policy, before (0) and after the step.
    #[serde(rename = "MeanKLBefore", serialize_with = "value")]
    pub mean_kl_before: f64,
    #[serde(rename = "MeanKL", serialize_with = "value")]
    pub mean_kl: f64,
    /// `LossBefore − LossAfter`.
    #[serde(rename = "dLoss", serialize_with = "value")]
    pub d_loss: f64,
    /// 1 when the line search accepted a step, else 0.
    pub line_search_accepted: u8,
    /// Backtracking steps tried (1 = the full step).
    pub line_search_steps: u64,
    /// Mean action component over the sampled steps (before clipping to [−1, 1]).
    #[serde(serialize_with = "value")]
    pub average_action: f64,
}

/// What both algorithms log of an epoch's acting path: the environment steps so far, the
/// wall clock, and the acting path's ledger for the epoch (host, mask source, coprocessor).
#[derive(Debug, Clone, Default, Serialize)]
pub struct ActingStats {
    /// Environment steps of the run so far (evaluations not counted).
    #[serde(rename = "EnvSteps")]
    pub env_steps: u64,
    /// Wall-clock seconds of the run so far (the only column that depends on the machine);
    /// filled in by the driver after the epoch, since the epoch cannot time itself.
    #[serde(rename = "WallSeconds", serialize_with = "value")]
    pub wall_seconds: f64,
    /// Energy (J) and time (s) of the acting path in the epoch.
    #[serde(serialize_with = "value")]
    pub acting_energy_j: f64,
    #[serde(serialize_with = "value")]
    pub acting_time_s: f64,
    /// Share of the acting time the host stalled waiting for mask bits.
    #[serde(serialize_with = "value")]
    pub acting_stall_fraction: f64,
    /// Overflow events of the fixed-point host in the epoch, weight quantization included.
    #[serde(rename = "HostSaturations")]
    pub host_saturations: u64,
    /// The mask bits' part of `acting_energy_j` (J) and `acting_time_s` (s)
    /// ([`Ledger::mask_energy_j`], [`Ledger::mask_time_s`]).
    #[serde(serialize_with = "value")]
    pub acting_mask_energy_j: f64,
    #[serde(serialize_with = "value")]
    pub acting_mask_time_s: f64,
}

impl ActingStats {
    /// The acting columns of an epoch whose acting path kept `ledger` and counted
    /// `host_saturations` overflows, with `env_steps` steps taken by the run so far.
    pub fn new(env_steps: u64, ledger: &Ledger, host_saturations: u64) -> ActingStats {
        ActingStats {
            env_steps,
            wall_seconds: 0.0,
            acting_energy_j: ledger.energy_j(),
            acting_time_s: ledger.time_s(),
            acting_stall_fraction: ledger.stall_fraction(),
            host_saturations,
            acting_mask_energy_j: ledger.mask_energy_j(),
            acting_mask_time_s: ledger.mask_time_s(),
        }
    }
}

/// The size of the epoch's evaluation (`TrainConfig::evaluation`), 0 in epochs without one.
#[derive(Debug, Clone, Default, Serialize)]
#[serde(rename_all = "PascalCase")]
pub struct EvalCounts {
    /// Evaluation paths.
    pub eval_num_trajs: u64,
    /// Environment steps the evaluation took (not counted in `EnvSteps`).
    pub eval_env_steps: u64,
}

impl EvalCounts {
    /// An evaluation of `paths` whole paths that took `steps` environment steps.
    pub fn new(paths: usize, steps: usize) -> EvalCounts {
        EvalCounts {
            eval_num_trajs: paths as u64,
            eval_env_steps: steps as u64,
        }
    }
}

/// TRPO's deterministic, dropout-off evaluation (DDPG's returns are its `AverageReturn …`):
/// mean and standard deviation of the undiscounted return, NaN in epochs without one.
#[derive(Debug, Clone, Default, Serialize)]
#[serde(rename_all = "PascalCase")]
pub struct TrpoEvalReturns {
    #[serde(serialize_with = "value")]
    pub eval_average_return: f64,
    #[serde(serialize_with = "value")]
    pub eval_std_return: f64,
}

/// One DDPG epoch's row: its statistics, the acting path, the evaluation's size.
#[derive(Debug, Clone, Default)]
pub struct DdpgRow {
    pub stats: DdpgStats,
    pub acting: ActingStats,
    pub eval: EvalCounts,
}

impl Serialize for DdpgRow {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        (&self.stats, &self.acting, &self.eval).serialize(s)
    }
}

/// One TRPO iteration's row: its statistics, the acting path, the evaluation.
#[derive(Debug, Clone, Default)]
pub struct TrpoRow {
    pub stats: TrpoStats,
    pub acting: ActingStats,
    pub eval_returns: TrpoEvalReturns,
    pub eval: EvalCounts,
}

impl Serialize for TrpoRow {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        (&self.stats, &self.acting, &self.eval_returns, &self.eval).serialize(s)
    }
}

/// One epoch's row of either algorithm, as the run driver handles it.
#[derive(Debug, Clone)]
pub enum EpochRow {
    Ddpg(DdpgRow),
    Trpo(TrpoRow),
}

impl EpochRow {
    /// An all-default row of `algo`'s type (for its header).
    pub fn blank(algo: Algo) -> EpochRow {
        match algo {
            Algo::Ddpg => EpochRow::Ddpg(DdpgRow::default()),
            Algo::Trpo => EpochRow::Trpo(TrpoRow::default()),
        }
    }

    /// The acting-path columns, which both algorithms share.
    pub fn acting_mut(&mut self) -> &mut ActingStats {
        match self {
            EpochRow::Ddpg(r) => &mut r.acting,
            EpochRow::Trpo(r) => &mut r.acting,
        }
    }

    /// The row's `AverageReturn` (DDPG: the evaluation's; TRPO: the sampled paths').
    pub fn average_return(&self) -> f64 {
        match self {
            EpochRow::Ddpg(r) => r.stats.average_return,
            EpochRow::Trpo(r) => r.stats.average_return,
        }
    }
}

impl Serialize for EpochRow {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            EpochRow::Ddpg(r) => r.serialize(s),
            EpochRow::Trpo(r) => r.serialize(s),
        }
    }
}

/// Every column of a run's progress.csv, in order: the header of `algo`'s row type.
pub fn columns(algo: Algo) -> Result<Vec<String>> {
    progress::header_of(&EpochRow::blank(algo))
}

/// Names of the columns that code elsewhere looks up in a progress.csv by name (the sweep's
/// readers; the wall-clock columns are `progress::WALL_CLOCK_COLUMNS`). Each is a field of the
/// rows above (tested), so a renamed field fails a test instead of leaving a reader with a
/// column of NaN.
pub mod column {
    /// Both algorithms ([`super::DdpgStats::average_return`], [`super::TrpoStats::average_return`]).
    pub const AVERAGE_RETURN: &str = "AverageReturn";
    /// TRPO only: its sampled paths ([`super::TrpoStats::num_trajs`]).
    pub const NUM_TRAJS: &str = "NumTrajs";
    /// [`super::ActingStats`]'s.
    pub const ENV_STEPS: &str = "EnvSteps";
    pub const ACTING_ENERGY_J: &str = "acting_energy_j";
    pub const ACTING_TIME_S: &str = "acting_time_s";
    pub const ACTING_MASK_ENERGY_J: &str = "acting_mask_energy_j";
    pub const ACTING_MASK_TIME_S: &str = "acting_mask_time_s";
    /// [`super::EvalCounts`]'s.
    pub const EVAL_NUM_TRAJS: &str = "EvalNumTrajs";
    pub const EVAL_ENV_STEPS: &str = "EvalEnvSteps";
    /// TRPO only ([`super::TrpoEvalReturns::eval_average_return`]).
    pub const EVAL_AVERAGE_RETURN: &str = "EvalAverageReturn";
    /// [`super::ActingStats::wall_seconds`].
    pub const WALL_SECONDS: &str = "WallSeconds";
    /// DDPG only ([`super::DdpgStats`]): the exploration episodes' mean return, the critic's
    /// loss and the actor's surrogate (TensorBoard's tags, `super::super::tensorboard`).
    pub const AVERAGE_ES_RETURN: &str = "AverageEsReturn";
    pub const AVERAGE_Q_LOSS: &str = "AverageQLoss";
    pub const AVERAGE_POLICY_SURR: &str = "AveragePolicySurr";
    /// TRPO only ([`super::TrpoStats`]): the surrogate after the step, the mean KL, the
    /// baseline's explained variance, the policy's mean standard deviation.
    pub const LOSS_AFTER: &str = "LossAfter";
    pub const MEAN_KL: &str = "MeanKL";
    pub const EXPLAINED_VARIANCE: &str = "ExplainedVariance";
    pub const AVERAGE_POLICY_STD: &str = "AveragePolicyStd";
}

#[cfg(test)]
mod tests {
    use super::*;

    /// progress.csv's columns as docs/training.md publishes them (and as every committed run
    /// holds them): the file format, pinned.
    const DDPG: &str = "Epoch,Iteration,AverageReturn,StdReturn,MaxReturn,MinReturn,\
        AverageDiscountedReturn,AverageEsReturn,StdEsReturn,MaxEsReturn,MinEsReturn,NumEsTrajs,\
        AverageQLoss,AveragePolicySurr,AverageQ,AverageAbsQ,AverageY,AverageAbsY,AverageAbsQYDiff,\
        AverageAction,PolicyRegParamNorm,QFunRegParamNorm,EnvSteps,WallSeconds,acting_energy_j,\
        acting_time_s,acting_stall_fraction,HostSaturations,acting_mask_energy_j,\
        acting_mask_time_s,EvalNumTrajs,EvalEnvSteps";
    const TRPO: &str = "Iteration,AverageReturn,StdReturn,MaxReturn,MinReturn,\
        AverageDiscountedReturn,NumTrajs,ExplainedVariance,Entropy,Perplexity,AveragePolicyStd,\
        LossBefore,LossAfter,MeanKLBefore,MeanKL,dLoss,LineSearchAccepted,LineSearchSteps,\
        AverageAction,EnvSteps,WallSeconds,acting_energy_j,acting_time_s,acting_stall_fraction,\
        HostSaturations,acting_mask_energy_j,acting_mask_time_s,EvalAverageReturn,EvalStdReturn,\
        EvalNumTrajs,EvalEnvSteps";

    #[test]
    fn each_rows_header_is_the_published_schema_and_holds_the_readers_columns() {
        assert_eq!(columns(Algo::Ddpg).unwrap().join(","), DDPG);
        assert_eq!(columns(Algo::Trpo).unwrap().join(","), TRPO);
        use column::*;
        let shared = [
            AVERAGE_RETURN,
            ENV_STEPS,
            ACTING_ENERGY_J,
            ACTING_TIME_S,
            ACTING_MASK_ENERGY_J,
            ACTING_MASK_TIME_S,
            EVAL_NUM_TRAJS,
            EVAL_ENV_STEPS,
            WALL_SECONDS,
        ];
        for algo in [Algo::Ddpg, Algo::Trpo] {
            let h = columns(algo).unwrap();
            for name in shared.iter().chain(progress::WALL_CLOCK_COLUMNS.iter()) {
                assert!(h.iter().any(|c| c == name), "{algo:?} lacks {name}");
            }
            let trpo = h.iter().any(|c| c == NUM_TRAJS);
            assert_eq!(trpo, algo == Algo::Trpo, "NumTrajs tells TRPO's header apart");
        }
        let trpo = columns(Algo::Trpo).unwrap();
        for name in [
            NUM_TRAJS,
            EVAL_AVERAGE_RETURN,
            LOSS_AFTER,
            MEAN_KL,
            EXPLAINED_VARIANCE,
            AVERAGE_POLICY_STD,
        ] {
            assert!(trpo.iter().any(|c| c == name), "TRPO lacks {name}");
        }
        let ddpg = columns(Algo::Ddpg).unwrap();
        for name in [AVERAGE_ES_RETURN, AVERAGE_Q_LOSS, AVERAGE_POLICY_SURR] {
            assert!(ddpg.iter().any(|c| c == name), "DDPG lacks {name}");
        }
    }

    #[test]
    fn values_are_written_as_progress_csv_writes_numbers() {
        let mut r = TrpoRow::default();
        r.stats.iteration = 7;
        r.stats.average_return = f64::NAN;
        r.stats.std_return = 3.0;
        r.stats.max_return = 1e-7;
        r.stats.min_return = 1e21;
        r.stats.average_discounted_return = -0.1;
        r.stats.line_search_accepted = 1;
        r.acting.acting_energy_j = f64::INFINITY;
        r.eval.eval_env_steps = 1000;
        let (h, v) = progress::encode(&r).unwrap();
        assert_eq!(h.len(), v.len());
        let at = |name: &str| &v[h.iter().position(|c| c == name).unwrap()];
        assert_eq!(at("Iteration"), "7");
        assert_eq!(at("AverageReturn"), "nan");
        assert_eq!(at("StdReturn"), "3");
        assert_eq!(at("MaxReturn"), "0.0000001");
        assert_eq!(at("MinReturn"), "1000000000000000000000");
        assert_eq!(at("AverageDiscountedReturn"), "-0.1");
        assert_eq!(at("LineSearchAccepted"), "1");
        assert_eq!(at("acting_energy_j"), "inf");
        assert_eq!(at("EvalEnvSteps"), "1000");
        for (name, x) in h.iter().zip(&v) {
            let parsed: f64 = x.parse().unwrap();
            assert!(
                parsed.is_nan() || progress::fmt_value(parsed) == *x,
                "{name}: {x}"
            );
        }
    }
}
