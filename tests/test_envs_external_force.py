"""The external body force (``set_external_force``, the kernel adding it to ``F u``) and the
wrapper's body channels: zero force is no force bit for bit, a force along ``I xi_re`` changes the
speed at the rate Euler-Poincare gives, batched == single, bad input is named."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from releq_gym.wrappers import ExternalDisturbance

IDS = list(releq_gym.env_ids())
SYSTEMS = {env_id: gym.make(env_id).unwrapped.system for env_id in IDS}


def _unit_momentum(env_id: str) -> tuple[np.ndarray, float]:
    s = SYSTEMS[env_id]
    p = s.inertia @ s.xi_re
    return p / np.linalg.norm(p), float(np.linalg.norm(p))


@pytest.mark.parametrize("env_id", IDS)
def test_zero_external_force_is_no_force(env_id):
    m = SYSTEMS[env_id].m
    actions = np.random.default_rng(0).uniform(-1, 1, size=(50, m))
    a, b = gym.make(env_id), gym.make(env_id)
    a.reset(seed=1)
    b.reset(seed=1)
    b.unwrapped.set_external_force(np.zeros(SYSTEMS[env_id].n))
    for u in actions:
        oa, ra, *_ = a.step(u)
        ob, rb, *_ = b.step(u)
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb


@pytest.mark.parametrize("env_id", IDS)
def test_a_force_along_the_momentum_of_xi_re_accelerates_along_xi_re(env_id):
    """On the relative equilibrium ``xi = v xi_re`` with no input, ``d/dt (I xi) = ad*_xi I xi + d``
    and ``ad*_{xi_re} I xi_re = 0``: a force ``d = a I xi_re / |I xi_re|`` keeps ``xi`` along
    ``xi_re`` and moves the speed by ``a t / |I xi_re|`` exactly."""
    unit, norm = _unit_momentum(env_id)
    a = 0.01
    env = gym.make(env_id)
    _, info = env.reset(seed=0, options={"initial_speed": (0.3, 0.3)})
    env.unwrapped.set_external_force(a * unit)
    np.testing.assert_array_equal(env.unwrapped.external_force, a * unit)
    steps = 200
    for _ in range(steps):
        _, _, _, _, info = env.step(np.zeros(SYSTEMS[env_id].m))
    expected = 0.3 + a * steps * env.unwrapped.dt / norm
    assert abs(info["speed"] - expected) <= 1e-12
    assert info["transverse_velocity"] <= 1e-12
    # a reset keeps the force; zeros remove it
    env.reset(seed=0, options={"initial_speed": (0.3, 0.3)})
    np.testing.assert_array_equal(env.unwrapped.external_force, a * unit)
    env.unwrapped.set_external_force(np.zeros(SYSTEMS[env_id].n))
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(SYSTEMS[env_id].m))
    assert abs(info["speed"] - 0.3) <= 1e-12


@pytest.mark.parametrize("env_id", IDS)
def test_batched_external_forces_equal_single(env_id):
    n, m = SYSTEMS[env_id].n, SYSTEMS[env_id].m
    forces = np.random.default_rng(2).normal(scale=0.05, size=(3, n))
    actions = np.random.default_rng(3).uniform(-1, 1, size=(40, 3, m)).astype(np.float32)
    vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    vec.reset(seed=5)
    vec.unwrapped.set_external_force(forces)
    np.testing.assert_array_equal(vec.unwrapped.external_force, forces)
    singles = [gym.make(env_id) for _ in range(3)]
    for i, e in enumerate(singles):
        e.reset(seed=5 + i)
        e.unwrapped.set_external_force(forces[i])
    for u in actions:
        obs, *_ = vec.step(u)
        for i, e in enumerate(singles):
            o, *_ = e.step(u[i])
            np.testing.assert_array_equal(obs[i], o)
    vec.unwrapped.set_external_force(forces[0])  # one force for every sub-environment
    np.testing.assert_array_equal(vec.unwrapped.external_force, np.tile(forces[0], (3, 1)))


def test_bad_external_force_is_named():
    env = gym.make("ReleqSatellite-v0")
    with pytest.raises(ValueError, match="force"):
        env.unwrapped.set_external_force([0.0, 1.0])
    with pytest.raises(ValueError, match="force"):
        env.unwrapped.set_external_force([0.0, np.nan, 0.0])
    vec = gym.make_vec("ReleqSatellite-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="force"):
        vec.unwrapped.set_external_force(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="force"):
        vec.unwrapped.set_external_force([[0.0, 0.0, 0.0], [0.0]])  # ragged


@pytest.mark.parametrize("env_id", IDS)
def test_unmatched_disturbance_wrapper(env_id):
    """``channels="body", direction="unmatched"``: the force is +-magnitude along ``I xi_re``, not
    in the span of the input forces, and it changes the speed the inputs cannot push directly."""
    s = SYSTEMS[env_id]
    unit, _ = _unit_momentum(env_id)
    # outside the span of the input forces
    residual = unit - s.forces @ np.linalg.lstsq(s.forces, unit, rcond=None)[0]
    assert np.linalg.norm(residual) > 1e-3
    env = ExternalDisturbance(
        gym.make(env_id), magnitude=0.004, channels="body", direction="unmatched"
    )
    plain = gym.make(env_id)
    _, info = env.reset(seed=3)
    plain.reset(seed=3)
    assert np.all(info["disturbance"] == 0.0)
    for _ in range(100):
        _, _, _, _, info = env.step(np.zeros(s.m))
        _, _, _, _, nominal = plain.step(np.zeros(s.m))
    d = info["disturbance"]
    assert abs(np.linalg.norm(d) - 0.004) <= 1e-15
    assert abs(abs(d @ unit) - 0.004) <= 1e-15
    assert info["speed"] != nominal["speed"]
    # zero magnitude: the bare environment, bit for bit
    zero = ExternalDisturbance(gym.make(env_id), magnitude=0.0, channels="body")
    o1, _ = zero.reset(seed=3)
    o2, _ = plain.reset(seed=3)
    for _ in range(20):
        o1, *_ = zero.step(np.ones(s.m) * 0.3)
        o2, *_ = plain.step(np.ones(s.m) * 0.3)
    np.testing.assert_array_equal(o1, o2)


def test_disturbance_wrapper_bad_channels():
    with pytest.raises(ValueError, match="channels must be"):
        ExternalDisturbance(gym.make("ReleqSatellite-v0"), magnitude=0.1, channels="all")
    with pytest.raises(ValueError, match="direction must be"):
        ExternalDisturbance(gym.make("ReleqSatellite-v0"), magnitude=0.1, direction="unmatched")
