"""The batched kernel's blocks and threads: a sub-environment's numbers do not depend on its lane,
its block, the batch size or the thread count; when threads are used; the ``info`` modes."""

from __future__ import annotations

import math
import os

import gymnasium as gym
import numpy as np
import pytest
from vector_helpers import next_step_records

import releq_gym
from releq_gym.envs import threads
from releq_gym.envs.info import LazyInfo
from releq_gym.mechanics.kernels import BLOCK

IDS = list(releq_gym.env_ids())
# short episodes and strong forces: truncations and terminations (autoresets) inside the run
KW = {"duration": 25 * 2 * math.pi / 64, "xi_limit": 1.0, "max_force": 3.0, "perturbation": 0.05}
N = 2 * threads.PARALLEL_MIN_ROWS + BLOCK + 3  # above the threshold of two threads; a partial block
STEPS = 40
LANES = [0, 1, BLOCK - 1, BLOCK, 2 * BLOCK + 5, N - 1]  # first, inner, last lanes of blocks


def _vec(env_id: str, num_envs: int = N, **kw):
    return gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **{**KW, **kw}
    )


def _actions(env_id: str, n: int = N) -> np.ndarray:
    m = gym.make(env_id).unwrapped.system.m
    return np.random.default_rng(7).uniform(-1.3, 1.3, size=(STEPS, n, m)).astype(np.float32)


def _run(env, actions):
    obs, _ = env.reset(seed=50)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        out += [obs, reward, terminated, truncated]
        out.append(env.unwrapped.controller_state()["xi"])
    return out


def _spied(env, calls):
    """``env`` with its steps forced through the threads, each parallel call recorded."""
    native = env.unwrapped
    native.thread_policy = threads.AdaptiveThreads(adaptive=False)
    config = native._config
    kernel = config.vector_step_parallel

    def spy(*args):
        calls.append(args[-1])
        return kernel(*args)

    config.vector_step_parallel = spy
    return env


@pytest.mark.parametrize("perturbation", [KW["perturbation"], 0.0])
@pytest.mark.parametrize("env_id", IDS)
def test_threads_and_batch_size_change_no_bit(env_id, perturbation):
    """With a perturbed reset the autoresets are drawn in Python; without, in the compiled step
    (each thread resetting the rows of its chunk)."""
    if threads.max_threads() < 2:
        pytest.skip("one thread in numba's pool")
    actions = _actions(env_id)
    kw = {"perturbation": perturbation}
    one = _run(_vec(env_id, num_threads=1, **kw), actions)
    calls: list[int] = []
    env = _spied(_vec(env_id, num_threads=2, **kw), calls)
    two = _run(env, actions)
    assert (env.unwrapped._function != 0) == (perturbation == 0.0)  # the compiled autoreset
    assert len(calls) == STEPS and set(calls) == {2}  # every step went through the threads
    ended = sum(int(np.count_nonzero(t | u)) for t, u in zip(one[3::5], one[4::5], strict=True))
    assert ended > 10  # autoresets inside the run
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b)
    # a smaller batch: the same sub-environments in other lanes of other blocks
    small = _run(_vec(env_id, num_envs=BLOCK + 7, num_threads=1, **kw), actions[:, : BLOCK + 7])
    for a, b in zip(one, small, strict=True):
        np.testing.assert_array_equal(a[: BLOCK + 7], b)
    # the adaptive policy (the default) switches modes freely: still the same numbers
    adaptive = _vec(env_id, num_threads=2, **kw)
    policy = adaptive.unwrapped.thread_policy
    policy.FIRST_RETRY = policy.retry = 3
    np.testing.assert_array_equal(_run(adaptive, actions)[-1], one[-1])
    assert min(policy.counts) > 0


def _clocked_modes(cost: dict[str, float]):
    """A serial and a parallel step that advance a fake clock by ``cost[mode]``, and the clock."""
    now = [0.0]

    def serial(*_):
        now[0] += cost["serial"]
        return -1

    def parallel(*_):
        now[0] += cost["parallel"]
        return -1

    return serial, parallel, lambda: now[0]


def test_adaptive_policy_follows_the_faster_mode():
    """With a clock the two modes advance by fixed amounts: the policy settles on the faster one,
    re-tries the slower one ever less often, and follows a change of which is faster."""
    cost = {"serial": 1.0, "parallel": 3.0}
    serial, parallel, clock = _clocked_modes(cost)
    rows = 2 * threads.PARALLEL_MIN_ROWS
    policy = threads.AdaptiveThreads(clock=clock)
    for _ in range(2000):
        assert policy.run(serial, parallel, (), rows, 2) == -1
    assert policy.preferred == 0 and policy.counts[1] < 30  # 64, 128, ... between re-tries
    cost.update(serial=5.0)  # the machine changed: now the threads pay
    before = list(policy.counts)
    for _ in range(3000):
        policy.run(serial, parallel, (), rows, 2)
    assert policy.preferred == 1
    assert policy.counts[1] - before[1] > 2500
    fresh = threads.AdaptiveThreads(clock=clock)
    assert fresh.run(serial, parallel, (), threads.PARALLEL_MIN_ROWS, 2) == -1  # too few rows
    assert fresh.counts == [0, 0]


def test_a_retried_mode_is_judged_on_its_fresh_times():
    """A mode that lost for a long time and then became the faster one wins its next trial: its
    old times are dropped at the trial's start (else they would outvote the trial for several
    re-tries, each waiting twice as long)."""
    cost = {"serial": 1.0, "parallel": 3.0}
    serial, parallel, clock = _clocked_modes(cost)
    rows = 2 * threads.PARALLEL_MIN_ROWS
    policy = threads.AdaptiveThreads(clock=clock)
    for _ in range(1000):
        policy.run(serial, parallel, (), rows, 2)
    assert policy.preferred == 0 and policy.retry >= 4 * policy.FIRST_RETRY
    assert len(policy.times[1]) == policy.TRIAL  # the last trial's times only
    cost.update(parallel=0.5)
    for _ in range(policy.countdown + policy.TRIAL):  # to the end of the next trial
        policy.run(serial, parallel, (), rows, 2)
    assert policy.preferred == 1 and policy.retry == policy.FIRST_RETRY


@pytest.mark.parametrize("perturbation", [0.05, 0.0])  # 0: the compiled autoreset path
@pytest.mark.parametrize("env_id", IDS)
def test_every_lane_of_a_block_equals_the_single_environment(env_id, perturbation):
    actions = _actions(env_id)
    kw = {**KW, "perturbation": perturbation}
    vec = gym.make_vec(
        env_id, num_envs=N, vectorization_mode="vector_entry_point",
        num_threads=threads.max_threads(), **kw,
    )  # fmt: skip
    vobs, _ = vec.reset(seed=50)
    first, records = next_step_records({i: gym.make(env_id, **kw) for i in LANES}, 50, actions)
    ends = 0
    for i in LANES:
        np.testing.assert_array_equal(vobs[i], first[i][0])
    for a, step in zip(actions, records, strict=True):
        vobs, vrew, vterm, vtrunc, _ = vec.step(a)
        for i in LANES:
            o, r, te, tr, _ = step[i]
            np.testing.assert_array_equal(vobs[i], o)
            assert (vrew[i], vterm[i], vtrunc[i]) == (r, te, tr)
        ends += int(vterm.sum() + vtrunc.sum())
    assert ends > BLOCK  # autoresets of rows in several blocks at once


@pytest.mark.parametrize("env_id", IDS)
def test_every_lane_of_the_full_info_equals_the_single_environment(env_id):
    """``info="full"``: the step stores the output columns too (on SE(3) as transposes of 8
    lanes, element by element in a partial group): every ``info`` entry of every lane equals the
    single environment's."""
    n = 2 * BLOCK + 3
    lanes = [0, 7, 8, BLOCK - 1, BLOCK, 2 * BLOCK + 1, n - 1]
    actions = _actions(env_id, n)
    vec = _vec(env_id, num_envs=n, num_threads=1, info="full")
    vec.reset(seed=50)
    _, records = next_step_records({i: gym.make(env_id, **KW) for i in lanes}, 50, actions)
    for a, step in zip(actions, records, strict=True):
        _, _, _, _, vinfo = vec.step(a)
        for i in lanes:
            info = step[i][4]
            assert set(info) <= set(vinfo)
            for key, value in info.items():
                np.testing.assert_array_equal(np.asarray(vinfo[key])[i], value, err_msg=key)


@pytest.mark.parametrize("outputs", [False, True])
@pytest.mark.parametrize("env_id", IDS)
def test_the_step_leaves_inactive_rows_as_they_were(env_id, outputs):
    """The compiled step writes the active rows only, wherever the inactive ones fall (on SE(3) a
    group of 8 with inactive rows is stored as transposes and those rows put back), and each
    active row gets the numbers of a step with every row active."""
    n = 3 * BLOCK + 5
    vec = _vec(env_id, num_envs=n, num_threads=1)
    vec.reset(seed=3)
    for a in _actions(env_id, n)[:5]:
        vec.step(a)  # away from the reset
    native = vec.unwrapped
    config = native._config
    rng = np.random.default_rng(0)
    action = rng.uniform(-1.3, 1.3, size=native._next_actions.shape)
    some = rng.random(n) > 0.25
    some[:8], some[8:16], some[16:24] = True, False, True  # full, empty and mixed groups
    some[19] = some[n - 2] = False
    results = {}
    for name, active in (("some", some), ("all", np.ones(n, dtype=np.bool_))):
        state, obs = native._state.copy(), native._obs.copy()
        out = np.full((3, n), 7.0)
        args = config.step_args(state, action, obs, active, native._model, out, outputs)
        assert config.task_step_serial(*args) == -1
        results[name] = state, obs, out
    (state, obs, out), (state_all, obs_all, out_all) = results["some"], results["all"]
    assert (~some).sum() >= 10 and some.sum() >= 60
    np.testing.assert_array_equal(state[~some], native._state[~some])
    np.testing.assert_array_equal(obs[~some], native._obs[~some])
    np.testing.assert_array_equal(out[:, ~some], 7.0)
    np.testing.assert_array_equal(state[some], state_all[some])
    np.testing.assert_array_equal(obs[some], obs_all[some])
    np.testing.assert_array_equal(out[:, some], out_all[:, some])
    assert not np.array_equal(state_all[~some], native._state[~some])  # the step moves them


def test_first_bad_action_is_the_first_active_row_with_a_non_finite_entry():
    from releq_gym.envs.task_kernels import first_bad_action

    rng = np.random.default_rng(1)
    for m in (2, 5):
        for _ in range(50):
            action = rng.uniform(-1, 1, size=(int(rng.integers(1, 70)), m))
            active = rng.random(action.shape[0]) > 0.3
            for _ in range(int(rng.integers(0, 4))):
                r, c = rng.integers(action.shape[0]), rng.integers(m)
                action[r, c] = rng.choice([np.nan, np.inf, -np.inf])
            bad = ~np.isfinite(action).all(axis=1) & active
            expected = int(np.flatnonzero(bad)[0]) if bad.any() else -1
            assert first_bad_action(action, active) == expected
            assert first_bad_action(np.asfortranarray(action), active) == expected


def test_serial_when_another_thread_is_inside_or_after_fork(monkeypatch):
    env_id = IDS[0]
    calls: list[int] = []
    vec = _spied(_vec(env_id, num_threads=2), calls)
    vec.reset(seed=0)
    actions = _actions(env_id)
    if threads.max_threads() >= 2:
        vec.step(actions[0])
        assert calls == [2]
    with threads._LOCK:  # another thread is in a parallel step: this one runs serially
        vec.step(actions[1])
    monkeypatch.setattr(threads, "_POOL_PID", [os.getpid() + 1])  # a forked child
    vec.step(actions[2])
    assert len(calls) == (1 if threads.max_threads() >= 2 else 0)


def test_thread_count_validation(monkeypatch):
    top = threads.max_threads()
    monkeypatch.delenv(threads.ENV_VAR, raising=False)
    assert threads.resolve_threads() == top
    assert threads.resolve_threads(1) == 1
    for bad in (0, -1, top + 1):
        with pytest.raises(ValueError, match="num_threads"):
            threads.resolve_threads(bad)
    for bad in (2.5, "2", True):
        with pytest.raises((TypeError, ValueError), match="num_threads"):
            threads.resolve_threads(bad)
    monkeypatch.setenv(threads.ENV_VAR, "1")
    assert threads.resolve_threads() == 1
    assert _vec(IDS[0], num_envs=2).unwrapped.num_threads == 1
    for bad in ("abc", "0", str(top + 1)):
        monkeypatch.setenv(threads.ENV_VAR, bad)
        with pytest.raises(ValueError, match=threads.ENV_VAR):
            threads.resolve_threads()
    with pytest.raises(ValueError, match="num_threads"):
        _vec(IDS[0], num_envs=2, num_threads=0)


@pytest.mark.parametrize("env_id", IDS)
def test_info_modes(env_id):
    actions = _actions(env_id, 5)
    lazy, full, none = (_vec(env_id, num_envs=5, info=mode) for mode in ("lazy", "full", "none"))
    with pytest.raises(ValueError, match="info"):
        _vec(env_id, num_envs=5, info="some")
    _, li = lazy.reset(seed=3)
    _, fi = full.reset(seed=3)
    assert none.reset(seed=3)[1] == {}
    assert isinstance(li, LazyInfo) and not li.built and isinstance(fi, dict)
    assert set(li) == set(fi) and "speed" in li and "_speed" in li and not li.built
    for key in fi:
        np.testing.assert_array_equal(li[key], fi[key])
    for step, a in enumerate(actions[:6]):
        *_, li = lazy.step(a)
        *_, fi = full.step(a)
        assert none.step(a)[-1] == {}
        li["episode"] = "set by a wrapper"  # before any read: kept, nothing built
        assert not li.built and li["episode"] == "set by a wrapper"
        if step % 2:
            copied = dict(li)  # read now, kept past the next step
            assert li.built and copied["episode"] == "set by a wrapper"
            for key in fi:
                np.testing.assert_array_equal(copied[key], fi[key])
        else:
            kept = li
    lazy.step(actions[6])
    with pytest.raises(RuntimeError, match="earlier step"):
        kept["speed"]
    assert "expired" in repr(kept)
    for key in fi:  # a copy taken before the next step stays what it was
        np.testing.assert_array_equal(copied[key], fi[key])


@pytest.mark.parametrize("env_id", IDS)
def test_the_task_kernels_step_over_threads_as_on_one(env_id):
    """The task kernels' own entry point (``task_step``, ``task_step_se3``) run over two threads
    gives the rows, observations and outputs of one thread, bit for bit."""
    if threads.max_threads() < 2:
        pytest.skip("one thread in numba's pool")
    from releq_gym.envs.task_kernels import task_step
    from releq_gym.envs.task_kernels_se3 import task_step_se3
    from releq_gym.mechanics.kernels import SE3_CODE

    vec = _vec(env_id, num_threads=1)
    vec.reset(seed=4)
    for a in _actions(env_id)[:3]:
        vec.step(a)
    native = vec.unwrapped
    c = native._config
    step = task_step_se3 if c.code == SE3_CODE else task_step
    action = np.random.default_rng(2).uniform(-1.3, 1.3, size=native._next_actions.shape)
    active = np.random.default_rng(3).random(N) > 0.1
    runs = []
    for count in (1, 2):
        state, obs, out = native._state.copy(), native._obs.copy(), np.zeros((3, N))
        bad = step(c.code, c.I, c.Iinv, c.params, state, action, obs, active, threads=count,
                   model=native._model, out=out)  # fmt: skip
        assert bad == -1
        runs.append((state, obs, out))
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(runs[0][0], native._state)  # the step moved the rows
