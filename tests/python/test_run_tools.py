"""psoc's run folders as the reinforcement-learning tools read them (issue 21, part 3):

* viskit's loader (`viskit.core.load_exps_data`) reads a sweep's run folders (progress.csv and
  variant.json) and splits them on the grid's axes;
* tbparse (over TensorBoard's own event reader) reads back `psoc train --tensorboard`'s events:
  the tags, the values of progress.csv and env steps as the step, and a killed and resumed run
  holds every step once;
* rliable's `get_interval_estimates` runs on `psoc sweep report`'s scores.json.

They call the release binary (`target/release/psoc`, or $PSOC_BIN) on PointMass, the built-in
task, in small runs of a few seconds. `make test-tools` installs the tools and runs them.
"""

import csv
import json
import math
import os
import pathlib
import signal
import subprocess
import time

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PSOC = pathlib.Path(os.environ.get("PSOC_BIN", ROOT / "target" / "release" / "psoc"))

pytestmark = pytest.mark.skipif(
    not PSOC.is_file(),
    reason=f"{PSOC} is not built: run `cargo build --release` (or `make build`) first",
)

# A DDPG run on PointMass that learns from its 2nd epoch and evaluates on 2 episodes per epoch.
DDPG = {
    "algo": "ddpg",
    "env": "PointMass",
    "epochs": 3,
    "ddpg": {"epoch_length": 200, "min_pool_size": 100},
    "evaluation": {"episodes": 2},
}


def psoc(*args, cwd=None):
    r = subprocess.run([str(PSOC), *map(str, args)], cwd=cwd, capture_output=True, text=True)
    assert r.returncode == 0, f"psoc {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}"
    return r.stdout


def progress(run):
    with open(run / "progress.csv") as f:
        return list(csv.DictReader(f))


def scalars(run):
    from tbparse import SummaryReader

    df = SummaryReader(str(run / "tb")).scalars
    assert len(df) > 0, f"{run / 'tb'}: no scalar read"
    return df


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A finished 2 × 2 grid: keep ∈ {0.6, 1} × seed ∈ {1, 2}, TensorBoard on."""
    d = tmp_path_factory.mktemp("sweep")
    grid = {
        "format": "psoc-sweep/1",
        "name": "tools",
        "base": {**DDPG, "dropout_at": "input"},
        "axes": {"keep": [0.6, 1.0], "seed": [1, 2]},
        "tensorboard": True,
    }
    (d / "grid.json").write_text(json.dumps(grid))
    psoc("sweep", "plan", "grid.json", "--out", "s", cwd=d)
    psoc("sweep", "run", "s", "--jobs", "2", "--plain", cwd=d)
    psoc("sweep", "report", "s", "--control", "keep=1", cwd=d)
    return d / "s"


def test_viskit_reads_a_sweep_and_splits_on_its_axes(sweep):
    from viskit import core

    exps = core.load_exps_data([str(sweep)])
    assert len(exps) == 4, [e.params.get("exp_name") for e in exps]
    names = sorted(e.params["exp_name"] for e in exps)
    assert names == ["tools_0000", "tools_0001", "tools_0002", "tools_0003"]
    for e in exps:
        assert len(e.progress["AverageReturn"]) == 3
        assert e.flat_params["algo"] == "ddpg" and e.flat_params["ddpg.epoch_length"] == 200
        # Flat already: viskit's flattening changes nothing.
        assert e.flat_params == e.params
        assert not any(isinstance(v, dict) for v in e.params.values())
    # The axes: keep varies, seed and exp_name are viskit's own exclusions. viskit 0.0.3's
    # smart_repr turns every non-empty tuple into 'tuple()' (`if x:` where an empty tuple was
    # meant), so its extract_distinct_params fails on any folder; with a repr that writes a
    # tuple element by element, as its callers mean, it lists the grid's axis and sorts its
    # values (which needs one type per key across the runs, as variant.json keeps them).
    def tuple_repr(x):
        if isinstance(x, tuple):
            return "(" + "".join(tuple_repr(i) + "," for i in x) + ")"
        return repr(x)

    broken = core.smart_repr
    core.smart_repr = tuple_repr
    try:
        distinct = core.extract_distinct_params(exps)
    finally:
        core.smart_repr = broken
    assert [k for k, _ in distinct] == ["keep"], distinct
    assert sorted(distinct[0][1]) == [0.6, 1.0]
    sel = core.Selector(exps)
    for keep in (0.6, 1.0):
        runs = sel.where("keep", keep).extract()
        assert sorted(r.params["seed"] for r in runs) == [1, 2]
    # Every run's variant.json is what its config.json's settings say.
    for run in sorted((sweep / "runs").iterdir()):
        v = json.loads((run / "variant.json").read_text())
        s = json.loads((run / "config.json").read_text())["settings"]
        assert v["keep"] == s["keep"] and v["seed"] == s["seed"]
        assert v["ddpg.ou.sigma"] == s["ddpg"]["ou"]["sigma"]
        assert v["host"] == "float" and "architecture.name" not in v


def test_a_grid_with_tensorboard_writes_events_for_every_run(sweep):
    for run in sorted((sweep / "runs").iterdir()):
        files = list((run / "tb").glob("events.out.tfevents.*.psoc"))
        assert len(files) == 1, files
        df = scalars(run)
        steps = sorted(set(df["step"]))
        assert steps == [int(r["EnvSteps"]) for r in progress(run)]


def test_tbparse_reads_the_values_of_progress_csv_at_env_steps(tmp_path):
    out = tmp_path / "ddpg"
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(DDPG))
    psoc("train", "--config", cfg, "--tensorboard", "--plain", "--out", out)
    rows = progress(out)
    df = scalars(out)
    tags = set(df["tag"])
    for t in ["rollout/ep_rew_mean", "eval/mean_reward", "eval/mean_ep_length", "time/fps",
              "train/critic_loss", "train/actor_loss", "psoc/acting_energy_j",
              "psoc/acting_mask_energy_j"]:
        assert t in tags, (t, sorted(tags))
    # Float masks on a float host cost nothing: the share is left out, not NaN.
    assert "psoc/mask_energy_share" not in tags
    by = {(t, s): v for t, s, v in zip(df["tag"], df["step"], df["value"])}
    for r in rows:
        step = int(r["EnvSteps"])
        assert by[("eval/mean_reward", step)] == pytest.approx(float(r["AverageReturn"]), rel=1e-6)
        assert by[("time/fps", step)] == pytest.approx(step / float(r["WallSeconds"]), rel=1e-6)
        loss = float(r["AverageQLoss"])
        if math.isnan(loss):
            assert ("train/critic_loss", step) not in by
        else:
            assert by[("train/critic_loss", step)] == pytest.approx(loss, rel=1e-6)
    # TensorBoard's own reader agrees.
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(out / "tb"))
    acc.Reload()
    ev = acc.Scalars("eval/mean_reward")
    assert [e.step for e in ev] == [int(r["EnvSteps"]) for r in rows]


def test_trpo_rows_become_sb3_tags(tmp_path):
    out = tmp_path / "trpo"
    psoc("train", "--algo", "trpo", "--env", "PointMass", "--epochs", "2", "--trpo-batch-size", "400",
         "--eval-episodes", "1", "--tensorboard", "--plain", "--out", out)
    rows = progress(out)
    df = scalars(out)
    by = {(t, s): v for t, s, v in zip(df["tag"], df["step"], df["value"])}
    prev = 0
    for r in rows:
        step = int(r["EnvSteps"])
        assert by[("rollout/ep_rew_mean", step)] == pytest.approx(float(r["AverageReturn"]), rel=1e-6)
        assert by[("rollout/ep_len_mean", step)] == pytest.approx((step - prev) / float(r["NumTrajs"]), rel=1e-6)
        assert by[("eval/mean_reward", step)] == pytest.approx(float(r["EvalAverageReturn"]), rel=1e-6)
        assert by[("train/approx_kl", step)] == pytest.approx(float(r["MeanKL"]), rel=1e-5, abs=1e-12)
        prev = step


def test_a_killed_and_resumed_run_holds_each_step_once(tmp_path):
    cfg = dict(DDPG, epochs=40, checkpoint_every=3)
    (tmp_path / "c.json").write_text(json.dumps(cfg))
    whole, part = tmp_path / "whole", tmp_path / "part"
    psoc("train", "--config", tmp_path / "c.json", "--tensorboard", "--plain", "--out", whole)
    p = subprocess.Popen([str(PSOC), "train", "--config", str(tmp_path / "c.json"), "--tensorboard",
                          "--plain", "--out", str(part)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None:
        if (part / "progress.csv").exists() and len(progress(part)) >= 5:
            break
        time.sleep(0.01)
    p.send_signal(signal.SIGKILL)
    p.wait()
    killed_at = len(progress(part))
    assert killed_at < 40, "the run finished before it was killed; make it longer"
    psoc("train", "--resume", part, "--plain")
    rows = progress(part)
    assert len(rows) == 40
    df = scalars(part)
    for tag, g in df.groupby("tag"):
        steps = list(g["step"])
        assert len(steps) == len(set(steps)), f"{tag}: duplicated steps {steps}"
    fps = df[df["tag"] == "time/fps"]
    assert sorted(fps["step"]) == [int(r["EnvSteps"]) for r in rows]
    # Everything but the wall clock equals the uninterrupted run's.
    a = df[df["tag"] != "time/fps"].sort_values(["tag", "step"]).reset_index(drop=True)
    w = scalars(whole)
    b = w[w["tag"] != "time/fps"].sort_values(["tag", "step"]).reset_index(drop=True)
    assert list(a["tag"]) == list(b["tag"]) and list(a["step"]) == list(b["step"])
    assert np.array_equal(a["value"].to_numpy(), b["value"].to_numpy())


def test_rliable_takes_scores_json(sweep):
    from rliable import library as rly
    from rliable import metrics

    scores = json.loads((sweep / "report" / "scores.json").read_text())
    meta = json.loads((sweep / "report" / "scores_meta.json").read_text())
    assert list(scores) == ["keep=0.6", "keep=1.0"]
    assert meta["tasks"] == ["PointMass"]
    assert meta["seeds"] == {"keep=0.6": [1, 2], "keep=1.0": [1, 2]}
    score_dict = {k: np.array(v) for k, v in scores.items()}
    for v in score_dict.values():
        assert v.shape == (2, 1)
    # The report's final value is each run's mean of its last 10 (here all 3) AverageReturn.
    report = json.loads((sweep / "report" / "report.json").read_text())
    finals = {r["label"]: sorted(r["finals"]) for r in report["rows"]}
    for k, v in score_dict.items():
        assert sorted(v[:, 0]) == pytest.approx(finals[k])
    agg = lambda x: np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x)])  # noqa: E731
    point, ci = rly.get_interval_estimates(score_dict, agg, reps=200)
    assert set(point) == set(score_dict) and set(ci) == set(score_dict)
    for k in score_dict:
        assert ci[k].shape == (2, 2)
        assert np.all(np.isfinite(ci[k]))
