"""``releq figures``: the paper's figures (``python -m experiments.figures``) and the learning
curves of a benchmark directory.

Without ``--benchmark`` the learning curves are drawn from the packaged results of the standard
benchmark (``experiments/results/standard``) when the install holds them, and skipped with a note
otherwise.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from .common import UsageError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``releq figures``."""
    parser.add_argument(
        "--benchmark",
        default=None,
        help="benchmark directory for the learning curves (default: the packaged results of "
        "the standard benchmark, if installed)",
    )
    parser.add_argument(
        "--out", default=None, help="learning-curve PNG (default <benchmark>/learning_curves.png)"
    )
    parser.add_argument("--skip-paper", action="store_true", help="only the learning curves")
    parser.add_argument(
        "figures_args",
        nargs=argparse.REMAINDER,
        help="arguments after -- go to python -m experiments.figures",
    )


def run(args: argparse.Namespace) -> int:
    """Draw the figures; the status of ``experiments.figures`` (0 if it succeeded)."""
    figures_args = list(args.figures_args)
    if figures_args and figures_args[0] == "--":
        figures_args = figures_args[1:]
    status = 0
    if not args.skip_paper:
        command = [sys.executable, "-m", "experiments.figures", *figures_args]
        status = subprocess.call(command)
        if status != 0:
            print(
                f"releq figures: {' '.join(command)} failed with status {status}", file=sys.stderr
            )
    if args.benchmark is not None:
        bench = Path(args.benchmark)
        if not bench.is_dir():
            raise UsageError(f"--benchmark: benchmark directory not found: {bench}")
    else:
        from experiments.data import packaged_path

        bench = packaged_path("results", "standard")
        if not bench.is_dir():
            print(
                "releq figures: no packaged benchmark results in this install; pass "
                "--benchmark DIR for the learning curves",
                file=sys.stderr,
            )
            return status
    from experiments.learning_curves import plot_learning_curves

    png = plot_learning_curves(bench, args.out)
    print(f"learning curves -> {png}")
    return status
