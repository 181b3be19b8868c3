#!/usr/bin/env bash
# Runs every test: Rust (unit, integration) and Python (oracle checks against Pinocchio, MuJoCo,
# scikit-fem, and the Python API).
# Installs what it needs on a fresh machine: a virtualenv in .venv with the pinned packages of
# python/requirements-test.txt, and the prehensa Python package built from crates/prehensa-py.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Format and lints"
cargo fmt --all --check
cargo clippy --release --workspace --all-targets -- -D warnings

echo "== Rust tests"
cargo test --workspace --release
# The CLI now, while the test build's artifacts are fresh (the Python build below uses other flags).
cargo build --release -p prehensa-cli

echo "== Python environment"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -r python/requirements-test.txt
(source .venv/bin/activate && maturin develop --release --quiet -m crates/prehensa-py/Cargo.toml)

echo "== Python tests"
PREHENSA_BIN="$PWD/target/release/prehensa" .venv/bin/python -m pytest python/tests -q "$@"

echo "== The package installed as a researcher would (README): a fresh virtualenv, one pip command"
bash scripts/check-pip-install.sh
