"""The robustness battery: every agent over a grid of perturbation sizes, on every id.

``python -m experiments.robustness --config smoke|standard|PATH --out DIR [--jobs N]`` (and
``releq robustness``) runs each (agent, id, perturbation kind, size) cell through the one
evaluation loop (:func:`agents.evaluation.evaluate`) in an environment wrapped by
:mod:`releq_gym.wrappers`, then writes ``robustness.csv``, ``robustness.md`` and one plot per id
(see :mod:`experiments.robustness.tables`). Reruns skip the cells that finished;
``--only-agents LABEL ...`` / ``--only-envs ID ...`` run only part of the pending cells.

This module only builds the parser (:func:`add_arguments`) and dispatches (:func:`run_from_args`);
it imports no SB3, torch or evaluation code until a battery runs.
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "main", "run_from_args"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the battery's flags to ``parser``."""
    parser.add_argument(
        "--config",
        default="smoke",
        help="a packaged configuration (smoke, standard) or a YAML file (default: smoke)",
    )
    parser.add_argument(
        "--out",
        default=None,
        help="output folder (default: experiments/results/robustness/<config name>)",
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument(
        "--backend",
        default="local",
        help="local (a process pool of --jobs) or ray (each cell a Ray task), as the benchmark's",
    )
    parser.add_argument(
        "--address", default=None, help="with --backend ray: auto, host:port or ray://host:port"
    )
    parser.add_argument(
        "--list-configs", action="store_true", help="print the packaged configurations and exit"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--only-agents",
        nargs="+",
        default=None,
        metavar="LABEL",
        help="run only the pending cells of these agent labels (the tables still cover every "
        "agent)",
    )
    parser.add_argument(
        "--only-envs",
        nargs="+",
        default=None,
        metavar="ID",
        help="run only the pending cells of these ids (the tables still cover every id)",
    )
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: write the tables and plots from the cells already in --out",
    )


def run_from_args(args: argparse.Namespace) -> int:
    """Run the battery the parsed flags describe; returns the exit code (1 if a cell failed).

    Raises:
        ConfigError: For an unknown configuration, an invalid one, or a bad ``--jobs``.
    """
    from pathlib import Path

    from experiments.data import config_names

    if getattr(args, "list_configs", False):
        for name in config_names("robustness_configs"):
            print(name)
        return 0
    from .config import load_config
    from .runner import run_battery

    config = load_config(args.config)
    out = Path(args.out) if args.out else Path("experiments/results/robustness") / config.name
    summary = run_battery(
        config,
        out,
        jobs=args.jobs,
        progress=not args.no_progress,
        report_only=getattr(args, "report_only", False),
        backend=getattr(args, "backend", "local"),
        address=getattr(args, "address", None),
        agents=getattr(args, "only_agents", None),
        env_ids=getattr(args, "only_envs", None),
    )
    left = f", {summary['not_selected']} not selected" if summary.get("not_selected") else ""
    print(
        f"robustness {config.name}: {summary['cells']} cells ({summary['ran']} run, "
        f"{summary['skipped']} done, {summary['failed']} failed, {summary['missing']} missing"
        f"{left}) in {summary['seconds']:.1f} s -> {out / 'robustness.md'}"
    )
    return 1 if summary["failed"] else 0


def main(argv: list[str] | None = None) -> int:
    """``python -m experiments.robustness``; user errors exit 2 with one line."""
    from agents.errors import ConfigError

    parser = argparse.ArgumentParser(
        prog="python -m experiments.robustness", description=__doc__.splitlines()[0]
    )
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_from_args(args)
    except (ConfigError, ValueError, TypeError) as error:
        parser.exit(2, f"error: {error}\n")
