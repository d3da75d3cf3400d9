#!/usr/bin/env bash
# Creates .venv from the pinned requirements (once; again when they change).
set -euo pipefail
cd "$(dirname "$0")/.."
req=python_tests/requirements.txt
stamp=.venv/.requirements.sha
sum=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$sum" ]; then
    python3 -m venv .venv
    .venv/bin/python -m pip install --quiet --disable-pip-version-check -r "$req"
    # The co-simulation package of this repository, editable, with the pinned setuptools.
    .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
    echo "$sum" > "$stamp"
fi
