//! Where a hardware source's lanes can reach Δa across steps: the unit pairs of two steps whose
//! mask bits come from one lane, or from one coprocessor cycle.

use serde::Serialize;

/// Unit pairs (unit j at step t, unit j′ at step t+k) whose mask bits come from the same lane
/// of a hardware source: where a lane's own temporal correlation can reach Δa.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneShare {
    /// Lag k, steps.
    pub lag: usize,
    /// Pairs (j, j′) with both bits from one lane (the same for every t).
    pub unit_pairs: usize,
    /// Those pairs' distance in the lane's own evaluations (coprocessor cycles), distinct values.
    pub cycles_apart: Vec<u64>,
    /// Pairs whose bits come from one coprocessor cycle (where common-mode noise can reach Δa),
    /// averaged over the phases of the step in the lane stream.
    pub same_cycle_pairs: f64,
}

/// [`LaneShare`] for lags 1 ..= `max_lag` when each step takes `bits` consecutive bits of a
/// stream in which bit i comes from lane i mod `lanes` of cycle ⌊i / lanes⌋ (the acting path's
/// order, [`crate::mask::MaskSource::fill`] per step). Lags with neither kind of pair are left out.
pub fn lane_sharing(bits: usize, lanes: usize, max_lag: usize) -> Vec<LaneShare> {
    let (b, l) = (bits as u64, lanes.max(1) as u64);
    // The step's offset in the lane stream, b·t mod l, repeats every l / gcd(b, l) steps.
    let gcd = |mut a: u64, mut c: u64| {
        while c != 0 {
            (a, c) = (c, a % c);
        }
        a
    };
    let phases = l / gcd(b.max(1), l);
    (1..=max_lag as u64)
        .filter_map(|k| {
            let mut pairs = 0;
            let mut apart = Vec::new();
            let mut same = 0u64;
            for j in 0..b {
                for jp in 0..b {
                    let diff = k * b + jp - j; // > 0: k·b ≥ b > j
                    if diff % l == 0 {
                        pairs += 1;
                        if !apart.contains(&(diff / l)) {
                            apart.push(diff / l);
                        }
                    }
                    for t in 0..phases {
                        if (t * b + j) / l == ((t + k) * b + jp) / l {
                            same += 1;
                        }
                    }
                }
            }
            apart.sort_unstable();
            let same_cycle_pairs = same as f64 / phases as f64;
            (pairs > 0 || same > 0).then_some(LaneShare {
                lag: k as usize,
                unit_pairs: pairs,
                cycles_apart: apart,
                same_cycle_pairs,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_geometry_of_the_acting_stream() {
        // 32 bits a step on 32 lanes: unit j is always lane j, one evaluation apart at lag 1.
        let l = lane_sharing(32, 32, 3);
        assert_eq!(l[0].lag, 1);
        assert_eq!((l[0].unit_pairs, l[0].cycles_apart.clone()), (32, vec![1]));
        // Hopper's 11 input bits on 32 lanes: no pair shares a lane at lag 1; at lag 3 ten pairs
        // (j′ = j − 1) are one evaluation apart; 11·3 = 33 ≡ 1 (mod 32).
        let h = lane_sharing(11, 32, 10);
        let lag = |k: usize| h.iter().find(|x| x.lag == k).map_or(0, |x| x.unit_pairs);
        assert_eq!(lag(1), 0);
        assert_eq!(lag(2), 1);
        assert_eq!(lag(3), 10);
        assert_eq!(lag(6), 9);
        assert_eq!(lag(9), 8);
        assert_eq!(lag(4), 0);
        // Lag 1 shares cycles (common mode reaches it): steps t and t+1 often sit in one word.
        assert!(h[0].lag == 1 && h[0].same_cycle_pairs > 10.0, "{:?}", h[0]);
    }
}
