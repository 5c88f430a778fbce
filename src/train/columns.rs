//! The schemas of `progress.csv`: rllab's column names for each algorithm, then psoc's acting-
//! path energy and time, the mask generator's share, and the evaluation's size.

use super::config::Algo;

/// DDPG's columns.
pub const DDPG_COLUMNS: [&str; 26] = [
    "Epoch",
    "Iteration",
    "AverageReturn",
    "StdReturn",
    "MaxReturn",
    "MinReturn",
    "AverageDiscountedReturn",
    "AverageEsReturn",
    "StdEsReturn",
    "MaxEsReturn",
    "MinEsReturn",
    "NumEsTrajs",
    "AverageQLoss",
    "AveragePolicySurr",
    "AverageQ",
    "AverageAbsQ",
    "AverageY",
    "AverageAbsY",
    "AverageAbsQYDiff",
    "AverageAction",
    "PolicyRegParamNorm",
    "QFunRegParamNorm",
    "EnvSteps",
    "WallSeconds",
    "acting_energy_j",
    "acting_time_s",
];
/// TRPO's columns.
pub const TRPO_COLUMNS: [&str; 25] = [
    "Iteration",
    "AverageReturn",
    "StdReturn",
    "MaxReturn",
    "MinReturn",
    "AverageDiscountedReturn",
    "NumTrajs",
    "ExplainedVariance",
    "Entropy",
    "Perplexity",
    "AveragePolicyStd",
    "LossBefore",
    "LossAfter",
    "MeanKLBefore",
    "MeanKL",
    "dLoss",
    "LineSearchAccepted",
    "LineSearchSteps",
    "AverageAction",
    "EnvSteps",
    "WallSeconds",
    "acting_energy_j",
    "acting_time_s",
    "acting_stall_fraction",
    "HostSaturations",
];

/// The acting path's mask-bit share of `acting_energy_j` and `acting_time_s`
/// ([`crate::chip::Ledger::mask_energy_j`], [`crate::chip::Ledger::mask_time_s`]).
pub const MASK_COLUMNS: [&str; 2] = ["acting_mask_energy_j", "acting_mask_time_s"];

/// The evaluation's columns (`TrainConfig::evaluation`): TRPO's deterministic, dropout-off
/// evaluation (DDPG's is its `AverageReturn …`), the number of evaluation paths and the
/// environment steps the evaluation took in the epoch (not counted in `EnvSteps`). NaN
/// (returns) and 0 (counts) in epochs without an evaluation.
pub const TRPO_EVAL_COLUMNS: [&str; 4] = [
    "EvalAverageReturn",
    "EvalStdReturn",
    "EvalNumTrajs",
    "EvalEnvSteps",
];
/// DDPG's evaluation counts (its returns are `AverageReturn …`).
pub const DDPG_EVAL_COLUMNS: [&str; 2] = ["EvalNumTrajs", "EvalEnvSteps"];

/// Every column of a run's progress.csv, in order.
pub fn columns(algo: Algo) -> Vec<&'static str> {
    match algo {
        Algo::Ddpg => {
            let mut c = DDPG_COLUMNS.to_vec();
            c.push("acting_stall_fraction");
            c.push("HostSaturations");
            c.extend(MASK_COLUMNS);
            c.extend(DDPG_EVAL_COLUMNS);
            c
        }
        Algo::Trpo => {
            let mut c = TRPO_COLUMNS.to_vec();
            c.extend(MASK_COLUMNS);
            c.extend(TRPO_EVAL_COLUMNS);
            c
        }
    }
}
