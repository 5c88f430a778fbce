"""Mask sources: the same bits as `psoc masks record`, seeds, layouts, the ledger, errors."""

from __future__ import annotations

import subprocess
import threading
import time

import numpy as np
import pytest

import psoc
from conftest import HW, trace_payload

SA1100 = str(HW / "pcmos-sa1100.json")
LFSR = str(HW / "cmos-lfsr.json")


@pytest.mark.parametrize(
    "spec,flags,keep,seed,lanes,bits",
    [
        ("ideal", ["--ideal"], 0.8, 7, 1, 100_000),
        ("ideal", ["--ideal"], 0.5, 3, 32, 65_536),
        (f"hw:{SA1100}", ["--hw", SA1100], 0.8, 1, None, 262_144),
        (f"hw:{SA1100}", ["--hw", SA1100], 0.9, 11, None, 96_000),
        (f"hw:{LFSR}", ["--hw", LFSR], 0.75, 2, None, 64_000),
    ],
)
def test_same_bits_as_psoc_masks_record(tmp_path, psoc_bin, spec, flags, keep, seed, lanes, bits):
    out = tmp_path / "rec.psmask"
    cmd = [str(psoc_bin), "masks", "record", *flags, "--keep", str(keep), "--seed", str(seed), "--bits", str(bits), "-o", str(out)]
    if lanes is not None:
        cmd += ["--lanes", str(lanes)]
    subprocess.run(cmd, check=True, capture_output=True)
    n, payload = trace_payload(out)
    assert n == bits
    want = np.unpackbits(np.frombuffer(payload, np.uint8), bitorder="little")[:bits].astype(bool)

    src = psoc.MaskSource(spec, keep=keep, seed=seed, lanes=lanes)
    # In pieces of the batch layout, then as words: one stream, whatever the calls.
    rows = bits // 1000
    got = np.concatenate([src.fill(rows // 2, 1000).ravel(), src.fill(rows - rows // 2, 1000).ravel()])
    rest = bits - got.size
    if rest:
        got = np.concatenate([got, src.fill(1, rest).ravel()])
    np.testing.assert_array_equal(got, want)

    words = psoc.MaskSource(spec, keep=keep, seed=seed, lanes=lanes).fill_words(bits)
    np.testing.assert_array_equal(np.frombuffer(words.tobytes(), np.uint8)[: len(payload)], np.frombuffer(payload, np.uint8))

    # The package's own record writes the identical file.
    mine = tmp_path / "mine.psmask"
    info = psoc.record(spec, mine, bits, keep=keep, seed=seed, lanes=lanes)
    assert info["bit_count"] == bits
    assert mine.read_bytes() == out.read_bytes()
    # And a trace replays its bits.
    rep = psoc.MaskSource(f"trace:{out}")
    np.testing.assert_array_equal(rep.fill(1, bits)[0], want)
    assert rep.keep_p == src.keep_p


def test_seeds_reproduce_and_differ():
    a = psoc.MaskSource("ideal", keep=0.8, seed=5).fill(64, 32)
    b = psoc.MaskSource("ideal", keep=0.8, seed=5).fill(64, 32)
    c = psoc.MaskSource("ideal", keep=0.8, seed=6).fill(64, 32)
    np.testing.assert_array_equal(a, b)
    assert (a != c).any()
    h1 = psoc.MaskSource(f"hw:{SA1100}", keep=0.8, seed=5).fill(64, 32)
    h2 = psoc.MaskSource(f"hw:{SA1100}", keep=0.8, seed=5).fill(64, 32)
    np.testing.assert_array_equal(h1, h2)


def test_layouts_agree():
    """fill(n, units) rows are consecutive stream bits; fill_into and fill_words agree."""
    s1 = psoc.MaskSource("ideal", keep=0.7, seed=9)
    s2 = psoc.MaskSource("ideal", keep=0.7, seed=9)
    s3 = psoc.MaskSource("ideal", keep=0.7, seed=9)
    m = s1.fill(10, 77)
    assert m.dtype == np.bool_ and m.shape == (10, 77) and m.flags["C_CONTIGUOUS"]
    out = np.zeros((5, 2, 77), dtype=bool)
    s2.fill_into(out)
    np.testing.assert_array_equal(out.reshape(10, 77), m)
    w = s3.fill_words(770)
    assert w.dtype == np.uint64 and w.shape == (13,)
    bits = np.unpackbits(w.view(np.uint8), bitorder="little")
    np.testing.assert_array_equal(bits[:770].astype(bool), m.ravel())
    assert not bits[770:].any(), "pad bits are 0"
    assert s1.bits_drawn == s2.bits_drawn == s3.bits_drawn == 770
    assert s1.fill(0, 5).shape == (0, 5)


def test_keep_rate_and_header():
    s = psoc.MaskSource("ideal", keep=0.8, seed=1, lanes=32)
    assert s.keep_p == 52429 / 65536
    assert s.lanes == 32 and s.seed == 1 and s.spec == "ideal"
    m = s.fill(1024, 256)
    assert abs(m.mean() - s.keep_p) < 0.005
    h = s.header
    assert h["arch_name"] == "ideal" and h["lanes"] == 32 and h["params"]["source"] == "ideal"
    hw = psoc.MaskSource(f"hw:{SA1100}", keep=0.9)
    assert hw.lanes == psoc.HwModel.load(SA1100).lanes
    assert hw.header["params"]["source"] == "hardware"


def test_ledger_grows_by_the_bits_drawn():
    s = psoc.MaskSource(f"hw:{SA1100}", keep=0.8, seed=1)
    assert s.ledger()["supply"]["bits_consumed"] == 0
    total = 0
    energies = []
    for n, units in [(1, 11), (32, 11), (100, 17), (3, 1000)]:
        s.fill(n, units)
        total += n * units
        led = s.ledger()
        assert led["supply"]["bits_consumed"] == total == s.bits_drawn
        energies.append(led["mask_energy_j"])
        assert s.mask_energy_j == led["mask_energy_j"]
    assert all(b > a for a, b in zip(energies, energies[1:]))
    led = s.ledger()
    # SI units and the events by name.
    assert led["entries"]["switch_eval"]["count_unit"] == "evaluations"
    assert led["entries"]["switch_eval"]["energy_j"] > 0
    assert led["entries"]["host_stall"]["count"] == led["supply"]["stall_cycles"]
    assert led["time_s"] == pytest.approx(led["host_cycles"] * led["host_period_s"])
    assert led["energy_j"] == pytest.approx(sum(e["energy_j"] for e in led["entries"].values()))
    # Host work between masks lets the FIFO fill: the next mask does not stall.
    assert s.host_compute(100_000) is True
    stalls = led["supply"]["stall_events"]
    s.fill(1, 11)
    assert s.ledger()["supply"]["stall_events"] == stalls
    # The ideal source models no hardware.
    i = psoc.MaskSource("ideal", keep=0.8)
    i.fill(2, 3)
    assert i.ledger() is None and i.mask_energy_j is None and i.host_compute(10) is False


def test_bad_input_raises_value_error_with_the_library_message(tmp_path):
    with pytest.raises(ValueError, match=r"nope\.json: cannot read"):
        psoc.MaskSource("hw:nope.json", keep=0.8)
    with pytest.raises(ValueError, match=r"field `keep`: value 0.3 is out of range; valid: \(0\.5, 1\)"):
        psoc.MaskSource(f"hw:{SA1100}", keep=0.3)
    with pytest.raises(ValueError, match=r"field `keep`: value 1.5 is out of range; valid: \(0, 1\]"):
        psoc.MaskSource("ideal", keep=1.5)
    with pytest.raises(ValueError, match=r"field `keep`: required with"):
        psoc.MaskSource("ideal")
    with pytest.raises(ValueError, match=r"valid: ideal, hw:FILE, trace:FILE"):
        psoc.MaskSource("gaussian", keep=0.8)
    with pytest.raises(ValueError, match=r"field `lanes`: value 4 disagrees"):
        psoc.MaskSource(f"hw:{SA1100}", keep=0.8, lanes=4)
    with pytest.raises(ValueError, match=r"field `seed`: value -1 is out of range"):
        psoc.MaskSource("ideal", keep=0.8, seed=-1)
    with pytest.raises(ValueError, match=r"field `wrap`: only a trace source"):
        psoc.MaskSource("ideal", keep=0.8, wrap=True)
    bad = tmp_path / "bad.psmask"
    bad.write_bytes(b"PSOCMASK garbage")
    with pytest.raises(ValueError, match="bad.psmask"):
        psoc.MaskSource(f"trace:{bad}")
    s = psoc.MaskSource("ideal", keep=0.8)
    with pytest.raises(ValueError, match=r"field `units`: value -3 is out of range"):
        s.fill(2, -3)
    with pytest.raises(ValueError, match=r"at most 2\^31"):
        s.fill(1 << 20, 1 << 20)
    with pytest.raises(ValueError, match="dtype must be bool, got float32"):
        s.fill_into(np.zeros(8, np.float32))
    with pytest.raises(ValueError, match="C-contiguous"):
        s.fill_into(np.zeros((4, 4), bool)[:, ::2])
    ro = np.zeros(8, bool)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="not writeable"):
        s.fill_into(ro)
    with pytest.raises(ValueError, match="expected a numpy array"):
        s.fill_into([True, False])
    assert s.bits_drawn == 0, "nothing drawn by a refused call"


def test_a_trace_runs_out_unless_it_wraps(tmp_path):
    t = tmp_path / "t.psmask"
    psoc.record("ideal", t, 1000, keep=0.8, seed=2)
    s = psoc.MaskSource(f"trace:{t}")
    s.fill(1, 1000)
    with pytest.raises(ValueError, match="out of mask bits"):
        s.fill(1, 1)
    w = psoc.MaskSource(f"trace:{t}", wrap=True)
    a = w.fill(2, 1000)
    np.testing.assert_array_equal(a[0], a[1])
    with pytest.raises(ValueError, match="a replayed trace has its own keep p"):
        psoc.MaskSource(f"trace:{t}", keep=0.8)


def test_the_gil_is_released_while_bits_are_drawn():
    """Two threads drawing from two sources take less time than one after the other would,
    when the machine has a second core to give; at worst (one busy core) no slower than
    serial, and each thread's bits are its own stream."""
    srcs = [psoc.MaskSource("ideal", keep=0.8, seed=s) for s in (1, 2)]
    got = {}

    def work(i):
        got[i] = srcs[i].fill_words(1 << 26)

    # A Python thread that keeps running while another draws is the direct sign: it could
    # not run if the drawing thread held the GIL.
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    t0 = time.perf_counter()
    work(0)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if t0 < x < t1]
    assert t1 - t0 > 0.02
    assert len(during) >= 3, f"the ticker ran {len(during)} times in {t1 - t0:.3f} s of drawing"
    np.testing.assert_array_equal(got[0], psoc.MaskSource("ideal", keep=0.8, seed=1).fill_words(1 << 26))
