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

from .backends import BACKENDS, run_cells
from .cell import execute_run
from .command import add_arguments, main, run_from_args
from .config import AgentSpec, BenchmarkConfig, RunSpec, load_config, plan_runs
from .runner import run_benchmark
from .store import run_done
from .tables import TABLE_METRICS, Row, aggregate, write_tables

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
