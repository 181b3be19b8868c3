#!/usr/bin/env bash
# The main job: builds the prehensa CLI and runs the bundled press-brake scenario
# (scenarios/careful-three-bends.toml), ending with its summary and report (out/trial/).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --release -p prehensa-cli -- run "$@"
