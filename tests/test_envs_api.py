"""The single environments: Gymnasium/SB3 API conformance, registration, time limits, bad input,
pickling, determinism, rendering."""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from releq_gym.envs import PlanarBodyEnv, ReleqEnv, episode_steps

IDS = list(releq_gym.env_ids())
INFO_KEYS = {
    "g", "xi", "g_ref", "t", "speed", "target_speed", "force", "transverse_velocity", "pose_error",
    "cost_speed", "cost_transverse", "cost_pose", "cost_force", "diverged", "termination_penalty",
}  # fmt: skip


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_and_sb3_check_env_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id)
        check_env(env.unwrapped)  # also renders every declared render mode (via env.spec)
        sb3_check_env(env.unwrapped, warn=True)
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_registration_spec(env_id):
    spec = gym.spec(env_id)
    # the registry has no step limit (the env owns it: tests/test_time_limit.py); the made env's
    # spec carries it
    assert spec.max_episode_steps is None
    assert spec.reward_threshold is not None
    assert spec.vector_entry_point is not None
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == 2048 == episode_steps() == releq_gym.DEFAULT_EPISODE_STEPS
    assert isinstance(env.unwrapped, ReleqEnv)
    assert env.unwrapped.max_episode_steps == 2048
    n, m = env.unwrapped.system.n, env.unwrapped.system.m
    assert m == n - 1
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (2 * n + 2,)
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(
        np.isfinite(env.observation_space.high)
    )
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (m,), np.float32)
    assert releq_gym.__version__


def test_make_with_module_prefix_without_prior_import():
    code = (
        "import gymnasium as gym; e = gym.make('releq_gym:ReleqSatellite-v0'); "
        "e.reset(seed=0); print('ok')"
    )
    out = subprocess.run(
        [sys.executable, "-W", "error", "-c", code], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")


@pytest.mark.parametrize("env_id", IDS)
def test_time_limit_agrees_with_registered_max_episode_steps(env_id):
    """The env's own truncation (round(duration/dt)) fires at the same step as make's TimeLimit."""
    env = gym.make(env_id, max_force=1e-9)  # keeps the state on the equilibrium (no divergence)
    env.reset(seed=0)
    zero = np.zeros(env.unwrapped.system.m, np.float32)
    for k in range(1, 2049):
        _, _, terminated, truncated, info = env.step(zero)
        assert not terminated
        assert truncated == (k == 2048), k
    assert math.isclose(info["t"], 64 * math.pi)
    # the unwrapped env truncates by itself at the same step
    raw = env.unwrapped
    raw.reset(seed=0)
    flags = [raw.step(zero)[3] for _ in range(2048)]
    assert flags[-1] and not any(flags[:-1])


def test_time_limit_when_changing_steps_per_period():
    """Changing steps_per_period keeps the duration; pass max_episode_steps to gym.make to match."""
    n = episode_steps(64 * math.pi, 128)
    assert n == 4096
    env = gym.make("ReleqPlanarBody-v0", steps_per_period=128, max_episode_steps=n)
    assert env.unwrapped.max_episode_steps == n
    assert math.isclose(env.unwrapped.dt * n, env.unwrapped.duration)
    short = gym.make("ReleqPlanarBody-v0", duration=10 * 2 * math.pi / 64, max_force=1e-9)
    assert short.unwrapped.max_episode_steps == 10
    short.reset(seed=0)
    flags = [short.step(np.zeros(2, np.float32))[3] for _ in range(10)]
    assert flags == [False] * 9 + [True]
    # vector entry point: the same limit as the single env, round(duration / dt)
    venv = gym.make_vec("ReleqPlanarBody-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        steps_per_period=128)  # fmt: skip
    assert venv.unwrapped.max_episode_steps == 4096 == venv.spec.max_episode_steps
    venv = gym.make_vec("ReleqPlanarBody-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        steps_per_period=128, max_episode_steps=None)  # fmt: skip
    assert venv.unwrapped.max_episode_steps == 4096
    # without max_episode_steps the single env's limit follows steps_per_period too
    assert gym.make("ReleqPlanarBody-v0", steps_per_period=128).spec.max_episode_steps == 4096


@pytest.mark.parametrize("env_id", IDS)
def test_info_keys_and_attributes(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=3)
    assert INFO_KEYS <= set(info)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert INFO_KEYS <= set(info)
    s = env.unwrapped.system
    k = s.group.matrix_dim
    assert (
        info["g"].shape == (k, k) and info["g_ref"].shape == (k, k) and info["xi"].shape == (s.n,)
    )
    assert info["force"].shape == (s.m,) and info["pose_error"].shape == (s.n - 1,)
    assert (
        isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    )
    raw = env.unwrapped
    w = raw.reward_weights
    terms = ("speed", "transverse", "pose", "force")
    expected = -raw.dt * sum(w[k] * info["cost_" + k] for k in terms)
    assert math.isclose(reward, expected, rel_tol=1e-12, abs_tol=1e-15)
    assert math.isclose(info["t"], raw.dt)
    np.testing.assert_allclose(
        info["force"], raw.max_force * np.clip(env.unwrapped._action[0], -1, 1)
    )
    for name in ("system", "dt", "max_force", "duration", "max_episode_steps"):
        with pytest.raises(AttributeError):
            setattr(raw, name, 1.0)
    assert math.isclose(raw.dt, 2 * math.pi / 64)
    assert raw.max_force == (0.5 if "Planar" in env_id else 2.0)
    state = raw.controller_state()
    for key in INFO_KEYS:
        np.testing.assert_array_equal(state[key], info[key])
    state["g"][0, 0] = 123.0  # a copy: the env is unaffected
    assert raw.controller_state()["g"][0, 0] != 123.0


def test_speed_on_the_planar_body_is_not_v2():
    env = gym.make("ReleqPlanarBody-v0", mass=2.0, inertia=3.0, arm=0.5).unwrapped
    xi = np.array([0.1, 0.05, 0.3])
    _, info = env.reset(seed=0, options={"xi": xi})
    assert math.isclose(info["speed"], 0.3 + 3.0 * 0.1 / (0.5 * 2.0))
    assert math.isclose(info["speed"], env.system.speed(xi))
    d = xi - info["speed"] * env.system.xi_re
    assert math.isclose(info["transverse_velocity"], np.linalg.norm(d))


def test_pose_errors():
    env = gym.make("ReleqPlanarBody-v0").unwrapped
    g = np.array(
        [[math.cos(0.3), -math.sin(0.3), 0.7], [math.sin(0.3), math.cos(0.3), 5.0], [0, 0, 1]]
    )
    env.reset(seed=0)
    env._state[0, 0:9] = g.ravel()  # heading 0.3, lateral offset 0.7, along-track 5 (not observed)
    env.step(np.zeros(2, np.float32))
    obs_info = env.controller_state()
    assert (
        abs(obs_info["pose_error"][0] - 0.3) < 0.05 and abs(obs_info["pose_error"][1] - 0.7) < 0.05
    )
    # exact check of the quotient: left-translating along the reference line does not change it
    from releq_gym.envs.task import COL_POSE

    c = env.config
    for s in (0.0, 2.0, -7.5):
        shift = np.array([[1.0, 0, 0], [0, 1, s], [0, 0, 1]])
        env._state[0, 0:9] = (shift @ g).ravel()
        c.reset_rows(env._state, env._obs, env._active)
        np.testing.assert_allclose(env._state[0, COL_POSE : COL_POSE + 2], [0.3, 0.7], atol=1e-12)
    env._state[0, 0:9] = np.diag([-1.0, -1.0, 1.0]).ravel()  # heading error exactly pi, not -pi
    c.reset_rows(env._state, env._obs, env._active)
    assert env._state[0, COL_POSE] == math.pi

    sat = gym.make("ReleqSatellite-v0").unwrapped
    sat.reset(seed=0)
    from releq_gym.lie import SO3

    c = sat.config
    for e in ([0.1, -0.2, 0.0], [0.5, 0.3, 0.0], [2.0, -1.0, 0.0]):
        for spin in (0.0, 1.3):
            R = SO3.exp([0, 0, spin]) @ SO3.exp(e)  # R_ref = I, rotation about e3 on the left
            sat._state[0, 0:9] = R.ravel()
            sat.config.reset_rows(sat._state, sat._obs, sat._active)
            tilt = sat._state[0, COL_POSE : COL_POSE + 2]
            a = R.T @ [0, 0, 1.0]
            assert math.isclose(
                np.linalg.norm(tilt), math.acos(np.clip(a[2], -1, 1)), abs_tol=1e-12
            )
            np.testing.assert_allclose(
                tilt, e[:2], atol=1e-12
            )  # exact for rotations about axes in the e1-e2 plane


@pytest.mark.parametrize("env_id", IDS)
def test_non_finite_action_raises_and_leaves_state(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    m = env.system.m
    rest = [0.0] * (m - 2)
    before = env.controller_state()
    for bad in (
        [np.nan, 0.0, *rest],
        [0.0, np.inf, *rest],
        np.array([-np.inf, 1.0, *rest], np.float32),
    ):
        with pytest.raises(ValueError, match="finite"):
            env.step(bad)
    after = env.controller_state()
    np.testing.assert_array_equal(before["g"], after["g"])
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(m + 1))
    with pytest.raises(ValueError):
        env.step("left")
    # out-of-range actions are clipped
    _, _, _, _, info = env.step(np.array([5.0, -7.0, *rest]))
    np.testing.assert_allclose(info["force"], [env.max_force, -env.max_force, *rest])
    assert math.isclose(info["cost_force"], 2.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mass": 0.0}, "mass"),
        ({"mass": -1.0}, "mass"),
        ({"inertia": math.nan}, "inertia"),
        ({"arm": 0.0}, "arm.*Assumption 2"),
        ({"arm": math.inf}, "arm"),
        ({"steps_per_period": 0}, "steps_per_period"),
        ({"steps_per_period": 2.5}, "steps_per_period"),
        ({"substeps": 0}, "substeps"),
        ({"duration": -1.0}, "duration"),
        ({"max_force": 0.0}, "max_force"),
        ({"max_force": math.nan}, "max_force"),
        ({"initial_speed": (0.4, 0.2)}, "initial_speed"),
        ({"target_speed": math.inf}, "target_speed"),
        ({"target_speed": 10.0}, "target_speed"),
        ({"perturbation": -0.1}, "perturbation"),
        ({"reward_weights": {"speed": -1.0}}, "reward_weights"),
        ({"reward_weights": {"typo": 1.0}}, "reward_weights"),
        ({"xi_limit": 0.0}, "xi_limit"),
        ({"offset_limit": -1.0}, "offset_limit"),
        ({"render_mode": "ascii"}, "render_mode"),
    ],
)
def test_bad_planar_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PlanarBodyEnv(**kwargs)
    with pytest.raises(ValueError, match=match), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gym.make warns about an unknown render_mode first
        gym.make("ReleqPlanarBody-v0", **kwargs)


@pytest.mark.parametrize(
    "inertia, match",
    [
        ((1.0, 1.0, 3.0), "J1 = J2.*Assumption 2"),
        ((0.0, 2.0, 3.0), "J1"),
        ((1.0, -2.0, 3.0), "J2"),
        ((1.0, 2.0, math.nan), "J3"),
        ((1.0, 2.0), "inertia"),
    ],
)
def test_bad_satellite_inertia(inertia, match):
    with pytest.raises(ValueError, match=match):
        gym.make("ReleqSatellite-v0", inertia=inertia)
    with pytest.raises(ValueError, match=match):
        gym.make_vec(
            "ReleqSatellite-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            inertia=inertia,
        )


def test_bad_reset_options():
    env = gym.make("ReleqSatellite-v0").unwrapped
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"speed": 1.0})
    with pytest.raises(ValueError, match="options\\['g'\\]"):
        env.reset(options={"g": np.ones((3, 3))})
    with pytest.raises(ValueError, match="options\\['g'\\]"):
        env.reset(options={"g": np.eye(2)})
    with pytest.raises(ValueError, match="options\\['xi'\\]"):
        env.reset(options={"xi": [0.0, np.nan, 0.0]})
    with pytest.raises(ValueError, match="xi_limit"):
        env.reset(options={"xi": [0.0, 0.0, 50.0]})
    with pytest.raises(ValueError, match="target_speed"):
        env.reset(options={"target_speed": (1.0, 0.0)})


def test_reset_options_set_the_state():
    env = gym.make("ReleqSatellite-v0").unwrapped
    from releq_gym.lie import SO3

    R = SO3.exp([0.3, -0.2, 1.0])
    obs, info = env.reset(seed=0, options={"g": R, "xi": [0.01, 0.02, 0.5], "target_speed": 0.7})
    np.testing.assert_array_equal(info["g"], R)
    np.testing.assert_array_equal(info["g_ref"], R)
    np.testing.assert_array_equal(info["xi"], [0.01, 0.02, 0.5])
    assert info["target_speed"] == 0.7 and obs[3] == np.float32(0.7)
    assert np.allclose(obs[6:], 0.0)
    obs, info = env.reset(options={"initial_speed": 0.25, "target_speed": (0.3, 0.3)})
    np.testing.assert_allclose(info["xi"], [0, 0, 0.25])
    assert info["target_speed"] == 0.3 and info["speed"] == 0.25


def test_perturbation():
    env = gym.make("ReleqPlanarBody-v0", perturbation=0.1).unwrapped
    _, info = env.reset(seed=5)
    assert 0 < np.abs(info["xi"] - info["speed"] * env.system.xi_re).max()
    assert np.abs(info["pose_error"]).max() <= 0.1 * 1.5
    assert not np.array_equal(info["g"], info["g_ref"])


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_and_determinism(env_id):
    rng = np.random.default_rng(0)
    m = gym.spec(env_id).make().unwrapped.system.m
    actions = rng.uniform(-1.2, 1.2, size=(300, m)).astype(np.float32)

    def rollout(env, seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            obs, r, te, tr, info = env.step(a)
            out.append(np.concatenate([obs, [r, te, tr], info["g"].ravel(), info["xi"]]))
            if te or tr:
                obs, _ = env.reset()
        return out

    a = rollout(gym.make(env_id), 42)
    b = rollout(gym.make(env_id), 42)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    c = rollout(gym.make(env_id), 43)
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=1)
    env.step(env.action_space.sample())
    env.render()
    clone = pickle.loads(pickle.dumps(env))
    a1 = [env.step(x)[0] for x in actions[:50]]
    a2 = [clone.step(x)[0] for x in actions[:50]]
    np.testing.assert_array_equal(a1, a2)
    assert clone.render().shape == (400, 400, 3)


@pytest.mark.parametrize("env_id", IDS)
def test_render_modes(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, render_mode="rgb_array")
        assert env.metadata["render_fps"] > 0
        env.reset(seed=0)
        for _ in range(20):
            env.step(env.action_space.sample())
        frame = env.render()
        assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
        assert frame.std() > 0  # something was drawn
        env.close()
        human = gym.make(env_id, render_mode="human")
        human.reset(seed=0)
        human.step(human.action_space.sample())
        assert human.render() is None
        human.close()


def test_human_render_headless_subprocess_without_warnings():
    """On a machine without a display and without MPLBACKEND set: no warnings, no window."""
    code = (
        "import gymnasium as gym, releq_gym\n"
        "for i in ('ReleqPlanarBody-v0', 'ReleqSatellite-v0'):\n"
        "    e = gym.make(i, render_mode='human'); e.reset(seed=0)\n"
        "    e.step(e.action_space.sample()); e.close()\n"
        "print('ok')\n"
    )
    env = {
        k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "DISPLAY", "WAYLAND_DISPLAY")
    }
    command = [sys.executable, "-W", "error", "-c", code]
    out = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stderr.strip() == "", out.stderr


# ------------------------------------------------------------------- the pose error reference
@pytest.mark.parametrize("env_id", IDS)
def test_kernel_pose_error_equals_the_numpy_reference(env_id):
    """The compiled kernel's pose observation is releq_gym.mechanics.pose.pose_error of
    g_ref^{-1} g, over random states (perturbed resets and random actions)."""
    from releq_gym.mechanics.pose import pose_cost, pose_error, relative_pose

    env = gym.make(env_id, perturbation=1.0, max_force=3.0).unwrapped
    G, xi_re = env.system.group, env.system.xi_re
    rng = np.random.default_rng(0)
    checked = 0
    for seed in range(20):
        _, info = env.reset(seed=seed, options={"g": G.exp(rng.uniform(-2, 2, G.dim))})
        for _ in range(30):
            h = relative_pose(G, info["g_ref"], info["g"])
            expected = pose_error(G, xi_re, h)
            np.testing.assert_allclose(info["pose_error"], expected, rtol=0, atol=1e-12)
            e = info["pose_error"]
            if np.linalg.norm(e) < 0.1:  # the surrogate has the same second-order term
                assert pose_cost(G, xi_re, h) == pytest.approx(e @ e, rel=0.02, abs=1e-12)
            checked += 1
            _, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.system.m))
            if terminated or truncated:
                break
    assert checked > 200
    # a relative equilibrium with a rotational part on SE(2)/SE(3) (circular or helical glide) has
    # no axis frame; on SO(3) every xi_re has one (tests/test_envs_generic.py)
    from releq_gym.lie import SE2

    with pytest.raises(NotImplementedError, match="xi_re"):
        pose_error(SE2, [1.0, 0.0, 0.0], np.eye(3))


def test_info_builders_follow_the_table(info_reference):
    """row_info (the single env's hot path, a dict literal), batched_info and row_infos hold
    exactly the keys, columns and shapes of layout.INFO_FIELDS."""
    from releq_gym.envs.info import batched_info, row_info, row_infos
    from releq_gym.envs.layout import INFO_FIELDS, INFO_KEYS, STATE_WIDTH

    state = np.random.default_rng(0).normal(size=(6, STATE_WIDTH))
    state[:, 36] = [0.0, 1.0, 0.0, 1.0, 0.0, 0.0]  # diverged flags
    dt = 0.25
    batched = batched_info(state, dt)
    every = row_infos(state, dt)
    few = row_infos(state, dt, [4, 1])
    some = row_infos(state, dt, [0, 2, 5], keys=("speed", "g"))
    for i in range(6):
        info, values = row_info(state[i], dt)
        assert values == state[i].tolist()
        assert tuple(info) == INFO_KEYS == tuple(every[i])
        for key, col, shape, kind in INFO_FIELDS:
            expected = info_reference(state[i], col, shape, kind, dt)
            for got in (info[key], every[i][key], batched[key][i]):
                np.testing.assert_array_equal(got, expected)
                assert np.shape(got) == shape
            assert type(info[key]) is type(every[i][key])
    for got, i in zip(few, [4, 1], strict=True):
        assert tuple(got) == INFO_KEYS and got["speed"] == state[i, 24]
    assert [set(x) for x in some] == [{"speed", "g"}] * 3


@pytest.mark.parametrize("env_id", IDS)
def test_set_parameters_simulates_another_system_from_the_next_reset(env_id):
    from releq_gym.mechanics import rkmk4_step

    env = gym.make(env_id).unwrapped
    nominal = env.system
    other = {"mass": 2.0, "arm": 0.5} if "Planar" in env_id else {"inertia": (1.5, 2.5, 4.0)}
    m = env.system.m
    env.reset(seed=0)
    env.set_parameters(**other)
    _, info = env.step(np.zeros(m, np.float32))[3:]  # the running episode is unchanged
    assert "parameters" not in info
    _, info = env.reset(seed=0)
    assert env.system is nominal  # what a model-based agent knows
    assert {k: info["parameters"][k] for k in other} == other
    g, xi = info["g"], info["xi"]
    a = np.array([0.7, -0.4, 0.2, -0.1, 0.3][:m], np.float32)
    info = env.step(a)[4]
    true = env.config.system
    assert true is not nominal and np.allclose(
        info["parameters"][next(iter(other))], other[next(iter(other))]
    )
    g1, xi1 = rkmk4_step(true, g, xi, env.max_force * a.astype(float), env.dt, env.substeps)
    np.testing.assert_allclose(info["xi"], xi1, rtol=0, atol=1e-12)
    assert env.controller_state()["parameters"] == info["parameters"]
    env.set_parameters()  # back to nominal at the next reset
    _, info = env.reset(seed=0)
    assert "parameters" not in info and env.config.system is nominal
    with pytest.raises(ValueError, match="set_parameters.*unknown"):
        env.set_parameters(mas=1.0)
    with pytest.raises(ValueError, match="inertia|mass"):
        env.set_parameters(
            **(
                {"mass": 1e30}
                if "Planar" in env_id
                else {"inertia": (1.0, 1.0, 2.0)}
                if "Satellite" in env_id
                else {"inertia": (1.0, -1.0, 2.0)}
            )
        )
