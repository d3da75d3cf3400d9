#!/usr/bin/env bash
# The main job: build both FMUs into dist/ and run the paper's simulation study
# (3 controllers x 2 friction cases, 40 s at 4 ms) with `python -m cosim study`:
# traces, summary table and figures in results/, the table printed at the end.
# Extra arguments go to the study, e.g. `bash scripts/main.sh --stop 20 --out /tmp/r`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/venv.sh
cargo run --release --quiet --bin package
.venv/bin/python -m cosim study "$@"
