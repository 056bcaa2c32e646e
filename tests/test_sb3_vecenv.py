"""releq_gym.sb3: the SB3 VecEnv over Gymnasium 1.x vector environments.

The reference is SB3's own path, ``DummyVecEnv`` over ``Monitor(gym.make(env_id))``: for the same
seeds and actions the adapter must give the same observations, rewards, dones, terminal
observations, ``TimeLimit.truncated`` flags and episode statistics.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import releq_gym

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import (  # noqa: E402
    DummyVecEnv,
    SubprocVecEnv,
    VecMonitor,
    VecNormalize,
)

from releq_gym.sb3 import VecEnvAdapter, make_vec_env, split_vector_info  # noqa: E402

OUR_IDS = releq_gym.env_ids()
SHORT = {"max_episode_steps": 40}  # several episodes per test, for both paths


def _random_actions(space: gym.Space, n_envs: int, steps: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    if isinstance(space, gym.spaces.Discrete):
        return [rng.integers(0, space.n, n_envs) for _ in range(steps)]
    # a few out-of-range actions: both paths clip them the same way
    return [
        rng.uniform(1.2 * space.low, 1.2 * space.high, (n_envs, *space.shape)).astype(space.dtype)
        for _ in range(steps)
    ]


def _dummy(env_id: str, n_envs: int, seed: int, **kwargs) -> DummyVecEnv:
    reference = DummyVecEnv([lambda: Monitor(gym.make(env_id, **kwargs)) for _ in range(n_envs)])
    reference.seed(seed)
    return reference


def _compare(adapter, reference, steps: int, seed: int, exact: bool, info_keys=()) -> int:
    """Step both with the same actions, assert equality; return the number of finished episodes."""
    if exact:
        close = np.testing.assert_array_equal
    else:

        def close(actual, desired, err_msg=""):
            np.testing.assert_allclose(actual, desired, rtol=1e-6, atol=1e-6, err_msg=err_msg)

    close(adapter.reset(), reference.reset())
    episodes = 0
    for t, action in enumerate(
        _random_actions(adapter.action_space, adapter.num_envs, steps, seed)
    ):
        obs, rewards, dones, infos = adapter.step(action)
        ref_obs, ref_rewards, ref_dones, ref_infos = reference.step(action)
        assert obs.dtype == ref_obs.dtype and obs.shape == ref_obs.shape
        if isinstance(adapter, VecEnvAdapter):
            assert rewards.dtype == ref_rewards.dtype == np.float32  # as DummyVecEnv
        assert dones.dtype == ref_dones.dtype == np.bool_
        close(obs, ref_obs, err_msg=f"step {t}")
        # (SubprocVecEnv returns float64 rewards, DummyVecEnv float32)
        close(rewards.astype(np.float32), ref_rewards, err_msg=f"step {t}")
        np.testing.assert_array_equal(dones, ref_dones, err_msg=f"step {t}")
        assert len(infos) == adapter.num_envs
        for index, (info, ref_info) in enumerate(zip(infos, ref_infos, strict=True)):
            assert set(info) == set(ref_info), (t, index)
            assert info["TimeLimit.truncated"] == ref_info["TimeLimit.truncated"]
            for key in info_keys:
                np.testing.assert_allclose(info[key], ref_info[key], rtol=1e-9, atol=1e-12)
            if ref_dones[index]:
                episodes += 1
                close(info["terminal_observation"], ref_info["terminal_observation"])
                episode, ref_episode = info["episode"], ref_info["episode"]
                assert set(episode) == {"r", "l", "t"} == set(ref_episode)
                assert episode["l"] == ref_episode["l"]
                assert episode["r"] == pytest.approx(ref_episode["r"], abs=1e-6 if exact else 1e-5)
                assert episode["t"] >= 0.0
    return episodes


# ---------------------------------------------------------------------------- vs DummyVecEnv
@pytest.mark.parametrize("env_id", OUR_IDS)
def test_matches_dummy_vec_env_over_monitor(env_id):
    n_envs, seed = 3, 123
    adapter = make_vec_env(env_id, n_envs, seed=seed, **SHORT)
    assert isinstance(adapter, VecEnvAdapter)
    assert type(adapter.venv.unwrapped).__name__ != "SyncVectorEnv"  # the native batched env
    reference = _dummy(env_id, n_envs, seed, **SHORT)
    assert adapter.observation_space == reference.observation_space
    assert adapter.action_space == reference.action_space
    # 100 steps: every sub-env finishes two 40-step episodes (terminal obs, stats, reset in the
    # same step) and the comparison runs across the resets
    episodes = _compare(
        adapter, reference, 100, seed, exact=False, info_keys=("g", "xi", "t", "force")
    )
    assert episodes == 2 * n_envs


@pytest.mark.parametrize(
    "autoreset_mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED]
)
@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_generic_gymnasium_vector_envs_match_exactly(env_id, autoreset_mode):
    """Any 1.x vector env with partial resets (here SyncVectorEnv in all three autoreset modes)."""
    n_envs, seed = 4, 7
    kwargs = {"max_episode_steps": 37} if env_id == "Pendulum-v1" else {}
    venv = gym.make_vec(
        env_id,
        n_envs,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": autoreset_mode},
        **kwargs,
    )
    adapter = VecEnvAdapter(venv)
    adapter.seed(seed)
    episodes = _compare(adapter, _dummy(env_id, n_envs, seed, **kwargs), 200, seed, exact=True)
    assert episodes > n_envs  # terminations (CartPole) / truncations (Pendulum) happened


def test_vector_env_without_partial_reset_is_refused():
    """CartPoleVectorEnv ignores reset_mask and resets everything: caught, not silently wrong."""
    adapter = VecEnvAdapter(gym.make_vec("CartPole-v1", 8, vectorization_mode="vector_entry_point"))
    adapter.seed(0)
    adapter.reset()
    with pytest.raises(RuntimeError, match="reset_mask"):
        for _ in range(200):
            adapter.step(np.ones(8, dtype=np.int64))


# ---------------------------------------------------------------------------- reset_mask
@pytest.mark.parametrize("env_id", OUR_IDS)
def test_reset_mask_resets_only_the_masked_envs(env_id):
    n_envs = 4
    venv = gym.make_vec(env_id, n_envs, vectorization_mode="vector_entry_point")
    twin = gym.make_vec(env_id, n_envs, vectorization_mode="vector_entry_point")
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs0, _ = venv.reset(seed=5)
    twin.reset(seed=5)
    actions = _random_actions(venv.single_action_space, n_envs, 30, 0)
    for action in actions[:10]:
        obs, *_ = venv.step(action)
        twin.step(action)
    mask = np.array([False, True, False, True])
    reset_obs, reset_info = venv.reset(options={"reset_mask": mask})
    # the others keep their state, the masked ones start a new episode (t = 0)
    np.testing.assert_array_equal(np.asarray(reset_obs)[~mask], obs[~mask])
    assert np.all(np.asarray(reset_info["t"])[mask] == 0.0)
    for action in actions[10:]:
        obs, rewards, terminated, truncated, info = venv.step(action)
        twin_obs, twin_rewards, *_ = twin.step(action)
        np.testing.assert_array_equal(obs[~mask], twin_obs[~mask])
        np.testing.assert_array_equal(rewards[~mask], twin_rewards[~mask])
    np.testing.assert_allclose(info["t"][mask], 20 * venv.unwrapped.dt)
    np.testing.assert_allclose(info["t"][~mask], 30 * venv.unwrapped.dt)


@pytest.mark.parametrize("env_id", OUR_IDS)
def test_reset_mask_cancels_the_pending_next_step_autoreset(env_id):
    """After a masked reset of finished envs, the next step uses the action (no autoreset)."""
    n_envs = 2
    venv = gym.make_vec(
        env_id, n_envs, vectorization_mode="vector_entry_point", max_episode_steps=3
    )
    venv.reset(seed=1)
    action = np.full((n_envs, *venv.single_action_space.shape), 0.5, dtype=np.float32)
    for _ in range(3):
        _, _, terminated, truncated, _ = venv.step(action)
    assert truncated.all()
    venv.reset(options={"reset_mask": np.array([True, False])})
    _, rewards, terminated, truncated, info = venv.step(action)
    assert info["t"][0] == pytest.approx(venv.unwrapped.dt)  # a real step of env 0
    assert not truncated[0]
    np.testing.assert_allclose(info["force"][0], 0.5 * venv.unwrapped.max_force)
    assert info["t"][1] == 0.0 and rewards[1] == 0.0  # env 1 did its next-step autoreset


# ---------------------------------------------------------------------------- seeding, API
def test_seeding_like_dummy_vec_env():
    env_id = OUR_IDS[0]
    first = make_vec_env(env_id, 3, seed=42).reset()
    np.testing.assert_allclose(first, _dummy(env_id, 3, 42).reset(), rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(first, make_vec_env(env_id, 3, seed=42).reset())
    adapter = make_vec_env(env_id, 3, seed=42)
    assert adapter.seed(42) == [42, 43, 44]
    np.testing.assert_array_equal(adapter.reset(), first)
    # seeds are used once: the next reset continues the generators, as DummyVecEnv
    reference = _dummy(env_id, 3, 42)
    reference.reset()
    np.testing.assert_allclose(adapter.reset(), reference.reset(), rtol=1e-6, atol=1e-7)
    # seed=None still draws distinct random seeds
    assert not np.array_equal(make_vec_env(env_id, 3).reset(), make_vec_env(env_id, 3).reset())
    # options reach every sub-environment
    adapter.set_options({"target_speed": 0.3})
    np.testing.assert_allclose(adapter.reset()[:, 3], 0.3, rtol=1e-6)
    assert all(info["target_speed"] == pytest.approx(0.3) for info in adapter.reset_infos)
    adapter.set_options({"g": np.eye(3), "target_speed": 0.25})  # array values compare too
    adapter.reset()
    np.testing.assert_array_equal(adapter.reset_infos[2]["g"], np.eye(3))
    adapter.set_options([{"target_speed": 0.2}, {"target_speed": 0.3}, {"target_speed": 0.3}])
    with pytest.raises(ValueError, match="one options dict"):
        adapter.reset()


def test_attributes_methods_and_wrappers():
    env_id = OUR_IDS[1]
    adapter = make_vec_env(env_id, 2, seed=0)
    single = gym.make(env_id).unwrapped
    assert adapter.get_attr("render_mode") == [None, None]
    assert adapter.render_mode is None
    assert adapter.get_attr("dt") == [single.dt, single.dt]
    assert adapter.get_attr("max_force", indices=1) == [single.max_force]
    assert adapter.has_attr("system") and not adapter.has_attr("no_such_attribute")
    assert adapter.env_is_wrapped(Monitor) == [True, True]
    assert adapter.env_is_wrapped(gym.wrappers.RecordVideo) == [False, False]
    with pytest.raises(ValueError, match="indices=None"):
        adapter.set_attr("some_attribute", 1, indices=[0])
    adapter.set_attr("some_attribute", 1)
    assert adapter.get_attr("some_attribute") == [1, 1]
    assert adapter.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    # SB3's wrappers stack on it
    with pytest.warns(UserWarning, match="already wrapped with a `Monitor`"):
        VecMonitor(make_vec_env(env_id, 2, seed=0))  # SB3 sees the Monitor statistics
    wrapped = VecNormalize(make_vec_env(env_id, 2, seed=0, max_episode_steps=5))
    wrapped.reset()
    for _ in range(6):
        obs, rewards, dones, infos = wrapped.step(np.zeros((2, 2), dtype=np.float32))
    assert obs.shape == (2, 8)
    adapter.close()


def test_info_keys_and_split():
    adapter = make_vec_env(OUR_IDS[0], 2, seed=0, info_keys=("speed",), max_episode_steps=2)
    adapter.reset()
    _, _, _, infos = adapter.step(np.zeros((2, 2), dtype=np.float32))
    assert set(infos[0]) == {"speed", "TimeLimit.truncated"}
    _, _, dones, infos = adapter.step(np.zeros((2, 2), dtype=np.float32))
    assert dones.all() and {"terminal_observation", "episode"} <= set(infos[1])
    info = {
        "a": np.arange(3),
        "_a": np.array([True, False, True]),
        "b": {"c": np.ones(3), "_c": np.ones(3, bool)},
    }
    split = split_vector_info(info, 3)
    assert split[1] == {"b": {"c": 1.0}} and split[2]["a"] == 2


def test_render_rgb_array_tiles_the_frames():
    """The batched env does not render: make_vec_env falls back to rendering single envs."""
    adapter = make_vec_env(OUR_IDS[0], 2, seed=0, render_mode="rgb_array")
    assert adapter.render_mode == "rgb_array"
    np.testing.assert_allclose(
        adapter.reset(), make_vec_env(OUR_IDS[0], 2, seed=0).reset(), atol=1e-7
    )
    adapter.step(np.zeros((2, 2), dtype=np.float32))
    image = adapter.render()
    assert isinstance(image, np.ndarray) and image.ndim == 3 and image.shape[2] == 3
    assert len(adapter.get_images()) == 2
    adapter.close()


# ---------------------------------------------------------------------------- training, processes
def test_ppo_learns_on_it():
    import torch

    torch.set_num_threads(1)
    env = make_vec_env(OUR_IDS[0], 2, seed=0, max_episode_steps=128)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=128, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=2048)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) >= 8  # Monitor-style episode stats reached the logger
    assert model.ep_info_buffer[0]["l"] == 128


@pytest.mark.parametrize("env_id", OUR_IDS)
def test_subproc_vec_env_and_pickling(env_id):
    seed = 3
    # the single and the batched environment survive a pickle round trip mid-episode
    single = gym.make(env_id)
    single.reset(seed=seed)
    single.step(single.action_space.sample())
    clone = pickle.loads(pickle.dumps(single))
    action = np.full(single.action_space.shape, 0.3, dtype=np.float32)
    np.testing.assert_array_equal(single.step(action)[0], clone.step(action)[0])
    batched = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point")
    batched.reset(seed=seed)
    batched_clone = pickle.loads(pickle.dumps(batched))
    actions = np.full((2, *single.action_space.shape), 0.3, dtype=np.float32)
    np.testing.assert_array_equal(batched.step(actions)[0], batched_clone.step(actions)[0])
    # SB3's SubprocVecEnv, through SB3's make_vec_env (spawn: a fresh interpreter that has not
    # imported releq_gym, hence the "module:id" form, which imports it and registers the ids)
    subproc = sb3_make_vec_env(
        f"releq_gym:{env_id}",
        n_envs=1,  # one process: spawning costs seconds
        seed=seed,
        env_kwargs={**SHORT, "render_mode": None},  # SB3 defaults to rgb_array
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "spawn"},
    )
    try:
        episodes = _compare(subproc, _dummy(env_id, 1, seed, **SHORT), 45, seed, exact=True)
        assert episodes == 1
    finally:
        subproc.close()


# ---------------------------------------------------------------------------- optional dependency
def test_core_works_without_stable_baselines3():
    code = textwrap.dedent(
        """
        import sys
        sys.modules["stable_baselines3"] = None  # simulate absence: any import raises ImportError
        import gymnasium as gym
        import releq_gym
        for env_id in ("ReleqPlanarBody-v0", "ReleqSatellite-v0"):
            env = gym.make(env_id)
            env.reset(seed=0)
            env.step(env.action_space.sample())
            venv = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point")
            venv.reset(seed=0)
            venv.step(venv.action_space.sample())
        try:
            import releq_gym.sb3
        except ImportError as error:
            assert "releq_gym[train]" in str(error), error
        else:
            raise AssertionError("releq_gym.sb3 imported without stable_baselines3")
        print("ok")
        """
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith("ok")
    # and the core does not pull SB3 (nor torch) in by itself
    code = (
        "import sys, gymnasium as gym, releq_gym; gym.make('ReleqSatellite-v0');"
        "print('stable_baselines3' in sys.modules, 'torch' in sys.modules)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["False", "False"]


# ---------------------------------------------------------------------------- SB3's signature
def test_make_vec_env_takes_sb3_signature():
    """env_kwargs, vec_env_cls, wrapper_class, start_index, vec_env_kwargs as in SB3's."""
    env_id = OUR_IDS[0]
    kwargs = {"max_episode_steps": 7, "duration": 1.0}
    ours = make_vec_env(env_id, 2, 5, 0, None, None, kwargs)  # positional, as SB3's
    assert isinstance(ours, VecEnvAdapter) and ours.get_attr("max_episode_steps") == [7, 7]
    dummy = make_vec_env(env_id, 2, seed=5, env_kwargs=kwargs, vec_env_cls=DummyVecEnv)
    assert isinstance(dummy, DummyVecEnv)  # SB3's own path
    first = sb3_make_vec_env(env_id, 2, seed=5, env_kwargs=kwargs).reset()
    np.testing.assert_allclose(ours.reset(), first, rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(dummy.reset(), first)
    same = make_vec_env(env_id, 2, seed=5, env_kwargs=kwargs, vec_env_cls=VecEnvAdapter,
                        vec_env_kwargs={"info_keys": ("speed",)})  # fmt: skip
    same.reset()
    assert set(same.step(np.zeros((2, 2), np.float32))[3][0]) == {"speed", "TimeLimit.truncated"}
    wrapped = make_vec_env(env_id, 2, seed=5, env_kwargs=kwargs,
                           wrapper_class=gym.wrappers.ClipReward,
                           wrapper_kwargs={"min_reward": -1e-9, "max_reward": 0.0})  # fmt: skip
    assert type(wrapped.venv).__name__ == "SyncVectorEnv"
    wrapped.reset()
    _, rewards, _, _ = wrapped.step(np.ones((2, 2), np.float32))
    assert np.all(rewards >= -1e-9)
    shifted = make_vec_env(env_id, 2, seed=5, start_index=3, env_kwargs=kwargs)
    again = make_vec_env(env_id, 2, seed=5, env_kwargs=kwargs)
    np.testing.assert_array_equal(shifted.reset(), again.reset())  # start_index: action space


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"n_envs": "2"}, TypeError, "n_envs"),
        ({"n_envs": 0}, ValueError, "n_envs"),
        ({"seed": -1}, ValueError, "seed"),
        ({"seed": "1"}, TypeError, "seed"),
        ({"start_index": -2}, ValueError, "start_index"),
        ({"env_kwargs": "duration=1"}, TypeError, "env_kwargs"),
        ({"env_kwargs": {"duration": 1.0}, "duration": 2.0}, ValueError, "env_kwargs"),
        ({"vec_env_cls": dict}, TypeError, "vec_env_cls"),
        ({"vec_env_kwargs": {"start_method": "spawn"}}, ValueError, "vec_env_kwargs"),
        ({"monitor_dir": "/tmp/x"}, ValueError, "monitor_dir"),
        ({"monitor_kwargs": {"info_keywords": ("speed",)}}, ValueError, "monitor_kwargs"),
        ({"wrapper_kwargs": {"a": 1}}, ValueError, "wrapper_kwargs"),
        ({"wrapper_class": 3}, TypeError, "wrapper_class"),
        (
            {"wrapper_class": gym.wrappers.ClipReward, "vectorization_mode": "vector_entry_point"},
            ValueError,
            "wrapper_class",
        ),  # fmt: skip
    ],
)
def test_make_vec_env_bad_arguments_are_named(kwargs, error, match):
    kwargs = {"n_envs": 2, **kwargs}
    with pytest.raises(error, match=match):
        make_vec_env(OUR_IDS[0], **kwargs)
    with pytest.raises(TypeError, match="env_id"):
        make_vec_env(lambda: gym.make(OUR_IDS[0]))


@pytest.mark.parametrize("env_id", OUR_IDS)
@pytest.mark.parametrize("n_envs", [1, 2, 3, 8])
def test_speed_control_policy_with_evaluate_policy_on_our_vec_env(env_id, n_envs):
    """SpeedControlPolicy + evaluate_policy: the same returns on releq_gym.sb3.make_vec_env as on
    SB3's own make_vec_env (DummyVecEnv over Monitor), for 1 to 8 envs."""
    from stable_baselines3.common.evaluation import evaluate_policy

    from agents.speed_control import SpeedControlPolicy

    kwargs = {"duration": 4 * np.pi}  # one primitive: 128 steps per episode
    episodes = 2 * n_envs
    results = []
    for maker in (make_vec_env, sb3_make_vec_env):
        venv = maker(env_id, n_envs=n_envs, seed=11, env_kwargs=kwargs)
        returns, lengths = evaluate_policy(
            SpeedControlPolicy(venv), venv, n_eval_episodes=episodes, return_episode_rewards=True
        )
        assert len(returns) == episodes and set(lengths) == {128}
        results.append(returns)
    np.testing.assert_allclose(results[0], results[1], rtol=1e-9, atol=1e-9)
    assert max(results[0]) < 0.0
