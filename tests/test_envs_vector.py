"""The native vector environments: same numbers as the single env and SyncVectorEnv, autoreset,
reset_mask, seeding, bad input."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from vector_helpers import single_next_step

import releq_gym

IDS = list(releq_gym.env_ids())

#: inputs m and dimension n of each id's system (the tests take their shapes from the system)
M = {env_id: gym.make(env_id).unwrapped.system.m for env_id in IDS}
DIM = {env_id: gym.make(env_id).unwrapped.system.n for env_id in IDS}
# short episodes, a low divergence bound and strong forces: both truncations and terminations
KW = {"duration": 25 * 2 * math.pi / 64, "xi_limit": 1.0, "max_force": 3.0, "perturbation": 0.05}
N = 6
STEPS = 120


def _actions(seed: int, steps: int = STEPS, n: int = N, m: int = 2) -> np.ndarray:
    a = np.random.default_rng(seed).uniform(-1.3, 1.3, size=(steps, n, m))
    return a.astype(np.float32)


def _single_next_step(env_id, seed, actions, kw):
    """Single environments driven with NEXT_STEP autoreset semantics, one per sub-environment."""
    first, records = single_next_step(env_id, seed, actions, kw)
    return np.array([obs for obs, _ in first]), records


@pytest.mark.parametrize("perturbation", [0.05, 0.0])  # 0: the compiled autoreset path
@pytest.mark.parametrize("env_id", IDS)
def test_vector_equals_single_and_sync_across_autoresets(env_id, perturbation):
    kw = {**KW, "perturbation": perturbation}
    actions = _actions(1, m=M[env_id])
    obs0, single = _single_next_step(env_id, 100, actions, kw)
    vec = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec(env_id, num_envs=N, vectorization_mode="sync", **kw)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    vo, vinfo = vec.reset(seed=100)
    so, sinfo = sync.reset(seed=100)
    np.testing.assert_array_equal(vo, obs0)
    np.testing.assert_array_equal(so, obs0)
    n_term = n_trunc = 0
    for k, a in enumerate(actions):
        vo, vr, vte, vtr, vinfo = vec.step(a)
        so, sr, ste, strn, sinfo = sync.step(a)
        for i in range(N):
            o, r, te, tr, info = single[k][i]
            np.testing.assert_array_equal(vo[i], o)  # float32 rounding of the same float64 numbers
            np.testing.assert_array_equal(so[i], o)
            assert abs(vr[i] - r) <= 1e-12 and abs(sr[i] - r) <= 1e-12
            assert vte[i] == te == ste[i] and vtr[i] == tr == strn[i]
            for key in ("g", "xi", "g_ref"):
                np.testing.assert_allclose(vinfo[key][i], info[key], rtol=0, atol=1e-12)
                np.testing.assert_allclose(sinfo[key][i], info[key], rtol=0, atol=1e-12)
            for key in ("t", "speed", "target_speed", "cost_speed", "cost_pose", "diverged"):
                assert vinfo[key][i] == info[key] or abs(vinfo[key][i] - info[key]) <= 1e-12
        n_term += int(vte.sum())
        n_trunc += int(vtr.sum())
        assert vinfo["_g"].all()
    assert n_term > 0 and n_trunc > 0, (n_term, n_trunc)  # both kinds of episode end were exercised


@pytest.mark.parametrize("env_id", IDS)
def test_observations_in_space_and_batched_info(env_id):
    vec = gym.make_vec(env_id, num_envs=16, vectorization_mode="vector_entry_point", **KW)
    obs, info = vec.reset(seed=0)
    space = vec.single_observation_space
    n, m = DIM[env_id], M[env_id]
    k = vec.unwrapped.system.group.matrix_dim
    assert vec.observation_space.shape == (16, 2 * n + 2) and vec.action_space.shape == (16, m)
    for _ in range(200):
        obs, rew, te, tr, info = vec.step(vec.action_space.sample())
        assert obs.dtype == np.float32 and rew.dtype == np.float64
        assert te.dtype == np.bool_ and tr.dtype == np.bool_
        assert all(space.contains(o) for o in obs)
        assert info["g"].shape == (16, k, k) and info["force"].shape == (16, m)


@pytest.mark.parametrize("env_id", IDS)
def test_reset_mask(env_id):
    vec = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point", **KW)
    sync = gym.make_vec(env_id, num_envs=4, vectorization_mode="sync", **KW)
    vec.reset(seed=7)
    sync.reset(seed=7)
    a = _actions(3, steps=5, n=4, m=M[env_id])
    for x in a[:3]:
        vec.step(x)
        sync.step(x)
    mask = np.array([True, False, True, False])
    vo, vinfo = vec.reset(options={"reset_mask": mask})
    so, sinfo = sync.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(vo, so)
    np.testing.assert_array_equal(vinfo["_xi"], mask)
    for i in np.flatnonzero(mask):
        np.testing.assert_array_equal(vinfo["xi"][i], sinfo["xi"][i])
        assert vinfo["t"][i] == 0.0
    assert vinfo["t"][1] == 3 * vec.unwrapped.dt  # untouched
    for x in a[3:]:
        vo, vr, *_ = vec.step(x)
        so, sr, *_ = sync.step(x)
        np.testing.assert_array_equal(vo, so)
        np.testing.assert_allclose(vr, sr, rtol=0, atol=1e-12)
    # seeded partial reset reproduces seed + i for the masked sub-environments
    vo, _ = vec.reset(seed=11, options={"reset_mask": mask})
    single = gym.make(env_id, **KW)
    np.testing.assert_array_equal(vo[2], single.reset(seed=13)[0])
    with pytest.raises(ValueError, match="at least one"):
        vec.reset(options={"reset_mask": np.zeros(4, bool)})
    with pytest.raises(ValueError, match="shape"):
        vec.reset(options={"reset_mask": np.ones(3, bool)})
    with pytest.raises(TypeError):
        vec.reset(options={"reset_mask": [True] * 4})


def test_seeding_like_sync_vector_env():
    vec = gym.make_vec("ReleqSatellite-v0", num_envs=3, vectorization_mode="vector_entry_point")
    obs, info = vec.reset(seed=5)
    for i in range(3):
        single = gym.make("ReleqSatellite-v0")
        o, inf = single.reset(seed=5 + i)
        np.testing.assert_array_equal(obs[i], o)
    obs2, _ = vec.reset(seed=[5, 6, 7])
    np.testing.assert_array_equal(obs, obs2)
    obs3, _ = vec.reset()  # continues each generator: different draws
    assert not np.array_equal(obs3, obs)
    with pytest.raises(ValueError, match="num_envs"):
        vec.reset(seed=[1, 2])


def test_vector_bad_input_and_pickle():
    vec = gym.make_vec("ReleqPlanarBody-v0", num_envs=3, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    a = np.zeros((3, 2), np.float32)
    a[1, 0] = np.nan
    before = vec.unwrapped.controller_state()["g"]
    with pytest.raises(ValueError, match="finite"):
        vec.step(a)
    np.testing.assert_array_equal(vec.unwrapped.controller_state()["g"], before)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec("ReleqPlanarBody-v0", num_envs=0, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="render"):
        gym.make_vec("ReleqPlanarBody-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     render_mode="rgb_array")  # fmt: skip
    clone = pickle.loads(pickle.dumps(vec))
    x = np.full((3, 2), 0.3, np.float32)
    np.testing.assert_array_equal(vec.step(x)[0], clone.step(x)[0])


def test_pickled_copy_draws_from_its_own_generators():
    """The compiled autoresets draw through the generators' state addresses: a pickled copy reads
    its own generators' (not the original's, which it must never advance), and the two run the
    same episodes through many autoresets."""
    vec = gym.make_vec(
        "ReleqSatellite-v0", num_envs=16, vectorization_mode="vector_entry_point",
        max_episode_steps=9,
    )  # fmt: skip
    vec.reset(seed=4)
    clone = pickle.loads(pickle.dumps(vec))
    native, copy = vec.unwrapped, clone.unwrapped
    assert copy._function == native._function != 0
    originals = set(native._rng_addresses.tolist())
    assert originals.isdisjoint(copy._rng_addresses.tolist())
    rng = np.random.default_rng(0)
    for _ in range(40):  # four autoresets of every sub-environment
        x = rng.uniform(-1, 1, (16, 2)).astype(np.float32)
        for a, b in zip(vec.step(x)[:4], clone.step(x)[:4], strict=True):
            np.testing.assert_array_equal(a, b)
    assert [g.random() for g in native.sub_np_random] == [g.random() for g in copy.sub_np_random]


def test_vector_time_limit_from_make_vec():
    """make_vec passes max_episode_steps to the constructor; truncation happens at that step."""
    vec = gym.make_vec(
        "ReleqSatellite-v0", num_envs=2, vectorization_mode="vector_entry_point",
        max_episode_steps=5, max_force=1e-9,
    )  # fmt: skip
    assert vec.unwrapped.max_episode_steps == 5
    vec.reset(seed=0)
    zero = np.zeros((2, 2), np.float32)
    flags = [vec.step(zero)[3].tolist() for _ in range(6)]
    assert flags == [[False, False]] * 4 + [[True, True], [False, False]]  # then NEXT_STEP reset
    default = gym.make_vec("ReleqSatellite-v0", num_envs=2, vectorization_mode="vector_entry_point")
    single = gym.make("ReleqSatellite-v0")
    assert default.unwrapped.max_episode_steps == 2048 == single.spec.max_episode_steps


@pytest.mark.parametrize("perturbation", [0.05, 0.0])  # 0: the compiled autoreset path
@pytest.mark.parametrize("env_id", IDS)
def test_returned_observations_are_never_written_again(env_id, perturbation):
    """Each step returns a fresh array (no copy of a buffer the next step overwrites): every
    array returned by ``reset`` or ``step`` keeps its values through later steps, autoresets
    and partial resets, and the values are those a copy would have held."""
    kw = {**KW, "perturbation": perturbation}
    envs = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kw)
    actions = _actions(3, steps=60, m=M[env_id])
    obs, _ = envs.reset(seed=11)
    held = [(obs, obs.copy())]
    ended = 0
    for t, a in enumerate(actions):
        if t == 30:  # a partial reset in the middle
            mask = np.zeros(N, dtype=np.bool_)
            mask[1] = True
            obs, _ = envs.reset(options={"reset_mask": mask})
        else:
            obs, _, terminated, truncated, _ = envs.step(a)
            ended += int(np.count_nonzero(terminated | truncated))
        assert all(obs is not h for h, _ in held)
        held.append((obs, obs.copy()))
    assert ended > 3  # autoresets inside the run
    for h, copy in held:
        np.testing.assert_array_equal(h, copy)
    envs.close()
