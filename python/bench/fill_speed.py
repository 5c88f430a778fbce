#!/usr/bin/env python3
"""Time a (1024 × 256) mask fill through the Python package, per call and per bit, for the
figures docs/PERFORMANCE.md sets beside the Rust bench (`cargo bench --features bench --bench masks`).

    python3 python/bench/fill_speed.py              # every case, best of 7 rounds
    python3 python/bench/fill_speed.py --rounds 15 --json out.json

Cases: `fill` (a new bool array each call), `fill_into` (a preallocated bool array) and
`fill_words` (packed uint64) for the ideal source at p = 0.8 and p = ½ and the pcmos-sa1100
coprocessor at p = 0.8. Each round times enough calls to last about 0.2 s; the best round
stands for the machine, the median for its load. One thread; the load average is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import psoc

REPO = Path(__file__).resolve().parents[2]
ROWS, UNITS = 1024, 256
BITS = ROWS * UNITS


def time_call(f, rounds: int) -> tuple[float, float]:
    """(best, median) seconds per call over `rounds` rounds of ≈0.2 s each."""
    f()
    t0 = time.perf_counter()
    f()
    one = max(time.perf_counter() - t0, 1e-7)
    k = max(1, int(0.2 / one))
    per = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(k):
            f()
        per.append((time.perf_counter() - t0) / k)
    return min(per), statistics.median(per)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--json", type=Path, help="also write the figures here")
    a = ap.parse_args()
    sources = {
        "ideal p=0.8": ("ideal", 0.8),
        "ideal p=0.5": ("ideal", 0.5),
        "pcmos-sa1100 p=0.8": (f"hw:{REPO / 'hw-models' / 'pcmos-sa1100.json'}", 0.8),
    }
    out = np.zeros((ROWS, UNITS), dtype=bool)
    rows = []
    print(f"load average before: {os.getloadavg()}; {platform.processor() or platform.machine()}; numpy {np.__version__}")
    print(f"{'source':<20} {'call':<11} {'best µs':>9} {'median µs':>10} {'ns/bit':>8} {'Gbit/s':>8}")
    for name, (spec, keep) in sources.items():
        src = psoc.MaskSource(spec, keep=keep, seed=1)
        for call, f in [
            ("fill", lambda: src.fill(ROWS, UNITS)),
            ("fill_into", lambda: src.fill_into(out)),
            ("fill_words", lambda: src.fill_words(BITS)),
        ]:
            best, med = time_call(f, a.rounds)
            row = {
                "source": name,
                "call": call,
                "best_s": best,
                "median_s": med,
                "ns_per_bit": best / BITS * 1e9,
                "gbit_per_s": BITS / best / 1e9,
            }
            rows.append(row)
            print(f"{name:<20} {call:<11} {best * 1e6:9.1f} {med * 1e6:10.1f} {row['ns_per_bit']:8.4f} {row['gbit_per_s']:8.2f}")
    print(f"load average after: {os.getloadavg()}")
    if a.json:
        a.json.write_text(json.dumps({"bits": BITS, "rows": rows, "loadavg": os.getloadavg()}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
