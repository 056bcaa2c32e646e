"""``releq tune`` / ``python -m experiments.tune``: flags, checks and the run."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.errors import ConfigError

from .report import write_report
from .study import _import_optuna, open_storage, run_study, study_location

__all__ = ["add_arguments", "main", "run_from_args"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flags of ``releq tune`` (``python -m experiments.tune``) to ``parser``."""
    parser.add_argument("--env", required=True, help="environment id, e.g. ReleqSatellite-v0")
    parser.add_argument(
        "--trials", type=int, default=12, help="trials of this command (all workers)"
    )
    parser.add_argument("--timesteps", type=int, default=60_000, help="training steps per trial")
    parser.add_argument("--evaluations", type=int, default=4, help="validations per trial")
    parser.add_argument("--eval-episodes", type=int, default=3)
    parser.add_argument("--n-envs", type=int, default=8, help="training environments per trial")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=None, help="seconds for the session")
    parser.add_argument(
        "--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE", help="environment keywords"
    )
    parser.add_argument("--out", default="experiments/results/tune", help="report folder")
    parser.add_argument(
        "--storage",
        default=None,
        help="shared study storage: an RDB URL (sqlite:///..., postgresql://...) or a journal "
        "file path (default: sqlite in --out, one file per id)",
    )
    parser.add_argument("--study-name", default=None, help="study name (default ppo_<env>)")
    parser.add_argument(
        "--n-workers", type=int, default=1, help="local worker processes joining the study"
    )
    parser.add_argument(
        "--report-only", action="store_true", help="rewrite the report of the stored study and stop"
    )


def _env_kwargs(items: Sequence[str] | None) -> dict[str, Any]:
    import yaml

    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise ConfigError(f"--env-kwargs expects key:value pairs, got {item!r}")
        try:
            out[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ConfigError(f"--env-kwargs {key}: cannot parse {value!r}") from None
    return out


def run_from_args(args: argparse.Namespace) -> int:
    """Run ``releq tune`` with parsed arguments; the exit status (0).

    Raises:
        ConfigError: For a bad flag, an unknown id, a storage that cannot be opened or a
            missing stored study (one line naming the input).
    """
    for flag, value in (
        ("--trials", args.trials),
        ("--timesteps", args.timesteps),
        ("--evaluations", args.evaluations),
        ("--eval-episodes", args.eval_episodes),
        ("--n-envs", args.n_envs),
        ("--n-workers", args.n_workers),
    ):
        if value < 1:
            raise ConfigError(f"{flag} must be >= 1, got {value}")
    if args.timeout is not None and not args.timeout > 0:
        raise ConfigError(f"--timeout must be a positive number of seconds, got {args.timeout}")
    import gymnasium as gym

    import releq_gym  # noqa: F401 - registers the ids

    if args.env not in gym.registry:
        raise ConfigError(f"--env {args.env!r}: unknown environment id")
    optuna = _import_optuna()
    out = Path(args.out)
    if args.report_only:
        name, default = study_location(out, args.env)
        name = args.study_name or name
        if args.storage is None and not Path(default.removeprefix("sqlite:///")).is_file():
            raise ConfigError(
                f"--report-only: no stored study {default.removeprefix('sqlite:///')}"
            )
        storage = open_storage(args.storage or default)
        try:
            study = optuna.load_study(study_name=name, storage=storage)
        except KeyError:
            raise ConfigError(
                f"--study-name {name!r}: no such study in {args.storage or default}"
            ) from None
        write_report(study, out, args.env, args.timesteps, args.evaluations, args.eval_episodes)
        return 0
    study = run_study(
        args.env,
        args.trials,
        args.timesteps,
        out,
        n_evaluations=args.evaluations,
        eval_episodes=args.eval_episodes,
        seed=args.seed,
        timeout=args.timeout,
        env_kwargs=_env_kwargs(args.env_kwargs) or None,
        n_envs=args.n_envs,
        storage=args.storage,
        study_name=args.study_name,
        n_workers=args.n_workers,
    )
    complete = [t for t in study.trials if t.state.name == "COMPLETE"]
    if complete:
        print(
            f"best value {study.best_value:.4g} with {study.best_trial.user_attrs['hyperparams']}"
        )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m experiments.tune --env ID --trials N --timesteps T --out DIR``; bad input ends
    with exit status 2 and one line."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.tune", description="Optuna search for PPO (zoo style)."
    )
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_from_args(args)
    except ConfigError as error:
        parser.error(str(error).splitlines()[0])
