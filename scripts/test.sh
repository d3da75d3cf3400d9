#!/usr/bin/env bash
# All tests: Rust unit and integration tests, then the fmpy suite on the packaged FMUs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/venv.sh
cargo test --workspace --release
cargo run --release --quiet --bin package
.venv/bin/python -m pytest python_tests -q -rA "$@"
