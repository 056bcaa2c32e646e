"""Domain randomisation in the kernel (the ``randomize`` keyword): zero widths are the nominal
environment bit for bit, the batched environment reproduces the single one parameters included,
a randomized episode is the episode of the environment built with the drawn parameters, bad input
is named."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from vector_helpers import single_next_step

import releq_gym

IDS = list(releq_gym.env_ids())
PHYSICAL = {env_id: gym.make(env_id).unwrapped.physical_parameters for env_id in IDS}
M = {env_id: gym.make(env_id).unwrapped.system.m for env_id in IDS}
# short episodes and strong forces: truncations and terminations (autoresets) inside the run
KW = {"duration": 25 * 2 * math.pi / 64, "xi_limit": 1.0, "max_force": 3.0, "perturbation": 0.05}
N = 5
STEPS = 70


def _widths(env_id: str, w: float) -> dict[str, float]:
    return {name: w for name in PHYSICAL[env_id]}


def _actions(env_id: str, steps: int = STEPS, n: int = N) -> np.ndarray:
    rng = np.random.default_rng(3)
    return rng.uniform(-1.3, 1.3, size=(steps, n, M[env_id])).astype(np.float32)


@pytest.mark.parametrize("env_id", IDS)
def test_zero_widths_are_the_nominal_environment_bit_for_bit(env_id):
    actions = _actions(env_id)[:, 0]
    plain = gym.make(env_id, **KW)
    zero = gym.make(env_id, **KW, randomize=_widths(env_id, 0.0))
    assert zero.unwrapped.randomize == _widths(env_id, 0.0)
    o1, i1 = plain.reset(seed=4)
    o2, i2 = zero.reset(seed=4)
    np.testing.assert_array_equal(o1, o2)
    assert "parameters" not in i2
    for a in actions:
        o1, r1, te1, tr1, i1 = plain.step(a)
        o2, r2, te2, tr2, i2 = zero.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(i1["xi"], i2["xi"])
        assert r1 == r2 and te1 == te2 and tr1 == tr2
        if te1 or tr1:
            o1, _ = plain.reset()
            o2, _ = zero.reset()
            np.testing.assert_array_equal(o1, o2)


@pytest.mark.parametrize("perturbation", [0.05, 0.0])
@pytest.mark.parametrize("env_id", IDS)
def test_batched_equals_single_with_randomized_parameters(env_id, perturbation):
    kw = {**KW, "perturbation": perturbation, "randomize": _widths(env_id, 0.2)}
    actions = _actions(env_id)
    first, single = single_next_step(env_id, 30, actions, kw)
    vec = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kw)
    obs, info = vec.reset(seed=30)
    for i in range(N):
        np.testing.assert_array_equal(obs[i], first[i][0])
        for name, value in first[i][1]["parameters"].items():
            np.testing.assert_array_equal(info["parameters"][name][i], value)
    seen: set[tuple[float, ...]] = set()
    resets = 0
    for k, a in enumerate(actions):
        obs, reward, terminated, truncated, info = vec.step(a)
        rows = vec.unwrapped.info_dicts()
        for i in range(N):
            o, r, te, tr, one = single[k][i]
            np.testing.assert_array_equal(obs[i], o)
            assert reward[i] == r and terminated[i] == te and truncated[i] == tr
            np.testing.assert_array_equal(info["xi"][i], one["xi"])
            assert rows[i]["parameters"] == one["parameters"]
            seen.add(tuple(np.hstack(list(one["parameters"].values())).tolist()))
        resets += int(terminated.sum() + truncated.sum())
    assert resets > N  # several episodes per sub-environment
    assert len(seen) > N  # each episode has parameters of its own


@pytest.mark.parametrize("env_id", IDS)
def test_a_randomized_episode_is_the_episode_of_the_drawn_parameters(env_id):
    """The kernel's per-lane system gives the same numbers, bit for bit, as an environment built
    with the drawn values (same initial state through reset options, same actions)."""
    options = {"initial_speed": (0.3, 0.3), "target_speed": (0.35, 0.35)}
    kw = {"max_force": 1.0}
    env = gym.make(env_id, **kw, randomize=_widths(env_id, 0.25))
    _, info = env.reset(seed=8, options=options)
    drawn = info["parameters"]
    assert set(drawn) == set(PHYSICAL[env_id])
    assert drawn != PHYSICAL[env_id]
    # the nominal system stays what the agents see
    nominal = gym.make(env_id, **kw)
    np.testing.assert_array_equal(env.unwrapped.system.inertia, nominal.unwrapped.system.inertia)
    twin = gym.make(env_id, **kw, **drawn)
    twin.reset(seed=8, options=options)
    for a in _actions(env_id, steps=60, n=1)[:, 0]:
        _, r1, _, _, i1 = env.step(a)
        _, r2, _, _, i2 = twin.step(a)
        np.testing.assert_array_equal(i1["xi"], i2["xi"])
        np.testing.assert_array_equal(i1["g"], i2["g"])
        assert r1 == r2 and i1["speed"] == i2["speed"]
    # and it is not the nominal episode
    nominal.reset(seed=8, options=options)
    for a in _actions(env_id, steps=60, n=1)[:, 0]:
        _, _, _, _, i3 = nominal.step(a)
    assert not np.array_equal(i1["xi"], i3["xi"])


def test_draws_are_seeded_and_follow_the_widths():
    env = gym.make("ReleqSatellite-v0", randomize={"inertia": 0.1})
    a = [env.reset(seed=s)[1]["parameters"]["inertia"] for s in (1, 2, 1)]
    assert a[0] == a[2] and a[0] != a[1]
    draws = np.array([env.reset()[1]["parameters"]["inertia"] for _ in range(200)])
    nominal = np.array([1.0, 2.0, 3.0])
    ratio = draws / nominal - 1.0
    assert np.abs(ratio).max() <= 0.1 and np.abs(ratio).max() > 0.09
    assert abs(ratio.mean()) < 0.02  # uniform on (-w, w)


def test_batched_info_keys_and_lazy_info():
    vec = gym.make_vec(
        "ReleqPlanarBody-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        randomize={"mass": 0.1, "arm": 0.2},
    )
    _, info = vec.reset(seed=0)
    assert set(info["parameters"]) == {"mass", "arm"}
    assert info["parameters"]["mass"].shape == (3,)
    assert info["_parameters"].all()
    _, _, _, _, info = vec.step(np.zeros((3, 2), dtype=np.float32))
    assert "parameters" in info and info["parameters"]["arm"].shape == (3,)
    state = vec.unwrapped.controller_state()
    np.testing.assert_array_equal(state["parameters"]["mass"], info["parameters"]["mass"])
    only = vec.unwrapped.info_dicts([1], keys=["speed", "parameters"])
    assert set(only[0]) == {"speed", "parameters"}
    assert only[0]["parameters"]["mass"] == info["parameters"]["mass"][1]


@pytest.mark.parametrize(
    ("randomize", "error", "match"),
    [
        ({"mass": 0.1, "density": 0.1}, ValueError, "randomize: 'density'.*known: arm, inertia"),
        ({"mass": 1.0}, ValueError, r"randomize\['mass'\] must be < 1"),
        ({"mass": -0.1}, ValueError, r"randomize\['mass'\] must be non-negative"),
        ({"mass": "big"}, TypeError, r"randomize\['mass'\]"),
        ("mass", TypeError, "randomize must be a mapping"),
    ],
)
def test_bad_randomize_is_named(randomize, error, match):
    with pytest.raises(error, match=match):
        gym.make("ReleqPlanarBody-v0", randomize=randomize)
    with pytest.raises(error, match=match):
        gym.make_vec(
            "ReleqPlanarBody-v0", num_envs=2, vectorization_mode="vector_entry_point",
            randomize=randomize,
        )  # fmt: skip


def test_an_invalid_draw_is_named_and_set_parameters_excludes_randomize():
    env = gym.make("ReleqSatellite-v0", randomize={"inertia": 0.1})
    randomizer = env.unwrapped._randomizer
    # an axisymmetric satellite has no symmetric product: Assumption 2 fails for that draw
    with pytest.raises(ValueError, match=r"randomize: the drawn parameters .*1\.0, 1\.0, 1\.0"):
        randomizer.model_row({"inertia": (1.0, 1.0, 1.0)})
    with pytest.raises(ValueError, match="set_parameters: this environment draws"):
        env.unwrapped.set_parameters(inertia=(1.0, 2.0, 3.5))


def test_generic_environment_without_physical_parameters_rejects_randomize():
    from releq_gym.envs import ReleqEnv
    from releq_gym.systems import satellite

    with pytest.raises(ValueError, match="not a physical parameter of ReleqEnv; known: none"):
        ReleqEnv(satellite((1.0, 2.0, 3.0)), randomize={"inertia": 0.1})
    env = ReleqEnv(satellite((1.0, 2.0, 3.0)), randomize={})
    assert env.randomize == {}
