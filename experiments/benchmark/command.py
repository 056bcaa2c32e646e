"""The ``releq benchmark`` command (also ``python -m experiments.benchmark``).

Examples::

    releq benchmark --list-configs
    releq benchmark --config smoke --out results/smoke
    releq benchmark --config standard --out results/standard --jobs 2
    releq benchmark --config my.yaml --out results/mine --backend ray            # local Ray
    releq benchmark --config standard --out results/std --backend ray --address auto

``--config`` takes a packaged name (``--list-configs``) or a path. Bad input raises
:class:`agents.errors.ConfigError` (a ``ValueError``) with a one-line message naming it; the
``releq`` CLI and :func:`main` turn it into exit status 2. Importing this module (to build a
parser) loads neither Gymnasium nor the agents: they are imported when the command runs.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from agents.errors import ConfigError

from .backends import BACKENDS

__all__ = ["add_arguments", "list_configs", "main", "resolve", "run_from_args"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flags of ``releq benchmark`` to ``parser`` (``--no-progress`` only if absent)."""
    parser.add_argument(
        "--config", default=None, help="packaged config name (see --list-configs) or a YAML file"
    )
    parser.add_argument("--out", default=None, help="output directory (resumed if it exists)")
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="cells in parallel (local processes, or the CPUs of a local Ray instance)",
    )
    parser.add_argument(
        "--threads", type=int, default=1, help="torch threads per cell (CPUs a Ray task declares)"
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="where the cells run: local process pool (default) or Ray tasks",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="with --backend ray: an existing cluster (auto, host:port or ray://host:port); "
        "default: a local Ray instance started and stopped by the command",
    )
    parser.add_argument(
        "--max-retries",
        type=int,
        default=3,
        help="with --backend ray: retries of a cell whose worker process died (default 3)",
    )
    parser.add_argument(
        "--tables-only", action="store_true", help="only rewrite the tables from --out"
    )
    parser.add_argument(
        "--list-configs", action="store_true", help="list the packaged configs and stop"
    )
    if "--no-progress" not in parser._option_string_actions:
        parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def resolve(config: str | None) -> Path:
    """The config file of ``--config`` (a packaged name or a path)."""
    from experiments.data import resolve_config

    if not config:
        raise ConfigError("--config is required (a packaged name, see --list-configs, or a file)")
    try:
        return resolve_config(config)
    except ConfigError:
        text = os.fspath(config)
        if Path(text).suffix in (".yaml", ".yml") or os.sep in text:
            raise ConfigError(f"--config: config file not found: {text}") from None
        raise


def list_configs() -> list[tuple[str, Path, str]]:
    """``(name, path, description)`` of every packaged config (its ``description`` key)."""
    from agents.io import read_yaml
    from experiments.data import config_names, resolve_config

    listing = []
    for name in config_names():
        path = resolve_config(name)
        data = read_yaml(path, "config file")
        summary = str(data.get("description", "")) if isinstance(data, dict) else ""
        listing.append((name, path, summary))
    return listing


def _positive(flag: str, value: int) -> None:
    if value < 1:
        raise ConfigError(f"{flag} must be >= 1, got {value}")


def run_from_args(args: argparse.Namespace) -> int:
    """Run ``releq benchmark`` with parsed arguments; the exit status.

    Returns 0 on success, 1 if a cell failed (named on stderr), 130 when interrupted.

    Raises:
        ConfigError: For bad flags or configs (one line naming the input).
    """
    from agents.progress import progress_bar

    from .backends import check_backend
    from .config import load_config, plan_runs
    from .runner import run_benchmark
    from .store import read_failures
    from .tables import write_tables

    if getattr(args, "list_configs", False):
        for name, _path, summary in list_configs():
            print(f"{name:<10} {summary}")
        return 0
    config_file = resolve(args.config)
    if not args.out:
        raise ConfigError("--out is required (the benchmark's output directory)")
    _positive("--jobs", args.jobs)
    _positive("--threads", getattr(args, "threads", 1))
    if getattr(args, "max_retries", 3) < 0:
        raise ConfigError(f"--max-retries must be >= 0, got {args.max_retries}")
    backend = getattr(args, "backend", "local")
    address = getattr(args, "address", None)
    config = load_config(config_file)
    check_backend(backend, address)
    out = Path(args.out)
    if args.tables_only:
        rows = write_tables(config, out)
        print(f"{len(rows)} rows -> {out / 'benchmark.md'}")
        return 0
    total = len(plan_runs(config))
    with progress_bar(not getattr(args, "no_progress", False)) as progress:
        task = progress.add_task(f"benchmark {config.name}", total=total)

        def report(message: str, done: int, _total: int) -> None:
            progress.update(task, completed=done, description=f"{config.name}: {message}")

        try:
            rows = run_benchmark(
                config_file,
                out,
                jobs=args.jobs,
                threads=getattr(args, "threads", 1),
                progress=report,
                backend=backend,
                address=address,
                max_retries=getattr(args, "max_retries", 3),
            )
        except KeyboardInterrupt:
            print(
                "releq benchmark: interrupted; run the same command again to resume "
                "(complete runs are skipped, training resumes from its last checkpoint)",
                file=sys.stderr,
            )
            return 130
    print(f"{len(rows)} rows -> {out / 'benchmark.md'}")
    failures = read_failures(out)
    for failure in failures:
        print(f"releq benchmark: run failed: {failure['run']}: {failure['error']}", file=sys.stderr)
    return 1 if failures else 0


def _terminate_as_interrupt() -> None:
    """SIGTERM takes the path of Ctrl-C (the session is recorded, Ray is stopped); main thread
    only."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return

    def handler(_signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m experiments.benchmark --config NAME|FILE --out DIR [--jobs N] [--backend ray]``."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.benchmark",
        description="Train and evaluate a grid of agents x envs x seeds; write benchmark.md/.csv.",
    )
    add_arguments(parser)
    args = parser.parse_args(argv)
    _terminate_as_interrupt()
    try:
        return run_from_args(args)
    except ConfigError as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"benchmark: error: {message}", file=sys.stderr)
        return 2
