"""Bad input to the environments, the vector environments and the SB3 adapter (issue 12).

Every case asserts the error type and that the message names the offending input; faults assert
what must hold afterwards (no random draw consumed, no repeated charge, a diverged state visible).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from releq_gym.envs import PlanarBodyEnv, SatelliteEnv, UnderwaterVehicleEnv

IDS = list(releq_gym.env_ids())


def _vec(env_id: str = "ReleqSatellite-v0", n: int = 3, **kwargs):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


# ------------------------------------------------------------------ construction
@pytest.mark.parametrize(
    "cls, kwargs, error, match",
    [
        (PlanarBodyEnv, {"max_force": 1e308}, ValueError, "max_force"),
        (SatelliteEnv, {"max_force": 1e308}, ValueError, "max_force"),
        (PlanarBodyEnv, {"mass": 1e30}, ValueError, "mass"),
        (PlanarBodyEnv, {"inertia": 1e-30}, ValueError, "inertia"),
        (PlanarBodyEnv, {"arm": 1e30}, ValueError, "arm"),
        (SatelliteEnv, {"inertia": (1.0, 2.0, 1e15)}, ValueError, "inertia"),
        (PlanarBodyEnv, {"reward_weights": "1234"}, TypeError, "reward_weights"),
        (PlanarBodyEnv, {"reward_weights": 5}, TypeError, "reward_weights"),
        (PlanarBodyEnv, {"reward_weights": (1.0, 2.0, 3.0)}, ValueError, "reward_weights"),
        (PlanarBodyEnv, {"reward_weights": {"speed": math.nan}}, ValueError, "reward_weights"),
        (PlanarBodyEnv, {"reward_weights": {"speed": "a"}}, TypeError, "reward_weights"),
        (PlanarBodyEnv, {"steps_per_period": 10**30}, ValueError, "steps_per_period"),
        (PlanarBodyEnv, {"steps_per_period": 3}, ValueError, "steps_per_period"),
        (PlanarBodyEnv, {"steps_per_period": "64"}, TypeError, "steps_per_period"),
        (PlanarBodyEnv, {"substeps": 10**7}, ValueError, "substeps"),
        (PlanarBodyEnv, {"substeps": True}, TypeError, "substeps"),
        (SatelliteEnv, {"duration": 1e300}, ValueError, "duration"),
        (SatelliteEnv, {"duration": math.nan}, ValueError, "duration"),
        (SatelliteEnv, {"duration": 5e5, "substeps": 100}, ValueError, "substeps"),
        (SatelliteEnv, {"perturbation": 100.0}, ValueError, "perturbation.*xi_limit"),
        (SatelliteEnv, {"perturbation": math.nan}, ValueError, "perturbation"),
        (SatelliteEnv, {"xi_limit": 1e300}, ValueError, "xi_limit"),
        (SatelliteEnv, {"initial_speed": "fast"}, TypeError, "initial_speed"),
        (SatelliteEnv, {"target_speed": (0.1, 0.2, 0.3)}, ValueError, "target_speed"),
        (SatelliteEnv, {"max_episode_steps": 0}, ValueError, "max_episode_steps"),
        (SatelliteEnv, {"max_episode_steps": "10"}, TypeError, "max_episode_steps"),
        (SatelliteEnv, {"max_episode_steps": 10**8}, ValueError, "max_episode_steps"),
        (UnderwaterVehicleEnv, {"inertia": (0.5, -1.0, 1.8)}, ValueError, "inertia"),
        (UnderwaterVehicleEnv, {"masses": (1.0, math.nan, 2.4)}, ValueError, "masses"),
        (UnderwaterVehicleEnv, {"masses": (1.0, 2.0)}, ValueError, "masses"),
        (UnderwaterVehicleEnv, {"masses": (1e-30, 2.0, 2.4)}, ValueError, "masses"),
        (UnderwaterVehicleEnv, {"max_force": 1e308}, ValueError, "max_force"),
        (UnderwaterVehicleEnv, {"pose_limit": (1.0,)}, TypeError, "pose_limit"),
    ],
)
def test_bad_construction_is_rejected_with_its_reason(cls, kwargs, error, match):
    with pytest.raises(error, match=match):
        cls(**kwargs)
    vector = {
        PlanarBodyEnv: releq_gym.envs.PlanarBodyVectorEnv,
        UnderwaterVehicleEnv: releq_gym.envs.UnderwaterVehicleVectorEnv,
    }.get(cls, releq_gym.envs.SatelliteVectorEnv)
    with pytest.raises(error, match=match):
        vector(2, **kwargs)


def test_the_documented_defaults_are_inside_the_limits():
    for env_id in IDS:
        env = gym.make(env_id, substeps=1, perturbation=5.0, max_episode_steps=10**6)
        assert env.unwrapped.max_episode_steps == 10**6


# ------------------------------------------------------------------ reset options
@pytest.mark.parametrize(
    "options, error, match",
    [
        ("g", TypeError, "options"),
        ([("g", np.eye(3))], TypeError, "options"),
        ({1: 2}, ValueError, "options"),
        ({"speed": 0.3}, ValueError, "options"),
        ({"xi": "abc"}, TypeError, r"options\['xi'\]"),
        ({"xi": [0.0, 0.0]}, ValueError, r"options\['xi'\]"),
        ({"g": 2.0 * np.eye(3)}, ValueError, r"options\['g'\]"),
        ({"g": np.diag([1.0, 1.0, -1.0])}, ValueError, r"options\['g'\]"),
        ({"initial_speed": 9.0}, ValueError, "initial_speed"),
        ({"target_speed": "x"}, TypeError, "target_speed"),
    ],
)
def test_bad_reset_options_are_named(options, error, match):
    env = gym.make("ReleqSatellite-v0").unwrapped
    with pytest.raises(error, match=match):
        env.reset(options=options)
    venv = _vec()
    with pytest.raises(error, match=match):
        venv.reset(options=options)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("kwargs", [{}, {"perturbation": 0.2}])
def test_a_rejected_reset_consumes_no_random_draw(env_id, kwargs):
    def episodes(disturb: bool) -> list[np.ndarray]:
        env = gym.make(env_id, **kwargs).unwrapped
        out = [env.reset(seed=0)[0]]
        for bad in ({"g": np.ones((3, 3))}, {"xi": [0, 0, 99.0]}, {"speed": 1}, "g"):
            if disturb:
                with pytest.raises((TypeError, ValueError)):
                    env.reset(seed=5, options=bad)  # neither the seed nor a draw is taken
            out.append(env.reset()[0])
        return out

    np.testing.assert_array_equal(episodes(True), episodes(False))


def test_a_rejected_vector_reset_consumes_no_random_draw():
    def episodes(disturb: bool) -> np.ndarray:
        venv = _vec(perturbation=0.2)
        first, _ = venv.reset(seed=0)
        if disturb:
            with pytest.raises(ValueError, match=r"options\['g'\]"):
                venv.reset(seed=9, options={"g": np.ones((3, 3))})
        second, _ = venv.reset()
        return np.stack([first, second])

    np.testing.assert_array_equal(episodes(True), episodes(False))


# ------------------------------------------------------------------ lifecycle
@pytest.mark.parametrize("env_id", IDS)
def test_step_before_reset_is_an_error(env_id):
    env = gym.make(env_id).unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.system.m, np.float32))
    with pytest.raises(RuntimeError, match="reset"):
        env.controller_state()
    venv = _vec(env_id)
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros(venv.action_space.shape, np.float32))
    with pytest.raises(RuntimeError, match="reset"):
        venv.unwrapped.controller_state()


@pytest.mark.parametrize("env_id", IDS)
def test_step_after_termination_is_an_error_and_charges_once(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    charges = []
    terminated = False
    while not terminated:
        _, reward, terminated, truncated, info = env.step(np.eye(env.system.m, dtype=np.float32)[0])
        charges.append(info["termination_penalty"])
    assert terminated and charges[-1] > 0 and not any(charges[:-1])
    for _ in range(3):
        with pytest.raises(RuntimeError, match="reset"):
            env.step(np.zeros(env.system.m, np.float32))
    env.reset(seed=1)  # a reset starts a new episode
    assert env.step(np.zeros(env.system.m, np.float32))[4]["termination_penalty"] == 0.0


@pytest.mark.parametrize("env_id", IDS)
def test_step_after_truncation_is_an_error(env_id):
    env = gym.make(env_id, max_episode_steps=3).unwrapped
    env.reset(seed=0)
    zero = np.zeros(env.system.m, np.float32)
    flags = [env.step(zero)[3] for _ in range(3)]
    assert flags == [False, False, True]
    with pytest.raises(RuntimeError, match="ended"):
        env.step(zero)


@pytest.mark.parametrize("env_id", IDS)
def test_a_non_finite_state_is_visibly_diverged(env_id):
    """A state that turns NaN terminates; its observation is at the box edge, not zero."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n, col = env.system.n, env.config.layout.col_xi
    env._state[0, col : col + n] = math.nan  # a fault: the velocity is lost
    obs, reward, terminated, truncated, info = env.step(np.zeros(env.system.m, np.float32))
    assert terminated and info["diverged"] and not truncated
    np.testing.assert_array_equal(obs[:n], np.full(n, env.xi_limit, np.float32))
    assert env.observation_space.contains(obs)
    assert math.isfinite(reward) and reward < -100.0  # the termination charge, not 0
    vec = _vec(env_id, 2)
    vec.reset(seed=0)
    vec.unwrapped._state[1, 0] = math.inf
    obs, rewards, terminated, _, _ = vec.step(np.zeros(vec.action_space.shape, np.float32))
    assert terminated.tolist() == [False, True] and rewards[1] < -100.0
    assert np.any(obs[1] != 0.0)


@pytest.mark.parametrize("action", [None, "left", [0.1], [[0.1, 0.2]], {"a": 1}])
def test_bad_actions_are_named(action):
    env = gym.make("ReleqPlanarBody-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


# ------------------------------------------------------------------ vector env and SB3 adapter
@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda: _vec(n="2"), TypeError, "num_envs"),
        (lambda: _vec(n=0), ValueError, "num_envs"),
        (lambda: _vec().reset(seed="abc"), TypeError, "seed"),
        (lambda: _vec().reset(seed=[0, 1, "2"]), TypeError, "seed"),
        (lambda: _vec().reset(seed=[0, 1]), ValueError, "num_envs"),
        (lambda: _vec().reset(options={"reset_mask": [True] * 3}), TypeError, "reset_mask"),
        (lambda: _vec().step(np.zeros((2, 2))), RuntimeError, "reset"),
    ],
)
def test_bad_vector_input_is_named(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_info_dicts_rejects_unknown_keys():
    venv = _vec()
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="keys"):
        venv.unwrapped.info_dicts(None, ("speed", "no_such_key"))


def test_sb3_make_vec_env_names_n_envs():
    pytest.importorskip("stable_baselines3")
    from releq_gym.sb3 import make_vec_env

    with pytest.raises(TypeError, match="n_envs"):
        make_vec_env("ReleqSatellite-v0", n_envs="2")
    with pytest.raises(ValueError, match="n_envs"):
        make_vec_env("ReleqSatellite-v0", n_envs=-1)
