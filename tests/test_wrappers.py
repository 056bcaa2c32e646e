"""The perturbation wrappers of releq_gym.wrappers: off == bare bit for bit, each perturbation
changes what it should and nothing else, determinism under seeds."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import releq_gym  # noqa: F401 - registers the ids
from releq_gym.wrappers import (
    ActionDelay,
    ActionNoise,
    ExternalDisturbance,
    ObservationNoise,
    observation_layout,
)

IDS = ("ReleqPlanarBody-v0", "ReleqSatellite-v0")
STEPS = 80
SEED = 123


def _make(env_id: str) -> gym.Env[Any, Any]:
    return gym.make(env_id, duration=STEPS * 2 * math.pi / 64, max_episode_steps=STEPS)


def _actions(env: gym.Env[Any, Any], k: int = STEPS, scale: float = 0.6) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    shape = env.action_space.shape
    assert shape is not None
    return [(scale * rng.uniform(-1, 1, shape)).astype(np.float32) for _ in range(k)]


def _rollout(env: gym.Env[Any, Any], actions: list[np.ndarray], seed: int = SEED) -> list[Any]:
    obs, info = env.reset(seed=seed)
    out: list[Any] = [(obs, 0.0, False, False, info)]
    for a in actions:
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            break
    return out


def _same_info(a: dict[str, Any], b: dict[str, Any], skip: tuple[str, ...] = ()) -> None:
    for key in b:
        if key in skip:
            continue
        assert np.array_equal(np.asarray(a[key]), np.asarray(b[key])), key


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize(
    "wrap",
    [
        lambda e: ObservationNoise(e),
        lambda e: ObservationNoise(e, xi=0.0, target=0.0, phase=0.0, pose=0.0),
        lambda e: ActionNoise(e, std=0.0),
        lambda e: ActionDelay(e, steps=0),
        lambda e: ExternalDisturbance(e, magnitude=0.0, walk_std=0.0),
    ],
    ids=["obs_default", "obs_zero", "action_noise", "delay", "disturbance"],
)
def test_off_is_the_bare_environment_bit_for_bit(env_id: str, wrap: Any) -> None:
    bare = _make(env_id)
    actions = _actions(bare)
    reference = _rollout(bare, actions)
    wrapped = _rollout(wrap(_make(env_id)), actions)
    assert len(wrapped) == len(reference)
    for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(wrapped, reference, strict=True):
        assert o1.dtype == o2.dtype and np.array_equal(o1, o2)
        assert r1 == r2 and t1 == t2 and u1 == u2
        assert set(i1) == set(i2)
        _same_info(i1, i2)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("group", ["xi", "target", "phase", "pose"])
def test_observation_noise_changes_its_group_only(env_id: str, group: str) -> None:
    bare = _make(env_id)
    layout = observation_layout(bare)
    actions = _actions(bare)
    reference = _rollout(bare, actions)
    kwargs: dict[str, Any] = {group: 0.01}
    wrapped = _rollout(ObservationNoise(_make(env_id), **kwargs), actions)
    changed = np.zeros(len(reference[0][0]), dtype=np.bool_)
    for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(wrapped, reference, strict=True):
        # the world is the same: rewards, flags and the true quantities are unchanged
        assert r1 == r2 and t1 == t2 and u1 == u2
        _same_info(i1, i2, skip=("xi", "g"))
        changed |= o1 != o2
        others = np.ones_like(changed)
        others[layout[group]] = False
        assert np.array_equal(o1[others], o2[others])
        # info: xi noisy exactly when the xi group is, g exactly when the pose group is
        assert np.array_equal(i1["xi"], i2["xi"]) == (group != "xi")
        assert np.array_equal(i1["g"], i2["g"]) == (group != "pose")
        if group == "xi":  # the measured xi carries the observation's noise
            np.testing.assert_allclose(
                i1["xi"] - i2["xi"], o1[layout["xi"]] - o2[layout["xi"]], atol=1e-6
            )
        if group == "pose":  # the noisy configuration is still a group element
            G = bare.unwrapped.system.group  # type: ignore[attr-defined]
            assert G.distance_from_group(i1["g"]) < 1e-12
            assert 0.0 < np.linalg.norm(i1["g"] - i2["g"]) < 0.2
    assert changed[layout[group]].all()


@pytest.mark.parametrize("env_id", IDS)
def test_observation_noise_has_the_documented_size(env_id: str) -> None:
    env = ObservationNoise(_make(env_id), xi=0.02)
    bare = _make(env_id)
    layout = observation_layout(bare)
    actions = _actions(bare, scale=0.0)
    diffs = [
        w[0][layout["xi"]] - b[0][layout["xi"]]
        for w, b in zip(_rollout(env, actions), _rollout(bare, actions), strict=True)
    ]
    std = float(np.std(np.concatenate(diffs)))
    assert 0.016 < std < 0.024


@pytest.mark.parametrize("env_id", IDS)
def test_action_noise_is_clipped_gaussian_on_the_applied_force(env_id: str) -> None:
    env = ActionNoise(_make(env_id), std=0.1)
    max_force = env.unwrapped.max_force  # type: ignore[attr-defined]
    steps = _rollout(env, _actions(env, scale=0.0))
    applied = np.array([s[4]["force"] for s in steps[1:]]) / max_force
    assert np.all(np.abs(applied) <= 1.0)
    assert 0.08 < float(np.std(applied)) < 0.12
    # same seed -> same noise; another seed -> other noise
    again = _rollout(ActionNoise(_make(env_id), std=0.1), _actions(env, scale=0.0))
    assert np.array_equal(applied, np.array([s[4]["force"] for s in again[1:]]) / max_force)
    other = _rollout(env, _actions(env, scale=0.0), seed=SEED + 1)
    assert not np.array_equal(applied, np.array([s[4]["force"] for s in other[1:]]) / max_force)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("k", [1, 3])
def test_action_delay_is_the_bare_env_with_shifted_actions(env_id: str, k: int) -> None:
    bare = _make(env_id)
    actions = _actions(bare)
    zero = np.zeros_like(actions[0])
    reference = _rollout(bare, [zero] * k + actions[:-k])
    wrapped = _rollout(ActionDelay(_make(env_id), steps=k), actions)
    for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(wrapped, reference, strict=True):
        assert np.array_equal(o1, o2) and r1 == r2 and t1 == t2 and u1 == u2
        _same_info(i1, i2)
    # the first k steps apply nothing
    for step in wrapped[1 : k + 1]:
        assert not np.any(step[4]["force"])


@pytest.mark.parametrize("env_id", IDS)
def test_constant_disturbance_adds_its_force_to_the_action(env_id: str) -> None:
    env = ExternalDisturbance(_make(env_id), magnitude=0.05)
    max_force = env.unwrapped.max_force  # type: ignore[attr-defined]
    actions = _actions(env, scale=0.3)
    wrapped = _rollout(env, actions)
    d = wrapped[1][4]["disturbance"]
    assert np.linalg.norm(d) == pytest.approx(0.05)
    for step in wrapped[1:]:
        assert np.array_equal(step[4]["disturbance"], d)  # constant over the episode
    # the bare env, given action + d / max_force, is the same world
    reference = _rollout(_make(env_id), [a + d / max_force for a in actions])
    for (o1, r1, *_), (o2, r2, *_) in zip(wrapped, reference, strict=True):
        assert np.array_equal(o1, o2) and r1 == r2
    # with zero action the applied force is the disturbance
    still = _rollout(ExternalDisturbance(_make(env_id), magnitude=0.05), _actions(env, scale=0.0))
    np.testing.assert_allclose(still[5][4]["force"], d, rtol=1e-12)
    # the random direction changes with the seed, not the magnitude
    other = _rollout(env, actions, seed=SEED + 1)[1][4]["disturbance"]
    assert not np.allclose(other, d)
    assert np.linalg.norm(other) == pytest.approx(0.05)


@pytest.mark.parametrize("env_id", IDS)
def test_disturbance_with_a_direction_and_a_random_walk(env_id: str) -> None:
    fixed = ExternalDisturbance(_make(env_id), magnitude=0.02, direction=[0.0, 3.0])
    np.testing.assert_allclose(_rollout(fixed, _actions(fixed))[1][4]["disturbance"], [0.0, 0.02])
    walk = ExternalDisturbance(_make(env_id), walk_std=0.5)
    steps = _rollout(walk, _actions(walk, scale=0.0))
    d = np.array([s[4]["disturbance"] for s in steps[1:]])
    assert np.array_equal(d[0], np.zeros(2))  # starts at 0
    increments = np.diff(d, axis=0)
    dt = walk.unwrapped.dt  # type: ignore[attr-defined]
    assert float(np.std(increments)) == pytest.approx(0.5 * math.sqrt(dt), rel=0.25)


@pytest.mark.parametrize(
    "wrap",
    [
        lambda e: ObservationNoise(e, xi=0.01, pose=0.01, target=0.01, phase=0.01),
        lambda e: ActionNoise(e, std=0.2),
        lambda e: ExternalDisturbance(e, magnitude=0.05, walk_std=0.1),
    ],
    ids=["obs", "action", "disturbance"],
)
def test_seeded_episodes_are_reproducible_and_leave_the_env_stream_alone(wrap: Any) -> None:
    env_id = IDS[1]
    env = wrap(_make(env_id))
    actions = _actions(env)
    first = _rollout(env, actions)
    _rollout(env, actions, seed=SEED + 5)
    second = _rollout(env, actions)  # reseeded: the same noise again
    for a, b in zip(first, second, strict=True):
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    # the environment's own draws (initial and target speeds) are those of the bare env
    bare = _make(env_id)
    for seed in (1, 2, 3):
        _, info_bare = bare.reset(seed=seed)
        _, info = env.reset(seed=seed)
        assert info["target_speed"] == info_bare["target_speed"]
        assert info["speed"] == info_bare["speed"]


def test_the_scripted_agent_measures_the_noisy_state() -> None:
    from agents.evaluation import run_episode
    from agents.registry import make_agent

    env_id = IDS[1]
    seen: list[tuple[np.ndarray, np.ndarray]] = []

    class Spy:
        def __init__(self, env: Any) -> None:
            self.inner = make_agent("scripted", env, epsilon=0.1)
            self.env = env

        def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
            self.inner.reset(obs, info)

        def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
            true = self.env.unwrapped.controller_state()
            seen.append((np.asarray(info["xi"]), true["xi"]))
            return self.inner.act(obs, info)

    noisy = ObservationNoise(gym.make(env_id, duration=60.0), xi=0.01, pose=0.01)
    bare = gym.make(env_id, duration=60.0)
    m_noisy = run_episode(noisy, Spy(noisy), seed=10_000)
    m_bare = run_episode(bare, make_agent("scripted", bare, epsilon=0.1), seed=10_000)
    differences = np.array([np.linalg.norm(a - b) for a, b in seen])
    assert np.all(differences > 0.0) and 0.005 < float(np.median(differences)) < 0.05
    # the agent acts on what it measures: its result differs from the nominal one
    assert m_noisy["final_speed_error"] != m_bare["final_speed_error"]
    assert m_bare["final_speed_error"] < 1e-6


def test_observation_layout_matches_the_observation() -> None:
    for env_id in IDS:
        env = _make(env_id)
        layout = observation_layout(env)
        obs, info = env.reset(seed=3)
        n = env.unwrapped.system.n  # type: ignore[attr-defined]
        assert layout["xi"] == slice(0, n) and layout["pose"] == slice(n + 3, 2 * n + 2)
        assert obs[layout["target"]][0] == np.float32(info["target_speed"])
        np.testing.assert_allclose(obs[layout["xi"]], info["xi"], atol=1e-6)
        np.testing.assert_allclose(obs[layout["phase"]], [1.0, 0.0])


# ------------------------------------------------------------------------- physical parameters
@pytest.mark.parametrize("env_id", IDS)
def test_zero_widths_are_the_bare_environment(env_id: str) -> None:
    from releq_gym.wrappers import RandomizedParameters, physical_parameters

    bare = _make(env_id)
    widths = {name: 0.0 for name in physical_parameters(bare)}
    actions = _actions(bare)
    reference = _rollout(bare, actions)
    wrapped = _rollout(RandomizedParameters(_make(env_id), widths), actions)
    for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(wrapped, reference, strict=True):
        assert np.array_equal(o1, o2) and r1 == r2 and t1 == t2 and u1 == u2
        assert set(i1) == set(i2)
        _same_info(i1, i2)


@pytest.mark.parametrize("env_id", IDS)
def test_randomized_parameters_change_the_world_not_the_model(env_id: str) -> None:
    from releq_gym.wrappers import RandomizedParameters, physical_parameters

    bare = _make(env_id)
    nominal = physical_parameters(bare)
    env = RandomizedParameters(_make(env_id), {name: 0.2 for name in nominal})
    actions = _actions(bare)
    wrapped = _rollout(env, actions)
    reference = _rollout(bare, actions)
    drawn = wrapped[0][4]["parameters"]
    assert set(drawn) == set(nominal)
    for name, value in drawn.items():
        low = np.asarray(nominal[name], dtype=float) * 0.8
        high = np.asarray(nominal[name], dtype=float) * 1.2
        v = np.asarray(value, dtype=float)
        assert np.all((low <= v) & (v <= high)) and not np.array_equal(v, np.asarray(nominal[name]))
    for step in wrapped[1:]:
        assert step[4]["parameters"] == drawn
    # same initial state (the env's own draws), other dynamics
    assert wrapped[0][4]["target_speed"] == reference[0][4]["target_speed"]
    assert np.array_equal(wrapped[0][0], reference[0][0])
    assert not np.array_equal(wrapped[-1][0], reference[-1][0])
    # the agents' model is the nominal system
    assert physical_parameters(env.unwrapped) == nominal
    G = bare.unwrapped.system.inertia  # type: ignore[attr-defined]
    assert np.array_equal(env.unwrapped.system.inertia, G)  # type: ignore[attr-defined]
    # reproducible per seed, different across seeds
    assert _rollout(env, actions)[0][4]["parameters"] == drawn
    assert _rollout(env, actions, seed=SEED + 1)[0][4]["parameters"] != drawn


def test_randomized_parameters_are_the_world_made_with_them() -> None:
    from releq_gym.wrappers import RandomizedParameters

    env_id = IDS[1]
    env = RandomizedParameters(_make(env_id), {"inertia": 0.1})
    actions = _actions(env)
    wrapped = _rollout(env, actions)
    inertia = wrapped[0][4]["parameters"]["inertia"]
    reference = _rollout(
        gym.make(env_id, duration=STEPS * 2 * math.pi / 64, max_episode_steps=STEPS,
                 inertia=inertia),
        actions,
    )  # fmt: skip
    for (o1, r1, *_), (o2, r2, *_) in zip(wrapped, reference, strict=True):
        assert np.array_equal(o1, o2) and r1 == r2
