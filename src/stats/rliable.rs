//! rliable's aggregates of per-seed scores: the interquartile mean and the probability of
//! improvement, with their stratified-bootstrap percentile intervals (seeded, deterministic).
//! Reference numbers in the tests: `scripts/stats-reference.py` (scipy, rliable).

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn has_nan(v: &[f64]) -> bool {
    v.iter().any(|x| x.is_nan())
}

// ---- rliable's aggregates: IQM and probability of improvement ------------------------------

/// The interquartile mean: sort, drop ⌊n/4⌋ values from each end, average the rest — exactly
/// scipy's `trim_mean(v, 0.25)` (which cuts int(0.25·n) per end), rliable's IQM. NaN when `v`
/// is empty or holds a NaN.
pub fn iqm(v: &[f64]) -> f64 {
    if v.is_empty() || has_nan(v) {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_unstable_by(f64::total_cmp);
    let k = s.len() / 4;
    let kept = &s[k..s.len() - k];
    kept.iter().sum::<f64>() / kept.len() as f64
}

/// P(X > Y) + ½·P(X = Y) for X drawn from `a`, Y from `b`:
/// (#{a_i > b_j} + ½·#{a_i = b_j})/(n·m), the Mann–Whitney U of `a` over n·m — rliable's
/// per-task probability of improvement (½ for identical samples). NaN when either sample is
/// empty or holds a NaN.
pub fn prob_improvement(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() || has_nan(a) || has_nan(b) {
        return f64::NAN;
    }
    let mut twice = 0.0;
    for x in a {
        for y in b {
            twice += if x > y {
                2.0
            } else if x == y {
                1.0
            } else {
                0.0
            };
        }
    }
    twice / (2.0 * a.len() as f64 * b.len() as f64)
}

/// rliable's probability of improvement over several tasks: the mean over tasks of
/// [`prob_improvement`]`(a[t], b[t])`. NaN when there are no tasks, the task counts differ, or
/// any task's value is NaN.
pub fn prob_improvement_tasks(a: &[&[f64]], b: &[&[f64]]) -> f64 {
    if a.is_empty() || a.len() != b.len() {
        return f64::NAN;
    }
    a.iter().zip(b).map(|(x, y)| prob_improvement(x, y)).sum::<f64>() / a.len() as f64
}

// ---- stratified bootstrap percentile intervals ---------------------------------------------

/// The largest number of bootstrap replications the interval functions accept (they keep every
/// replicate, 8 bytes each: 32 MiB at most); beyond it they return NaN.
pub const MAX_BOOTSTRAP_REPS: usize = 1 << 22;

/// A uniform index in [0, n) by Lemire's multiply-shift of one 64-bit word (bias below
/// n/2⁶⁴, far under any Monte Carlo error). `n` must be ≥ 1.
fn below(rng: &mut Xoshiro256PlusPlus, n: usize) -> usize {
    ((rng.next_u64() as u128 * n as u128) >> 64) as usize
}

/// The distinct values of all `groups` pooled, ascending, and each group's values replaced by
/// their index among them (the inputs must hold no NaN). A resample is then a count per
/// distinct value, and its IQM or Mann–Whitney count one linear walk: no sort per replicate.
fn rank_groups(groups: &[&[f64]]) -> (Vec<f64>, Vec<Vec<usize>>) {
    let mut distinct: Vec<f64> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    distinct.sort_unstable_by(f64::total_cmp);
    distinct.dedup();
    let ids = groups
        .iter()
        .map(|g| g.iter().map(|x| distinct.partition_point(|d| d < x)).collect())
        .collect();
    (distinct, ids)
}

/// Adds to `counts` one resample with replacement of the runs whose value indices are `ids`
/// (as many draws as runs).
fn resample_into(rng: &mut Xoshiro256PlusPlus, ids: &[usize], counts: &mut [usize]) {
    for _ in 0..ids.len() {
        counts[ids[below(rng, ids.len())]] += 1;
    }
}

/// The 25%-trimmed mean (as [`iqm`]) of the multiset holding `counts[i]` copies of
/// `distinct[i]` (ascending), `n` values in all (n ≥ 1).
fn trimmed_mean_counts(distinct: &[f64], counts: &[usize], n: usize) -> f64 {
    let k = n / 4;
    let (lo, hi) = (k, n - k);
    let (mut cum, mut sum) = (0usize, 0.0);
    for (&v, &c) in distinct.iter().zip(counts) {
        let (from, to) = (cum.max(lo), (cum + c).min(hi));
        if to > from {
            sum += (to - from) as f64 * v;
        }
        cum += c;
        if cum >= hi {
            break;
        }
    }
    sum / (hi - lo) as f64
}

/// P(X > Y) + ½·P(X = Y) for the multisets with `ca[g]` and `cb[g]` copies of the g-th
/// distinct value (ascending), `na` and `nb` values in all.
fn poi_counts(ca: &[usize], cb: &[usize], na: usize, nb: usize) -> f64 {
    let (mut below_b, mut twice) = (0.0, 0.0);
    for (&x, &y) in ca.iter().zip(cb) {
        twice += x as f64 * (2.0 * below_b + y as f64);
        below_b += y as f64;
    }
    twice / (2.0 * na as f64 * nb as f64)
}

/// numpy's `percentile(v, 100·q)` with its default `method="linear"`: for v sorted and
/// h = (len − 1)·q, v[⌊h⌋] + (h − ⌊h⌋)·(v[⌊h⌋ + 1] − v[⌊h⌋]). Reorders `v` (selection, linear
/// time). NaN for an empty `v`.
fn percentile_linear(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = (v.len() - 1) as f64 * q;
    let j = (h.floor() as usize).min(v.len() - 1);
    let frac = h - j as f64;
    let (_, &mut low, rest) = v.select_nth_unstable_by(j, f64::total_cmp);
    if frac == 0.0 || rest.is_empty() {
        return low;
    }
    let high = rest.iter().copied().fold(f64::INFINITY, f64::min);
    low + frac * (high - low)
}

/// The percentile interval (α/2 and 1 − α/2 percentiles, as [`percentile_linear`]) of the
/// replicates.
fn percentile_interval(replicates: &mut [f64], alpha: f64) -> (f64, f64) {
    let lo = percentile_linear(replicates, alpha / 2.0);
    (lo, percentile_linear(replicates, 1.0 - alpha / 2.0))
}

fn bootstrap_arguments_ok(reps: usize, alpha: f64) -> bool {
    (1..=MAX_BOOTSTRAP_REPS).contains(&reps) && alpha > 0.0 && alpha < 1.0
}

/// The (1 − α) stratified-bootstrap percentile interval of the IQM of all runs pooled, as
/// rliable's `get_interval_estimates` with `aggregate_iqm` (task_bootstrap off): each
/// replicate resamples every stratum's runs with replacement (as many as it has), independently
/// of the others, and takes [`iqm`] of the pooled resample; the interval is the α/2 and
/// 1 − α/2 percentiles of the `reps` replicates, numpy's linear interpolation.
///
/// Deterministic: one `Xoshiro256PlusPlus::seed_from_u64(seed)`, drawn replicate by replicate,
/// stratum by stratum. Linear work per replicate (counts per distinct value, no sort) and no
/// allocation in the loop. (NaN, NaN) when there are no runs, any run is NaN, reps is 0 or
/// above [`MAX_BOOTSTRAP_REPS`], or α is not in (0, 1). Strata may differ in size; empty ones
/// are ignored.
pub fn bootstrap_iqm_interval(strata: &[&[f64]], reps: usize, alpha: f64, seed: u64) -> (f64, f64) {
    let n: usize = strata.iter().map(|s| s.len()).sum();
    if n == 0 || !bootstrap_arguments_ok(reps, alpha) || strata.iter().any(|s| has_nan(s)) {
        return (f64::NAN, f64::NAN);
    }
    let (distinct, ids) = rank_groups(strata);
    let mut counts = vec![0usize; distinct.len()];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut replicates = Vec::with_capacity(reps);
    for _ in 0..reps {
        counts.fill(0);
        for s in &ids {
            resample_into(&mut rng, s, &mut counts);
        }
        replicates.push(trimmed_mean_counts(&distinct, &counts, n));
    }
    percentile_interval(&mut replicates, alpha)
}

/// One task of a probability-of-improvement bootstrap: both samples' runs as indices into the
/// task's distinct values.
struct PoiTask {
    groups: usize,
    a: Vec<usize>,
    b: Vec<usize>,
}

impl PoiTask {
    fn new(a: &[f64], b: &[f64]) -> PoiTask {
        let (distinct, mut ids) = rank_groups(&[a, b]);
        let b = ids.pop().unwrap_or_default();
        let a = ids.pop().unwrap_or_default();
        PoiTask {
            groups: distinct.len(),
            a,
            b,
        }
    }
}

/// The (1 − α) stratified-bootstrap percentile interval of [`prob_improvement_tasks`]`(a, b)`,
/// as rliable's `get_interval_estimates` with `probability_of_improvement` (its
/// `StratifiedIndependentBootstrap`): each replicate resamples, within every task, `a`'s runs
/// and `b`'s runs with replacement, independently; the interval is the α/2 and 1 − α/2
/// percentiles of the replicates (numpy's linear interpolation). Seeding, cost and the
/// (NaN, NaN) cases as [`bootstrap_iqm_interval`], plus: no tasks, different task counts, or an
/// empty task sample.
pub fn bootstrap_poi_interval(a: &[&[f64]], b: &[&[f64]], reps: usize, alpha: f64, seed: u64) -> (f64, f64) {
    let bad = |v: &&[f64]| v.is_empty() || has_nan(v);
    if a.is_empty()
        || a.len() != b.len()
        || !bootstrap_arguments_ok(reps, alpha)
        || a.iter().chain(b).any(bad)
    {
        return (f64::NAN, f64::NAN);
    }
    let tasks: Vec<PoiTask> = a.iter().zip(b).map(|(x, y)| PoiTask::new(x, y)).collect();
    let widest = tasks.iter().map(|t| t.groups).max().unwrap_or(0);
    let (mut ca, mut cb) = (vec![0usize; widest], vec![0usize; widest]);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut replicates = Vec::with_capacity(reps);
    for _ in 0..reps {
        let mut sum = 0.0;
        for t in &tasks {
            let (ca, cb) = (&mut ca[..t.groups], &mut cb[..t.groups]);
            ca.fill(0);
            cb.fill(0);
            resample_into(&mut rng, &t.a, ca);
            resample_into(&mut rng, &t.b, cb);
            sum += poi_counts(ca, cb, t.a.len(), t.b.len());
        }
        replicates.push(sum / tasks.len() as f64);
    }
    percentile_interval(&mut replicates, alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(x: f64, y: f64, tol: f64) -> bool {
        (x - y).abs() <= tol * (1.0 + y.abs())
    }

    /// IQM against scipy's `trim_mean(V21[:n], 0.25)` for n = 4, 5, 7, 10, 21: n = 5 and 7 cut
    /// one value per end, 10 two, 21 five — a cut of n/4 rounded, or of 25% of the mass with
    /// fractional weights, gives other numbers for all but n = 4.
    #[test]
    fn iqm_matches_scipy_trim_mean() {
        let v21 = [
            3.2, -1.5, 7.7, 0.4, 12.9, 5.5, 5.5, 2.1, -4.8, 9.3, 6.6, 1.0, 8.8, 3.3, 0.0, 15.2, -2.2, 4.4,
            7.1, 2.9, 11.0,
        ];
        let reference = [
            (4, 1.8),
            (5, 3.766666666666667),
            (7, 4.46),
            (10, 4.066666666666666),
            (21, 4.481818181818182),
        ];
        for (n, m) in reference {
            assert!(close(iqm(&v21[..n]), m, 1e-13), "{n}: {}", iqm(&v21[..n]));
        }
        assert_eq!(iqm(&[7.0]), 7.0);
        assert!(iqm(&[]).is_nan() && iqm(&[1.0, f64::NAN]).is_nan());
    }

    const POI_X: [[f64; 5]; 3] = [
        [1.0, 2.0, 3.0, 3.0, 5.0],
        [10.5, 8.0, 9.1, 12.2, 7.7],
        [0.0, 0.0, 1.0, 1.0, 2.0],
    ];
    const POI_Y: [[f64; 4]; 3] = [[2.0, 3.0, 3.0, 4.0], [9.0, 9.1, 11.0, 6.5], [0.0, 1.0, 1.0, 3.0]];

    /// Against a count by hand and rliable's `metrics.probability_of_improvement` per task and
    /// averaged over tasks; ties count ½, so counting them as 0 or 1 fails.
    #[test]
    fn prob_improvement_matches_rliable() {
        // Task 0 by hand: x = 1: 0; x = 2: tie 2 → ½; x = 3 (twice): > 2, ties 3, 3 → 2 each;
        // x = 5: 4. (0 + ½ + 2 + 2 + 4)/20 = 0.425.
        assert!(close(prob_improvement(&POI_X[0], &POI_Y[0]), 0.425, 1e-15));
        for (t, want) in [(0, 0.425), (1, 0.575), (2, 0.4)] {
            assert!(
                close(prob_improvement(&POI_X[t], &POI_Y[t]), want, 1e-15),
                "task {t}"
            );
        }
        let (x, y): (Vec<&[f64]>, Vec<&[f64]>) = (
            POI_X.iter().map(|v| &v[..]).collect(),
            POI_Y.iter().map(|v| &v[..]).collect(),
        );
        assert!(close(prob_improvement_tasks(&x, &y), 0.4666666666666666, 1e-15));
        assert_eq!(prob_improvement(&POI_X[1], &POI_X[1]), 0.5);
        assert!(prob_improvement(&[], &[1.0]).is_nan() && prob_improvement(&[f64::NAN], &[1.0]).is_nan());
        assert!(prob_improvement_tasks(&x, &y[..2]).is_nan() && prob_improvement_tasks(&[], &[]).is_nan());
    }

    /// The count-based walks of the bootstrap equal the direct functions on the original sample
    /// (every count 1), with ties across strata and tasks.
    #[test]
    fn count_walks_equal_direct_functions() {
        let strata: [&[f64]; 2] = [&[3.0, 1.0, 4.0, 1.0, 5.0], &[9.0, 2.0, 6.0, 5.0, 3.0, 5.0]];
        let (distinct, ids) = rank_groups(&strata);
        let mut counts = vec![0; distinct.len()];
        ids.iter().flatten().for_each(|&i| counts[i] += 1);
        let pooled: Vec<f64> = strata.concat();
        assert!(close(
            trimmed_mean_counts(&distinct, &counts, 11),
            iqm(&pooled),
            1e-15
        ));
        for t in 0..3 {
            let task = PoiTask::new(&POI_X[t], &POI_Y[t]);
            let (mut ca, mut cb) = (vec![0; task.groups], vec![0; task.groups]);
            task.a.iter().for_each(|&i| ca[i] += 1);
            task.b.iter().for_each(|&i| cb[i] += 1);
            let want = prob_improvement(&POI_X[t], &POI_Y[t]);
            assert!(close(poi_counts(&ca, &cb, 5, 4), want, 1e-15), "task {t}");
        }
    }

    /// numpy's `percentile(..., method="linear")`: np.percentile([1, 2, 3, 4, 10], [2.5, 50, 97.5])
    /// = [1.1, 3.0, 9.4].
    #[test]
    fn percentile_is_numpy_linear() {
        for (q, want) in [(0.025, 1.1), (0.5, 3.0), (0.975, 9.4), (0.0, 1.0), (1.0, 10.0)] {
            let mut v = [10.0, 3.0, 1.0, 4.0, 2.0];
            assert!(close(percentile_linear(&mut v, q), want, 1e-14), "{q}");
        }
        assert!(percentile_linear(&mut [], 0.5).is_nan());
    }

    const BOOT_TASKS: [[f64; 10]; 3] = [
        [310.5, 288.1, 295.7, 60.2, 330.4, 301.9, 279.3, 85.6, 312.0, 298.8],
        [
            1520.0, 1610.3, 1490.7, 1702.2, 980.5, 1555.1, 1633.8, 1401.6, 1588.9, 1499.4,
        ],
        [45.3, 51.0, 48.2, 12.7, 55.9, 49.4, 47.7, 50.6, 53.3, 20.1],
    ];
    const BOOT_ONE: [f64; 20] = [
        310.5, 288.1, 295.7, 60.2, 330.4, 301.9, 279.3, 85.6, 312.0, 298.8, 305.2, 71.9, 290.0, 322.7, 284.4,
        299.1, 96.3, 317.5, 308.8, 293.6,
    ];
    const BOOT_X: [[f64; 10]; 3] = [
        [3.1, 2.7, 3.5, 0.4, 3.0, 2.9, 3.3, 0.6, 3.2, 2.8],
        [11.2, 10.4, 12.1, 9.8, 10.9, 11.5, 4.3, 10.0, 11.8, 10.6],
        [0.52, 0.61, 0.48, 0.55, 0.58, 0.12, 0.60, 0.57, 0.50, 0.54],
    ];
    const BOOT_Y: [[f64; 8]; 3] = [
        [2.9, 2.5, 3.0, 0.5, 2.6, 2.8, 2.4, 2.7],
        [10.1, 9.7, 11.0, 10.3, 3.9, 9.9, 10.5, 10.2],
        [0.50, 0.47, 0.53, 0.11, 0.49, 0.51, 0.46, 0.52],
    ];

    // rliable get_interval_estimates(..., reps=50000), 95% (scripts/stats-reference.py).
    const RLIABLE_IQM_TASKS: (f64, f64) = (341.79328125, 472.1125);
    const RLIABLE_IQM_ONE: (f64, f64) = (234.47974999999997, 305.31000000000006);
    const RLIABLE_POI: (f64, f64) = (0.5979166666666668, 0.8666666666666667);

    /// Within 3% of the interval's width of the ends rliable's `get_interval_estimates` gives at
    /// 50,000 replications (its RNG is numpy's, so only Monte Carlo agreement is possible; at
    /// this many replications the ends' MC error is about 0.5% of the width). Resampling the
    /// pooled runs instead of within strata, or the normal-theory interval, misses.
    #[test]
    fn bootstrap_intervals_match_rliable() {
        let within = |(lo, hi): (f64, f64), (rlo, rhi): (f64, f64)| {
            let tol = 0.03 * (rhi - rlo);
            println!(
                "bootstrap ends off by {:.4}, {:.4} of the width",
                (lo - rlo) / (rhi - rlo),
                (hi - rhi) / (rhi - rlo)
            );
            assert!(
                (lo - rlo).abs() <= tol && (hi - rhi).abs() <= tol,
                "({lo}, {hi}) vs ({rlo}, {rhi})"
            );
        };
        let tasks: Vec<&[f64]> = BOOT_TASKS.iter().map(|v| &v[..]).collect();
        within(bootstrap_iqm_interval(&tasks, 50_000, 0.05, 1), RLIABLE_IQM_TASKS);
        within(
            bootstrap_iqm_interval(&[&BOOT_ONE], 50_000, 0.05, 2),
            RLIABLE_IQM_ONE,
        );
        let x: Vec<&[f64]> = BOOT_X.iter().map(|v| &v[..]).collect();
        let y: Vec<&[f64]> = BOOT_Y.iter().map(|v| &v[..]).collect();
        within(bootstrap_poi_interval(&x, &y, 50_000, 0.05, 3), RLIABLE_POI);
    }

    #[test]
    fn bootstrap_is_deterministic_and_rejects_bad_input() {
        let tasks: Vec<&[f64]> = BOOT_TASKS.iter().map(|v| &v[..]).collect();
        assert_eq!(
            bootstrap_iqm_interval(&tasks, 2000, 0.05, 9),
            bootstrap_iqm_interval(&tasks, 2000, 0.05, 9)
        );
        assert_ne!(
            bootstrap_iqm_interval(&tasks, 2000, 0.05, 9),
            bootstrap_iqm_interval(&tasks, 2000, 0.05, 10)
        );
        let nan = |(lo, hi): (f64, f64)| lo.is_nan() && hi.is_nan();
        assert!(nan(bootstrap_iqm_interval(&[], 100, 0.05, 0)));
        assert!(nan(bootstrap_iqm_interval(&[&[]], 100, 0.05, 0)));
        assert!(nan(bootstrap_iqm_interval(&tasks, 0, 0.05, 0)));
        assert!(nan(bootstrap_iqm_interval(
            &tasks,
            MAX_BOOTSTRAP_REPS + 1,
            0.05,
            0
        )));
        assert!(nan(bootstrap_iqm_interval(&tasks, 100, 1.0, 0)));
        assert!(nan(bootstrap_iqm_interval(&[&[1.0, f64::NAN]], 100, 0.05, 0)));
        assert!(nan(bootstrap_poi_interval(&tasks, &tasks[..2], 100, 0.05, 0)));
        assert!(nan(bootstrap_poi_interval(&[&[1.0]], &[&[]], 100, 0.05, 0)));
        // One run per stratum: every replicate is the sample itself.
        assert_eq!(
            bootstrap_iqm_interval(&[&[4.0], &[4.0]], 100, 0.05, 0),
            (4.0, 4.0)
        );
    }
}
