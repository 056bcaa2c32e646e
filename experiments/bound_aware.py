"""The scripted agent under its force bound (issue 15 point 3), measured; writes a Markdown table.

Run ``python -m experiments.bound_aware`` (about a minute; ``--mpc`` adds the MPC agent, about 25 s
per episode; ``--out FILE``, default ``experiments/results/bound_aware.md``). Every episode goes through ``gym.make`` and the one
evaluation loop (:func:`agents.evaluation.run_episode`, time to target with the tolerance
``1e-3``: the time after the last step with ``|speed - target| > 1e-3``), seed 0.

Cases:

* the planar body of issue 15 (``mass=2, inertia=0.5, arm=0.3``), ``0.2 -> 0.45`` at
  ``eps = 0.1``, ``max_force`` 0.5 and 0.2, ``duration = 512 pi``;
* every registered id with its default keywords, ``0.2 -> 0.4`` (the default duration
  ``64 pi``).

Agents: the scripted agent ignoring the bound (``respect_bound=False``: the environment clips),
respecting it with ``mode="fixed"`` (``eps = 0.1``, ``rho`` shrunk under the bound) and with
``mode="fastest"`` (per-primitive ``eps in [0.1, 0.3]``, ``|rho| <= 2``), and with ``--mpc``
the MPC agent (``agents.mpc``, default settings; on the issue cases for ``64 pi``). Columns: time to target,
final speed error, peak commanded ``|u|`` as a fraction of ``max_force``, commanded actions beyond
the bound (clipped by the environment), infeasible primitives, primitives, final transverse
velocity and pose error, wall seconds of the episode. A second table: the test episodes of
``releq evaluate --seed 0`` (``--episodes``, default 50) of ``fixed`` and ``fastest`` on every
registered id with its defaults.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import releq_gym
from agents.evaluation import evaluate, evaluation_seeds, run_episode
from agents.io import atomic_write_text
from agents.speed_control import SpeedControlAgent

TOLERANCE = 1e-3
ISSUE_PLANAR = {"mass": 2.0, "inertia": 0.5, "arm": 0.3}
CASES: list[tuple[str, str, dict[str, Any], dict[str, float]]] = [
    (
        "planar m=2 J=0.5 h=0.3, max_force 0.5",
        "ReleqPlanarBody-v0",
        {**ISSUE_PLANAR, "max_force": 0.5, "duration": 512 * math.pi},
        {"initial_speed": 0.2, "target_speed": 0.45},
    ),
    (
        "planar m=2 J=0.5 h=0.3, max_force 0.2",
        "ReleqPlanarBody-v0",
        {**ISSUE_PLANAR, "max_force": 0.2, "duration": 512 * math.pi},
        {"initial_speed": 0.2, "target_speed": 0.45},
    ),
] + [
    (f"{env_id}, standard", env_id, {}, {"initial_speed": 0.2, "target_speed": 0.4})
    for env_id in releq_gym.env_ids()
]
AGENTS: list[tuple[str, dict[str, Any]]] = [
    ("ignore bound", {"respect_bound": False}),
    ("fixed", {"mode": "fixed"}),
    ("fastest", {"mode": "fastest"}),
]
#: The ids with MPC rows (every registered id).
MPC_IDS = tuple(releq_gym.env_ids())
#: MPC's episodes (``--mpc``) run for the default duration (it reaches the target within it).
MPC_DURATION = 64 * math.pi


def measure(
    env_id: str, env_kwargs: dict[str, Any], options: dict[str, float], agent: str
) -> dict[str, float]:
    """One episode of ``agent`` (a name of :data:`AGENTS` or ``"mpc"``); the evaluation loop's
    metrics plus ``wall`` (seconds) and ``peak_fraction`` (peak commanded ``|u|`` / max_force)."""
    if agent == "mpc":
        from agents.mpc import MPCAgent

        env = gym.make(env_id, **{**env_kwargs, "duration": MPC_DURATION})
        controller: Any = MPCAgent(env)
    else:
        env = gym.make(env_id, **env_kwargs)
        controller = SpeedControlAgent(env, epsilon=0.1, **dict(AGENTS)[agent])
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        record = run_episode(env, controller, seed=0, options=options, speed_tolerance=TOLERANCE)
    record["wall"] = time.perf_counter() - start
    max_force = float(env.unwrapped.max_force)  # type: ignore[attr-defined]
    peak = getattr(controller, "peak_force", record["peak_force"])
    record["peak_fraction"] = float(peak) / max_force
    return record


def test_episodes(episodes: int) -> str:
    """The ``releq evaluate`` figures (test seeds of evaluation seed 0) of ``fixed`` and
    ``fastest`` on every registered id with its defaults, as a Markdown table."""
    lines = [
        "| env | agent | mean return | median time to target (tol. 0.01) | median peak force "
        "/ max_force | infeasible primitives (total) |",
        "|---|---|---|---|---|---|",
    ]
    for env_id in releq_gym.env_ids():
        for name in ("fixed", "fastest"):
            env = gym.make(env_id)
            agent = SpeedControlAgent(env, mode=name)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = evaluate(env, agent, evaluation_seeds(0, episodes), env_id=env_id)
            summary = result.summary()
            max_force = float(env.unwrapped.max_force)  # type: ignore[attr-defined]
            lines.append(
                f"| {env_id} | {name} | {summary['return_mean']:.4g} "
                f"| {summary['time_to_target_median']:.1f} "
                f"| {summary['peak_force_median'] / max_force:.3f} "
                f"| {int(np.nansum(result.column('agent_infeasible_primitives')))} |"
            )
            print(lines[-1], file=sys.stderr)
    return "\n".join(lines) + "\n"


def _count(record: dict[str, float], key: str) -> str:
    return str(int(record[key])) if key in record else "-"


def table(rows: list[tuple[str, str, dict[str, float]]]) -> str:
    header = (
        "| case | agent | time to target | final speed error | peak / max_force | clipped steps "
        "| infeasible primitives | primitives | final transverse vel. | final pose error | wall s |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for case, agent, r in rows:
        t = r["time_to_target"]

        lines.append(
            f"| {case} | {agent} | {'not reached' if math.isinf(t) else f'{t:.1f}'} "
            f"| {r['final_speed_error']:.1e} | {r['peak_fraction']:.3f} "
            f"| {_count(r, 'agent_saturated_steps')} | {_count(r, 'agent_infeasible_primitives')} "
            f"| {_count(r, 'agent_n_primitives')} | {r['final_transverse_velocity']:.1e} "
            f"| {r['final_pose_error']:.1e} | {r['wall']:.1f} |"
        )
    return header + "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "bound_aware.md"
    )
    parser.add_argument(
        "--episodes", type=int, default=50, help="test episodes per id of the second table"
    )
    parser.add_argument(
        "--mpc", action="store_true", help="add MPC rows (about 25 s per episode; needs casadi)"
    )
    args = parser.parse_args(argv)
    names = [name for name, _ in AGENTS] + (["mpc"] if args.mpc else [])
    rows = []
    failures: list[str] = []
    for case, env_id, env_kwargs, options in CASES:
        for name in names:
            if name == "mpc" and env_id not in MPC_IDS:
                failures.append(f"- {case}, mpc: not run (MPC rows only on {', '.join(MPC_IDS)})")
                continue
            try:
                record = measure(env_id, env_kwargs, options, name)
            except (RuntimeError, ValueError, NotImplementedError) as error:
                failures.append(
                    f"- {case}, {name}: {type(error).__name__}: {' '.join(str(error).split())[:200]}"
                )
                print(failures[-1], file=sys.stderr)
                continue
            rows.append((case, name, record))
            print(f"{case:40s} {name:13s} t={record['time_to_target']:.1f}", file=sys.stderr)
    text = (
        "# The scripted agent under its force bound (issue 15 point 3)\n\n"
        "Written by `python -m experiments.bound_aware` (seed 0, one episode per row, "
        f"eps = 0.1, time to target with tolerance {TOLERANCE:g}, force margin 0.9). "
        "'clipped steps' counts the commanded actions beyond max_force (the environment clips "
        "them); 'infeasible primitives' those with no admissible (eps, rho) under "
        "0.9 max_force. Issue cases run for 512 pi (MPC: 64 pi), the standard ones for the "
        "default 64 pi. MPC: agents.mpc.MPCAgent with its default settings (its peak is the "
        "applied force; '-': not an MPC figure).\n\n"
        + table(rows)
        + ("\nNo row:\n\n" + "\n".join(failures) + "\n" if failures else "")
        + f"\n## The {args.episodes} test episodes of `releq evaluate --seed 0`, default "
        "keywords\n\n`releq evaluate --agent scripted --env ID --episodes "
        f"{args.episodes} --seed 0` (fixed) and the same with `--scripted-mode fastest`:\n\n"
        + test_episodes(args.episodes)
    )
    atomic_write_text(args.out, text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
