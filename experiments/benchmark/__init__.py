"""The benchmark: a grid of agents x environments x seeds, resumable, on local processes or Ray.

Modules, one concern each:

* :mod:`~experiments.benchmark.config` -- the YAML config, validated; the grid's cells;
* :mod:`~experiments.benchmark.cell` -- one cell: train (resuming) and evaluate;
* :mod:`~experiments.benchmark.backends` -- where cells run (``local`` pool or ``ray`` tasks);
* :mod:`~experiments.benchmark.store` -- the output folder: done cells, sessions, failures;
* :mod:`~experiments.benchmark.runner` -- a session: skip done cells, run the rest, tables;
* :mod:`~experiments.benchmark.tables` -- aggregation (IQM, medians, intervals) and the tables;
* :mod:`~experiments.benchmark.command` -- ``releq benchmark`` / ``python -m experiments.benchmark``;
* :mod:`~experiments.benchmark.scaling` -- the measured speed-up of the backends (scaling.md).

Usage::

    releq benchmark --config standard --out results/standard --jobs 2 [--backend ray]
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .backends import BACKENDS
from .command import add_arguments, main, run_from_args

#: Public name -> submodule; imported on first access, so that building the ``releq`` parser
#: (``add_arguments``) loads neither Gymnasium nor the agents.
_LAZY = {
    "run_cells": "backends",
    "execute_run": "cell",
    "AgentSpec": "config",
    "BenchmarkConfig": "config",
    "RunSpec": "config",
    "load_config": "config",
    "plan_runs": "config",
    "run_benchmark": "runner",
    "run_done": "store",
    "TABLE_METRICS": "tables",
    "Row": "tables",
    "aggregate": "tables",
    "write_tables": "tables",
}


if TYPE_CHECKING:
    from .backends import run_cells
    from .cell import execute_run
    from .config import AgentSpec, BenchmarkConfig, RunSpec, load_config, plan_runs
    from .runner import run_benchmark
    from .store import run_done
    from .tables import TABLE_METRICS, Row, aggregate, write_tables


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BACKENDS",
    "TABLE_METRICS",
    "AgentSpec",
    "BenchmarkConfig",
    "Row",
    "RunSpec",
    "add_arguments",
    "aggregate",
    "execute_run",
    "load_config",
    "main",
    "plan_runs",
    "run_benchmark",
    "run_cells",
    "run_done",
    "run_from_args",
    "write_tables",
]
