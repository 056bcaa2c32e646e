"""``python -m experiments.benchmark``: see :mod:`experiments.benchmark.command`."""

from .command import main

raise SystemExit(main())
