#!/usr/bin/env python3
"""Set up the MuJoCo library and the Gymnasium model files that psoc's `mujoco` feature needs.

What it does, in order (each step fails with a message saying what went wrong and what to do):
  1. If every file listed in `mujoco.sha256` (repo root) that is extracted from a wheel is already
     present with the recorded SHA-256, and the `libmujoco.so` link is right, it stops: nothing to
     do, no network needed.
  2. Otherwise it makes sure the two pinned wheels are in `third_party/wheels/` with their recorded
     SHA-256, downloading them with `pip download --no-deps` when missing or wrong. The mujoco
     wheel is pinned to one exact file (CPython 3.11, manylinux x86_64) whatever Python runs this
     script, so its checksum is fixed; only `libmujoco.so.3.17.0` is used from it, and that library
     needs only libc/libm.
  3. It extracts `libmujoco.so.3.17.0` and `hopper.xml` / `half_cheetah.xml` from the wheels,
     verifies them, and creates the `libmujoco.so -> libmujoco.so.3.17.0` link that the linker
     looks for (`MUJOCO_DYNAMIC_LINK_DIR` points at `third_party/mujoco/lib`, see
     `.cargo/config.toml`).

Every file is written to a temporary name in its final folder and renamed into place, so an
interrupted run never leaves a half-written library behind. Nothing here is committed: the
`third_party/` folder is git-ignored.

Usage: python3 scripts/setup-mujoco.py   (from anywhere; paths are relative to the repo root)
"""

import hashlib
import os
import sys
import tempfile
import zipfile

import pinned
from pinned import REPO, SetupError, is_verified
CHECKSUMS = os.path.join(REPO, "mujoco.sha256")
THIRD_PARTY = os.path.join(REPO, "third_party")
WHEEL_DIR = os.path.join(THIRD_PARTY, "wheels")
LIB_DIR = os.path.join(THIRD_PARTY, "mujoco", "lib")

MUJOCO_WHEEL = "mujoco-3.17.0-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl"
GYMNASIUM_WHEEL = "gymnasium-1.4.0-py3-none-any.whl"

# pip arguments that select exactly the wheel file named above, whatever the running Python is.
PIP_SELECT = {
    MUJOCO_WHEEL: [
        "mujoco==3.17.0",
        "--only-binary=:all:",
        "--platform", "manylinux_2_28_x86_64",
        "--python-version", "3.11",
        "--implementation", "cp",
        "--abi", "cp311",
    ],
    GYMNASIUM_WHEEL: ["gymnasium==1.4.0", "--only-binary=:all:"],
}

# Files taken out of the wheels: repo-relative destination -> (wheel, member path in the wheel).
EXTRACT = {
    "third_party/mujoco/lib/libmujoco.so.3.17.0": (MUJOCO_WHEEL, "mujoco/libmujoco.so.3.17.0"),
    "third_party/mujoco/model/hopper.xml": (
        GYMNASIUM_WHEEL,
        "gymnasium/envs/mujoco/assets/hopper.xml",
    ),
    "third_party/mujoco/model/half_cheetah.xml": (
        GYMNASIUM_WHEEL,
        "gymnasium/envs/mujoco/assets/half_cheetah.xml",
    ),
}

LINK_NAME = "libmujoco.so"
LINK_TARGET = "libmujoco.so.3.17.0"


def read_checksums():
    """The recorded SHA-256 of every file, keyed by repo-relative path."""
    needed = list(EXTRACT) + [f"third_party/wheels/{w}" for w in PIP_SELECT]
    return pinned.read_checksums(CHECKSUMS, needed)


def link_ok():
    link = os.path.join(LIB_DIR, LINK_NAME)
    return os.path.islink(link) and os.readlink(link) == LINK_TARGET


def write_atomically(dest, data):
    """Write `data` to `dest` through a temporary file in the same folder and a rename."""
    folder = os.path.dirname(dest)
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, dest)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def fetch_wheel(wheel, sums):
    rel = f"third_party/wheels/{wheel}"
    if is_verified(rel, sums):
        return
    pinned.fetch_wheel("setup-mujoco", wheel, WHEEL_DIR, PIP_SELECT[wheel], sums[rel],
                       os.path.basename(CHECKSUMS))


def extract(rel, sums):
    if is_verified(rel, sums):
        return
    wheel, member = EXTRACT[rel]
    wheel_path = os.path.join(WHEEL_DIR, wheel)
    try:
        with zipfile.ZipFile(wheel_path) as z:
            data = z.read(member)
    except (OSError, KeyError, zipfile.BadZipFile) as e:
        raise SetupError(f"{wheel_path}: cannot extract {member}: {e}")
    digest = hashlib.sha256(data).hexdigest()
    if digest != sums[rel]:
        raise SetupError(
            f"{member} in {wheel}: SHA-256 is {digest}, but {os.path.basename(CHECKSUMS)} records "
            f"{sums[rel]} for {rel}"
        )
    write_atomically(os.path.join(REPO, rel), data)


def make_link():
    if link_ok():
        return
    link = os.path.join(LIB_DIR, LINK_NAME)
    tmp = os.path.join(LIB_DIR, f".tmp-{LINK_NAME}-{os.getpid()}")
    if os.path.lexists(tmp):
        os.unlink(tmp)
    os.symlink(LINK_TARGET, tmp)
    os.replace(tmp, link)


def main():
    sums = read_checksums()
    if all(is_verified(rel, sums) for rel in EXTRACT) and link_ok():
        print("setup-mujoco: MuJoCo 3.17.0 and the Gymnasium 1.4.0 models are in place and verified",
              file=sys.stderr)
        return 0
    wheels_needed = {EXTRACT[rel][0] for rel in EXTRACT if not is_verified(rel, sums)}
    for wheel in sorted(wheels_needed):
        fetch_wheel(wheel, sums)
    for rel in EXTRACT:
        extract(rel, sums)
    make_link()
    print(f"setup-mujoco: installed MuJoCo 3.17.0 into {LIB_DIR} and the models beside it",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except SetupError as e:
        print(f"setup-mujoco: error: {e}", file=sys.stderr)
        sys.exit(1)
    except OSError as e:
        print(f"setup-mujoco: error: {e}", file=sys.stderr)
        sys.exit(1)
