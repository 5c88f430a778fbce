# Two entry points for a fresh machine (see README.md):
#   make run   — the main job on the embedded defaults
#   make test  — the whole test suite, setting up what it needs first
# and the Python package's (docs/python.md):
#   make test-python — install python/ and what its tests need, then run them
#   make test-tools  — the RL tools (viskit, tbparse, rliable) reading psoc's run folders
.PHONY: run test build bench setup test-python test-tools

CARGO ?= cargo
PYTHON ?= python3
PIP_INSTALL := $(PYTHON) -m pip install --quiet --disable-pip-version-check --root-user-action=ignore
OUT ?= out/epp
HW := --hw hw-models/software-baseline.json --hw hw-models/cmos-lfsr.json \
      --hw hw-models/pcmos-sa1100.json --hw hw-models/pcmos-modern.json

build: setup
	$(CARGO) build --release

# Fetch and verify MuJoCo 3.17.0 and the Gymnasium model files into third_party/ (idempotent;
# offline once done). The default `mujoco` feature needs it before any build. Then the SkyWater
# SKY130 device models (PyPI `sky130` 0.15.3) that the circuit characterisation and its test
# run ngspice on (docs/circuit.md).
setup:
	python3 scripts/setup-mujoco.py
	python3 scripts/setup-sky130.py

run: build
	./target/release/psoc epp synthetic $(HW) --out $(OUT)
	./target/release/psoc epp synthetic --sweep-flux $(HW) --out $(OUT)/sweep
	./target/release/psoc epp actor $(HW) --sweep-keep 0.55,0.6,0.7,0.8,0.9,0.95 --out $(OUT)/actor
	./target/release/psoc epp bayesnet $(HW) --sweep-flux --out $(OUT)/bayesnet
	./target/release/psoc demo $(HW) --out out

test: setup
	$(CARGO) test --release

bench: setup
	$(CARGO) bench --features bench

# The Python package (python/, docs/python.md): built from this checkout by pip through
# maturin (incremental in python/target/), then what its tests need — pip skips whatever is
# already installed, so a second run downloads nothing — then pytest. The release binary
# (`build`) is what the tests compare the package's bits with (`psoc masks record`).
test-python: build
	$(PIP_INSTALL) ./python
	$(PIP_INSTALL) torch stable-baselines3 "gymnasium[mujoco]" pytest
	$(PYTHON) -m pytest -q python/tests

# The RL tools' readers on psoc's run folders (tests/python/test_run_tools.py): viskit's loader,
# tbparse and TensorBoard's event reader, rliable. pip leaves what is installed alone, so this is
# idempotent. viskit 0.0.3 on PyPI names plotly by a GitHub tarball, which pip refuses from PyPI;
# its loader (viskit.core) needs only numpy, so it goes in without its dependencies. rliable's
# arch (< 8) breaks on import under pandas 3 (its deprecate_kwarg), hence pandas < 3.
test-tools: build
	$(PIP_INSTALL) tbparse rliable pytest numpy "pandas<3"
	$(PIP_INSTALL) --no-deps viskit==0.0.3
	$(PYTHON) -m pytest -q tests/python
