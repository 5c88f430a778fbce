#!/usr/bin/env python3
"""Keep the committed results store small (docs/sweeps.md, "The results store").

Every run folder under results/ keeps in git what a report, a test or a study reads:
config.json, progress.csv, done.json (and a grid's sweep.json, runs.csv, looks.json, reports).
Of the two large per-run files no report reads:
  * host-formats.jsonl (the fixed host's per-epoch formats, ~150 kB a run) is never kept;
  * policy.json (the trained actor, ~32 kB a run) is kept for one run per setting, the one with
    the smallest seed, plus the runs named in KEEP (inputs of a committed study).
Both are ignored by .gitignore, so a new run adds neither; a kept policy is added with `git add -f`.
Packed grids (DIR/pack.zst, `psoc sweep pack`) hold their kept files inside the pack and are
skipped here: run this before packing a grid.
Any dropped file is re-made bit for bit by running its run again:
    psoc train --config RUN/config.json --out NEW      (about 30 s a DDPG run, 1-2 min a TRPO run)

    python3 scripts/run-store.py            # list what would change
    python3 scripts/run-store.py --apply    # untrack the rest, force-add the kept policies
"""
import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "results"
# (grid, setting column, value, seeds): policies a committed study reads beyond one per setting.
KEEP = [("tolerance-ddpg", "masks", "ideal", {1, 2, 3})]  # scripts/exploration-signature.sh


def tracked():
    out = subprocess.run(["git", "ls-files", "-z", "results"], cwd=ROOT,
                         check=True, capture_output=True).stdout.decode()
    return {p for p in out.split("\0") if p}


def kept_policies():
    keep = set()
    for table in sorted(RUNS.glob("*/runs.csv")):
        grid = table.parent
        with open(table, newline="") as f:
            rows = list(csv.DictReader(f))
        first = {}
        for r in rows:
            policy = grid / r["folder"] / "policy.json"
            if not (grid / r["folder"] / "done.json").exists() or not policy.exists():
                continue
            setting = tuple((k, v) for k, v in r.items() if k not in ("index", "folder", "seed"))
            seed = int(r["seed"])
            if setting not in first or seed < first[setting][0]:
                first[setting] = (seed, policy)
            for name, col, val, seeds in KEEP:
                if grid.name == name and r.get(col) == val and seed in seeds:
                    keep.add(policy)
        keep.update(p for _, p in first.values())
    return {str(p.relative_to(ROOT)) for p in keep}


def main():
    apply = "--apply" in sys.argv[1:]
    have = tracked()
    keep = kept_policies()
    drop = sorted(p for p in have
                  if p.endswith("/host-formats.jsonl") or (p.endswith("/policy.json") and p not in keep))
    add = sorted(keep - have)
    print(f"{len(drop)} files to untrack, {len(add)} kept policies to add, {len(keep)} policies kept")
    if apply:
        for i in range(0, len(drop), 200):
            subprocess.run(["git", "rm", "--cached", "-q", "--"] + drop[i:i + 200], cwd=ROOT, check=True)
        for i in range(0, len(add), 200):
            subprocess.run(["git", "add", "-f", "--"] + add[i:i + 200], cwd=ROOT, check=True)


if __name__ == "__main__":
    main()
