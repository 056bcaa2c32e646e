"""``releq train``: train a Stable-Baselines3 agent into a run directory.

Flags take both the project's and rl-baselines3-zoo's spellings:

* ``--timesteps N`` / ``-n N`` / ``--n-timesteps N``: the training budget;
* ``--out DIR``: the run directory, or ``-f LOG_FOLDER`` / ``--log-folder``: the zoo's layout
  ``LOG_FOLDER/<algo>/<env>_<n>/`` with the next free ``n`` (with ``--resume``: the latest ``n``);
* ``--conf-file FILE``: a hyperparameter file instead of the packaged ``<algo>.yml``;
  ``--hyperparams FILE`` (one argument that is an existing file or ends with ``.yml``/``.yaml``)
  is the same; ``--hyperparams key:value ...`` (the zoo's meaning) replaces entries of the file,
  as ``--override key:value ...`` does.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .common import (
    UsageError,
    add_common_arguments,
    check_env_id,
    parse_key_values,
    progress_enabled,
)

__all__ = ["add_arguments", "hyperparams_file_and_overrides", "run", "zoo_run_dir"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``releq train``."""
    from agents.registry import SB3_ALGOS

    parser.description = (
        "Train with the packaged hyperparameters experiments/hyperparams/<algo>.yml "
        "(rl-baselines3-zoo format, keyed by env id) or --conf-file. Writes model.zip, "
        "vecnormalize.pkl, config.yml (with versions and git commit), evaluations.npz, tb/ and "
        "atomic checkpoints into the run directory. --resume continues from the last checkpoint; "
        "it is not bitwise identical to an uninterrupted run."
    )
    parser.add_argument("--algo", required=True, choices=SB3_ALGOS)
    parser.add_argument("--env", required=True, help="environment id, e.g. ReleqSatellite-v0")
    parser.add_argument(
        "--timesteps",
        "-n",
        "--n-timesteps",
        dest="timesteps",
        type=int,
        default=None,
        help="training budget (default: the file's n_timesteps)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="training seed (envs get seed + rank < 5000)"
    )
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--out", default=None, help="run directory")
    where.add_argument(
        "-f",
        "--log-folder",
        dest="log_folder",
        default=None,
        help="zoo layout: the run goes to LOG_FOLDER/<algo>/<env>_<n>/ (next free n; with "
        "--resume the latest n)",
    )
    parser.add_argument(
        "--conf-file",
        "-conf",
        dest="conf_file",
        default=None,
        metavar="FILE",
        help="hyperparameter YAML file instead of the packaged experiments/hyperparams/<algo>.yml",
    )
    parser.add_argument(
        "--hyperparams",
        "-params",
        dest="hyperparams",
        nargs="+",
        default=None,
        metavar="FILE | KEY:VALUE",
        help="either one hyperparameter file (an existing file or a name ending in .yml/.yaml: "
        "the same as --conf-file) or KEY:VALUE pairs replacing entries of the file (the zoo's "
        "meaning, the same as --override)",
    )
    parser.add_argument(
        "--override",
        nargs="*",
        default=None,
        metavar="KEY:VALUE",
        help="replace hyperparameters of the file (as the zoo's --hyperparams k:v)",
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY:VALUE",
        help="environment keywords (override the file's env_kwargs)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue from the last checkpoint of the run"
    )
    parser.add_argument(
        "--eval-freq", type=int, default=50_000, help="validation every N timesteps (0: off)"
    )
    parser.add_argument(
        "--eval-episodes", type=int, default=5, help="validation episodes (seeds 5000 + k)"
    )
    parser.add_argument(
        "--checkpoint-freq",
        "--save-freq",
        dest="checkpoint_freq",
        type=int,
        default=50_000,
        help="checkpoint every N timesteps",
    )
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--verbose", type=int, default=0, help="SB3 verbosity")
    add_common_arguments(parser)


def _is_file_argument(text: str) -> bool:
    return Path(text).is_file() or text.lower().endswith((".yml", ".yaml"))


def hyperparams_file_and_overrides(
    args: argparse.Namespace,
) -> tuple[str | None, dict[str, Any]]:
    """The hyperparameter file and the overrides from ``--conf-file``, ``--hyperparams`` and
    ``--override``.

    ``--hyperparams`` with a single argument that is an existing file or ends with ``.yml`` or
    ``.yaml`` names the file; otherwise every argument is a ``key:value`` override.

    Raises:
        UsageError: For two files, a file that does not exist, or an item that is neither.
    """
    file: str | None = args.conf_file
    overrides: dict[str, Any] = {}
    given = args.hyperparams or []
    if len(given) == 1 and _is_file_argument(given[0]):
        if file is not None:
            raise UsageError(
                f"--hyperparams {given[0]!r} names a file and --conf-file {file!r} another; "
                "give one of them"
            )
        file = given[0]
    elif given:
        for item in given:
            if ":" not in item:
                hint = " (not an existing file)" if len(given) == 1 else ""
                raise UsageError(
                    f"--hyperparams expects one file or key:value pairs, got {item!r}{hint}"
                )
        overrides.update(parse_key_values(given, "--hyperparams"))
    extra = parse_key_values(args.override, "--override")
    both = sorted(set(overrides) & set(extra))
    if both:
        raise UsageError(f"--hyperparams and --override both set {', '.join(both)}")
    overrides.update(extra)
    if file is not None and not Path(file).is_file():
        option = "--conf-file" if args.conf_file is not None else "--hyperparams"
        raise UsageError(f"{option}: hyperparameter file not found: {file}")
    return file, overrides


def zoo_run_dir(log_folder: str | Path, algo: str, env_id: str, resume: bool = False) -> Path:
    """``log_folder/<algo>/<env_id>_<n>``, as rl-baselines3-zoo lays out its runs.

    ``n`` is one more than the largest existing ``n`` (1 for the first run,
    :func:`agents.zoo.next_zoo_run_dir`); with ``resume`` it is the largest existing one (1 if
    there is none), the run an interrupted command was writing.
    """
    from agents.zoo import next_zoo_run_dir

    following = next_zoo_run_dir(log_folder, algo, env_id)
    n = int(following.name.rsplit("_", 1)[1])
    if resume and n > 1:
        return following.with_name(f"{env_id}_{n - 1}")
    return following


def _check_numbers(args: argparse.Namespace) -> None:
    if args.timesteps is not None and args.timesteps < 1:
        raise UsageError(f"--timesteps must be positive, got {args.timesteps}")
    if args.eval_freq < 0:
        raise UsageError(f"--eval-freq must be >= 0 (0: no validation), got {args.eval_freq}")
    if args.eval_episodes < 1:
        raise UsageError(f"--eval-episodes must be >= 1, got {args.eval_episodes}")
    if args.checkpoint_freq < 0:
        raise UsageError(
            f"--checkpoint-freq must be >= 0 (0: only at the end), got {args.checkpoint_freq}"
        )
    if args.threads < 1:
        raise UsageError(f"--threads must be >= 1, got {args.threads}")


def run(args: argparse.Namespace) -> int:
    """Train; print the run directory. Exit status 130 after an interruption."""
    check_env_id(args.env)
    _check_numbers(args)
    file, overrides = hyperparams_file_and_overrides(args)
    env_kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
    if args.out is not None:
        out = Path(args.out)
    else:
        out = zoo_run_dir(args.log_folder, args.algo, args.env, resume=args.resume)
    from agents.hyperparams import load_hyperparams
    from agents.training import train
    from experiments.data import hyperparams_file

    source = file if file is not None else hyperparams_file(args.algo)
    hyperparams = {**load_hyperparams(source, args.env), **overrides}
    try:
        result = train(
            args.algo,
            args.env,
            out,
            timesteps=args.timesteps,
            seed=args.seed,
            hyperparams=hyperparams,
            env_kwargs=env_kwargs,
            resume=args.resume,
            eval_freq=args.eval_freq,
            eval_episodes=args.eval_episodes,
            checkpoint_freq=args.checkpoint_freq,
            progress_bar=progress_enabled(args),
            verbose=args.verbose,
            threads=args.threads,
            log=lambda message: print(message, file=sys.stderr),
        )
    except KeyboardInterrupt:
        print(
            f"releq train: interrupted; continue with the same command and --resume "
            f"(from the last checkpoint in {out}/checkpoints)",
            file=sys.stderr,
        )
        return 130
    print(
        f"trained {result.timesteps} timesteps in {result.train_seconds:.1f} s -> {result.out_dir}"
    )
    return 0
