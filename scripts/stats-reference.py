#!/usr/bin/env python3
"""Reference numbers for the tests of src/sweep/stats.rs and src/sweep/sequential.rs.

Run it in a virtual environment with the reference libraries:

    python3 -m venv /tmp/statsvenv
    /tmp/statsvenv/bin/pip install scipy statsmodels rliable "pandas<3"
    /tmp/statsvenv/bin/python scripts/stats-reference.py            # everything (~15 min)
    /tmp/statsvenv/bin/python scripts/stats-reference.py --no-bootstrap   # skip rliable's bootstrap

(rliable 1.2.0 imports arch 7.2.0, which fails to import with pandas 3: hence "pandas<3".)
The numbers were made with scipy 1.17.1, statsmodels 0.15.0, rliable 1.2.0 (arch 7.2.0, pandas
2.3.3, numpy 2.4) and pasted
into the Rust tests, each block under a comment naming this script. The fixed data below are the
same literals the Rust tests use; change both together.

What each block is checked against:
  * TOST: statsmodels `ttost_ind(a, b, -delta, delta, usevar="unequal")`;
  * Welch's 90% interval: scipy `ttest_ind(a, b, equal_var=False).confidence_interval(0.90)`;
  * IQM: scipy `trim_mean(v, 0.25)` (rliable's `aggregate_iqm`);
  * probability of improvement: rliable `metrics.probability_of_improvement` (Mann-Whitney U/nm);
  * stratified bootstrap percentile intervals: rliable `get_interval_estimates` (50,000 reps);
  * noncentral t CDF: scipy `stats.nct.cdf` (Boost's algorithm);
  * power and sample size of the superiority test: statsmodels `TTestIndPower`;
  * power of TOST with equal n and common sd: statsmodels has none for two independent means
    (`statsmodels.stats.power` has only superiority powers, `tt_ind_solve_power` included;
    `oneway.power_equivalence_oneway` is Wellek's F-based test, not TOST), so this script
    integrates the exact formula with scipy `quad` as an independent implementation (the Rust
    test also checks it by Monte Carlo);
  * group-sequential boundaries: Lan-DeMets spending, solved look by look with scipy's
    multivariate normal CDF (Genz) of the z-statistics, corr(Z_j, Z_k) = sqrt(t_j / t_k) -- an
    implementation independent of the recursive integration in sequential.rs. Genz's
    algorithm is randomized quasi-Monte Carlo: the z-bounds vary by up to about 1e-5 from run to
    run (the Rust test allows 2e-5); everything else prints the same numbers every run.
"""

import argparse
import math
import sys

import numpy as np
from scipy import integrate, optimize, stats
from statsmodels.stats.power import TTestIndPower
from statsmodels.stats.weightstats import ttost_ind

# ---- fixed data (same literals as the Rust tests) ----------------------------------------------
A = [312.4, 287.9, 301.2, 295.6, 330.1, 276.8, 305.3, 298.7]
B = [290.2, 305.8, 281.4, 299.9, 310.6, 268.3, 293.1]
TOST_DELTAS = [5.0, 15.0, 30.0, 60.0]

V21 = [3.2, -1.5, 7.7, 0.4, 12.9, 5.5, 5.5, 2.1, -4.8, 9.3, 6.6, 1.0, 8.8, 3.3, 0.0, 15.2, -2.2,
       4.4, 7.1, 2.9, 11.0]
IQM_NS = [4, 5, 7, 10, 21]

POI_X = [[1.0, 2.0, 3.0, 3.0, 5.0], [10.5, 8.0, 9.1, 12.2, 7.7], [0.0, 0.0, 1.0, 1.0, 2.0]]
POI_Y = [[2.0, 3.0, 3.0, 4.0], [9.0, 9.1, 11.0, 6.5], [0.0, 1.0, 1.0, 3.0]]

BOOT_TASKS = [
    [310.5, 288.1, 295.7, 60.2, 330.4, 301.9, 279.3, 85.6, 312.0, 298.8],
    [1520.0, 1610.3, 1490.7, 1702.2, 980.5, 1555.1, 1633.8, 1401.6, 1588.9, 1499.4],
    [45.3, 51.0, 48.2, 12.7, 55.9, 49.4, 47.7, 50.6, 53.3, 20.1],
]
BOOT_ONE = [310.5, 288.1, 295.7, 60.2, 330.4, 301.9, 279.3, 85.6, 312.0, 298.8,
            305.2, 71.9, 290.0, 322.7, 284.4, 299.1, 96.3, 317.5, 308.8, 293.6]
BOOT_X = [
    [3.1, 2.7, 3.5, 0.4, 3.0, 2.9, 3.3, 0.6, 3.2, 2.8],
    [11.2, 10.4, 12.1, 9.8, 10.9, 11.5, 4.3, 10.0, 11.8, 10.6],
    [0.52, 0.61, 0.48, 0.55, 0.58, 0.12, 0.60, 0.57, 0.50, 0.54],
]
BOOT_Y = [
    [2.9, 2.5, 3.0, 0.5, 2.6, 2.8, 2.4, 2.7],
    [10.1, 9.7, 11.0, 10.3, 3.9, 9.9, 10.5, 10.2],
    [0.50, 0.47, 0.53, 0.11, 0.49, 0.51, 0.46, 0.52],
]
BOOT_REPS = 50_000

NCT_DF = [2, 3, 7, 20, 61, 200]
NCT_NCP = [-10.0, -4.5, -1.0, 0.0, 0.7, 3.0, 10.0]
NCT_T = [-12.0, -2.5, 0.0, 1.2, 4.0, 11.0]

# (effect size = diff/sd, n per arm, alpha)
POWER_CASES = [(0.5, 20, 0.05), (1.0, 5, 0.05), (1.3, 12, 0.01), (0.2, 60, 0.05), (2.5, 3, 0.10),
               (-0.8, 15, 0.05)]
# (effect size, alpha, power)
N_CASES = [(0.5, 0.05, 0.8), (1.0, 0.05, 0.8), (1.0, 0.01, 0.9), (2.0, 0.05, 0.8),
           (0.3, 0.05, 0.8), (0.8, 0.00625, 0.8)]
# (sd, n, delta, true diff, alpha)
EQUIV_CASES = [(1.0, 10, 1.0, 0.0, 0.05), (1.0, 10, 1.0, 0.3, 0.05), (2.0, 20, 1.5, -0.5, 0.05),
               (1.0, 5, 1.0, 0.0, 0.05), (1.0, 20, 1.0, 0.0, 0.00625), (1.0, 40, 0.5, 0.1, 0.025)]

# (spending, alpha, fractions, two_sided)
GS_CASES = [
    ("obrien-fleming", 0.05, [0.5, 1.0], True),
    ("obrien-fleming", 0.05, [1 / 3, 2 / 3, 1.0], True),
    ("obrien-fleming", 0.05, [0.25, 0.5, 0.75, 1.0], True),
    ("pocock", 0.05, [1 / 3, 2 / 3, 1.0], True),
    ("obrien-fleming", 0.025, [0.5, 1.0], False),
    ("obrien-fleming", 0.025, [1 / 3, 2 / 3, 1.0], False),
    ("pocock", 0.025, [0.25, 0.5, 0.75, 1.0], False),
    ("obrien-fleming", 0.00625, [0.3, 0.55, 0.8], False),
    ("obrien-fleming", 0.00625, [0.25, 0.5, 0.75, 1.0], True),
]


def rust_f64(x):
    return repr(float(x))


def tost_block():
    print("// TOST: statsmodels ttost_ind(A, B, -delta, delta, usevar='unequal')")
    print("//   (delta, p, p_lower = p1, p_upper = p2, df)")
    for d in TOST_DELTAS:
        p, (t1, p1, df1), (t2, p2, df2) = ttost_ind(np.array(A), np.array(B), -d, d,
                                                    usevar="unequal")
        print(f"({rust_f64(d)}, {rust_f64(p)}, {rust_f64(p1)}, {rust_f64(p2)}, {rust_f64(df1)}),")
    r = stats.ttest_ind(A, B, equal_var=False)
    ci = r.confidence_interval(0.90)
    print("// Welch 90%: scipy ttest_ind(A, B, equal_var=False).confidence_interval(0.90)")
    print(f"({rust_f64(ci.low)}, {rust_f64(ci.high)})  df = {rust_f64(r.df)}")


def iqm_block():
    print("// IQM: scipy trim_mean(V21[:n], 0.25) for n in", IQM_NS)
    for n in IQM_NS:
        print(f"({n}, {rust_f64(stats.trim_mean(np.array(V21[:n]), 0.25))}),")


def poi_block():
    from rliable import metrics
    X = np.array(POI_X).T  # runs x tasks
    Y = np.array(POI_Y).T
    print("// POI: rliable metrics.probability_of_improvement, per task then all tasks")
    for k in range(3):
        v = metrics.probability_of_improvement(X[:, k:k + 1], Y[:, k:k + 1])
        print(f"task {k}: {rust_f64(v)}")
    print(f"all: {rust_f64(metrics.probability_of_improvement(X, Y))}")


def bootstrap_block():
    from rliable import library as rly
    from rliable import metrics
    print(f"// Bootstrap: rliable get_interval_estimates, {BOOT_REPS} reps, 95%, seed 0")
    np.random.seed(0)
    iqm = lambda x: np.array([metrics.aggregate_iqm(x)])
    m3 = np.array(BOOT_TASKS).T
    m1 = np.array(BOOT_ONE).reshape(-1, 1)
    for name, m in (("iqm 3 tasks", m3), ("iqm 1 task", m1)):
        pt, ci = rly.get_interval_estimates({"k": m}, iqm, reps=BOOT_REPS,
                                            random_state=np.random.RandomState(0))
        print(f"{name}: point {rust_f64(pt['k'][0])}, interval ({rust_f64(ci['k'][0][0])}, "
              f"{rust_f64(ci['k'][1][0])})")
    poi = lambda x, y: np.array([metrics.probability_of_improvement(x, y)])
    X, Y = np.array(BOOT_X).T, np.array(BOOT_Y).T
    pt, ci = rly.get_interval_estimates({"k": [X, Y]}, poi, reps=BOOT_REPS,
                                        random_state=np.random.RandomState(0))
    print(f"poi 3 tasks: point {rust_f64(pt['k'][0])}, interval ({rust_f64(ci['k'][0][0])}, "
          f"{rust_f64(ci['k'][1][0])})")


def nct_block():
    # The file tests/data/stats/nct_scipy.csv (read by src/stats/power.rs's test).
    print("# scipy stats.nct.cdf(t, df, ncp), from scripts/stats-reference.py (its nct block); "
          "the note says where scipy's cdf is nan")
    print("df,ncp,t,cdf,note")
    for df in NCT_DF:
        for ncp in NCT_NCP:
            for t in NCT_T:
                v = stats.nct.cdf(t, df, ncp)
                note = ""
                if math.isnan(v):
                    # Boost's nct CDF gives nan for some values far below 1e-20; the reflection
                    # F(t; df, ncp) = sf(-t; df, -ncp) gives them (as 0).
                    v = stats.nct.sf(-t, df, -ncp)
                    note = "scipy cdf: nan; sf(-t, df, -ncp)"
                print(f"{df}.0,{rust_f64(ncp)},{rust_f64(t)},{rust_f64(v)},{note}")


def power_block():
    pw = TTestIndPower()
    print("// power: statsmodels TTestIndPower().power(effect_size, nobs1=n, alpha, ratio=1,")
    print("//   alternative='two-sided'); rows (effect, n, alpha, power)")
    for es, n, a in POWER_CASES:
        v = pw.power(effect_size=es, nobs1=n, alpha=a, ratio=1.0, alternative="two-sided")
        print(f"({rust_f64(es)}, {n}, {rust_f64(a)}, {rust_f64(v)}),")
    print("// n: ceil(statsmodels TTestIndPower().solve_power(effect_size, alpha=, power=));")
    print("//   rows (effect, alpha, power, n, fractional n)")
    for es, a, p in N_CASES:
        v = pw.solve_power(effect_size=es, nobs1=None, alpha=a, power=p, ratio=1.0,
                           alternative="two-sided")
        print(f"({rust_f64(es)}, {rust_f64(a)}, {rust_f64(p)}, {math.ceil(v)}),  // {v!r}")


def tost_power(sd, n, delta, diff, alpha):
    """Exact power of the pooled-variance TOST: an integral over s = sd_hat / sd."""
    df = 2 * n - 2
    k = sd * math.sqrt(2.0 / n)
    tc = stats.t.ppf(1 - alpha, df)
    hi = delta / (k * tc)
    chi = stats.chi(df, scale=1 / math.sqrt(df))

    def f(s):
        up = stats.norm.cdf((delta - diff) / k - tc * s)
        lo = stats.norm.cdf((-delta - diff) / k + tc * s)
        return chi.pdf(s) * max(0.0, up - lo)

    v, _ = integrate.quad(f, 0.0, hi, epsabs=1e-13, epsrel=1e-12, limit=200)
    return v


def equiv_block():
    print("// TOST power, exact integral with scipy quad; rows (sd, n, delta, diff, alpha, power)")
    for sd, n, d, diff, a in EQUIV_CASES:
        print(f"({rust_f64(sd)}, {n}, {rust_f64(d)}, {rust_f64(diff)}, {rust_f64(a)}, "
              f"{rust_f64(tost_power(sd, n, d, diff, a))}),")


def spent(name, alpha, t):
    if name == "obrien-fleming":
        return 2.0 * stats.norm.sf(stats.norm.isf(alpha / 2) / math.sqrt(t))
    return alpha * math.log(1.0 + (math.e - 1.0) * t)


def continuation(bounds, fractions, two_sided):
    """P(no crossing at any of the looks) for z-bounds, by scipy's multivariate normal CDF."""
    k = len(bounds)
    cov = np.array([[math.sqrt(min(a, b) / max(a, b)) for b in fractions[:k]]
                    for a in fractions[:k]])
    upper = np.array(bounds)
    lower = -upper if two_sided else np.full(k, -np.inf)
    if k == 1:
        return stats.norm.cdf(upper[0]) - (stats.norm.cdf(lower[0]) if two_sided else 0.0)
    mvn = stats.multivariate_normal(mean=np.zeros(k), cov=cov, allow_singular=False,
                                    maxpts=2_000_000 * k, abseps=1e-11, releps=1e-11)
    return mvn.cdf(upper, lower_limit=lower)


def gs_block():
    print("// Group-sequential: Lan-DeMets spending, bounds solved with scipy multivariate_normal")
    print("//   rows: spending, alpha, fractions, two_sided -> z bounds; nominal p levels")
    for name, alpha, fr, two in GS_CASES:
        bounds = []
        for k, t in enumerate(fr):
            target = spent(name, alpha, t)

            def g(c):
                return 1.0 - continuation(bounds + [c], fr, two) - target

            bounds.append(optimize.brentq(g, 0.5, 12.0, xtol=1e-12))
        levels = [2 * stats.norm.sf(c) if two else stats.norm.sf(c) for c in bounds]
        print(f"{name} {alpha} {[round(t, 6) for t in fr]} two_sided={two}")
        print("  z:", ", ".join(f"{c:.6f}" for c in bounds))
        print("  p:", ", ".join(repr(float(p)) for p in levels))
    # Classical O'Brien-Fleming (1979): bounds C*sqrt(K/k); the published C for K = 2, 3.
    for kk in (2, 3):
        fr = [(i + 1) / kk for i in range(kk)]

        def h(c):
            bs = [c * math.sqrt(kk / (i + 1)) for i in range(kk)]
            return 1.0 - continuation(bs, fr, True) - 0.05

        c = optimize.brentq(h, 1.5, 3.0, xtol=1e-12)
        print(f"classical OBF K={kk}: C = {c:.6f}, bounds",
              ", ".join(f"{c * math.sqrt(kk / (i + 1)):.4f}" for i in range(kk)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-bootstrap", action="store_true", help="skip rliable's bootstrap")
    args = ap.parse_args()
    tost_block()
    iqm_block()
    poi_block()
    if not args.no_bootstrap:
        bootstrap_block()
    nct_block()
    power_block()
    equiv_block()
    gs_block()
    return 0


if __name__ == "__main__":
    sys.exit(main())
