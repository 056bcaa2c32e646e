"""Running a benchmark: plan the grid, skip the cells already done, run the rest, write tables.

A cell whose ``evaluation.json`` exists with the same fingerprint (everything that determines its
result) is skipped, so an interrupted benchmark resumes where it stopped (a partial training run
resumes from its last checkpoint). A cell that raises is recorded in ``failures.json`` and in the
table's notes; the other cells go on. The session's wall time is recorded in ``sessions.json`` as
the session goes (:class:`~experiments.benchmark.store.SessionLog`).

Cells write into ``out`` wherever they run; on a Ray cluster of several machines ``out`` must
therefore be a folder that every node sees at the same path (a shared file system). A cell that
finished on a node whose ``out`` the driver cannot see is reported as a failure saying so.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from agents.errors import ConfigError
from agents.io import atomic_write_text

from .backends import check_backend, run_cells
from .config import RunSpec, load_config, plan_runs
from .store import SessionLog, evaluation_file, run_done, write_failures
from .tables import Row, write_tables

__all__ = ["Progress", "run_benchmark"]

#: ``progress(message, done, total)``.
Progress = Callable[[str, int, int], None]


def run_benchmark(
    config_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    jobs: int = 1,
    threads: int = 1,
    progress: Progress | None = None,
    reps: int = 50_000,
    backend: str = "local",
    address: str | None = None,
    max_retries: int = 3,
    heartbeat: float = 15.0,
) -> list[Row]:
    """Run every missing cell of the grid, then write the tables.

    Args:
        config_path: Benchmark config file (see :mod:`experiments.benchmark.config`).
        out: Output directory.
        jobs: Cells in parallel (processes of the local pool, or CPUs of a local Ray instance).
        threads: Torch threads per cell (the CPUs each Ray task declares).
        progress: Called as ``progress(message, done, total)``.
        reps: Bootstrap replicates of the table's intervals.
        backend: ``local`` or ``ray`` (:mod:`experiments.benchmark.backends`).
        address: Ray cluster to join (``ray`` only; default: a local instance).
        max_retries: Ray's retries of a cell whose worker died.
        heartbeat: Seconds between updates of the session's wall time.

    Returns:
        The table's rows.

    Raises:
        ConfigError: For an invalid config, backend or address.
    """
    config = load_config(config_path)
    check_backend(backend, address)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = plan_runs(config)
    todo = [spec for spec in runs if not run_done(spec, out)]
    count = {"done": len(runs) - len(todo), "executed": 0}
    say = progress or (lambda _m, _d, _t: None)
    say(f"{count['done']} of {len(runs)} runs already complete", count["done"], len(runs))
    atomic_write_text(out / "config.yaml", Path(config_path).read_text(encoding="utf-8"))
    failures: list[dict[str, str]] = []
    session = SessionLog(out, jobs=jobs, backend=backend, heartbeat=heartbeat)

    def done(spec: RunSpec, error: BaseException | None) -> None:
        if error is None and not evaluation_file(spec, out).is_file():
            error = ConfigError(
                f"{evaluation_file(spec, out)}: the cell finished but its evaluation is not "
                "visible here; with a Ray cluster --out must be a folder every node shares "
                "(the same path on a shared file system)"
            )
        count["executed"] += 1
        session.update(count["executed"])
        if error is not None:
            failures.append({"run": spec.describe(), "error": f"{type(error).__name__}: {error}"})
            say(f"FAILED {spec.describe()}: {error}", count["done"], len(runs))
            return
        count["done"] += 1
        say(spec.describe(), count["done"], len(runs))

    started = {"yes": False}

    def start() -> None:
        session.start(planned=len(todo))
        started["yes"] = True

    finished = False
    try:
        run_cells(
            todo,
            out,
            done,
            backend=backend,
            jobs=jobs,
            threads=threads,
            address=address,
            max_retries=max_retries,
            started=start,
        )
        finished = True
    finally:
        if started["yes"]:
            session.finish(finished)
            write_failures(out, failures)
    return write_tables(config, out, reps=reps)
