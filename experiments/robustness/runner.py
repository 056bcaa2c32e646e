"""The battery's driver: the cells to run, resume, a local process pool, then the tables.

The cells run on the benchmark's backends (:func:`experiments.benchmark.backends.run_cells`:
this process, a local process pool, or Ray). Resume: a cell whose result file exists with the same fingerprint (agent, id, perturbation, size,
keywords, episodes, seed, models) is skipped; any other cell is run (again). Only the driver writes
the files outside ``cells/`` (``config.yaml``, ``run.json``, the tables and plots), each
atomically.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from agents.errors import ConfigError
from agents.io import atomic_write_text, read_json

from .cell import run_cell
from .config import CellSpec, RobustnessConfig

__all__ = ["pending_cells", "run_battery"]


def _repository_root() -> Path:
    """The folder the configs' relative ``runs`` paths are read from: the working directory if
    it holds them, else the checkout that holds this package."""
    return Path(__file__).resolve().parents[2]


def pending_cells(cells: Sequence[CellSpec], out: Path) -> list[CellSpec]:
    """The cells without a result file of the same fingerprint."""
    todo = []
    for spec in cells:
        file = spec.file(out)
        if file.is_file():
            try:
                record = read_json(file, "cell result")
            except ConfigError:
                record = {}
            if isinstance(record, dict) and record.get("fingerprint") == spec.fingerprint():
                continue
        todo.append(spec)
    return todo


def run_battery(
    config: RobustnessConfig,
    out: str | os.PathLike[str],
    *,
    jobs: int = 1,
    root: str | os.PathLike[str] | None = None,
    progress: bool = True,
    reps: int = 10_000,
    report_only: bool = False,
    backend: str = "local",
    address: str | None = None,
) -> dict[str, Any]:
    """Run every pending cell of ``config`` into ``out`` and write the tables and plots.

    Args:
        config: The battery.
        out: Output folder (created).
        jobs: Worker processes (``1``: in this process).
        root: Folder the agents' relative ``runs`` paths are read from (default: the working
            directory when it holds them, else the checkout of this package).
        progress: Show a progress bar on stderr.
        reps: Bootstrap replicates of the intervals.
        report_only: Run nothing; write the tables and plots from the cells already done.
        backend: ``local`` (a process pool of ``jobs``) or ``ray`` (each cell a Ray task; see
            :mod:`experiments.benchmark.backends`, the benchmark's backends).
        address: A Ray cluster to join (``auto``, ``host:port``, ``ray://host:port``).

    Returns:
        ``{"cells", "ran", "skipped", "failed", "seconds"}``; the failures are also in
        ``failures.json``.

    Raises:
        ConfigError: For an invalid ``jobs``, unknown ids, an unknown backend, a missing Ray or an
            unreachable ``address``.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConfigError(f"--jobs must be a positive integer, got {jobs!r}")
    from experiments.benchmark.backends import check_backend

    check_backend(backend, address)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = Path(root) if root is not None else _runs_root(config)
    cells = config.cells(base)
    todo = pending_cells(cells, out)
    from .tables import write_outputs

    if report_only:
        write_outputs(config, cells, out, reps=reps)
        done = len(cells) - len(todo)
        return {"config": config.name, "cells": len(cells), "ran": 0, "skipped": done,
                "failed": 0, "missing": len(todo), "seconds": 0.0, "jobs": jobs}  # fmt: skip
    atomic_write_text(out / "config.yaml", yaml.safe_dump(config.raw, sort_keys=False))
    start = time.perf_counter()
    failures: dict[str, str] = {}
    _run(todo, out, config.success_tolerance, jobs, progress, failures, backend, address)
    seconds = time.perf_counter() - start
    from agents.provenance import environment_info

    summary = {
        "config": config.name,
        "cells": len(cells),
        "ran": len(todo) - len(failures),
        "skipped": len(cells) - len(todo),
        "failed": len(failures),
        "missing": len(failures),
        "seconds": seconds,
        "jobs": jobs,
    }
    atomic_write_text(
        out / "run.json",
        json.dumps({**summary, "environment": environment_info()}, indent=1, default=str),
    )
    atomic_write_text(out / "failures.json", json.dumps(failures, indent=1))
    write_outputs(config, cells, out, reps=reps)
    return summary


def _runs_root(config: RobustnessConfig) -> Path:
    cwd = Path.cwd()
    for agent in config.agents:
        if agent.runs is not None and not Path(agent.runs).is_absolute():
            if (cwd / agent.runs).is_dir():
                return cwd
            return _repository_root()
    return cwd


def _key(spec: CellSpec) -> str:
    return f"{spec.env_id}/{spec.agent.label}/{spec.kind}_{spec.size_label}"


def _run(
    todo: Sequence[CellSpec],
    out: Path,
    tolerance: float,
    jobs: int,
    show: bool,
    failures: dict[str, str],
    backend: str = "local",
    address: str | None = None,
) -> None:
    from agents.progress import progress_bar
    from experiments.benchmark.backends import run_cells

    # the cheap agents first: an interrupted run has their whole grid
    ordered = [
        dataclasses.replace(spec, success_tolerance=tolerance)
        for spec in sorted(todo, key=lambda s: s.agent.name == "mpc")
    ]
    with progress_bar(enabled=show and bool(todo) and sys.stderr.isatty()) as bar:
        task = bar.add_task("robustness cells", total=len(todo))

        def done(spec: CellSpec, error: BaseException | None) -> None:
            if error is not None:
                failures[_key(spec)] = f"{type(error).__name__}: {error}"
            bar.advance(task)

        run_cells(
            ordered, out, done, backend=backend, jobs=jobs, address=address, function=run_cell
        )
