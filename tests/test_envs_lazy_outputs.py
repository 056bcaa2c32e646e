"""The vector environment's output columns computed on demand (``info="lazy"``/``"none"``).

A step that nobody reads the ``info`` of leaves the output columns of the state (force, pose
error, speed, costs, reward, flags) to ``TaskConfig.refresh_outputs``, which computes them on the
first read from the state and the last actions. Every value read must be the one the step (or the
reset, for a row at step 0) would have stored: bit for bit what ``info="full"`` gives.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import releq_gym

IDS = list(releq_gym.env_ids())
N = 67  # a full block and a partial one


def _pair(env_id: str, **kw):
    make = dict(num_envs=N, vectorization_mode="vector_entry_point", **kw)
    return gym.make_vec(env_id, info="full", **make), gym.make_vec(env_id, info="lazy", **make)


def _same(full: dict, lazy, where: str) -> None:
    lazy = dict(lazy)
    assert list(lazy) == list(full), where
    for key, value in full.items():
        if key == "parameters":
            for name, array in value.items():
                np.testing.assert_array_equal(lazy[key][name], array, err_msg=f"{where} {key}")
            continue
        a, b = np.asarray(value), np.asarray(lazy[key])
        assert a.dtype == b.dtype and a.shape == b.shape, f"{where} {key}"
        assert np.array_equal(a, b, equal_nan=True), f"{where} {key}"


@pytest.mark.parametrize("randomize", [None, {"inertia": 0.1}], ids=["nominal", "randomized"])
@pytest.mark.parametrize("env_id", IDS)
def test_lazy_outputs_equal_the_stored_ones(env_id, randomize):
    """Reads after 0, 1 and 2 unread steps, across autoresets (large actions: divergence) and a
    partial reset, of the step info, ``controller_state`` and ``info_dicts``."""
    kw = {} if randomize is None else {"randomize": randomize}
    full, lazy = _pair(env_id, max_episode_steps=25, **kw)
    _same(full.reset(seed=5)[1], lazy.reset(seed=5)[1], "reset")
    rng = np.random.default_rng(1)
    refreshed = 0
    for k in range(120):
        action = rng.uniform(-3.0, 3.0, full.action_space.shape).astype(np.float32)
        a, b = full.step(action), lazy.step(action)
        for x, y in zip(a[:4], b[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        if k % 4 == 3:  # the two steps before were not read: the columns are stale
            refreshed += lazy.unwrapped._outputs_stale
            _same(a[4], b[4], f"step {k}")
        if k % 8 == 5:
            np.testing.assert_equal(
                lazy.unwrapped.info_dicts([0, 3, N - 1]), full.unwrapped.info_dicts([0, 3, N - 1])
            )
            _same(full.unwrapped.controller_state(), lazy.unwrapped.controller_state(), "state")
        if k == 60:
            mask = np.zeros(N, dtype=bool)
            mask[::4] = True
            _same(
                full.reset(options={"reset_mask": mask})[1],
                lazy.reset(options={"reset_mask": mask})[1],
                "partial reset",
            )
    assert refreshed > 20  # the lazy path was taken


@pytest.mark.parametrize("env_id", IDS)
def test_unread_steps_leave_the_output_columns(env_id):
    """Unread steps do not write the output columns; the first read computes them."""
    env = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", info="none")
    native = env.unwrapped
    env.reset(seed=0)
    lay = native._layout
    cols = slice(lay.col_reward, lay.col_penalty + 1)
    env.step(np.full(env.action_space.shape, 0.5, dtype=np.float32))
    before = native._state[:, cols].copy()
    env.step(np.full(env.action_space.shape, -0.5, dtype=np.float32))
    assert native._outputs_stale
    np.testing.assert_array_equal(native._state[:, cols], before)
    state = native.controller_state()
    assert not native._outputs_stale
    assert not np.array_equal(native._state[:, cols], before)
    force = native.config.max_force * -0.5
    np.testing.assert_array_equal(state["force"], np.full((N, lay.m), force))


@pytest.mark.parametrize("env_id", IDS)
def test_rejected_action_keeps_the_outputs_of_the_last_step(env_id):
    """A step rejected for a non-finite action changes nothing, the later read included (the
    outputs are computed from the last accepted actions)."""
    full, lazy = _pair(env_id)
    full.reset(seed=2)
    lazy.reset(seed=2)
    action = np.full(full.action_space.shape, 0.25, dtype=np.float32)
    full.step(action)
    lazy.step(action)
    bad = action.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="sub-environment 3"):
        lazy.step(bad)
    _same(full.unwrapped.controller_state(), lazy.unwrapped.controller_state(), "after the error")


@pytest.mark.parametrize("rows", [1, 63, 64, 67, 130, 1000])
def test_parallel_info_snapshot_equals_the_serial_one(rows):
    """The full ``info``'s copy taken by the threads that stepped the rows (each its own chunk of
    blocks) is the serial copy, bit for bit, for any batch size (chunks of zero rows included)."""
    from releq_gym.envs import info
    from releq_gym.envs.layout import LAYOUT_3

    how = info._batched_of(LAYOUT_3)
    rng = np.random.default_rng(rows)
    state = rng.normal(size=(rows, LAYOUT_3.state_width))
    state[::3, LAYOUT_3.col_diverged] = 0.0
    serial = info._snapshot(state, how.bool_cols, how.time_cols, 0.1)
    for threads in (2, 3):
        parallel = info._snapshot_parallel(state, how.bool_cols, how.time_cols, 0.1, threads)
        for a, b in zip(serial, parallel, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
    assert rows < 3 or (serial[1].any() and not serial[1].all())  # both flags occur
