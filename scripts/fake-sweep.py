#!/usr/bin/env python3
"""A synthetic decision sweep for timing `psoc sweep report` and `psoc sweep power`.

Plans a grid of 51 keep rates x 20 seeds (1,020 runs, one look) into DIR with the given psoc
binary, then marks every run finished with a fake 100-epoch progress.csv (an evaluation every
5th epoch, returns drawn with a fixed seed). Nothing is trained.

usage: scripts/fake-sweep.py PSOC DIR
"""
import json
import os
import random
import subprocess
import sys

psoc, out = sys.argv[1], sys.argv[2]
keeps = [round(0.5 + 0.01 * i, 2) for i in range(50)] + [1.0]
grid = {
    "format": "psoc-sweep/1",
    "name": "fake-1020",
    "base": {"algo": "ddpg", "env": "Pendulum-v1", "epochs": 100, "dropout_at": "input",
             "evaluation": {"every": 5, "steps": 1000}},
    "axes": {"keep": keeps},
    "decision": {"metric": "auc", "control": {"keep": 1.0}, "delta": 30.0,
                 "seeds": {"first": 1, "n0": 20, "n_max": 20}},
}
os.makedirs(out, exist_ok=False)
with open(os.path.join(out, "grid.json"), "w") as f:
    json.dump(grid, f)
subprocess.run([psoc, "sweep", "plan", os.path.join(out, "grid.json"), "--out", os.path.join(out, "sw")], check=True)
rng = random.Random(1)
sw = os.path.join(out, "sw")
for line in open(os.path.join(sw, "runs.csv")).read().splitlines()[1:]:
    _, folder, keep, seed = line.split(",")
    level = 200 + 40 * rng.gauss(0, 1) + 30 * float(keep)
    rows = ["Epoch,AverageReturn,EnvSteps"]
    for e in range(100):
        v = level * (e + 1) / 100 + rng.gauss(0, 10) if (e + 1) % 5 == 0 else float("nan")
        rows.append(f"{e},{v},{(e + 1) * 1000}")
    d = os.path.join(sw, folder)
    with open(os.path.join(d, "progress.csv"), "w") as f:
        f.write("\n".join(rows).replace("nan", "NaN") + "\n")
    with open(os.path.join(d, "done.json"), "w") as f:
        f.write("{}")
