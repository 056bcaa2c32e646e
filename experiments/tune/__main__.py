"""``python -m experiments.tune``: see :mod:`experiments.tune.command`."""

from .command import main

raise SystemExit(main())
