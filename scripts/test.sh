#!/usr/bin/env bash
# All tests: Rust unit and integration tests, then the fmpy suite on the packaged FMUs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/system-deps.sh
bash scripts/venv.sh
cargo run --release --quiet --bin package
cargo build --release --quiet --bin frictionfmu-sim
cargo test --workspace --release
.venv/bin/python -m pytest python_tests -q -rA "$@"
bash scripts/valgrind.sh
