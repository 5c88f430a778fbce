"""psoc: a cycle-level simulator of a probabilistic-CMOS (PCMOS) dropout-mask coprocessor.

The package is a thin client of the Rust library (docs/python.md): every value it returns is
the library's own — hardware models, mask sources and their ledger, the energy-performance
product (eq. 4 and eq. 5) and the statistical quality battery. Units are SI (J, s, Hz, V).
Bad input raises ``ValueError`` with the library's message (file, field, value, valid range).

    >>> import psoc
    >>> src = psoc.MaskSource("hw:hw-models/pcmos-sa1100.json", keep=0.8, seed=1)
    >>> mask = src.fill(1024, 256)          # bool array (1024, 256), True = keep
    >>> src.ledger()["mask_energy_j"]       # what those bits cost, J
    >>> psoc.analyze(mask, keep=src.keep_p)["verdict"]

``psoc.torch.HwDropout`` is a PyTorch dropout layer drawing its masks from a source (it
needs torch, imported only there).
"""

from ._psoc import (
    MAX_FILL_BITS,
    HwModel,
    MaskSource,
    analyze,
    analyze_trace,
    epp_synthetic,
    gamma_eq5,
    record,
    validate_hw,
)

__all__ = [
    "MAX_FILL_BITS",
    "HwModel",
    "MaskSource",
    "analyze",
    "analyze_trace",
    "epp_synthetic",
    "gamma_eq5",
    "record",
    "validate_hw",
]
__version__ = "0.1.0"
