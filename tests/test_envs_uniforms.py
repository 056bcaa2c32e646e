"""The compiled autoreset draws (:mod:`releq_gym.envs.uniforms`) are ``rng.random()`` bit for bit:
the same numbers, the same generator states after them, in the vector environment too."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import releq_gym
from releq_gym.envs.uniforms import NEXT_DOUBLE, draw_rows, state_address


def _twins(count: int, seed: int) -> tuple[list[np.random.Generator], list[np.random.Generator]]:
    return (
        [seeding.np_random(seed + i)[0] for i in range(count)],
        [seeding.np_random(seed + i)[0] for i in range(count)],
    )


def test_draws_and_states_equal_the_generators_own():
    rngs, twins = _twins(37, 5)
    for rng in rngs[::3]:  # some generators already advanced, one draw out of a pair
        rng.random()
    for twin in twins[::3]:
        twin.random()
    addresses = np.array([state_address(rng) for rng in rngs], dtype=np.uint64)
    assert addresses.all()
    for _ in range(3):
        out = np.empty((len(rngs), 2))
        draw_rows(NEXT_DOUBLE, addresses, np.arange(len(rngs)), out)
        expected = np.array([twin.random(2) for twin in twins])
        assert np.array_equal(out, expected)
    # the generators themselves advanced exactly as their twins
    assert [rng.random() for rng in rngs] == [twin.random() for twin in twins]
    assert [rng.integers(1 << 40) for rng in rngs] == [twin.integers(1 << 40) for twin in twins]


def test_draw_rows_draws_only_the_rows_named():
    """``draw_rows`` on a subset of rows (what the compiled autoreset draws): those generators
    advance by two draws each, in the order given, and no other generator moves."""
    rngs, twins = _twins(20, 9)
    addresses = np.array([state_address(rng) for rng in rngs], dtype=np.uint64)
    rows = np.array([3, 4, 11, 19])
    out = np.full((rows.size, 2), np.nan)
    draw_rows(NEXT_DOUBLE, addresses, rows, out)
    assert np.array_equal(out, np.array([twins[i].random(2) for i in rows]))
    assert [rng.random() for rng in rngs] == [twin.random() for twin in twins]


@pytest.mark.parametrize("bit_generator", [np.random.MT19937, np.random.Philox, np.random.SFC64])
def test_other_bit_generators_are_left_to_python(bit_generator):
    assert state_address(np.random.Generator(bit_generator(0))) == 0


@pytest.mark.parametrize("env_id", releq_gym.env_ids())
def test_autoreset_draws_compiled_or_in_python_agree(env_id):
    """Two vector environments, one of whose generators report no state address (the Python
    path), step through many autoresets: equal observations, rewards and generator states."""
    envs = [
        gym.make_vec(
            env_id, num_envs=40, vectorization_mode="vector_entry_point", max_episode_steps=37
        )
        for _ in range(2)
    ]
    for env in envs:
        env.reset(seed=11)
    python_path = envs[1].unwrapped
    # as for another bit generator: no state addresses, every draw by rng.random() in Python
    python_path._rng_addresses[:] = 0
    python_path._function = np.uint64(0)
    rng = np.random.default_rng(2)
    resets = 0
    for _ in range(300):
        action = rng.uniform(-1, 1, envs[0].action_space.shape).astype(np.float32)
        results = [env.step(action) for env in envs]
        for a, b in zip(results[0][:4], results[1][:4], strict=True):
            assert np.array_equal(a, b)
        resets += int(np.sum(results[0][2] | results[0][3]))
    assert resets > 200
    assert envs[0].unwrapped._rng_addresses.any()
    assert not python_path._rng_addresses.any()
    states = [[g.random() for g in env.unwrapped.sub_np_random] for env in envs]
    assert states[0] == states[1]
