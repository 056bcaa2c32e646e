"""The ``releq`` command line: train, evaluate, benchmark, tune, figures.

Examples::

    releq train --algo ppo --env ReleqSatellite-v0 --timesteps 200000 --seed 0 --out runs/sat0
    releq train --algo ppo --env ReleqSatellite-v0 -n 200000 -f logs   # zoo: logs/ppo/<env>_<n>/
    releq train ... --out runs/sat0 --resume          # continue an interrupted run
    releq evaluate --agent scripted --env ReleqPlanarBody-v0 --episodes 5 --seed 0
    releq evaluate --agent ppo --model runs/sat0 --env ReleqSatellite-v0 --episodes 5 --json
    releq benchmark --config smoke --out results/smoke  # a packaged config by name, or a path
    releq benchmark --list-configs
    releq tune --env ReleqSatellite-v0 --trials 12 --out results/tune
    releq robustness --config smoke --out results/robustness
    releq figures --benchmark results/standard

Subcommands are a registry, :data:`COMMANDS` (name -> module). Each module has ``HELP`` (one
line), ``add_arguments(parser)`` and ``run(args) -> int`` (or ``run_from_args``); ``main`` imports
only the module of the command it runs, and no module imports Gymnasium, Stable-Baselines3 or
torch while the parser is built.

Exit status: 0 success; 1 a benchmark with failed runs; 2 a user error (bad argument, bad or
missing file, bad configuration, ...), reported as one line ``releq <command>: error: <message>``
on stderr that names the input; 130 interrupted (Ctrl-C or SIGTERM; the message says how to
resume). ``--debug`` (or the environment variable ``RELEQ_DEBUG=1``) shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pickle
import sys
import zipfile
from collections.abc import Iterable, Sequence
from types import ModuleType
from typing import Any, NoReturn

__all__ = ["COMMANDS", "USER_ERRORS", "build_parser", "main"]

#: Command name -> (module, one-line help). The module defines ``add_arguments(parser)`` and
#: ``run(args) -> int`` (or ``run_from_args``).
COMMANDS: dict[str, tuple[str, str]] = {
    "train": (
        "experiments.commands.train",
        "train an SB3 agent (zoo hyperparameters, TensorBoard, checkpoints)",
    ),
    "evaluate": (
        "experiments.commands.evaluate",
        "evaluate an agent with the shared loop and task metrics",
    ),
    "benchmark": (
        "experiments.benchmark",
        "train and evaluate a grid of agents x envs x seeds; write benchmark.md/.csv",
    ),
    "tune": (
        "experiments.tune",
        "search PPO hyperparameters with Optuna (resumable, shared storage)",
    ),
    "robustness": (
        "experiments.robustness",
        "evaluate agents under parameter, noise and delay perturbations; write robustness tables",
    ),
    "figures": (
        "experiments.commands.figures",
        "the paper's figures (python -m experiments.figures) and the learning curves",
    ),
}

#: The exception types that are user errors: one line on stderr and exit status 2. They cover
#: :class:`experiments.commands.common.UsageError` and :class:`agents.errors.ConfigError` (both
#: ``ValueError``), invalid environment keywords (``ValueError``/``TypeError`` naming the keyword),
#: missing or unreadable files (``OSError``: not found, permission denied, is a directory, ...),
#: and broken model files (a zip that is not one, a pickle that does not load).
USER_ERRORS: tuple[type[BaseException], ...] = (
    ValueError,
    TypeError,
    KeyError,
    OSError,
    EOFError,
    zipfile.BadZipFile,
    pickle.UnpicklingError,
)


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _module(name: str) -> ModuleType:
    return importlib.import_module(COMMANDS[name][0])


def build_parser(commands: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """The ``releq`` argument parser.

    Args:
        commands: The commands whose arguments are added (default: all). The others are listed
            with their help line only, so that parsing one command imports only its module.
    """
    wanted = set(COMMANDS) if commands is None else set(commands)
    parser = _Parser(
        prog="releq",
        description="releq_gym: train, evaluate and benchmark agents on the "
        "relative-equilibrium tasks. Exit status 2 with one line on stderr for a user error; "
        "--debug shows the traceback.",
    )
    parser.add_argument(
        "--debug", action="store_true", help="show Python tracebacks instead of one-line errors"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, (_module_name, help_line) in COMMANDS.items():
        command = sub.add_parser(name, help=help_line, description=f"releq {name}: {help_line}.")
        command.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="show the Python traceback of an error instead of the one-line message",
        )
        if name in wanted:
            _module(name).add_arguments(command)
    return parser


def _command_of(argv: Sequence[str]) -> str | None:
    """The first argument that names a command (options before it are the top-level ones)."""
    for item in argv:
        if item in COMMANDS:
            return item
        if not item.startswith("-"):
            return None
    return None


def _terminate_as_interrupt() -> None:
    """Treat SIGTERM like Ctrl-C, so that an interrupted run records its session and says how to
    resume (only in the main thread; a no-op elsewhere)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return

    def handler(_signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


def _one_line(error: BaseException) -> str:
    """The error's message on one line (a ``KeyError`` says which key)."""
    if isinstance(error, KeyError) and len(error.args) == 1:
        text = f"missing key {error.args[0]!r}"
    elif isinstance(error, OSError) and error.filename is not None and error.strerror:
        text = f"{error.strerror}: {error.filename}"
    else:
        text = str(error)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    if not lines:
        return type(error).__name__
    return " ".join(lines) if len(lines) <= 3 else lines[0]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``releq`` console script and of ``python -m experiments``.

    Returns:
        The exit status (see the module docstring).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    command = _command_of(argv)
    parser = build_parser([] if command is None else [command])
    args = parser.parse_args(argv)
    debug = bool(args.debug) or bool(os.environ.get("RELEQ_DEBUG"))
    prog = f"releq {args.command}"
    module = _module(args.command)
    run = getattr(module, "run", None) or module.run_from_args
    _terminate_as_interrupt()
    try:
        return int(run(args))
    except USER_ERRORS as error:
        if debug:
            raise
        print(f"{prog}: error: {_one_line(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
