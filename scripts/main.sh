#!/usr/bin/env bash
# The main job: build both FMUs (FMI 2 and 3, three platforms) and the SSP into dist/ with SHA256SUMS, and run the paper's simulation study
# (3 controllers x 2 friction cases, 40 s at 4 ms) with `python -m cosim study`:
# traces, summary table and figures in results/, the table printed at the end.
# Extra arguments go to the study, e.g. `bash scripts/main.sh --stop 20 --out /tmp/r`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/venv.sh
# The release artefact: FMI 2 and FMI 3 archives, the SSP, and dist/SHA256SUMS. The package
# command installs the cross toolchains it lacks (apt-get, as root or with password-less sudo);
# where it cannot, it warns, leaves those platforms out of the archives and carries on.
cargo run --release --quiet --bin package
# The native co-simulation master (frictionfmu-sim, the sweep's default engine). The fmi crate's
# bindgen needs libclang; without it the main job warns and the sweep uses its fmpy engine.
bash scripts/system-deps.sh --only libclang || echo "main: could not install libclang-dev; frictionfmu-sim is not built" >&2
cargo build --release --quiet --bin frictionfmu-sim || echo "main: frictionfmu-sim did not build; the sweep falls back to fmpy" >&2
.venv/bin/python -m cosim study "$@"
