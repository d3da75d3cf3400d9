#!/usr/bin/env bash
# Creates .venv from the pinned locks (once; again when any of them changes): requirements/test.txt
# (the test suite) and requirements/sweep.txt (Dask sweeps), each on requirements/base.txt (what
# the cosim package needs). Exactly the locks are installed (--no-deps), then pip check proves
# that nothing they require is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
locks=(requirements/base.txt requirements/test.txt requirements/sweep.txt)
stamp=.venv/.requirements.sha
sum=$(cat "${locks[@]}" | sha256sum | cut -d' ' -f1)
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$sum" ]; then
    python3 -m venv --clear .venv
    .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps \
        -r requirements/test.txt -r requirements/sweep.txt
    .venv/bin/python -m pip check
    # The co-simulation package of this repository, editable, with the pinned setuptools.
    .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
    echo "$sum" > "$stamp"
fi
