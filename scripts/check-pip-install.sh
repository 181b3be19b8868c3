#!/usr/bin/env bash
# Installs the Python package the way the README tells a researcher to — `pip install
# ./crates/prehensa-py` into a fresh virtualenv — and checks that it imports, steps a
# simulation, and brought no run-time dependency but numpy and scipy.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/pip-check-venv
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
# The build's Rust artifacts are kept between runs (the pip build directory is not).
CARGO_TARGET_DIR="$PWD/target/pip-build" "$venv/bin/python" -m pip install --quiet ./crates/prehensa-py
"$venv/bin/python" - <<'PY'
import importlib.metadata as md

import numpy as np
import prehensa

hand = prehensa.Hand.from_anthropometry("right", sex="female", percentile=5)
scene = prehensa.Scene(timestep=1e-3)
scene.add_hand(hand, "right")
report = prehensa.Simulation(scene).step(10)
assert abs(report.time - 0.01) < 1e-12 and report.fallbacks == [], report
assert report.contacts.dtype.names[:2] == ("body_a", "body_b")
installed = {d.metadata["Name"].lower() for d in md.distributions()}
extra = installed - {"prehensa", "numpy", "scipy", "pip", "setuptools", "wheel"}
assert not extra, f"run-time dependencies beyond numpy and scipy: {sorted(extra)}"
print(f"pip install ./crates/prehensa-py: prehensa {md.version('prehensa')} with numpy {np.__version__}, scipy {md.version('scipy')}; nothing else")
PY
