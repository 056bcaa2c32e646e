"""``python -m experiments.robustness``: see :mod:`experiments.robustness`."""

import sys

from . import main

sys.exit(main())
