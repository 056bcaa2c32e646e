"""The return near zero force: a stationary point that gradient methods struggle to leave.

The speed along ``xi_re`` is not actuated: to first order along the relative equilibrium the
forces move only the transverse velocity (the linearization does not reach ``xi_re``), and every
cost term is quadratic in quantities that vanish there. Hence for any open-loop action sequence
``v`` the episode return is

    J(c v) = J(0) + c^2 Q(v) + O(c^3),

with no term linear in ``c``: zero force is a *stationary point* of the return. On the satellite
the dynamics are moreover symmetric under ``u -> -u`` (with ``(w1, w2, w3) -> (-w1, -w2, w3)``),
so ``J`` is even and the odd part vanishes to roundoff. Measured (``landscape.md``):

* satellite: ``Q > 0`` along the scripted agent's controls (the Lie-bracket motion that changes
  the speed) and ``Q < 0`` along random directions of the same RMS: a saddle;
* planar body: ``Q < 0`` along both; along the scripted controls the return first falls below
  that of zero force (a partial primitive leaves a lateral offset whose cost accumulates over the
  episode; only the whole primitive of Proposition 10 cancels it) and rises above it near
  ``c = 1``: zero force is a local maximum along that line.

A policy-gradient method whose policy mean starts near zero (SB3 initialises the action head with
gain 0.01) thus gets no first-order signal towards the useful controls, and on the satellite, by
the symmetry, none even from symmetric exploration noise. This script measures it:

    python -m experiments.landscape            # table + experiments/results/landscape.{md,png}

For each id (default: every id of :func:`releq_gym.env_ids`; ``--envs`` to choose) and test seed it replays ``c`` times the scripted agent's actions, and ``c`` times a
random Gaussian action sequence of the same RMS, open loop, and splits ``J(c) - J(0)`` into its
even and odd parts in ``c``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import releq_gym
from agents.speed_control import SpeedControlAgent

__all__ = [
    "open_loop_return", "scripted_actions", "directions", "split_parts", "bias_table", "main",
]  # fmt: skip

SCALES = (0.2, 0.1, 0.05, 0.025)


def open_loop_return(env: gym.Env, actions: np.ndarray, seed: int) -> float:
    """Return of the episode ``reset(seed=seed)`` driven by ``actions`` (one row per step).

    Stops early if the episode ends; runs zero actions after the sequence if it is shorter.
    """
    env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape or (), dtype=np.float32)
    total = 0.0
    k = 0
    while True:
        action = actions[k] if k < len(actions) else zero
        _, reward, terminated, truncated, _ = env.step(action)
        total += float(reward)
        k += 1
        if terminated or truncated:
            return total


def scripted_actions(env: gym.Env, seed: int, epsilon: float = 0.1) -> np.ndarray:
    """The scripted agent's actions over the episode ``reset(seed=seed)``, as a float32 array."""
    agent = SpeedControlAgent(env, epsilon=epsilon)
    obs, info = env.reset(seed=seed)
    agent.reset(obs, info)
    rows = []
    while True:
        action = np.asarray(agent.act(obs, info), dtype=np.float32)
        rows.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return np.array(rows)


def directions(env: gym.Env, seed: int) -> dict[str, np.ndarray]:
    """The scripted agent's actions on ``seed`` and Gaussian noise of the same RMS (seeded by it)."""
    scripted = scripted_actions(env, seed)
    rms = float(np.sqrt(np.mean(scripted.astype(np.float64) ** 2)))
    noise = np.random.default_rng(seed).standard_normal(scripted.shape)
    return {"scripted": scripted, "random": (rms * noise).astype(np.float32)}


def split_parts(
    env: gym.Env, direction: np.ndarray, seed: int, c: float, j0: float | None = None
) -> tuple[float, float]:
    """``(even, odd)`` parts of ``J(c v) - J(0)``: ``(J(c) + J(-c)) / 2 - J(0)``, ``(J(c) - J(-c)) / 2``.

    ``j0``: ``J(0)`` if already known (it is computed otherwise).
    """
    if j0 is None:
        j0 = open_loop_return(env, np.zeros_like(direction), seed)
    jp = open_loop_return(env, (c * direction).astype(np.float32), seed)
    jm = open_loop_return(env, (-c * direction).astype(np.float32), seed)
    return 0.5 * (jp + jm) - j0, 0.5 * (jp - jm)


def measure(
    env_id: str, seeds: Sequence[int], scales: Sequence[float] = SCALES
) -> list[dict[str, Any]]:
    """Even/odd parts of the return along the scripted and a random direction, per seed and scale."""
    env = gym.make(env_id)
    rows = []
    for seed in seeds:
        found = directions(env, seed)
        j0 = open_loop_return(env, np.zeros_like(found["scripted"]), seed)
        for name, v in found.items():
            for c in scales:
                even, odd = split_parts(env, v, seed, c, j0)
                rows.append(
                    {"env": env_id, "seed": seed, "direction": name, "c": c, "J0": j0,
                     "even": even, "odd": odd, "Q": even / c**2}
                )  # fmt: skip
    env.close()
    return rows


def curve(env_id: str, seed: int, cs: np.ndarray) -> dict[str, np.ndarray]:
    """``J(c v)`` over ``cs`` along the scripted and a random direction (for the plot)."""
    env = gym.make(env_id)
    out = {}
    for name, v in directions(env, seed).items():
        out[name] = np.array([open_loop_return(env, (c * v).astype(np.float32), seed) for c in cs])
    env.close()
    return out


def bias_table(
    seeds: Sequence[int],
    biases: Sequence[float] = (0.001, 0.01),
    env_ids: Sequence[str] | None = None,
) -> str:
    """Return of a constant action ``b e_i`` held over the whole episode, against zero force.

    The planar body's transverse dynamics are integrators (``u1`` drives ``v1``, which moves the
    lateral offset; ``u2`` drives ``omega``, which turns the heading), so a force bias grows the
    pose error polynomially in time; on the satellite the spin makes them oscillatory and the
    response to a bias stays bounded. A policy's small output bias costs accordingly.

    ``env_ids``: default every id of :func:`releq_gym.env_ids`. The columns are the first two
    force components (``e1``, ``e2``; ``nan`` where the force has fewer).
    """
    lines = [
        "| env | seed | J(0) | "
        + " | ".join(f"J({b:g} e{i})" for b in biases for i in (1, 2))
        + " |",
        "|---|---|---|" + "---|" * (2 * len(biases)),
    ]
    for env_id in releq_gym.env_ids() if env_ids is None else env_ids:
        env = gym.make(env_id)
        steps = _episode_steps(env)
        shape = env.action_space.shape or (1,)
        for seed in seeds:
            cells = [open_loop_return(env, np.zeros((steps, *shape), np.float32), seed)]
            for b in biases:
                for i in (0, 1):
                    action = np.zeros(shape, np.float32)
                    if i >= action.size:
                        cells.append(math.nan)  # a one-dimensional force has no e2
                        continue
                    action.flat[i] = b
                    cells.append(open_loop_return(env, np.tile(action, (steps, 1)), seed))
            lines.append(f"| {env_id} | {seed} | " + " | ".join(f"{c:.4g}" for c in cells) + " |")
        env.close()
    return "\n".join(lines)


def _episode_steps(env: gym.Env) -> int:
    """The episode length the registered time limit allows."""
    limit = env.spec.max_episode_steps if env.spec is not None else None
    if limit is None:
        raise ValueError(f"{env}: no time limit; landscape needs a fixed episode length")
    return int(limit)


def _table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| env | seed | direction | c | J(0) | even part | odd part | even / c^2 | odd / even |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ratio = abs(r["odd"]) / abs(r["even"]) if r["even"] != 0 else math.inf
        lines.append(
            f"| {r['env']} | {r['seed']} | {r['direction']} | {r['c']:g} | {r['J0']:.4g} | "
            f"{r['even']:+.3e} | {r['odd']:+.2e} | {r['Q']:+.4g} | {ratio:.2e} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the table and write ``landscape.md`` and ``landscape.png`` to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[10_000, 10_001, 10_002])
    parser.add_argument(
        "--envs", nargs="+", default=None, help="environment ids (default: releq_gym.env_ids())"
    )
    parser.add_argument(
        "--out", default=None, help="output folder (default: the package's experiments/results)"
    )
    parser.add_argument("--no-plot", action="store_true")
    args = parser.parse_args(argv)
    env_ids = list(releq_gym.env_ids()) if args.envs is None else args.envs
    rows = [row for env_id in env_ids for row in measure(env_id, args.seeds)]
    table = _table(rows)
    print(table)
    from agents.io import atomic_savefig, atomic_write_text
    from experiments.data import packaged_path

    out = packaged_path("results") if args.out is None else Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    header = (
        "# Return near zero force\n\n`python -m experiments.landscape` (see its docstring). "
        "`J(c v)` for open-loop action sequences `c v`: `v` the scripted agent's actions on the "
        "test seed, or Gaussian noise of the same RMS. Even part `(J(c)+J(-c))/2 - J(0)`, odd "
        "part `(J(c)-J(-c))/2`. A stationary point: the odd part is `O(c^3)` (planar) or "
        "roundoff (satellite, `J` is even); `even / c^2 -> Q(v)`: positive along the scripted "
        "direction on the satellite (a saddle), negative along the random one, and negative along "
        "both on the planar body (where the return along the scripted line dips below J(0) "
        "before it rises near c = 1; see landscape.png).\n\n"
    )
    bias = bias_table(args.seeds, env_ids=env_ids)
    print(bias)
    bias_header = (
        "\n## A constant force bias\n\nThe return of a constant action `b e_i` (as a fraction of "
        "`max_force`) held for the whole episode. The planar body's transverse dynamics are "
        "integrators, so a bias grows the pose error polynomially in time; the satellite's spin "
        "keeps the response bounded.\n\n"
    )
    atomic_write_text(out / "landscape.md", header + table + "\n" + bias_header + bias + "\n")
    if not args.no_plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        cs = np.linspace(-1.25, 1.25, 51)
        fig, axes = plt.subplots(
            1, len(env_ids), figsize=(5 * len(env_ids), 3.6), constrained_layout=True, squeeze=False
        )
        for ax, env_id in zip(axes[0], env_ids, strict=True):
            data = curve(env_id, args.seeds[0], cs)
            for name, style in (("scripted", "-"), ("random", "--")):
                ax.plot(cs, data[name], style, label=f"c x {name} actions")
            ax.axvline(0.0, color="0.6", lw=0.8)
            ax.set_yscale("symlog", linthresh=10.0)
            ax.set_xlabel("c (scale of the open-loop action sequence)")
            ax.set_ylabel("episode return J(c)")
            ax.set_title(f"{env_id}, seed {args.seeds[0]}")
            ax.legend(loc="lower left", fontsize="small")
        atomic_savefig(fig, out / "landscape.png", dpi=110)
        print(f"wrote {out / 'landscape.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
