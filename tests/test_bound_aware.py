"""The scripted agent under the actuators' force bound (issue 15 point 3): the search of
``agents.force_bound``, the agent never exceeding ``force_margin * max_force`` on a grid of systems
and bounds, the issue's planar case reaching its target without a clipped action, the infeasible
case warning once and counting, and the default settings unchanged where the bound is inactive."""

from __future__ import annotations

import math
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from agents.evaluation import run_episode
from agents.force_bound import BISECTION_STEPS, EPS_SHRINK, ForceBoundWarning, choose_primitive
from agents.speed_control import SpeedControlAgent

IDS = list(releq_gym.env_ids())
#: the planar case of issue 15 ("What was found")
ISSUE_PLANAR: dict[str, Any] = {"mass": 2.0, "inertia": 0.5, "arm": 0.3}


def episode(env, agent, options, seed=0):
    """Run one episode; returns (actions, last info)."""
    obs, info = env.reset(seed=seed, options=options)
    agent.reset(obs, info)
    actions = []
    while True:
        action = agent.act(obs, info)
        actions.append(np.array(action))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return np.array(actions), info


# ------------------------------------------------------------------ the search (synthetic peaks)
def square_root_peak(eps, rho, offset=0.0):
    """A peak shaped like the planar body's: ``c sqrt(eps^2 |rho|)`` plus an error term."""
    return 3.7 * math.sqrt(eps * eps * abs(rho)) + offset


def test_the_nominal_choice_is_kept_with_one_build():
    calls = []

    def build(eps, rho):
        calls.append((eps, rho))
        return square_root_peak(eps, rho), "payload"

    choice = choose_primitive(build, 1.0, epsilon=0.1, rho_nominal=2.0)
    assert calls == [(0.1, 2.0)]
    assert (choice.eps, choice.rho, choice.feasible, choice.payload, choice.builds) == (
        0.1,
        2.0,
        True,
        "payload",
        1,
    )


def test_bisection_finds_the_largest_admissible_rho():
    limit = 0.45
    choice = choose_primitive(
        lambda e, r: (square_root_peak(e, r), None), limit, epsilon=0.1, rho_nominal=2.0
    )
    exact = (limit / 3.7) ** 2 / 0.01  # the rho at which the peak equals the limit
    assert choice.feasible and choice.peak <= limit
    assert choice.eps == 0.1
    assert exact * (1.0 - 2.0 ** (1 - BISECTION_STEPS)) <= choice.rho <= exact
    assert choice.builds == 2 + BISECTION_STEPS
    # a negative nominal rho keeps its sign
    negative = choose_primitive(
        lambda e, r: (square_root_peak(e, r), None), limit, epsilon=0.1, rho_nominal=-2.0
    )
    assert negative.rho == -choice.rho


def test_no_admissible_choice_returns_the_smallest_peak_and_says_infeasible():
    built = []

    def build(eps, rho):
        built.append((eps, rho))
        return square_root_peak(eps, rho, offset=1.0 + eps), None

    choice = choose_primitive(build, 0.5, epsilon=0.1, rho_nominal=1.0)
    assert not choice.feasible
    assert built == [(0.1, 1.0), (0.1, 0.0)] + [(0.1 * f, 0.0) for f in EPS_SHRINK]
    assert (choice.eps, choice.rho) == (0.1 * EPS_SHRINK[-1], 0.0)
    assert choice.peak == pytest.approx(1.0 + 0.1 * EPS_SHRINK[-1])


def test_a_smaller_eps_is_taken_when_it_is_admissible():
    choice = choose_primitive(
        lambda e, r: (square_root_peak(e, r, offset=10.0 * e), None),
        0.6,
        epsilon=0.1,
        rho_nominal=1.0,
    )
    assert choice.feasible
    assert (choice.eps, choice.rho) == (0.05, 0.0)


def test_fastest_family_grows_eps_only_beyond_rho_max():
    """mode='fastest': the speed step is the gap clipped to eps_max^2 rho_max; eps is the smallest
    in [epsilon, eps_max] with |rho| <= rho_max."""
    seen = []

    def build(eps, rho):
        seen.append((eps, rho))
        return 0.0, None

    small = choose_primitive(build, 1.0, mode="fastest", epsilon=0.1, gap=0.01, rho_max=2.0)
    assert small.eps == 0.1 and small.rho == pytest.approx(1.0)
    large = choose_primitive(build, 1.0, mode="fastest", epsilon=0.1, gap=0.08, rho_max=2.0)
    assert large.eps == pytest.approx(0.2) and large.rho == pytest.approx(2.0)
    clipped = choose_primitive(
        build, 1.0, mode="fastest", epsilon=0.1, gap=-5.0, eps_max=0.3, rho_max=2.0
    )
    assert clipped.eps == pytest.approx(0.3) and clipped.rho == pytest.approx(-2.0)


# ------------------------------------------------------------------ the agent in the environments
@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("seed", [0, 1])
def test_default_settings_unchanged_where_the_bound_is_inactive(env_id, seed):
    """Standard settings: the bound-aware agent applies bitwise the actions of the agent that
    ignores the bound, and none of its primitives is infeasible."""
    runs = {}
    for respect in (True, False):
        env = gym.make(env_id)
        agent = SpeedControlAgent(env, respect_bound=respect)
        runs[respect], _ = episode(env, agent, None, seed=seed)
        assert agent.saturated_steps == 0 and agent.infeasible_primitives == 0
    np.testing.assert_array_equal(runs[True], runs[False])


@pytest.mark.parametrize("max_force", [0.5, 0.2])
def test_issue_planar_case_reaches_the_target_without_clipping(max_force):
    """Issue 15: ReleqPlanarBody-v0 with mass 2, inertia 0.5, arm 0.3, 0.2 -> 0.45 at eps = 0.1.
    Ignoring the bound clips actions (and at 0.2 misses the target); respecting it reaches 0.45
    with every commanded action inside the bound (long enough episodes: the step per primitive
    shrinks with the bound)."""
    duration = (128 if max_force == 0.5 else 512) * math.pi
    options = {"initial_speed": 0.2, "target_speed": 0.45}
    env = gym.make("ReleqPlanarBody-v0", max_force=max_force, duration=duration, **ISSUE_PLANAR)
    agent = SpeedControlAgent(env, epsilon=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ForceBoundWarning)
        actions, info = episode(env, agent, options)
    assert agent.saturated_steps == 0
    assert agent.infeasible_primitives == 0
    assert agent.peak_force <= 0.9 * max_force
    assert np.abs(actions).max() <= 0.9 + 1e-6
    assert abs(info["speed"] - 0.45) < 1e-3
    assert info["transverse_velocity"] < 1e-3
    assert agent.sigma == 0.45

    blind = SpeedControlAgent(env, epsilon=0.1, respect_bound=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        episode(env, blind, options)
    assert blind.saturated_steps > 0


PLANAR_GRID = [
    ({"mass": 1.0, "inertia": 1.0, "arm": 1.0}, 0.15),
    ({"mass": 1.0, "inertia": 1.0, "arm": 1.0}, 0.05),
    ({"mass": 2.0, "inertia": 0.5, "arm": 0.3}, 0.3),
    ({"mass": 0.5, "inertia": 2.0, "arm": 0.5}, 0.1),
    ({"mass": 3.0, "inertia": 1.0, "arm": 2.0}, 0.4),
]
SATELLITE_GRID = [
    ({"inertia": (1.0, 2.0, 3.0)}, 0.5),
    ({"inertia": (1.0, 2.0, 3.0)}, 0.2),
    ({"inertia": (2.0, 3.0, 5.0)}, 0.8),
    ({"inertia": (1.0, 1.5, 4.0)}, 0.3),
]
GRID = [("ReleqPlanarBody-v0", k, f) for k, f in PLANAR_GRID] + [
    ("ReleqSatellite-v0", k, f) for k, f in SATELLITE_GRID
]


@pytest.mark.parametrize("env_id, kwargs, max_force", GRID)
@pytest.mark.parametrize("mode", ["fixed", "fastest"])
def test_the_bound_is_never_exceeded(env_id, kwargs, max_force, mode):
    """Accelerating 0.2 -> 0.4 and decelerating 0.4 -> 0.25 over 8 primitives: every commanded
    action is at most force_margin * max_force, no primitive is infeasible, the speed moves
    towards the target."""
    env = gym.make(env_id, max_force=max_force, duration=32 * math.pi, **kwargs)
    for initial, target in ((0.2, 0.4), (0.4, 0.25)):
        agent = SpeedControlAgent(env, mode=mode)
        actions, info = episode(env, agent, {"initial_speed": initial, "target_speed": target})
        assert agent.infeasible_primitives == 0
        assert agent.saturated_steps == 0
        assert agent.peak_force <= agent.force_limit
        assert np.abs(actions).max() <= agent.force_margin + 1e-6
        assert abs(info["speed"] - target) < abs(initial - target)
        for p in agent.primitives:
            assert agent.epsilon <= p.eps <= agent.eps_max
            assert abs(p.rho) <= agent.rho_max * (1.0 + 1e-12)


def test_infeasible_primitives_warn_once_and_are_counted():
    """A bound too small for the correction of the measured error: one ForceBoundWarning for the
    agent (none in its second episode), the primitives counted per episode in episode_stats
    (agent_infeasible_primitives in the evaluation loop's record)."""
    env = gym.make("ReleqPlanarBody-v0", max_force=0.02, duration=16 * math.pi)
    agent = SpeedControlAgent(env)
    options = {"initial_speed": 0.3, "target_speed": 0.3, "xi": [0.02, 0.01, 0.3]}
    with pytest.warns(ForceBoundWarning, match="force_margin \\* max_force = 0.018") as record:
        first = run_episode(env, agent, seed=0, options=options)
    assert sum(issubclass(w.category, ForceBoundWarning) for w in record) == 1
    assert record[0].filename.endswith("evaluation.py")  # the caller of act(), not the agent
    assert agent.infeasible_primitives >= 1
    assert first["agent_infeasible_primitives"] == agent.infeasible_primitives
    assert first["agent_saturated_steps"] == agent.saturated_steps > 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", ForceBoundWarning)
        second = run_episode(env, agent, seed=0, options=options)
    assert second["agent_infeasible_primitives"] == first["agent_infeasible_primitives"]


def test_first_half_infeasible_from_a_large_velocity_error():
    """The first half's correction alone exceeds the bound: counted for that primitive, and the
    primitive applied is the one with the smallest peak among those searched (rho = 0)."""
    env = gym.make("ReleqPlanarBody-v0", max_force=0.01, duration=8 * math.pi)
    agent = SpeedControlAgent(env)
    options = {"initial_speed": 0.3, "target_speed": 0.35, "xi": [0.05, 0.05, 0.3]}
    with pytest.warns(ForceBoundWarning, match="first half of primitive 1"):
        episode(env, agent, options)
    assert agent.infeasible_primitives >= 1
    assert agent.primitives[0].rho == 0.0


def test_fastest_mode_reaches_the_target_sooner_where_the_bound_allows():
    """Default planar body 0.2 -> 0.4: 'fixed' needs 10 primitives (steps of eps^2 rho_max =
    0.02); 'fastest' takes larger steps (eps up to 0.3) within the bound."""
    times = {}
    for mode in ("fixed", "fastest"):
        env = gym.make("ReleqPlanarBody-v0")
        agent = SpeedControlAgent(env, mode=mode)
        record = run_episode(
            env,
            agent,
            seed=0,
            options={"initial_speed": 0.2, "target_speed": 0.4},
            speed_tolerance=1e-3,
        )
        assert agent.peak_force <= agent.force_limit
        assert record["final_speed_error"] < 1e-3
        times[mode] = record["time_to_target"]
    assert times["fastest"] < 0.75 * times["fixed"], times


@pytest.mark.parametrize("env_id", IDS)
def test_every_registered_id_under_a_tight_bound(env_id):
    """Every registered id with its defaults and max_force at 30% of its default (the bound is
    active): 0.2 -> 0.4 over 8 primitives stays within force_margin * max_force."""
    default = SpeedControlAgent(gym.make(env_id)).max_force
    env = gym.make(env_id, max_force=0.3 * default, duration=32 * math.pi)
    agent = SpeedControlAgent(env)
    actions, info = episode(env, agent, {"initial_speed": 0.2, "target_speed": 0.4})
    assert agent.infeasible_primitives == 0 and agent.saturated_steps == 0
    assert agent.peak_force <= agent.force_limit
    assert np.abs(actions).max() <= agent.force_margin + 1e-6
    assert 0.2 < info["speed"] < 0.4
    assert any(p.rho < agent.rho_max for p in agent.primitives[:-1])  # the bound was active
