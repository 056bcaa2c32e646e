"""The ``releq`` command line: train, evaluate, benchmark, figures.

Examples::

    releq train --algo ppo --env ReleqSatellite-v0 --timesteps 200000 --seed 0 --out runs/sat0
    releq train ... --out runs/sat0 --resume          # continue an interrupted run
    releq evaluate --agent scripted --env ReleqPlanarBody-v0 --episodes 5 --seed 0
    releq evaluate --agent ppo --model runs/sat0 --env ReleqSatellite-v0 --episodes 5 --json
    releq benchmark --config experiments/configs/smoke.yaml --out results/smoke
    releq figures --benchmark experiments/results/standard

Bad arguments (unknown id or agent, missing model file, bad config) end with exit status 2 and a
one-line message on stderr. This module is the top layer: it imports everything, nothing imports it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import yaml

__all__ = ["main", "build_parser"]


class UsageError(Exception):
    """A bad argument: reported in one line with exit status 2."""


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _env_kwargs(items: Sequence[str] | None, option: str = "--env-kwargs") -> dict[str, Any]:
    """Parse zoo-style ``key:value`` pairs (values read as YAML)."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise UsageError(f"{option} expects key:value pairs, got {item!r}")
        try:
            out[key] = yaml.safe_load(value)
        except yaml.YAMLError as error:
            raise UsageError(f"{option} {key}: cannot parse {value!r}") from error
    return out


def _check_env_id(env_id: str) -> None:
    import gymnasium as gym

    import releq_gym  # noqa: F401 - registers the ids

    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("Releq"))
        raise UsageError(f"unknown environment id {env_id!r} (releq ids: {', '.join(known)})")


def _progress_enabled(args: argparse.Namespace) -> bool:
    return not getattr(args, "no_progress", False)


# ------------------------------------------------------------------------------------ train
def _cmd_train(args: argparse.Namespace) -> int:
    _check_env_id(args.env)
    from agents.sb3_agents import load_hyperparams, train

    if args.timesteps is not None and args.timesteps < 1:
        raise UsageError(f"--timesteps must be positive, got {args.timesteps}")
    if args.hyperparams is not None and not Path(args.hyperparams).is_file():
        raise UsageError(f"hyperparameter file not found: {args.hyperparams}")
    hyperparams = {
        **load_hyperparams(args.algo, args.env, args.hyperparams),
        **_env_kwargs(args.override, "--override"),
    }
    try:
        result = train(
            args.algo,
            args.env,
            args.out,
            timesteps=args.timesteps,
            seed=args.seed,
            hyperparams=hyperparams,
            env_kwargs=_env_kwargs(args.env_kwargs),
            resume=args.resume,
            eval_freq=args.eval_freq,
            eval_episodes=args.eval_episodes,
            checkpoint_freq=args.checkpoint_freq,
            progress_bar=_progress_enabled(args),
            verbose=args.verbose,
            threads=args.threads,
            log=lambda message: print(message, file=sys.stderr),
        )
    except KeyboardInterrupt:
        print(
            f"releq train: interrupted; continue with the same command and --resume "
            f"(from the last checkpoint in {args.out}/checkpoints)",
            file=sys.stderr,
        )
        return 130
    print(
        f"trained {result.timesteps} timesteps in {result.train_seconds:.1f} s -> {result.out_dir}"
    )
    return 0


# --------------------------------------------------------------------------------- evaluate
def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _cmd_evaluate(args: argparse.Namespace) -> int:
    _check_env_id(args.env)
    from agents.evaluation import (
        SB3_ALGOS,
        evaluate,
        evaluation_seeds,
        make_agent,
        summarize,
    )
    from agents.sb3_agents import make_eval_env, resolve_model_path

    if args.agent in SB3_ALGOS:
        if args.model is None:
            raise UsageError(f"--agent {args.agent} needs --model PATH (run directory or .zip)")
        resolve_model_path(args.model)  # FileNotFoundError -> exit 2
    elif args.model is not None:
        raise UsageError(f"--model is only for trained agents, not {args.agent!r}")
    if args.episodes < 1 or args.episodes > 1000:
        raise UsageError(f"--episodes must be in [1, 1000], got {args.episodes}")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    kwargs: dict[str, Any] = {}
    if args.agent == "scripted":
        kwargs["epsilon"] = args.epsilon
        kwargs["rho"] = args.rho
    elif args.epsilon != 0.1 or args.rho is not None:
        raise UsageError("--epsilon/--rho are options of the scripted agent")
    if args.agent == "mpc" and args.mpc_config is not None:
        if not Path(args.mpc_config).is_file():
            raise UsageError(f"MPC config not found: {args.mpc_config}")
        kwargs["config"] = args.mpc_config
    env = make_eval_env(args.env, _env_kwargs(args.env_kwargs))
    agent = make_agent(args.agent, env, model=args.model, seed=args.seed, **kwargs)
    seeds = evaluation_seeds(args.seed, args.episodes)
    progress = _progress(_progress_enabled(args))
    with progress:
        task = progress.add_task(f"{args.agent} on {args.env}", total=len(seeds))
        result = evaluate(
            env,
            agent,
            seeds,
            agent_name=args.agent,
            env_id=args.env,
            speed_tolerance=args.tolerance,
            progress=lambda _k, _m: progress.advance(task),
        )
    env.close()
    summary = summarize(result.episodes)
    if args.json:
        payload = {
            "agent": args.agent,
            "model": args.model,
            "env_id": args.env,
            "seed": args.seed,
            "episode_seeds": seeds,
            "speed_tolerance": args.tolerance,
            "episodes": [{k: _finite_or_none(v) for k, v in e.items()} for e in result.episodes],
            "summary": {k: _finite_or_none(v) for k, v in summary.items()},
        }
        print(json.dumps(payload, indent=2))
        return 0
    _print_table(result.episodes, summary, args)
    return 0


_COLUMNS = (
    ("seed", "seed", "{:.0f}"),
    ("return", "return", "{:.4g}"),
    ("final_speed_error", "speed err", "{:.2e}"),
    ("time_to_target", "t target", "{:.1f}"),
    ("final_transverse_velocity", "transv. vel", "{:.2e}"),
    ("final_pose_error", "pose err", "{:.2e}"),
    ("control_effort", "effort", "{:.3g}"),
    ("peak_force", "peak |u|", "{:.3g}"),
    ("saturation_fraction", "saturated", "{:.1%}"),
)


def _print_table(episodes: list[dict[str, float]], summary: dict[str, float], args: Any) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{args.agent} on {args.env} (evaluation seed {args.seed})")
    for _key, title, _pattern in _COLUMNS:
        table.add_column(title, justify="right")
    for episode in episodes:
        table.add_row(*(_fmt(fmt, episode.get(key, math.nan)) for key, _t, fmt in _COLUMNS))
    console = Console(width=None if sys.stdout.isatty() else 160)
    console.print(table)
    console.print(
        f"mean return {summary['return_mean']:.4g} ± {summary['return_std']:.2g} (std); "
        f"median final speed error {summary['final_speed_error_median']:.2e}; "
        f"time to target: first time |speed - target| <= {args.tolerance:g} for good "
        f"(inf: not reached)"
    )


def _fmt(fmt: str, value: float) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "n/a"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return fmt.format(value)


def _progress(enabled: bool) -> Any:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    return Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        disable=not enabled,
        transient=False,
    )


# -------------------------------------------------------------------------------- benchmark
def _cmd_benchmark(args: argparse.Namespace) -> int:
    from experiments.benchmark import load_config, plan_runs, run_benchmark, write_tables

    config = load_config(args.config)  # ConfigError -> exit 2
    if args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.tables_only:
        rows = write_tables(config, args.out)
        print(f"{len(rows)} rows -> {Path(args.out) / 'benchmark.md'}")
        return 0
    progress = _progress(_progress_enabled(args))
    total = len(plan_runs(config))
    with progress:
        task = progress.add_task(f"benchmark {config.name}", total=total)

        def report(message: str, done: int, _total: int) -> None:
            progress.update(task, completed=done, description=f"{config.name}: {message}")

        try:
            rows = run_benchmark(args.config, args.out, jobs=args.jobs, progress=report)
        except KeyboardInterrupt:
            print(
                "releq benchmark: interrupted; run the same command again to resume "
                "(complete runs are skipped, training resumes from its last checkpoint)",
                file=sys.stderr,
            )
            return 130
    print(f"{len(rows)} rows -> {Path(args.out) / 'benchmark.md'}")
    failures = json.loads((Path(args.out) / "failures.json").read_text())
    for failure in failures:
        print(f"releq benchmark: run failed: {failure['run']}: {failure['error']}", file=sys.stderr)
    return 1 if failures else 0


# ---------------------------------------------------------------------------------- figures
def _cmd_figures(args: argparse.Namespace) -> int:
    import importlib.util

    status = 0
    if not args.skip_paper:
        if importlib.util.find_spec("experiments.figures") is None:
            print(
                "releq figures: experiments.figures is not installed; skipping the paper's figures",
                file=sys.stderr,
            )
        else:
            command = [sys.executable, "-m", "experiments.figures", *args.figures_args]
            status = subprocess.call(command)
            if status != 0:
                print(
                    f"releq figures: {' '.join(command)} failed with status {status}",
                    file=sys.stderr,
                )
    bench = Path(args.benchmark)
    if not bench.is_dir():
        if args.benchmark_given:
            raise UsageError(f"benchmark directory not found: {bench}")
        print(
            f"releq figures: no benchmark results in {bench}; skipping learning curves",
            file=sys.stderr,
        )
        return status
    from experiments.learning_curves import plot_learning_curves

    png = plot_learning_curves(bench, args.out)
    print(f"learning curves -> {png}")
    return status


# ----------------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    """The ``releq`` argument parser."""
    from agents.evaluation import AGENT_NAMES, SB3_ALGOS, SPEED_TOLERANCE

    parser = _Parser(
        prog="releq",
        description="releq_gym: train, evaluate and benchmark agents on the "
        "relative-equilibrium tasks.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--no-progress", action="store_true", help="no progress bars")

    p = sub.add_parser(
        "train",
        help="train an SB3 agent (zoo hyperparameters, TensorBoard, checkpoints)",
        description="Train with experiments/hyperparams/<algo>.yml (rl-baselines3-zoo format, "
        "keyed "
        "by env id). Writes model.zip, vecnormalize.pkl, config.yml (with versions and git "
        "commit), evaluations.npz, tb/ and atomic checkpoints into --out. --resume continues "
        "from the last checkpoint; it is not bitwise identical to an uninterrupted run.",
    )
    p.add_argument("--algo", required=True, choices=SB3_ALGOS)
    p.add_argument("--env", required=True, help="environment id, e.g. ReleqSatellite-v0")
    p.add_argument("--timesteps", type=int, default=None, help="default: the file's n_timesteps")
    p.add_argument(
        "--seed", type=int, default=0, help="training seed (envs get seed + rank < 5000)"
    )
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument(
        "--hyperparams",
        default=None,
        help="YAML file instead of experiments/hyperparams/<algo>.yml",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY:VALUE",
        help="environment keywords (override the file's env_kwargs)",
    )
    p.add_argument(
        "--override",
        nargs="*",
        default=None,
        metavar="KEY:VALUE",
        help="replace hyperparameters of the file (as the zoo's --hyperparams k:v)",
    )
    p.add_argument(
        "--resume", action="store_true", help="continue from the last checkpoint in --out"
    )
    p.add_argument(
        "--eval-freq", type=int, default=50_000, help="validation every N timesteps (0: off)"
    )
    p.add_argument(
        "--eval-episodes", type=int, default=5, help="validation episodes (seeds 5000 + k)"
    )
    p.add_argument(
        "--checkpoint-freq", type=int, default=50_000, help="checkpoint every N timesteps"
    )
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--verbose", type=int, default=0)
    common(p)
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser(
        "evaluate",
        help="evaluate an agent with the shared loop and task metrics",
        description="Runs the agent on test seeds 10000 + 1000*SEED + k (disjoint from training "
        "and "
        "validation seeds) and prints per-episode return and task metrics. Returns are raw; a "
        "model's VecNormalize statistics are loaded in evaluation mode.",
    )
    p.add_argument("--agent", required=True, choices=AGENT_NAMES)
    p.add_argument("--model", default=None, help="run directory or model .zip (trained agents)")
    p.add_argument("--env", required=True)
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--seed", type=int, default=0, help="evaluation seed S")
    p.add_argument("--json", action="store_true", help="print JSON (non-finite values as null)")
    p.add_argument("--epsilon", type=float, default=0.1, help="scripted agent: epsilon")
    p.add_argument(
        "--rho",
        type=float,
        default=None,
        help="scripted agent: fixed rho (default: track the target)",
    )
    p.add_argument("--mpc-config", default=None, help="MPC agent: settings YAML")
    p.add_argument(
        "--tolerance",
        type=float,
        default=SPEED_TOLERANCE,
        help=f"speed tolerance of time-to-target (default {SPEED_TOLERANCE:g})",
    )
    p.add_argument("--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE")
    common(p)
    p.set_defaults(func=_cmd_evaluate)

    p = sub.add_parser(
        "benchmark",
        help="train and evaluate a grid of agents x envs x seeds; write benchmark.md/.csv",
        description="Skips runs already complete in --out, so an interrupted benchmark resumes.",
    )
    p.add_argument("--config", required=True, help="e.g. experiments/configs/standard.yaml")
    p.add_argument("--out", required=True)
    p.add_argument("--jobs", type=int, default=1, help="runs in parallel (processes)")
    p.add_argument("--tables-only", action="store_true", help="only rewrite the tables from --out")
    common(p)
    p.set_defaults(func=_cmd_benchmark)

    p = sub.add_parser(
        "figures",
        help="the paper's figures (python -m experiments.figures) and the learning curves",
    )
    p.add_argument(
        "--benchmark",
        default=None,
        help="benchmark directory for the learning curves (default experiments/results/standard)",
    )
    p.add_argument(
        "--out", default=None, help="learning-curve PNG (default <benchmark>/learning_curves.png)"
    )
    p.add_argument("--skip-paper", action="store_true", help="only the learning curves")
    p.add_argument(
        "figures_args",
        nargs=argparse.REMAINDER,
        help="arguments after -- go to python -m experiments.figures",
    )
    p.set_defaults(func=_cmd_figures)
    return parser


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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``releq`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "figures":
        args.benchmark_given = args.benchmark is not None
        if args.benchmark is None:
            args.benchmark = str(
                Path(__file__).resolve().parents[1] / "experiments" / "results" / "standard"
            )
        if args.figures_args and args.figures_args[0] == "--":
            args.figures_args = args.figures_args[1:]
    prog = f"releq {args.command}"
    from agents.sb3_agents import ConfigError

    _terminate_as_interrupt()
    try:
        return int(args.func(args))
    except (UsageError, ConfigError, FileNotFoundError, ValueError) as error:
        if os.environ.get("RELEQ_DEBUG"):
            raise
        # ValueError: invalid environment keywords and the like (the library's own message);
        # set RELEQ_DEBUG=1 for the traceback
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"{prog}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    raise SystemExit(main())
