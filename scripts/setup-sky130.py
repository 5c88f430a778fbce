#!/usr/bin/env python3
"""Set up the SkyWater SKY130 device models that `psoc hw characterize` runs ngspice on.

What it does, in order (each step fails with a message saying what went wrong):
  1. If `third_party/sky130/sky130_fd_pr/combined_models/sky130.lib.spice` is present with the
     SHA-256 recorded in `sky130.sha256` (repo root) and the tree was extracted completely (the
     marker file `third_party/sky130/.extracted` names the verified wheel), it stops: nothing to
     do, no network needed.
  2. Otherwise it makes sure the pinned wheel `sky130-0.15.3-py3-none-any.whl` (PyPI package
     `sky130`, the SkyWater SKY130 primitive library) is in `third_party/sky130/` with its
     recorded SHA-256, downloading it with `pip download --no-deps` when missing or wrong.
  3. It extracts the wheel's `sky130/src/sky130_fd_pr/` tree (the combined models with their
     corners, and the cell files they include) into a temporary folder beside the final one,
     checks the library file's SHA-256, and renames the folder into place, so an interrupted
     run never leaves a half-extracted library behind.

Nothing here is committed: `third_party/` is git-ignored.

Usage: python3 scripts/setup-sky130.py   (from anywhere; paths are relative to the repo root)
"""

import os
import shutil
import sys
import tempfile
import zipfile

import pinned
from pinned import REPO, SetupError, is_verified, sha256_of
CHECKSUMS = os.path.join(REPO, "sky130.sha256")
DEST = os.path.join(REPO, "third_party", "sky130")
VERSION = "0.15.3"
WHEEL = f"sky130-{VERSION}-py3-none-any.whl"
WHEEL_REL = f"third_party/sky130/{WHEEL}"
LIB_REL = "third_party/sky130/sky130_fd_pr/combined_models/sky130.lib.spice"
MEMBER_PREFIX = "sky130/src/sky130_fd_pr/"
TREE = os.path.join(DEST, "sky130_fd_pr")
MARKER = os.path.join(DEST, ".extracted")


def read_checksums():
    return pinned.read_checksums(CHECKSUMS, (WHEEL_REL, LIB_REL))


def extracted(sums):
    try:
        with open(MARKER, encoding="utf-8") as f:
            marker = f.read().strip()
    except OSError:
        return False
    return marker == sums[WHEEL_REL] and is_verified(LIB_REL, sums)


def fetch_wheel(sums):
    if is_verified(WHEEL_REL, sums):
        return
    pinned.fetch_wheel("setup-sky130", WHEEL, DEST, ["--only-binary=:all:", f"sky130=={VERSION}"],
                       sums[WHEEL_REL], os.path.basename(CHECKSUMS))


def extract(sums):
    wheel_path = os.path.join(DEST, WHEEL)
    tmp = tempfile.mkdtemp(dir=DEST, prefix=".extract-")
    try:
        with zipfile.ZipFile(wheel_path) as z:
            for info in z.infolist():
                name = info.filename
                if not name.startswith(MEMBER_PREFIX) or name.endswith("/"):
                    continue
                rel = name[len("sky130/src/"):]
                if ".." in rel.split("/"):
                    raise SetupError(f"{wheel_path}: member {name!r} leaves its folder")
                out = os.path.join(tmp, rel)
                os.makedirs(os.path.dirname(out), exist_ok=True)
                with z.open(info) as src, open(out, "wb") as dst:
                    shutil.copyfileobj(src, dst)
        lib = os.path.join(tmp, "sky130_fd_pr", "combined_models", "sky130.lib.spice")
        if not os.path.isfile(lib) or sha256_of(lib) != sums[LIB_REL]:
            raise SetupError(
                f"{WHEEL}: sky130_fd_pr/combined_models/sky130.lib.spice is missing or its SHA-256 "
                f"differs from {os.path.basename(CHECKSUMS)}'s"
            )
        if os.path.isdir(TREE):
            shutil.rmtree(TREE)
        os.replace(os.path.join(tmp, "sky130_fd_pr"), TREE)
    except (OSError, zipfile.BadZipFile) as e:
        raise SetupError(f"{wheel_path}: cannot extract {MEMBER_PREFIX}: {e}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    with open(MARKER + ".tmp", "w", encoding="utf-8") as f:
        f.write(sums[WHEEL_REL] + "\n")
    os.replace(MARKER + ".tmp", MARKER)


def main():
    sums = read_checksums()
    if extracted(sums):
        print(f"setup-sky130: the SKY130 models (sky130 {VERSION}) are in place and verified",
              file=sys.stderr)
        return 0
    fetch_wheel(sums)
    extract(sums)
    print(f"setup-sky130: installed the SKY130 models (sky130 {VERSION}) into {TREE}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (SetupError, OSError) as e:
        print(f"setup-sky130: error: {e}", file=sys.stderr)
        sys.exit(1)
