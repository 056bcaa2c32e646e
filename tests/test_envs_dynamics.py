"""Physics through the environments: zero-force invariants, the group constraint, observation bounds
over long random rollouts, the reward's dt scaling."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from releq_gym.envs import ACCURATE_SUBSTEPS

IDS = list(releq_gym.env_ids())

#: inputs m and dimension n of each id's system (the tests take their shapes from the system)
M = {env_id: gym.make(env_id).unwrapped.system.m for env_id in IDS}
DIM = {env_id: gym.make(env_id).unwrapped.system.n for env_id in IDS}


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("substeps, tol", [(2, 1e-4), (ACCURATE_SUBSTEPS, 1e-6)])
def test_zero_force_invariants_over_1e4_steps(env_id, substeps, tol):
    steps = 10_000
    dt = 2 * math.pi / 64
    env = gym.make(env_id, substeps=substeps, duration=steps * dt, max_episode_steps=-1).unwrapped
    system = env.system
    rng = np.random.default_rng(11)
    zero = np.zeros(M[env_id], np.float32)
    for _ in range(2):  # two generic states with |xi| = 1
        xi0 = rng.normal(size=DIM[env_id])
        xi0 /= np.linalg.norm(xi0)
        _, info = env.reset(seed=0, options={"xi": xi0})
        g0 = info["g"]
        for _ in range(steps):
            _, _, terminated, truncated, info = env.step(zero)
            assert not terminated
        assert truncated
        E0, E = system.kinetic_energy(xi0), system.kinetic_energy(info["xi"])
        p0, p = system.spatial_momentum(g0, xi0), system.spatial_momentum(info["g"], info["xi"])
        assert abs(E - E0) / E0 < tol, (E, E0)
        assert np.linalg.norm(p - p0) / np.linalg.norm(p0) < tol
        k = system.group.rotation_dim
        R = info["g"][:k, :k]
        assert np.abs(R.T @ R - np.eye(len(R))).max() < 1e-12


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("kw", [{}, {"perturbation": 0.3}, {"max_force": 20.0}])
def test_long_random_rollouts_stay_in_the_observation_space(env_id, kw):
    n = 64
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    space = vec.single_observation_space
    obs, _ = vec.reset(seed=1)
    rng = np.random.default_rng(2)
    ended = 0
    for k in range(2100):
        a = (
            rng.choice([-1.5, -1.0, 0.0, 1.0, 1.5], size=(n, M[env_id]))
            if k % 2
            else rng.uniform(-1, 1, (n, M[env_id]))
        )
        obs, rew, te, tr, info = vec.step(a)
        assert obs.dtype == np.float32
        assert np.all(obs >= space.low) and np.all(obs <= space.high), obs[
            ~np.all((obs >= space.low) & (obs <= space.high), axis=1)
        ]
        assert np.all(np.isfinite(rew)) and np.all(rew <= 0.0)
        np.testing.assert_array_equal(te, info["diverged"])
        ended += int((te | tr).sum())
    assert ended >= n  # every sub-environment finished at least one episode
    # the single env's observations agree with the space too (PassiveEnvChecker-free check)
    env = gym.make(env_id, **kw)
    obs, _ = env.reset(seed=3)
    for _ in range(3000):
        obs, _, te, tr, _ = env.step(env.action_space.sample())
        assert space.contains(obs)
        if te or tr:
            obs, _ = env.reset()
            assert space.contains(obs)


def test_divergence_terminates_with_flag():
    env = gym.make("ReleqSatellite-v0", max_force=50.0, xi_limit=1.0)
    env.reset(seed=0)
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(np.ones(2, np.float32))
        if terminated:
            break
    assert terminated and info["diverged"] and not truncated
    assert np.abs(info["xi"]).max() > 1.0
    assert env.observation_space.contains(obs)
    assert math.isfinite(reward)


@pytest.mark.parametrize("env_id", IDS)
def test_returns_do_not_depend_on_steps_per_period(env_id):
    """The reward is dt-scaled: a zero-action episode's return is the same at 64 and 128."""
    returns = []
    for spp in (64, 128):
        env = gym.make(env_id, steps_per_period=spp, duration=8 * math.pi, max_episode_steps=-1,
                       initial_speed=0.2, target_speed=0.35, perturbation=0.0)  # fmt: skip
        env.reset(seed=0)
        total, done = 0.0, False
        while not done:
            _, r, te, tr, _ = env.step(np.zeros(M[env_id], np.float32))
            total += r
            done = te or tr
        returns.append(total)
    assert math.isclose(returns[0], returns[1], rel_tol=1e-9)
    w_speed = env.unwrapped.reward_weights["speed"]
    assert math.isclose(returns[0], -8 * math.pi * w_speed * 0.15**2, rel_tol=1e-9)


def test_relative_equilibrium_is_a_fixed_point_of_the_task():
    """On xi_re at the target speed with zero force every cost term stays zero."""
    for env_id in IDS:
        env = gym.make(env_id, initial_speed=0.3, target_speed=0.3)
        env.reset(seed=0)
        for _ in range(500):
            obs, r, *_, info = env.step(np.zeros(M[env_id], np.float32))
        assert abs(r) < 1e-20 and info["cost_pose"] < 1e-20
        assert abs(info["speed"] - 0.3) < 1e-14


@pytest.mark.parametrize("env_id", IDS)
def test_env_step_is_the_reference_integrator(env_id):
    """One env step = rkmk4_step(system, g, xi, max_force * clip(action), dt, substeps)."""
    from releq_gym.mechanics import rkmk4_step

    env = gym.make(env_id, perturbation=0.2).unwrapped
    _, info = env.reset(seed=4)
    g, xi = info["g"], info["xi"]
    rng = np.random.default_rng(5)
    for _ in range(40):
        a = rng.uniform(-1.3, 1.3, size=M[env_id]).astype(np.float32)
        _, _, _, _, info = env.step(a)
        u = env.max_force * np.clip(a.astype(float), -1.0, 1.0)
        g, xi = rkmk4_step(env.system, g, xi, u, env.dt, env.substeps)
        np.testing.assert_allclose(info["g"], g, rtol=0, atol=1e-12)
        np.testing.assert_allclose(info["xi"], xi, rtol=0, atol=1e-12)
        np.testing.assert_allclose(info["force"], u, rtol=0, atol=0)


# ------------------------------------------------------------------- termination charge
def SPIN_OUT(env_id: str) -> np.ndarray:
    """Full force on u1 (leaves the box on every registered body)."""
    return np.eye(M[env_id], dtype=np.float32)[0]


def _spin_out(env_id: str, seed: int) -> tuple[float, int, dict]:
    env = gym.make(env_id)
    env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(SPIN_OUT(env_id))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            assert terminated and not truncated and info["diverged"]
            return total, steps, {"reward": float(reward), **info, "env": env}


@pytest.mark.parametrize("env_id", IDS)
def test_terminating_step_charges_the_rest_of_the_episode(env_id: str) -> None:
    _total, steps, last = _spin_out(env_id, 0)
    env = last["env"].unwrapped
    w = env.reward_weights
    rate = (
        w["speed"] * last["cost_speed"]
        + w["transverse"] * last["cost_transverse"]
        + w["pose"] * last["cost_pose"]
        + w["force"] * last["cost_force"]
    )
    remaining = 2048 - steps
    assert remaining > 0 and rate >= 25.0  # a velocity component sits at the bound 5
    assert last["termination_penalty"] == pytest.approx(remaining * env.dt * rate, rel=1e-12)
    assert last["reward"] == pytest.approx(-env.dt * rate * (1 + remaining), rel=1e-12)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_spinning_out_of_the_box_never_beats_doing_nothing(env_id: str, seed: int) -> None:
    spin, _steps, _ = _spin_out(env_id, seed)
    env = gym.make(env_id)
    env.reset(seed=seed)
    zero = np.zeros(M[env_id], np.float32)
    total = 0.0
    for _ in range(2048):
        _, reward, terminated, truncated, info = env.step(zero)
        total += float(reward)
        assert info["termination_penalty"] == 0.0
        if terminated or truncated:
            break
    assert spin < 5.0 * total  # both negative: spinning out costs over 5x doing nothing


@pytest.mark.parametrize("env_id", IDS)
def test_termination_charge_is_the_same_in_the_vector_env(env_id: str) -> None:
    _total, steps, last = _spin_out(env_id, 7)
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=7)
    action = np.tile(SPIN_OUT(env_id), (2, 1))
    for _ in range(steps):
        _, rewards, terminated, _, infos = venv.step(action)
    assert terminated[0]
    assert rewards[0] == last["reward"]
    assert infos["termination_penalty"][0] == last["termination_penalty"]
