#!/usr/bin/env bash
# The main job: build both FMUs into dist/ and run the default simulation.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/venv.sh
cargo run --release --quiet --bin package
.venv/bin/python scripts/simulate.py "$@"
