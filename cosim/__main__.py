"""`python -m cosim [--fmus DIR] {run,study,sensing,identify,bench,sweep}`: see cosim/cli.py.

`--fmus DIR` is taken before the package is imported, because the FMU paths are resolved then
(cosim.loop.fmu_folder); it is the same as FRICTIONFMU_DIST=DIR."""

import os
import sys


def _fmus_option(argv):
    for i, arg in enumerate(argv):
        if arg == "--fmus" and i + 1 < len(argv):
            return argv[i + 1]
        if arg.startswith("--fmus="):
            return arg.split("=", 1)[1]
    return None


folder = _fmus_option(sys.argv[1:])
if folder:
    os.environ["FRICTIONFMU_DIST"] = os.path.abspath(folder)

from .cli import main  # noqa: E402

sys.exit(main())
