"""``releq evaluate``: run an agent on the test seeds and print its per-episode task metrics.

The agent names and their options (``--epsilon``, ``--rho``, ``--mpc-config``,
``--allow-env-mismatch``, ...) come from the agent registry :mod:`agents.registry`: one flag per
option of a registered agent; an option of another agent than ``--agent`` is a usage error. A
trained agent (``--agent ppo`` ...) needs ``--model``: a run directory written by ``releq train``,
a run folder of rl-baselines3-zoo (``logs/<algo>/<env>_<n>``) or a model ``.zip``. The model
loader refuses a model trained on another environment unless ``--allow-env-mismatch`` is given,
and a model whose normalisation statistics are missing unless ``--allow-unnormalized`` is given;
the output records what the agent reports about itself, e.g. which statistics were used
(``agent_info``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from .common import (
    UsageError,
    add_common_arguments,
    check_env_id,
    finite_or_none,
    parse_key_values,
    progress_enabled,
)

__all__ = ["add_arguments", "run"]


#: The largest ``--episodes`` (episodes per evaluation seed of the seed scheme).
MAX_EPISODES = 1000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``releq evaluate``: the fixed ones and one per option of a registered agent."""
    from agents.registry import AGENT_NAMES, agent_options

    parser.description = (
        "Runs the agent on test seeds 10000 + 1000*SEED + k (disjoint from training and "
        "validation seeds) and prints per-episode return and task metrics. Returns are raw; a "
        "model's VecNormalize statistics are loaded in evaluation mode."
    )
    parser.add_argument("--agent", required=True, choices=AGENT_NAMES)
    parser.add_argument(
        "--model",
        default=None,
        help="trained agents: run directory of releq train or rl_zoo3.train, or a model .zip",
    )
    parser.add_argument("--env", required=True, help="environment id, e.g. ReleqSatellite-v0")
    parser.add_argument("--episodes", type=int, default=5, help=f"1 to {MAX_EPISODES}")
    parser.add_argument("--seed", type=int, default=0, help="evaluation seed S >= 0")
    parser.add_argument(
        "--json", action="store_true", help="print JSON (non-finite values as null)"
    )
    parser.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help="absolute speed tolerance of time-to-target, finite and >= 0 (default: the "
        "evaluation loop's agents.evaluation.SPEED_TOLERANCE)",
    )
    parser.add_argument(
        "--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE", help="environment keywords"
    )
    for flag, option in agent_options().items():
        if option.action == "store":
            default = "" if option.default is None else f" (default {option.default})"
            parser.add_argument(
                flag,
                dest=_dest(flag),
                type=option.type,
                default=None,
                metavar=option.name.upper(),
                help=option.help + default,
            )
        else:  # store_true / store_false: given or not
            parser.add_argument(
                flag,
                dest=_dest(flag),
                action="store_const",
                const=option.action == "store_true",
                default=None,
                help=option.help,
            )
    add_common_arguments(parser)


def _dest(flag: str) -> str:
    return "agent_option_" + flag.lstrip("-").replace("-", "_")


def _agent_options(args: argparse.Namespace) -> dict[str, Any]:
    """The agent options given on the command line, by constructor keyword.

    Raises:
        UsageError: For a flag that is not an option of ``--agent``.
    """
    from agents.registry import AGENTS, agent_options

    own = {option.flag: option for option in AGENTS[args.agent].options}
    options: dict[str, Any] = {}
    for flag in agent_options():
        value = getattr(args, _dest(flag), None)
        if value is None:
            continue
        if flag not in own:
            raise UsageError(f"{flag} is not an option of the {args.agent} agent")
        options[own[flag].name] = value
    return options


def _check(args: argparse.Namespace, trained: bool) -> None:
    if trained and args.model is None:
        raise UsageError(
            f"--agent {args.agent} needs --model PATH (run directory, zoo run folder or .zip)"
        )
    if not trained and args.model is not None:
        raise UsageError(f"--model is only for trained agents, not {args.agent!r}")
    if not 1 <= args.episodes <= MAX_EPISODES:
        raise UsageError(f"--episodes must be in [1, {MAX_EPISODES}], got {args.episodes}")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    if args.tolerance is None:
        from agents.evaluation import SPEED_TOLERANCE

        args.tolerance = SPEED_TOLERANCE
    if not math.isfinite(args.tolerance) or args.tolerance < 0:
        raise UsageError(f"--tolerance must be finite and >= 0, got {args.tolerance}")


def run(args: argparse.Namespace) -> int:
    """Evaluate; print a table (or JSON with ``--json``)."""
    from agents.registry import AGENTS

    check_env_id(args.env)
    entry = AGENTS[args.agent]
    _check(args, entry.trained)
    options = _agent_options(args)
    env_kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
    from agents.env_factory import make_eval_env
    from agents.evaluation import evaluate, evaluation_seeds, summarize
    from agents.progress import progress_bar
    from agents.registry import make_agent

    env = make_eval_env(args.env, env_kwargs)
    try:
        agent = make_agent(args.agent, env, model=args.model, seed=args.seed, **options)
        seeds = evaluation_seeds(args.seed, args.episodes)
        progress = progress_bar(progress_enabled(args))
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
    finally:
        env.close()
    summary = summarize(result.episodes)
    if args.json:
        payload = {
            "agent": args.agent,
            "model": args.model,
            "env_id": args.env,
            "env_kwargs": env_kwargs,
            "seed": args.seed,
            "episode_seeds": seeds,
            "speed_tolerance": args.tolerance,
            "agent_info": getattr(result, "agent_info", {}) or {},
            "episodes": [{k: finite_or_none(v) for k, v in e.items()} for e in result.episodes],
            "summary": {k: finite_or_none(v) for k, v in summary.items()},
        }
        print(json.dumps(payload, indent=2))
        return 0
    _print_table(result.episodes, summary, args, getattr(result, "agent_info", {}) or {})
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


def _print_table(
    episodes: list[dict[str, float]],
    summary: dict[str, float],
    args: argparse.Namespace,
    agent_info: dict[str, Any],
) -> None:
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
    for key, value in agent_info.items():
        console.print(f"{key}: {value}")


def _fmt(fmt: str, value: float) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "n/a"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return fmt.format(value)
