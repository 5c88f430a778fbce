"""What the set-up scripts share: recorded checksums, verified files and pinned wheels.

`setup-mujoco.py` and `setup-sky130.py` each fetch pinned wheels from PyPI with pip, check every
file against a SHA-256 recorded in the repository (`mujoco.sha256`, `sky130.sha256`: lines of
`SHA256  PATH`, PATH relative to the repository root), and take what they need out of them.
A wheel is downloaded into a temporary folder beside its final place and renamed there only
once its checksum matches, so a file present under its final name has always been checked.
"""

import hashlib
import os
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class SetupError(Exception):
    pass


def read_checksums(path, needed):
    """The recorded SHA-256 of every file in `path`, keyed by repo-relative path; each of `needed`
    must be recorded."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise SetupError(f"{path}: cannot read the recorded checksums: {e}")
    sums = {}
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.startswith("#"):
            continue
        parts = line.split()
        if len(parts) != 2 or len(parts[0]) != 64:
            raise SetupError(f"{path}:{n}: expected `SHA256  PATH`, found {line!r}")
        sums[parts[1]] = parts[0].lower()
    missing = [p for p in needed if p not in sums]
    if missing:
        raise SetupError(f"{path}: no checksum recorded for {', '.join(missing)}")
    return sums


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def is_verified(rel, sums):
    """True when the repo-relative file `rel` exists with its recorded checksum."""
    path = os.path.join(REPO, rel)
    return os.path.isfile(path) and sha256_of(path) == sums[rel]


def fetch_wheel(tool, wheel, folder, pip_select, expected_sha256, checksums_name):
    """Download `wheel` with `pip download --no-deps` and the arguments `pip_select` into
    `folder`, refusing a file whose SHA-256 is not `expected_sha256`. `tool` names the script in
    messages."""
    os.makedirs(folder, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".download-") as tmp:
        cmd = [sys.executable, "-m", "pip", "download", "--no-deps", "--disable-pip-version-check",
               "--dest", tmp] + list(pip_select)
        print(f"{tool}: downloading {wheel} with pip", file=sys.stderr)
        res = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if res.returncode != 0:
            raise SetupError(
                f"`{' '.join(cmd)}` failed (exit {res.returncode}); is PyPI reachable and pip "
                f"installed for {sys.executable}?\n{res.stdout.strip()}"
            )
        got = os.path.join(tmp, wheel)
        if not os.path.isfile(got):
            raise SetupError(
                f"pip did not produce {wheel}; it wrote: {', '.join(sorted(os.listdir(tmp))) or 'nothing'}"
            )
        digest = sha256_of(got)
        if digest != expected_sha256:
            raise SetupError(
                f"{wheel}: SHA-256 is {digest}, but {checksums_name} records {expected_sha256}; "
                "refusing to use it"
            )
        os.replace(got, os.path.join(folder, wheel))
