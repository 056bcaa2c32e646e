"""The phase clock's table in the kernels' parameters: the same numbers as computing it, and no
table for episodes too long for one."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from releq_gym.envs.config import PHASE_TABLE_STEPS
from releq_gym.envs.task_kernels import phase_clock

IDS = list(releq_gym.env_ids())


@pytest.mark.parametrize("env_id", IDS)
def test_table_equals_the_computed_clock(env_id):
    config = gym.make(env_id).unwrapped.config
    lay = config.layout
    P = config.params
    count = int(P[lay.p_phase_n])
    assert count == config.time_limit + 1
    assert P.shape == (lay.param_width + 2 * count,)
    no_table = P[: lay.param_width].copy()
    no_table[lay.p_phase_n] = 0.0
    for k in (0, 1, 2, 63, 1000, count - 1):
        looked_up = phase_clock(P, lay.p_phase_n, lay.param_width, float(k), config.dt)
        computed = phase_clock(no_table, lay.p_phase_n, lay.param_width, float(k), config.dt)
        assert looked_up == computed  # bit for bit
        assert computed == (math.cos(0.5 * k * config.dt), math.sin(0.5 * k * config.dt))


def test_long_episodes_compute_the_clock():
    env = gym.make("ReleqSatellite-v0", max_episode_steps=PHASE_TABLE_STEPS)
    config = env.unwrapped.config
    assert config.params[config.layout.p_phase_n] == 0.0
    assert config.params.shape == (config.layout.param_width,)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(np.zeros(2))
    t = 3 * config.dt
    np.testing.assert_allclose(obs[4:6], [math.cos(t / 2), math.sin(t / 2)], rtol=0, atol=1e-7)
