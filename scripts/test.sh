#!/usr/bin/env bash
# Runs every test: Rust (unit, integration) and Python (oracle checks against Pinocchio, MuJoCo,
# scikit-fem, and the Python API).
# Installs what it needs on a fresh machine: a virtualenv in .venv with the pinned packages of
# python/requirements-test.txt, the prehensa Python package built from crates/prehensa-py, and
# Debian's chromium (the trial reports and the live viewer are rendered in it; screenshots in
# out/test-artifacts/), and the viewer's npm packages (web/package-lock.json).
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

echo "== Chromium for the report and viewer tests (Debian's package, as root)"
if [ ! -x /usr/bin/chromium ]; then
  SUDO=""
  if [ "$(id -u)" != 0 ] && command -v sudo > /dev/null; then SUDO="sudo"; fi
  $SUDO apt-get install -y -q chromium > /dev/null 2>&1 || { $SUDO apt-get update -q > /dev/null && $SUDO apt-get install -y -q chromium > /dev/null; }
fi

echo "== The live viewer (web/): npm packages from the lock file, its build, its Playwright tests in Debian's Chromium"
# No browser is downloaded: the tests launch /usr/bin/chromium (web/playwright.config.ts).
(cd web && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error && npm run build --silent)
PREHENSA_BIN="$PWD/target/release/prehensa" npx --prefix web playwright test -c web/playwright.config.ts

echo "== Python tests"
PREHENSA_BIN="$PWD/target/release/prehensa" .venv/bin/python -m pytest python/tests -q "$@"

echo "== The package installed as a researcher would (README): a fresh virtualenv, one pip command"
bash scripts/check-pip-install.sh
