"""``python -m experiments``: the ``releq`` command line (:func:`experiments.cli.main`)."""

from __future__ import annotations

import os

from experiments.cli import main

if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    raise SystemExit(main())
