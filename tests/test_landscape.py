"""The return near zero force (``experiments.landscape``): stationary point, symmetry, curvature."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from experiments import landscape
from experiments.landscape import open_loop_return, split_parts

SEED = 10_000


@pytest.fixture(scope="module")
def directions() -> dict[str, dict[str, np.ndarray]]:
    return {
        env_id: landscape.directions(gym.make(env_id), SEED)
        for env_id in ("ReleqPlanarBody-v0", "ReleqSatellite-v0")
    }


@pytest.mark.parametrize("direction", ["scripted", "random"])
def test_satellite_return_is_even_in_the_force(directions, direction: str) -> None:  # noqa: ANN001
    # (w1, w2, w3) -> (-w1, -w2, w3) with u -> -u maps solutions to solutions; every cost is even
    env = gym.make("ReleqSatellite-v0")
    v = directions["ReleqSatellite-v0"][direction]
    j0 = open_loop_return(env, np.zeros_like(v), SEED)
    for c in (0.05, 0.5, 1.0):
        even, odd = split_parts(env, v, SEED, c)
        assert abs(odd) <= 1e-10 * abs(j0)
        assert even != 0.0


@pytest.mark.parametrize("direction", ["scripted", "random"])
def test_planar_zero_force_is_a_stationary_point(directions, direction: str) -> None:  # noqa: ANN001
    # J(c v) - J(0) = c^2 Q + c^3 R + ...: halving c divides the even part by 4, the odd part by 8
    env = gym.make("ReleqPlanarBody-v0")
    v = directions["ReleqPlanarBody-v0"][direction]
    (e1, o1), (e2, o2) = split_parts(env, v, SEED, 0.05), split_parts(env, v, SEED, 0.025)
    assert 3.6 < e1 / e2 < 4.4
    assert 6.0 < o1 / o2 < 10.0
    assert abs(o2) < 0.1 * abs(e2)  # no first-order term


def test_curvature_signs(directions) -> None:  # noqa: ANN001
    c = 0.025
    sat, planar = gym.make("ReleqSatellite-v0"), gym.make("ReleqPlanarBody-v0")
    # satellite: a saddle (up along the scripted controls, down along noise)
    assert split_parts(sat, directions["ReleqSatellite-v0"]["scripted"], SEED, c)[0] > 0.0
    assert split_parts(sat, directions["ReleqSatellite-v0"]["random"], SEED, c)[0] < 0.0
    # planar: down along both, yet the whole scripted sequence beats zero force
    v = directions["ReleqPlanarBody-v0"]["scripted"]
    assert split_parts(planar, v, SEED, c)[0] < 0.0
    assert split_parts(planar, directions["ReleqPlanarBody-v0"]["random"], SEED, c)[0] < 0.0
    assert (
        open_loop_return(planar, v, SEED) > open_loop_return(planar, np.zeros_like(v), SEED) + 1.0
    )


def test_a_small_force_bias_is_ruinous_only_on_the_planar_body() -> None:
    # planar: integrators from force to pose error; satellite: the spin bounds the response
    steps = 2048
    for env_id, worst in (("ReleqPlanarBody-v0", None), ("ReleqSatellite-v0", 1.1)):
        env = gym.make(env_id)
        j0 = open_loop_return(env, np.zeros((steps, 2), np.float32), SEED)
        for i in (0, 1):
            action = np.zeros(2, np.float32)
            action[i] = 1e-3
            j = open_loop_return(env, np.tile(action, (steps, 1)), SEED)
            if worst is None:
                assert j < 100.0 * j0  # over 100x the cost of doing nothing, from a 0.1% bias
            else:
                assert j0 * worst < j < j0  # within 10%
