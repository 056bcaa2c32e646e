"""Bad options of the bound-aware scripted agent (issue 15 point 3): each raises naming the option."""

from __future__ import annotations

import gymnasium as gym
import pytest

import releq_gym  # noqa: F401 - registers the ids
from agents.force_bound import choose_primitive
from agents.speed_control import SpeedControlAgent


@pytest.fixture(scope="module")
def env():
    return gym.make("ReleqPlanarBody-v0")


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"force_margin": 0.0}, ValueError, "force_margin"),
        ({"force_margin": -0.5}, ValueError, "force_margin"),
        ({"force_margin": 1.5}, ValueError, "force_margin"),
        ({"force_margin": float("nan")}, ValueError, "force_margin"),
        ({"force_margin": "0.9"}, TypeError, "force_margin"),
        ({"force_margin": None}, TypeError, "force_margin"),
        ({"mode": "fast"}, ValueError, "mode"),
        ({"mode": None}, TypeError, "mode"),
        ({"mode": 1}, TypeError, "mode"),
        ({"respect_bound": "yes"}, TypeError, "respect_bound"),
        ({"respect_bound": 1}, TypeError, "respect_bound"),
        ({"eps_max": 0.05}, ValueError, "eps_max"),
        ({"eps_max": 1.0}, ValueError, "eps_max"),
        ({"eps_max": "0.3"}, TypeError, "eps_max"),
        ({"mode": "fastest", "rho": 1.0}, ValueError, "rho"),
        ({"mode": "fastest", "respect_bound": False}, ValueError, "respect_bound"),
    ],
)
def test_bad_bound_options_are_named(env, kwargs, error, match):
    with pytest.raises(error, match=match):
        SpeedControlAgent(env, **kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"limit": float("nan")}, "limit"),
        ({"limit": "1"}, "limit"),
        ({"mode": "slowest"}, "mode"),
    ],
)
def test_bad_search_arguments_are_named(kwargs, match):
    arguments = {"limit": 1.0, "epsilon": 0.1, **kwargs}
    limit = arguments.pop("limit")
    with pytest.raises(ValueError, match=match):
        choose_primitive(lambda e, r: (0.0, None), limit, **arguments)
