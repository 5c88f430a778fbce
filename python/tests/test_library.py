"""Hardware models, EPP (eq. 4, eq. 5) and the battery, through the package."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import psoc
from conftest import HW

SA1100 = HW / "pcmos-sa1100.json"


def test_models_load_validate_and_show(tmp_path, psoc_bin):
    m = psoc.HwModel.load(SA1100)
    assert m.name == "pcmos-sa1100" and m.kind == "pcmos" and m.lanes > 0 and m.host_clock_hz > 0
    m.validate()
    assert psoc.validate_hw(SA1100) == "pcmos-sa1100"
    shown = m.show(keep=0.9)
    # The same view as `psoc hw show --json`.
    cli = json.loads(subprocess.run([str(psoc_bin), "hw", "show", str(SA1100), "--keep", "0.9", "--json"], check=True, capture_output=True, text=True).stdout)
    assert shown == cli
    assert psoc.HwModel.default().name == "pcmos-sa1100"
    for f in sorted(HW.glob("*.json")):
        psoc.HwModel.load(f)


def test_validation_errors_name_file_field_value_and_range(tmp_path, psoc_bin):
    doc = json.loads(SA1100.read_text())
    doc["host"]["clock_hz"] = -5
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(ValueError) as e:
        psoc.validate_hw(bad)
    msg = str(e.value)
    assert "bad.json" in msg and "host.clock_hz" in msg and "-5" in msg
    # The same text `psoc hw validate` prints.
    r = subprocess.run([str(psoc_bin), "hw", "validate", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2
    assert f"error: {msg}" in r.stderr
    with pytest.raises(ValueError, match="host.clock_hz"):
        psoc.HwModel.from_json(json.dumps(doc), "mine")
    with pytest.raises(ValueError, match="cannot read"):
        psoc.HwModel.load(tmp_path / "missing.json")
    with pytest.raises(ValueError, match="out of range"):
        psoc.HwModel.load(SA1100).show(keep=0.2)


def test_epp_eq4_and_eq5():
    r = psoc.epp_synthetic(SA1100, requests=500, bits=32, host_cycles=2000, seed=1)
    assert r["architecture"] == "pcmos-sa1100"
    assert r["workload"] == {"requests": 500, "bits_per_request": 32, "host_cycles_per_request": 2000}
    # eq. 4 from the two ledgers.
    b, a = r["baseline_ledger"], r["ledger"]
    assert r["gamma_eq4"] == pytest.approx(b["epp_js"] / a["epp_js"], rel=1e-12)
    assert a["epp_js"] == pytest.approx(a["energy_j"] * a["time_s"], rel=1e-12)
    # eq. 5 in closed form, and from the package's own eq. 5 call.
    t = r["eq5_terms"]
    f = 32 / 2000
    want = (1 + f * t["energy_flux_baseline_j"] / t["energy_cycle_host_j"]) * (1 + f * t["time_flux_baseline_s"] / t["time_cycle_host_s"])
    assert r["gamma_eq5"] == pytest.approx(want, rel=1e-12)
    g = psoc.gamma_eq5(psoc.HwModel.load(SA1100), f)
    assert g["gamma_eq5"] == pytest.approx(want, rel=1e-12) and g["terms"] == t
    with pytest.raises(ValueError, match=r"field `bits`: value 0 .*\[1, 2\^24\]"):
        psoc.epp_synthetic(SA1100, bits=0)
    with pytest.raises(ValueError, match="flux"):
        psoc.gamma_eq5(SA1100, -1.0)
    with pytest.raises(ValueError, match="expected an HwModel or a path"):
        psoc.epp_synthetic(3.5)


def test_battery_on_arrays_and_traces(tmp_path, psoc_bin):
    s = psoc.MaskSource("ideal", keep=0.8, seed=4, lanes=32)
    m = s.fill(4096, 256)
    r = psoc.analyze(m, keep=s.keep_p, lanes=32)
    assert r["bits"] == m.size and r["lanes"] == 32 and r["verdict"] in ("pass", "weak")
    assert r["keep_rate"] == pytest.approx(m.mean())
    # Words and bools give one report.
    w = psoc.MaskSource("ideal", keep=0.8, seed=4, lanes=32).fill_words(m.size)
    rw = psoc.analyze(w, keep=s.keep_p, lanes=32)
    assert [t["p_value"] for t in rw["tests"]] == [t["p_value"] for t in r["tests"]]
    # A biased stream fails.
    assert psoc.analyze(m, keep=0.6, lanes=32)["verdict"] == "fail"
    # A trace: the same report as `psoc masks analyze FILE --json`.
    t = tmp_path / "t.psmask"
    psoc.record("ideal", t, 1 << 20, keep=0.8, seed=4, lanes=32)
    mine = psoc.analyze_trace(t)
    r = subprocess.run([str(psoc_bin), "masks", "analyze", str(t), "--json"], capture_output=True, text=True)
    assert json.loads(r.stdout) == mine
    with pytest.raises(ValueError, match="dtype must be bool"):
        psoc.analyze(m.astype(np.float64), keep=0.8)
    with pytest.raises(ValueError, match="must be 1-D"):
        psoc.analyze(w.reshape(2, -1), keep=0.8)
    with pytest.raises(ValueError, match="not a multiple of lanes"):
        psoc.analyze(m.ravel()[:1001], keep=0.8, lanes=32)
    with pytest.raises(ValueError, match="field `keep`"):
        psoc.analyze(m, keep=1.5)
    with pytest.raises(ValueError, match="C-contiguous"):
        psoc.analyze(m[:, ::2], keep=0.8)
    with pytest.raises(ValueError, match="cannot read"):
        psoc.analyze_trace(tmp_path / "none.psmask")
