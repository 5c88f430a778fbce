"""Shared fixtures: the repository's paths and the `psoc` binary (for the record test)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HW = REPO / "hw-models"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def psoc_bin() -> Path:
    """The release binary `make test` builds (`target/release/psoc`), or `$PSOC_BIN`. Built
    here only when PSOC_BUILD=1 (a release build takes minutes); otherwise the test skips."""
    env = os.environ.get("PSOC_BIN")
    if env:
        return Path(env)
    b = REPO / "target" / "release" / "psoc"
    if b.exists():
        return b
    if os.environ.get("PSOC_BUILD") == "1" and shutil.which("cargo"):
        subprocess.run(["cargo", "build", "--release", "--bin", "psoc"], cwd=REPO, check=True)
        return b
    pytest.skip(
        f"{b} does not exist: build it with `make build` (or `cargo build --release`), "
        "or set PSOC_BIN=path or PSOC_BUILD=1"
    )


def trace_payload(path: Path) -> tuple[int, bytes]:
    """(bit count, payload bytes) of a .psmask trace, read from the format of docs/traces.md
    directly rather than through the library's reader."""
    data = path.read_bytes()
    assert data[:8] == b"PSOCMASK"
    h = int.from_bytes(data[12:16], "little")
    body = data[16 : 16 + h]
    bits = int.from_bytes(body[52:60], "little")
    start = 20 + h
    return bits, data[start : start + (bits + 7) // 8]
