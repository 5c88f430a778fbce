"""psoc.torch.HwDropout: mask / keep, the modes, replay, per-episode masks, the ledger."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import psoc  # noqa: E402
from conftest import HW  # noqa: E402
from psoc.torch import HwDropout  # noqa: E402

SA1100 = f"hw:{HW / 'pcmos-sa1100.json'}"


def test_acting_multiplies_by_mask_over_keep():
    layer = HwDropout("ideal", 0.8, seed=3, mode="acting")
    x = torch.randn(64, 17, dtype=torch.float64)
    y = layer(x)
    m = layer.last_mask
    assert m.dtype == torch.bool and m.shape == x.shape
    torch.testing.assert_close(y, x * m.double() / 0.8)
    # The mask is the source's stream, rows in order.
    want = psoc.MaskSource("ideal", keep=0.8, seed=3).fill(64, 17)
    np.testing.assert_array_equal(m.numpy(), want)
    assert layer.bits_drawn == 64 * 17
    # A fresh mask each call.
    layer(x)
    assert not torch.equal(layer.last_mask, m)
    # float32 and 1-D inputs.
    x1 = torch.ones(11)
    y1 = layer(x1)
    assert y1.dtype == torch.float32 and y1.shape == (11,)
    torch.testing.assert_close(y1, layer.last_mask.float() / 0.8)


def test_default_follows_nn_dropout_train_and_eval():
    """In place of nn.Dropout: masks in train(), the input unchanged in eval()."""
    layer = HwDropout("ideal", 0.8, seed=3)
    assert layer.mode == "dropout" and layer.training
    x = torch.randn(8, 5, dtype=torch.float64)
    y = layer(x)
    torch.testing.assert_close(y, x * layer.last_mask.double() / 0.8)
    assert layer.bits_drawn == 40
    net = torch.nn.Sequential(layer).eval()
    assert net(x) is x and layer.bits_drawn == 40
    net.train()
    net(x)
    assert layer.bits_drawn == 80
    # The explicit modes ignore train()/eval().
    layer.eval()
    with layer.acting():
        layer(x)
    assert layer.bits_drawn == 120


def test_learning_mode_draws_nothing_and_passes_through():
    layer = HwDropout("ideal", 0.8, mode="learning")
    assert layer.mode == "learning"
    x = torch.randn(5, 6, requires_grad=True)
    y = layer(x)
    assert y is x and layer.bits_drawn == 0 and layer.learning_calls == 1
    with layer.acting():
        layer(x)
    assert layer.mode == "learning" and layer.bits_drawn == 30 and layer.acting_calls == 1
    # Gradients flow through the kept units only, scaled by 1/keep.
    with layer.acting():
        y = layer(x)
    y.sum().backward()
    torch.testing.assert_close(x.grad, layer.last_mask.float() / 0.8)


def test_mask_argument_replays_stored_masks():
    """TRPO-style: store the masks used while acting, replay them when learning."""
    layer = HwDropout("ideal", 0.9, seed=8, mode="learning")
    x = torch.randn(20, 9)
    acted, masks = [], []
    with layer.acting():
        for i in range(20):
            acted.append(layer(x[i]))
            masks.append(layer.last_mask)
    masks = torch.stack(masks)
    replay = layer(x, mask=masks)  # learning mode, the stored masks
    torch.testing.assert_close(replay, torch.stack(acted))
    assert layer.bits_drawn == 20 * 9, "replay draws nothing"
    # Numpy masks too; a broadcast mask; bad masks are refused.
    torch.testing.assert_close(layer(x, mask=masks.numpy()), replay)
    one = masks[0]
    torch.testing.assert_close(layer(x, mask=one), x * one.float() / 0.9)
    with pytest.raises(ValueError, match="dtype must be bool"):
        layer(x, mask=masks.float())
    with pytest.raises(ValueError, match="does not broadcast"):
        layer(x, mask=torch.ones(3, 3, dtype=torch.bool))


def test_per_episode_masks():
    layer = HwDropout("ideal", 0.8, seed=2, per_episode=True, mode="acting")
    x = torch.ones(4, 10)
    layer(x)
    m1 = layer.last_mask
    assert m1.shape == (10,)
    for _ in range(5):
        y = layer(x)
        assert torch.equal(layer.last_mask, m1)
        torch.testing.assert_close(y, x * m1.float() / 0.8)  # every row, one mask
    assert layer.bits_drawn == 10
    layer.new_episode()
    layer(x)
    assert layer.bits_drawn == 20 and not torch.equal(layer.last_mask, m1)
    with pytest.raises(ValueError, match="new_episode"):
        layer(torch.ones(4, 12))


def test_the_ledger_grows_by_the_bits_drawn():
    layer = HwDropout(SA1100, 0.8, seed=1, mode="acting")
    assert layer.energy_j() == 0.0
    e = [0.0]
    for rows in (1, 1, 8, 32):
        layer(torch.zeros(rows, 11))
        led = layer.ledger()
        assert led["supply"]["bits_consumed"] == layer.bits_drawn
        # Non-decreasing: 11 bits may come from the rest of a 32-bit word already taken.
        assert layer.energy_j() == led["mask_energy_j"] >= e[-1]
        e.append(layer.energy_j())
    assert e[-1] > e[1] > 0
    assert layer.bits_drawn == 42 * 11
    # host_cycles: the host's work between masks reaches the coprocessor.
    busy = HwDropout(SA1100, 0.8, seed=1, mode="acting", host_cycles=5000)
    for _ in range(10):
        busy(torch.zeros(1, 11))
    led = busy.ledger()
    assert led["entries"]["host_compute"]["count"] == 50_000
    # The ideal source costs nothing the ledger can say.
    ideal = HwDropout("ideal", 0.8, mode="acting")
    ideal(torch.zeros(3, 3))
    assert ideal.energy_j() == 0.0 and ideal.ledger() is None


def test_seeds_reproduce():
    x = torch.randn(16, 11)
    a = HwDropout(SA1100, 0.8, seed=4, mode="acting")
    b = HwDropout(SA1100, 0.8, seed=4, mode="acting")
    c = HwDropout(SA1100, 0.8, seed=5, mode="acting")
    ya, yb, yc = a(x), b(x), c(x)
    torch.testing.assert_close(ya, yb)
    assert not torch.equal(ya, yc)
    assert a.energy_j() == b.energy_j()


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"field `keep`: value 0.4 is out of range; valid: \(0\.5, 1\)"):
        HwDropout(SA1100, 0.4)
    with pytest.raises(ValueError, match="cannot read"):
        HwDropout("hw:missing.json", 0.8)
    with pytest.raises(ValueError, match=r"field `keep`"):
        HwDropout("ideal", 0.0)
    with pytest.raises(ValueError, match="disagrees with the source's keep p"):
        HwDropout(psoc.MaskSource("ideal", keep=0.9), 0.8)
    with pytest.raises(ValueError, match="mode"):
        HwDropout("ideal", 0.8, mode="eval")
    with pytest.raises(ValueError, match="expected a torch.Tensor"):
        HwDropout("ideal", 0.8, mode="acting")(np.ones(3))
