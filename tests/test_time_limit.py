"""One time limit (issue 11.6): the environment owns it, make/make_vec/TimeAwareObservation agree."""

from __future__ import annotations

import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import TimeAwareObservation

import releq_gym
from releq_gym.envs import episode_steps

IDS = list(releq_gym.env_ids())
DT = 2 * math.pi / 64
CALM = {"max_force": 1e-9}  # stays on the equilibrium: no termination


def _length(env, cap=100_000) -> int:
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    for k in range(1, cap + 1):
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated
        if truncated:
            return k
    raise AssertionError("no truncation")


def _vector_length(venv, cap=100_000) -> int:
    venv.reset(seed=0)
    zero = np.zeros(venv.action_space.shape, np.float32)
    for k in range(1, cap + 1):
        _, _, terminated, truncated, _ = venv.step(zero)
        assert not terminated.any()
        if truncated.any():
            assert truncated.all()
            return k
    raise AssertionError("no truncation")


def test_env_ids_come_from_the_registry():
    assert IDS == ["ReleqPlanarBody-v0", "ReleqSatellite-v0", "ReleqUnderwaterVehicle-v0"]
    for env_id in IDS:
        assert gym.spec(env_id).entry_point.startswith("releq_gym.")


@pytest.mark.parametrize("env_id", IDS)
def test_duration_sets_the_length_single_and_vector(env_id):
    duration = 400.0  # longer than the default 64 pi: no TimeLimit of the default length cuts it
    steps = round(duration / DT)
    assert steps == episode_steps(duration) == 4074
    env = gym.make(env_id, duration=duration, **CALM)
    assert env.spec.max_episode_steps == steps == env.unwrapped.max_episode_steps
    assert _length(env) == steps
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                        duration=duration, **CALM)  # fmt: skip
    assert venv.spec.max_episode_steps == steps == venv.unwrapped.max_episode_steps
    assert _vector_length(venv) == steps
    short = gym.make(env_id, duration=10 * DT, **CALM)
    assert short.spec.max_episode_steps == 10 and _length(short) == 10


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("steps", [5, 3000])
def test_max_episode_steps_sets_the_length_single_and_vector(env_id, steps):
    env = gym.make(env_id, max_episode_steps=steps, **CALM)
    assert env.spec.max_episode_steps == steps == env.unwrapped.max_episode_steps
    assert _length(env) == steps
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                        max_episode_steps=steps, **CALM)  # fmt: skip
    assert venv.unwrapped.max_episode_steps == steps
    assert _vector_length(venv) == steps
    sync = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync", max_episode_steps=steps,
                        **CALM)  # fmt: skip
    assert sync.envs[0].unwrapped.max_episode_steps == steps
    raw = type(env.unwrapped)(max_episode_steps=steps, **CALM)
    assert _length(raw) == steps


@pytest.mark.parametrize("env_id", IDS)
def test_default_length_and_minus_one(env_id):
    env = gym.make(env_id, **CALM)
    assert env.spec.max_episode_steps == 2048 == releq_gym.DEFAULT_EPISODE_STEPS
    assert _length(env) == 2048
    unlimited = gym.make(env_id, max_episode_steps=-1, duration=20 * DT, **CALM)
    assert unlimited.spec.max_episode_steps == 20 and _length(unlimited) == 20


@pytest.mark.parametrize("env_id", IDS)
def test_termination_charge_uses_the_limit(env_id):
    """The rest of the episode charged at a termination is counted against max_episode_steps."""
    charges = {}
    for steps in (1000, 3000):
        env = gym.make(env_id, max_episode_steps=steps)
        env.reset(seed=0)
        k, terminated = 0, False
        while not terminated and k < steps:
            _, _, terminated, _, info = env.step(
                np.eye(env.action_space.shape[0], dtype=np.float32)[0]
            )
            k += 1
        assert terminated
        w = env.unwrapped.reward_weights
        rate = sum(w[t] * info["cost_" + t] for t in ("speed", "transverse", "pose", "force"))
        charges[steps] = info["termination_penalty"]
        assert charges[steps] == pytest.approx((steps - k) * env.unwrapped.dt * rate, rel=1e-12)
    assert charges[3000] > charges[1000]


@pytest.mark.parametrize("env_id", IDS)
def test_time_aware_observation_sees_the_true_length(env_id):
    for kwargs, steps in (
        ({}, 2048),
        ({"duration": 400.0}, 4074),
        ({"max_episode_steps": 3000}, 3000),
    ):
        env = TimeAwareObservation(gym.make(env_id, **kwargs), normalize_time=True)
        assert env.max_timesteps == steps
        obs, _ = env.reset(seed=0)
        obs, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
        assert obs[-1] == pytest.approx(1 / steps)


def test_episode_steps_after_a_plain_import():
    code = (
        "import sys, releq_gym\n"
        "assert 'numba' not in sys.modules\n"
        "print(releq_gym.envs.episode_steps(), releq_gym.envs.episode_steps(400.0))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["2048", "4074"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"max_episode_steps": 2.5}, "max_episode_steps"),
        ({"max_episode_steps": 10**8}, "max_episode_steps"),
        ({"duration": 1e300}, "duration"),
    ],
)
def test_bad_time_limits_name_the_argument(kwargs, match):
    for cls in (releq_gym.envs.PlanarBodyEnv, releq_gym.envs.SatelliteEnv):
        with pytest.raises(ValueError, match=match):
            cls(**kwargs)
