"""ReleqUnderwaterVehicle-v0: the documented physics, bounds, threshold and interfaces."""

from __future__ import annotations

import itertools
import math

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from releq_gym.envs import ReleqEnv, UnderwaterVehicleEnv
from releq_gym.envs.underwater_vehicle import DEFAULT_MAX_FORCE, PEAK_SCRIPTED_FORCE
from releq_gym.systems import underwater_vehicle

ID = "ReleqUnderwaterVehicle-v0"


def test_registered_with_the_measured_threshold_and_the_system():
    assert ID in releq_gym.env_ids()
    spec = gym.spec(ID)
    assert spec.reward_threshold == releq_gym.REWARD_THRESHOLDS[ID] == -21.0
    env = gym.make(ID, inertia=(0.6, 1.4, 1.7), masses=(1.1, 2.1, 2.5))
    s = env.unwrapped.system
    np.testing.assert_array_equal(np.diag(s.inertia), [0.6, 1.4, 1.7, 1.1, 2.1, 2.5])
    np.testing.assert_array_equal(s.xi_re, [0, 0, 0, 1, 0, 0])
    assert env.unwrapped.max_force == DEFAULT_MAX_FORCE == 2.0
    assert env.unwrapped.physical_parameters == {
        "inertia": (0.6, 1.4, 1.7),
        "masses": (1.1, 2.1, 2.5),
    }
    s.require("standing", "assumption_1", "assumption_2", "assumption_3", "assumption_4")


def test_docstring_has_the_gymnasium_sections():
    doc = UnderwaterVehicleEnv.__doc__ or ""
    for section in (
        "## Description",
        "## Action Space",
        "## Observation Space",
        "## Rewards",
        "## Starting State",
        "## Episode End",
        "## Arguments",
        "## Version History",
    ):
        assert section in doc, section
    assert "Munk moment" in doc and "unstable" in doc


def test_the_steady_glide_is_unstable_with_the_documented_eigenvalues():
    J, m, sigma = (0.5, 1.5, 1.8), (1.0, 2.0, 2.4), 0.3
    s = underwater_vehicle(J, m)
    x0 = sigma * s.xi_re
    A = np.zeros((6, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = 1e-6
        A[:, i] = (s.velocity_rhs(x0 + e) - s.velocity_rhs(x0 - e)) / 2e-6
    eigenvalues = np.sort(np.linalg.eigvals(A).real)
    pitch = sigma * math.sqrt(m[0] * (m[2] - m[0]) / (J[1] * m[2]))
    yaw = sigma * math.sqrt(m[0] * (m[1] - m[0]) / (J[2] * m[1]))
    np.testing.assert_allclose(eigenvalues, [-pitch, -yaw, 0, 0, yaw, pitch], atol=1e-8)
    # and the environment shows it: a tiny perturbation grows with zero force
    env = gym.make(ID, initial_speed=sigma, target_speed=sigma).unwrapped
    xi = x0.copy()
    xi[2] = 1e-6  # a little yaw rate
    _, info = env.reset(seed=0, options={"xi": xi})
    for _ in range(640):  # 10 periods
        _, _, terminated, _, info = env.step(np.zeros(5, np.float32))
        if terminated:
            break
    assert info["transverse_velocity"] > 1e-3


def _scripted_peak(initial: float, target: float) -> tuple[float, float]:
    from agents.speed_control import SpeedControlAgent

    env = ReleqEnv(underwater_vehicle(), max_force=10.0)  # no bound active
    agent = SpeedControlAgent(env, epsilon=0.1, respect_bound=False)
    obs, info = env.reset(seed=0, options={"initial_speed": initial, "target_speed": target})
    agent.reset(obs, info)
    peak = 0.0
    for _ in range(2048):
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        peak = max(peak, float(np.abs(info["force"]).max()))
        if terminated or truncated:
            break
    return peak, abs(info["speed"] - target)


def test_max_force_leaves_the_scripted_agent_under_80_percent():
    """Over the default speed range (corners and midpoint; the full 9 x 9 grid peaks at 1.4999,
    at 0.4 -> 0.2) the scripted agent at eps = 0.1 needs at most 80% of max_force."""
    for a, b in itertools.product((0.2, 0.3, 0.4), repeat=2):
        if a == b and a != 0.3:
            continue
        peak, error = _scripted_peak(a, b)
        assert peak <= PEAK_SCRIPTED_FORCE * (1 + 1e-3) <= 0.8 * DEFAULT_MAX_FORCE, (a, b, peak)
        assert error < 1e-3, (a, b, error)


@pytest.mark.parametrize("options", [{}, {"initial_speed": 0.25, "target_speed": 0.35}])
def test_reset_options_and_info_shapes(options):
    env = gym.make(ID)
    obs, info = env.reset(seed=0, options=options)
    assert obs.shape == (14,) and env.observation_space.contains(obs)
    assert info["g"].shape == (4, 4) and info["xi"].shape == (6,)
    assert info["force"].shape == (5,) and info["pose_error"].shape == (5,)
    g = np.eye(4)
    g[:3, 3] = [1.0, 2.0, 3.0]
    _, info = env.reset(seed=0, options={"g": g, "xi": [0, 0, 0, 0.3, 0.01, 0]})
    np.testing.assert_array_equal(info["g"], g)
    np.testing.assert_array_equal(info["g_ref"], g)
    assert info["speed"] == 0.3 and np.all(info["pose_error"] == 0.0)
