"""The battery's driver: the cells to run, resume, a local process pool, then the tables.

The cells run on the benchmark's backends (:func:`experiments.benchmark.backends.run_cells`:
this process, a local process pool, or Ray). Resume: a cell whose result file exists with the same fingerprint (agent, id, perturbation, size,
keywords, episodes, seed, models) is skipped; any other cell is run (again). A selection
(``agents`` labels and/or ``env_ids``) runs only the pending cells it covers; the tables still cover
the whole configuration (unrun cells are left out of them, as when a run was interrupted). Only the
driver writes the files outside ``cells/`` (``config.yaml``, ``run.json``, the tables and plots),
each atomically; ``run.json`` describes the latest session and keeps the earlier sessions'
records under ``previous``.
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

__all__ = ["pending_cells", "run_battery", "select_cells"]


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


def select_cells(
    config: RobustnessConfig,
    cells: Sequence[CellSpec],
    agents: Sequence[str] | None = None,
    env_ids: Sequence[str] | None = None,
) -> list[CellSpec]:
    """The cells of the given agent labels and ids (``None``: every one).

    Raises:
        ConfigError: For a label that is not an agent of ``config`` (``--only-agents``) or an id
            that is not one of its ids (``--only-envs``), or an empty selection list.
    """
    if agents is not None:
        labels = [a.label for a in config.agents]
        unknown = [a for a in agents if a not in labels]
        if not agents or unknown:
            raise ConfigError(
                f"--only-agents: unknown agent labels {list(unknown)} of configuration "
                f"{config.name!r}; its labels: {', '.join(labels)}"
            )
    if env_ids is not None:
        known = config.env_ids()
        unknown = [e for e in env_ids if e not in known]
        if not env_ids or unknown:
            raise ConfigError(
                f"--only-envs: ids {list(unknown)} are not in configuration {config.name!r}; "
                f"its ids: {', '.join(known)}"
            )
    return [
        c
        for c in cells
        if (agents is None or c.agent.label in agents) and (env_ids is None or c.env_id in env_ids)
    ]


def _previous_sessions(file: Path) -> list[Any]:
    if not file.is_file():
        return []
    try:
        old = read_json(file, "battery run record")
    except ConfigError:
        return []
    if not isinstance(old, dict):
        return []
    earlier = old.pop("previous", [])
    return [*(earlier if isinstance(earlier, list) else []), old]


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
    agents: Sequence[str] | None = None,
    env_ids: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Run every pending cell of ``config`` (or of a selection) into ``out`` and write the tables
    and plots of the whole configuration.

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
        agents: Run only the cells of these agent labels (``None``: all).
        env_ids: Run only the cells of these ids (``None``: all).

    Returns:
        ``{"cells", "ran", "skipped", "failed", "missing", "not_selected", "seconds", ...}``
        (``not_selected``: pending cells outside the selection); the failures are also in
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
    pending = pending_cells(cells, out)
    todo = pending
    if agents is not None or env_ids is not None:
        todo = select_cells(config, pending, agents, env_ids)
    not_selected = len(pending) - len(todo)
    from .tables import write_outputs

    if report_only:
        write_outputs(config, cells, out, reps=reps)
        done = len(cells) - len(pending)
        return {"config": config.name, "cells": len(cells), "ran": 0, "skipped": done,
                "failed": 0, "missing": len(pending), "not_selected": 0, "seconds": 0.0,
                "jobs": jobs}  # fmt: skip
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
        "skipped": len(cells) - len(pending),
        "failed": len(failures),
        "missing": len(failures) + not_selected,
        "not_selected": not_selected,
        "seconds": seconds,
        "jobs": jobs,
    }
    selection = {"agents": list(agents) if agents is not None else "all",
                 "env_ids": list(env_ids) if env_ids is not None else "all"}  # fmt: skip
    record = {**summary, "selection": selection, "environment": environment_info()}
    previous = _previous_sessions(out / "run.json")
    if previous:
        record["previous"] = previous
    atomic_write_text(out / "run.json", json.dumps(record, indent=1, default=str))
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
