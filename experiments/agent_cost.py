"""Cost of the scripted speed_control agent next to the environment's own step cost, in one run.

Run ``python -m experiments.agent_cost`` (about a minute; ``--quick`` for seconds). Prints, per
environment id:

* the time to build one primitive's controls (``speed_inversion`` + ``configuration_inversion``
  with their analytic signals, and their sampling at the midpoints of the 2 x 64 steps);
* the wall-clock time of a whole default episode (2048 steps) stepped with zero actions, and with
  the scripted agent (its ``act`` calls included), as a median over interleaved repeats, and
  their ratio; the target is at most 2x;
* the agent's own cost per step (episode with agent minus episode with zero actions, per step).

Every episode goes through ``gym.make`` (default wrappers).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import gymnasium as gym
import numpy as np

import releq_gym  # noqa: F401  (registers the ids)
from agents.speed_control import SpeedControlAgent
from releq_gym.control import configuration_inversion, speed_inversion, system_data

IDS = ("ReleqPlanarBody-v0", "ReleqSatellite-v0")
TARGET_RATIO = 2.0


def _episode(env: gym.Env, agent: SpeedControlAgent | None, seed: int) -> float:
    obs, info = env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    start = time.perf_counter()
    if agent is not None:
        agent.reset(obs, info)
    while True:
        action = zero if agent is None else agent.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return time.perf_counter() - start


def build_cost(system, repeats: int) -> float:  # noqa: ANN001
    """Median seconds to build one primitive's controls and sample them at 2 x 64 midpoints."""
    system_data(system)  # per-system constants, built once
    tau = (np.arange(64) + 0.5) * (2 * math.pi / 64)
    xi_re = system.xi_re
    times = []
    for k in range(repeats):
        sigma = 0.2 + 0.2 * (k % 7) / 6
        start = time.perf_counter()
        first = speed_inversion(system, sigma, 1.5 * xi_re + 0.01 * np.array([1.0, -0.5, 0.2]))
        first.control(0.1)(tau)
        second = configuration_inversion(system, sigma + 0.015, np.array([0.3, -0.2]))
        second.control(0.1)(tau)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few repeats (checks that it runs)")
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else 15
    failed = False
    print(f"{'env':<22}{'build/primitive':>17}{'zero ep':>11}{'agent ep':>11}{'ratio':>8}{'agent/step':>13}")
    for env_id in IDS:
        env = gym.make(env_id)
        agent = SpeedControlAgent(env, epsilon=0.1)
        build = build_cost(env.unwrapped.system, 10 * repeats)
        _episode(env, None, 0)  # warm-up (JIT, caches)
        _episode(env, agent, 0)
        zero_times, agent_times = [], []
        for r in range(repeats):
            zero_times.append(_episode(env, None, r))
            agent_times.append(_episode(env, agent, r))
        zero, scripted = statistics.median(zero_times), statistics.median(agent_times)
        steps = env.unwrapped.max_episode_steps
        ratio = scripted / zero
        failed |= ratio > TARGET_RATIO
        print(
            f"{env_id:<22}{build * 1e3:>14.3f} ms{zero * 1e3:>8.1f} ms{scripted * 1e3:>8.1f} ms"
            f"{ratio:>7.2f}x{(scripted - zero) / steps * 1e6:>10.2f} us"
        )
        env.close()
    print(f"target: agent episode <= {TARGET_RATIO}x zero-action episode: {'FAIL' if failed else 'ok'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
