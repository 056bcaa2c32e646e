"""``python -m experiments.perf``: see :mod:`experiments.perf`."""

from .command import main

raise SystemExit(main())
