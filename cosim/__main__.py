"""`python -m cosim {run,study,bench}`: see cosim/cli.py."""

import sys

from .cli import main

sys.exit(main())
