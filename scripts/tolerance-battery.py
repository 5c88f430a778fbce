#!/usr/bin/env python3
"""The tolerance study's hardware axis on another architecture: the battery per non-ideality level.

    python3 scripts/tolerance-battery.py BASE.json --keep P --out DIR [--psoc BIN] [--prefix NAME]

Makes one psoc-hw/1 file per level of the co-design tolerance study (AR(1) correlation by noise
bandwidth, common-mode fraction, per-lane threshold offsets; the same physical levels as
docs/experiments/hw/tolerance/) from BASE, each differing from BASE only in those fields, into
DIR/hw/. Then runs `psoc masks analyze` on 5 streams (seeds 1-5) of 2^20 bits at keep P,
alpha = 0.01, for BASE and every level, keeps every stream's verdict and
per-test adjusted p-values in DIR/battery.json, and
writes DIR/battery.md: per level the verdict (FAIL when a majority of the 5 streams fail, as
the study's report decides), the tests failing in a majority, the resolved AR(1) rho of the
correlation levels and stream 1's lane keep rates. Files are written whole (temporary name, then
rename); the same BASE, P and binary give the same files.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

# (kind, level label, file suffix, fields of mask_generator.pcmos to set)
LEVELS = [
    ("AR(1) correlation", "B = 25 MHz", "corr-25mhz", {"noise.bandwidth_hz": 25e6, "nonideal.temporal_correlation": True}),
    ("AR(1) correlation", "B = 10 MHz", "corr-10mhz", {"noise.bandwidth_hz": 10e6, "nonideal.temporal_correlation": True}),
    ("AR(1) correlation", "B = 5 MHz", "corr-5mhz", {"noise.bandwidth_hz": 5e6, "nonideal.temporal_correlation": True}),
    ("AR(1) correlation", "B = 2 MHz", "corr-2mhz", {"noise.bandwidth_hz": 2e6, "nonideal.temporal_correlation": True}),
    ("common mode", "0.05", "common-0.05", {"nonideal.common_mode_fraction": 0.05}),
    ("common mode", "0.1", "common-0.1", {"nonideal.common_mode_fraction": 0.1}),
    ("common mode", "0.2", "common-0.2", {"nonideal.common_mode_fraction": 0.2}),
    ("common mode", "0.4", "common-0.4", {"nonideal.common_mode_fraction": 0.4}),
    ("lane offsets", "σ = 17 mV", "offset-17mv", {"nonideal.offset_sigma_v": 0.017}),
    ("lane offsets", "σ = 50 mV", "offset-50mv", {"nonideal.offset_sigma_v": 0.05}),
    ("lane offsets", "σ = 100 mV", "offset-100mv", {"nonideal.offset_sigma_v": 0.1}),
]
SEEDS = [1, 2, 3, 4, 5]
BITS = 1 << 20
ALPHA = 0.01


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def variant(base: dict, name: str, fields: dict, what: str) -> dict:
    m = json.loads(json.dumps(base))
    m["name"] = name
    m["description"] = f"{base['name']} with {what}; one level of the tolerance study's hardware axis (scripts/tolerance-battery.py)."
    pcmos = m["mask_generator"]["pcmos"]
    for dotted, value in fields.items():
        node = pcmos
        *parents, leaf = dotted.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return m


def battery(psoc: str, hw: Path, keep: float, seed: int) -> dict:
    r = subprocess.run(
        [psoc, "masks", "analyze", "--hw", str(hw), "--keep", str(keep), "--seed", str(seed),
         "--bits", str(BITS), "--alpha", str(ALPHA), "--json"],
        capture_output=True, text=True)
    # Exit 3 is a failed test, a result; anything else is an error.
    if r.returncode not in (0, 3):
        sys.exit(f"{hw}: psoc masks analyze exited {r.returncode}: {r.stderr.strip()}")
    return json.loads(r.stdout)


def brief(seed: int, r: dict) -> dict:
    """What battery.json keeps of a stream's report: its verdict, keep rate and each test's
    adjusted p-value and verdict (the full report is `psoc masks analyze --json`'s)."""
    return {"seed": seed, "verdict": r["verdict"], "keep_rate": r["keep_rate"],
            "tests": [{"name": t["name"], "p_adjusted": t["p_adjusted"], "verdict": t["verdict"]}
                      for t in r["tests"]]}


def rho(psoc: str, hw: Path) -> str:
    r = subprocess.run([psoc, "hw", "show", str(hw)], capture_output=True, text=True, check=True)
    for line in r.stdout.splitlines():
        if line.strip().startswith("noise AR(1) ρ") and "simulated ρ = " in line:
            return "ρ = " + line.split("simulated ρ = ")[1].strip()
    return ""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", type=Path)
    ap.add_argument("--keep", type=float, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--psoc", default="target/release/psoc")
    ap.add_argument("--prefix", help="name prefix of the variants (default: the base's name)")
    a = ap.parse_args()
    if not (0.5 < a.keep < 1.0):
        sys.exit(f"--keep: value {a.keep} is out of range; valid: (0.5, 1)")
    base = json.loads(a.base.read_text())
    prefix = a.prefix or base["name"]
    rows = [("none", "0", a.base, {}, "")]
    for kind, label, suffix, fields in LEVELS:
        what = f"{kind} at {label}"
        m = variant(base, f"{prefix}-{suffix}", fields, what)
        path = a.out / "hw" / f"{prefix}-{suffix}.json"
        write_atomic(path, json.dumps(m, indent=2) + "\n")
        rows.append((kind, label, path, fields, suffix))
    lines = [
        f"Battery per non-ideality level on `{base['name']}` at keep {a.keep}: {len(SEEDS)} streams "
        f"(seeds {SEEDS[0]}-{SEEDS[-1]}) of 2^20 bits each, alpha = {ALPHA} family-wise (Holm); "
        "FAIL when a majority of the streams fail. Made by `scripts/tolerance-battery.py`.",
        "",
        "| non-ideality | level | AR(1) | battery (streams failed of 5) | tests failing in a majority | lane keep rates (stream 1) |",
        "|---|---|---|---|---|---|",
    ]
    every = []
    for kind, label, path, _fields, suffix in rows:
        reports = [battery(a.psoc, path, a.keep, s) for s in SEEDS]
        every.append({"non_ideality": kind, "level": label, "hw_file": str(path),
                      "streams": [brief(s, r) for s, r in zip(SEEDS, reports)]})
        failed = sum(r["verdict"] == "fail" for r in reports)
        counts: dict = {}
        for r in reports:
            for t in r["tests"]:
                if t["verdict"] == "fail":
                    counts[t["name"]] = counts.get(t["name"], 0) + 1
        majority = [f"`{n}` ({c})" for n, c in counts.items() if 2 * c > len(SEEDS)]
        lanes = next((t["detail"].get("lane_keep_rate") for t in reports[0]["tests"]
                      if t["name"] == "per_lane_bias"), None)
        spread = f"{min(lanes):.4f} – {max(lanes):.4f}" if lanes else "—"
        verdict = "FAIL" if 2 * failed > len(SEEDS) else ("PASS" if failed == 0 else "WEAK")
        lines.append(f"| {kind} | {label} | {rho(a.psoc, path) if suffix.startswith('corr') else '—'} | "
                     f"{verdict} ({failed}/5) | {', '.join(majority) or '—'} | {spread} |")
    write_atomic(a.out / "battery.json", json.dumps({"keep_p": a.keep, "bits": BITS, "alpha": ALPHA,
                                                     "seeds": SEEDS, "levels": every}, separators=(",", ":")) + "\n")
    write_atomic(a.out / "battery.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
