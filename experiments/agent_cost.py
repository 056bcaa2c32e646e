"""Cost of the scripted speed_control agent next to the environment's own step cost, in one run.

Run ``python -m experiments.agent_cost`` (about 10 s on one core; ``--quick`` for seconds,
``--repeats N`` for more episode pairs). Prints, per
environment id (default: every id of :func:`releq_gym.env_ids`; ``--envs`` to choose):

* the time to build one primitive's controls (``speed_inversion`` + ``configuration_inversion``
  with their analytic signals, and their sampling at the midpoints of the 2 x 64 steps);
* the wall-clock time of a whole default episode (2048 steps) stepped with zero actions, and with
  the scripted agent (its ``act`` calls included), as a median over interleaved repeats, and
  their ratio; the target is at most 2x;
* the agent's own cost per step (episode with agent minus episode with zero actions, per step).

Both wall-clock (``perf_counter``) and CPU time of this process (``process_time``) are measured;
on a machine shared with other jobs the CPU-time ratio is the less noisy of the two, and the
pass/fail line uses it (the wall-clock ratio is printed next to it).

Every episode goes through ``gym.make`` (default wrappers).

``--range`` also measures what the force bound and the reward threshold need: the scripted agent's
peak ``|u|`` at ``eps = 0.1`` (``rho`` chosen per primitive, ``|rho| <= 2``) over a grid of initial
and target speeds covering the default range ``[0.2, 0.4]`` (steps of 0.025, both ends included),
as a fraction of the environment's ``max_force``, and its mean return over ``--episodes`` default
episodes (seeds ``10_000 + k``, the first evaluation seeds of ``agents.evaluation``).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import releq_gym
from agents.speed_control import SpeedControlAgent
from releq_gym.control import configuration_inversion, speed_inversion, system_data

TARGET_RATIO = 2.0


def _episode(
    env: gym.Env,
    agent: SpeedControlAgent | None,
    seed: int,
    clock: Callable[[], float] = time.perf_counter,
) -> float:
    obs, info = env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape or (), dtype=np.float32)
    start = clock()
    if agent is not None:
        agent.reset(obs, info)
    while True:
        action = zero if agent is None else agent.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return clock() - start


def build_cost(system, repeats: int) -> float:  # noqa: ANN001
    """Median seconds to build one primitive's controls and sample them at 2 x 64 midpoints."""
    system_data(system)  # per-system constants, built once
    tau = (np.arange(64) + 0.5) * (2 * math.pi / 64)
    xi_re = system.xi_re
    # a fixed transverse disturbance and configuration target, of the system's own dimensions
    offset = 0.01 * np.cos(np.arange(system.n) + 0.5)
    mu = 0.3 * np.cos(np.arange(system.m) + 1.0)
    times = []
    for k in range(repeats):
        sigma = 0.2 + 0.2 * (k % 7) / 6
        start = time.perf_counter()
        first = speed_inversion(system, sigma, 1.5 * xi_re + offset)
        first.control(0.1)(tau)
        second = configuration_inversion(system, sigma + 0.015, mu)
        second.control(0.1)(tau)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def measure_range(env_id: str, episodes: int, grid_step: float = 0.025) -> dict[str, float]:
    """Peak |u| over the default speed grid and the mean return over default episodes."""
    env = gym.make(env_id)
    agent = SpeedControlAgent(env, epsilon=0.1)
    grid = np.round(np.arange(0.2, 0.4 + 1e-9, grid_step), 6)
    peak, worst_final = 0.0, 0.0
    saturated = 0
    for initial in grid:
        for target in grid:
            obs, info = env.reset(
                seed=0, options={"initial_speed": initial, "target_speed": target}
            )
            agent.reset(obs, info)
            while True:
                obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
                if terminated or truncated:
                    break
            peak = max(peak, agent.peak_force)
            saturated += agent.saturated_steps
            worst_final = max(worst_final, abs(info["speed"] - info["target_speed"]))
    returns = []
    for k in range(episodes):
        obs, info = env.reset(seed=10_000 + k)
        agent.reset(obs, info)
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(agent.act(obs, info))
            total += float(reward)
            if terminated or truncated:
                break
        returns.append(total)
    base: Any = env.unwrapped
    max_force = float(base.max_force)
    env.close()
    return {
        "max_force": max_force,
        "peak_force": peak,
        "peak_fraction": peak / max_force,
        "saturated_steps": saturated,
        "worst_final_speed_error": worst_final,
        "mean_return": float(np.mean(returns)),
        "min_return": float(np.min(returns)),
        "std_return": float(np.std(returns)),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few repeats (checks that it runs)")
    parser.add_argument(
        "--range", action="store_true", help="also measure peak |u| and mean return"
    )
    parser.add_argument(
        "--episodes", type=int, default=50, help="default episodes for the mean return"
    )
    parser.add_argument(
        "--envs", nargs="+", default=None, help="environment ids (default: releq_gym.env_ids())"
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=None,
        help="interleaved episode pairs per id (default 15; 3 with --quick)",
    )
    args = parser.parse_args(argv)
    env_ids = list(releq_gym.env_ids()) if args.envs is None else args.envs
    repeats = args.repeats if args.repeats is not None else 3 if args.quick else 15
    if repeats < 1:
        parser.error(f"--repeats must be >= 1, got {repeats}")
    failed = False
    print(
        f"{'env':<22}{'build/primitive':>17}{'zero ep':>11}{'agent ep':>11}{'ratio':>8}"
        f"{'agent/step':>13}{'wall ratio':>12}"
    )
    for env_id in env_ids:
        env = gym.make(env_id)
        agent = SpeedControlAgent(env, epsilon=0.1)
        base: Any = env.unwrapped
        build = build_cost(base.system, 10 * repeats)
        _episode(env, None, 0)  # warm-up (JIT, caches)
        _episode(env, agent, 0)
        times: dict[str, list[float]] = {"zero": [], "agent": [], "zero_wall": [], "agent_wall": []}
        for r in range(repeats):  # interleaved
            times["zero"].append(_episode(env, None, r, time.process_time))
            times["agent"].append(_episode(env, agent, r, time.process_time))
            times["zero_wall"].append(_episode(env, None, r))
            times["agent_wall"].append(_episode(env, agent, r))
        zero, scripted = statistics.median(times["zero"]), statistics.median(times["agent"])
        wall = statistics.median(times["agent_wall"]) / statistics.median(times["zero_wall"])
        steps = int(base.max_episode_steps)
        ratio = scripted / zero
        failed |= ratio > TARGET_RATIO
        print(
            f"{env_id:<22}{build * 1e3:>14.3f} ms{zero * 1e3:>8.1f} ms{scripted * 1e3:>8.1f} ms"
            f"{ratio:>7.2f}x{(scripted - zero) / steps * 1e6:>10.2f} us{wall:>11.2f}x"
        )
        env.close()
    verdict = "FAIL" if failed else "ok"
    print(f"target: agent episode <= {TARGET_RATIO}x zero-action episode (CPU time): {verdict}")
    if args.range:
        print("\nscripted agent, eps = 0.1, |rho| <= 2, speeds 0.2..0.4 (grid 0.025):")
        for env_id in env_ids:
            m = measure_range(env_id, 3 if args.quick else args.episodes)
            print(
                f"{env_id:<22} peak |u| {m['peak_force']:.4f} = {100 * m['peak_fraction']:.1f}% of "
                f"max_force {m['max_force']:g} (saturated steps {m['saturated_steps']}); worst final "
                f"|speed - target| {m['worst_final_speed_error']:.1e}; return over default episodes: "
                f"mean {m['mean_return']:.3f}, min {m['min_return']:.3f}, std {m['std_return']:.3f}"
            )
            failed |= m["peak_fraction"] > 0.8
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
