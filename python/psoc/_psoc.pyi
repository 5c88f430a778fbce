"""Type stubs of the compiled module psoc._psoc (python/src/lib.rs). Units are SI."""

from os import PathLike
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]

MAX_FILL_BITS: int
"""Most bits one fill may ask for (2^31)."""

class HwModel:
    """A psoc-hw/1 architecture (docs/hw-models.md), loaded and validated by the library."""

    @staticmethod
    def load(path: _Path) -> HwModel:
        """Load and validate the parameter file at `path`; ValueError names file, field, value, range."""
    @staticmethod
    def from_json(text: str, origin: str = "<string>") -> HwModel:
        """Parse and validate a model from JSON text; `origin` names it in errors."""
    @staticmethod
    def default() -> HwModel:
        """The embedded default architecture (hw-models/pcmos-sa1100.json)."""
    @property
    def name(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def kind(self) -> str:
        """`pcmos`, `lfsr` or `software`."""
    @property
    def lanes(self) -> Optional[int]:
        """Mask bits per coprocessor cycle; None for the software generator."""
    @property
    def host_clock_hz(self) -> float: ...
    def validate(self) -> None:
        """Re-run the library's validation."""
    def show(self, keep: Optional[float] = None) -> dict[str, Any]:
        """What `psoc hw show --json` prints: derived σ (V), Vdd (V) or p, energy per bit (J) by
        ledger entry, bits/s, lane p_i."""

def validate_hw(path: _Path) -> str:
    """Validate a hardware file as `psoc hw validate` does; returns its name, or raises ValueError
    with the message that command prints."""

class MaskSource:
    """A mask source the library opens from `spec`: `ideal`, `hw:FILE` or `trace:FILE`."""

    def __init__(
        self,
        spec: str,
        keep: Optional[float] = None,
        seed: int = 1,
        lanes: Optional[int] = None,
        precision_bits: int = 16,
        wrap: bool = False,
    ) -> None: ...
    @property
    def keep_p(self) -> float:
        """Keep probability of the bits after the source's quantisation."""
    @property
    def lanes(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def spec(self) -> str: ...
    @property
    def header(self) -> dict[str, Any]:
        """What a trace of these bits records: arch_name, arch_hash, keep_p, seed, lanes, params."""
    @property
    def bits_drawn(self) -> int:
        """Bits handed out so far."""
    @property
    def mask_energy_j(self) -> Optional[float]:
        """Energy of the bits drawn so far, J; None without a hardware model."""
    @property
    def time_s(self) -> Optional[float]:
        """Elapsed host time, s; None without a hardware model."""
    def fill(self, n: int, units: int) -> npt.NDArray[np.bool_]:
        """The next n × units bits as a bool array of shape (n, units), rows in stream order."""
    def fill_into(self, out: npt.NDArray[np.bool_]) -> None:
        """Overwrite a writeable C-contiguous bool array with the next bits, in C order."""
    def fill_words(self, n_bits: int) -> npt.NDArray[np.uint64]:
        """The next n_bits bits packed LSB first into ⌈n_bits/64⌉ uint64 words."""
    def host_compute(self, cycles: int) -> bool:
        """Host cycles spent since the last request: a hardware source advances its coprocessor
        and ledger (True); other sources ignore them (False)."""
    def ledger(self) -> Optional[dict[str, Any]]:
        """energy_j, time_s, epp_js, host_cycles, stall_fraction, mask_energy_j, mask_time_s,
        host_period_s, entries {event: {count, count_unit, energy_j}}, supply {bits_consumed,
        stall_events, stall_cycles, …}; None without a hardware model."""

def record(
    spec: str,
    path: _Path,
    bits: int,
    keep: Optional[float] = None,
    seed: int = 1,
    lanes: Optional[int] = None,
    precision_bits: int = 16,
    wrap: bool = False,
) -> dict[str, Any]:
    """Record a trace exactly as `psoc masks record`; returns its header fields and ledger."""

def epp_synthetic(
    hw: Union[HwModel, _Path],
    requests: int = 1000,
    bits: int = 32,
    host_cycles: int = 2000,
    keep: Optional[float] = None,
    seed: int = 1,
) -> dict[str, Any]:
    """The synthetic workload on `hw` and its software baseline: gamma_eq4, gamma_eq5,
    eq5_terms, ledger, baseline_ledger, stats."""

def gamma_eq5(hw: Union[HwModel, _Path], flux: float) -> dict[str, Any]:
    """Γ by eq. 5 at `flux` mask bits per host cycle: {gamma_eq5, terms}."""

def analyze(
    bits: Union[npt.NDArray[np.bool_], npt.NDArray[np.uint64]],
    keep: float,
    lanes: int = 1,
    alpha: float = 0.01,
    weak: Optional[float] = None,
    n_bits: Optional[int] = None,
    source: str = "array",
) -> dict[str, Any]:
    """The quality battery on a bool array (C order) or uint64 words: the JSON report of
    `psoc masks analyze --json` as a dict."""

def analyze_trace(
    path: _Path, keep: Optional[float] = None, alpha: float = 0.01, weak: Optional[float] = None
) -> dict[str, Any]:
    """The battery on a .psmask trace (`psoc masks analyze FILE --json`)."""
