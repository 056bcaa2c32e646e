"""Generic environments: ReleqEnv(system) / ReleqVectorEnv(system, N) for user-defined systems on
SO(3), SE(2) and SE(3) with any xi_re (brought to the axis by a change of body frame)."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from vector_helpers import next_step_records

import releq_gym
from releq_gym.envs import ReleqEnv, ReleqVectorEnv
from releq_gym.envs import layout as lay_module
from releq_gym.lie import SE2, SE3, SO3
from releq_gym.mechanics import MechanicalSystem
from releq_gym.mechanics.kernels import BLOCK
from releq_gym.mechanics.pose import axis_frame, pose_cost, pose_error, relative_pose
from releq_gym.systems import planar_body, satellite, underwater_vehicle


def _rotation(seed: int) -> np.ndarray:
    return np.asarray(SO3.exp(np.random.default_rng(seed).uniform(-2.0, 2.0, 3)))


def _rotated_satellite() -> MechanicalSystem:
    """The satellite written in a generic body frame: full inertia, xi_re off every axis."""
    return satellite().in_body_frame(_rotation(1), name="rotated satellite")


def _rotated_planar_body() -> MechanicalSystem:
    c = np.eye(3)
    c[:2, :2] = [[math.cos(0.7), -math.sin(0.7)], [math.sin(0.7), math.cos(0.7)]]
    return planar_body().in_body_frame(c, name="rotated planar body")


def _rotated_vehicle() -> MechanicalSystem:
    c = np.eye(4)
    c[:3, :3] = _rotation(2)
    return underwater_vehicle().in_body_frame(c, name="rotated vehicle")


#: user-defined systems (name -> (factory, task keywords))
SYSTEMS = {
    "rotated_satellite": (_rotated_satellite, {"max_force": 2.0}),
    "rotated_planar_body": (_rotated_planar_body, {"max_force": 0.5}),
    "rotated_vehicle": (_rotated_vehicle, {"max_force": 2.0}),
    "vehicle": (underwater_vehicle, {"max_force": 2.0}),
}
NAMES = list(SYSTEMS)


def _make(name: str, **kwargs):
    factory, kw = SYSTEMS[name]
    return ReleqEnv(factory(), **{**kw, **kwargs})


def test_the_config_flags_a_diagonal_inertia_once():
    """``P[p_diagonal]``, set by the config, is what the SE(3) step reads instead of checking the
    matrices per block: 1 on the vehicle's principal axes, 0 in a rotated body frame."""
    for factory, expected in ((underwater_vehicle, 1.0), (_rotated_vehicle, 0.0)):
        config = ReleqEnv(factory(), max_force=2.0)._config
        assert config.params[config.layout.p_diagonal] == expected


def test_the_n3_layout_is_the_module_constants():
    lay = lay_module.task_layout(3, 2, 3)
    assert lay == lay_module.LAYOUT_3
    for field in lay.__dataclass_fields__:
        if field.startswith(("col_", "p_", "m_")) or field in (
            "state_width",
            "param_width",
            "model_width",
            "obs_dim",
        ):
            assert getattr(lay_module, field.upper()) == getattr(lay, field), field
    assert lay.info_fields() == lay_module.INFO_FIELDS
    assert lay.observation_layout == lay_module.OBSERVATION_LAYOUT
    six = lay_module.task_layout(6, 5, 4)
    assert six.obs_dim == 14 and six.observation_layout["pose"] == slice(9, 14)
    # g, xi, g_ref, 5 numbers, pose (5), 4 costs, force (5), 4 flags, external force (6): every
    # column once
    assert six.state_width == 16 + 6 + 16 + 5 + 5 + 4 + 5 + 4 + 6
    # I, I^-1, forces (6 x 5), speed row, diagonal flag
    assert six.model_width == 36 + 36 + 30 + 6 + 1


@pytest.mark.parametrize("name", NAMES)
def test_spaces_and_info_follow_the_system(name):
    env = _make(name)
    s = env.system
    n, m, k = s.n, s.m, s.group.matrix_dim
    assert env.observation_space.shape == (2 * n + 2,) and env.action_space.shape == (m,)
    obs, info = env.reset(seed=0)
    assert info["g"].shape == (k, k) and info["xi"].shape == (n,)
    assert info["pose_error"].shape == (n - 1,) and info["force"].shape == (m,)
    lay = env.observation_layout
    np.testing.assert_array_equal(obs[lay["xi"]], info["xi"].astype(np.float32))
    assert obs[lay["target"]][0] == np.float32(info["target_speed"])
    # the relative equilibrium at the initial speed: speed measured along xi_re, nothing else
    np.testing.assert_allclose(info["xi"], info["speed"] * s.xi_re, atol=1e-15)


@pytest.mark.parametrize("name", NAMES)
def test_check_env_is_clean(name):
    env = _make(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("name", NAMES)
def test_pose_error_is_the_class_modulo_exp_s_xi_re_of_the_users_frame(name):
    """The env works in the frame where xi_re is along the axis (env.system); its pose error
    equals pose_error of the user's system (its xi_re, its frame: g = g' c) to rounding, and the
    NumPy reference of the env's own system."""
    user = SYSTEMS[name][0]()
    env = _make(name, perturbation=0.5, max_force=3.0)
    G = user.group
    c = env.config.frame
    assert (c is None) == (name == "vehicle")
    rng = np.random.default_rng(0)
    checked = 0
    for seed in range(8):
        _, info = env.reset(seed=seed, options={"g": G.exp(rng.uniform(-2, 2, G.dim))})
        for _ in range(25):
            h = relative_pose(G, info["g_ref"], info["g"])
            mine = pose_error(G, env.system.xi_re, h)
            np.testing.assert_allclose(info["pose_error"], mine, rtol=0, atol=1e-9)
            if c is not None:
                g, g_ref = info["g"] @ c, info["g_ref"] @ c  # the user's frame
                theirs = pose_error(G, user.xi_re, relative_pose(G, g_ref, g))
                np.testing.assert_allclose(info["pose_error"], theirs, rtol=0, atol=1e-9)
            e = info["pose_error"]
            if np.linalg.norm(e) < 0.1:
                assert pose_cost(G, user.xi_re if c is None else env.system.xi_re, h) == (
                    pytest.approx(e @ e, rel=0.02, abs=1e-12)
                )
            checked += 1
            _, _, te, tr, info = env.step(rng.uniform(-1, 1, env.system.m))
            if te or tr:
                break
    assert checked > 100


def test_pose_error_is_invariant_under_a_shift_along_the_reference():
    """pose_error(h) == pose_error(exp(s xi_re) h) for a general xi_re on every group."""
    rng = np.random.default_rng(3)
    for s in (_rotated_satellite(), _rotated_planar_body(), _rotated_vehicle()):
        G = s.group
        for _ in range(20):
            h = G.exp(rng.uniform(-1.5, 1.5, G.dim))
            shifted = G.exp(rng.uniform(-3, 3) * s.xi_re) @ h
            np.testing.assert_allclose(
                pose_error(G, s.xi_re, shifted), pose_error(G, s.xi_re, h), atol=1e-10
            )
        # and it sees a shift across the reference
        across = G.exp(0.1 * np.linalg.svd(s.xi_re[None])[2][-1])
        assert np.linalg.norm(pose_error(G, s.xi_re, across)) > 1e-3


def test_se3_pose_error_near_a_half_turn_matches_the_reference():
    from releq_gym.envs.task_kernels_se3 import _so3_log

    rng = np.random.default_rng(4)
    for _ in range(200):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = math.pi - 10.0 ** rng.uniform(-9, 0)
        R = np.asarray(SO3.exp(angle * axis))
        got = np.array(_so3_log(*R.ravel()))
        np.testing.assert_allclose(got, SO3.log(R), atol=1e-7)
    assert np.array(_so3_log(*np.eye(3).ravel())).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("lanes", [BLOCK, BLOCK // 2 + 5])
def test_se3_block_evaluation_logs_every_lane(lanes):
    """The block evaluation's rotation vectors, lanes on both sides of pi/2 (the skew and the
    symmetric part, selected per lane in one vector loop) and near pi, in a full and a partial
    block, against ``SO3.log``."""
    import gymnasium as gym

    from releq_gym.envs import task_kernels_se3 as tk

    config = gym.make("ReleqUnderwaterVehicle-v0").unwrapped._config
    rng = np.random.default_rng(lanes)
    W = np.zeros(tk._WIDTH * BLOCK)
    expected = []
    for j in range(lanes):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = [rng.uniform(0, math.pi), math.pi - 10.0 ** rng.uniform(-10, -6)][j % 2]
        R_ref = np.asarray(SO3.exp(rng.normal(size=3)))
        R = R_ref @ np.asarray(SO3.exp(angle * axis))
        # R's rows in the rows of (R | p), row-major
        W[[(tk._GR + 4 * r + c) * BLOCK + j for r in range(3) for c in range(3)]] = R_ref.ravel()
        W[[(tk._WG + 4 * r + c) * BLOCK + j for r in range(3) for c in range(3)]] = R.ravel()
        expected.append(SO3.log(R_ref.T @ R))
    tk._evaluate_lanes(config.params, W, lanes, False)
    got = np.array([[W[(tk._E + k) * BLOCK + j] for k in range(3)] for j in range(lanes)])
    np.testing.assert_allclose(got, np.array(expected), atol=1e-9)


def test_axis_frame_rejects_what_it_cannot_do():
    with pytest.raises(NotImplementedError, match="xi_re"):
        axis_frame(SE2, [1.0, 0.5, 0.0])  # a circular glide
    with pytest.raises(NotImplementedError, match="xi_re"):
        axis_frame(SE3, [0.0, 0.0, 1.0, 1.0, 0.0, 0.0])  # a helical glide
    with pytest.raises(ValueError, match="xi_re"):
        axis_frame(SO3, [0.0, 0.0, 0.0])
    assert axis_frame(SO3, [0.0, 0.0, 2.0]) is None
    R = axis_frame(SO3, [0.0, 0.0, -1.0])  # the opposite direction: a half turn
    np.testing.assert_allclose(R @ [0.0, 0.0, -1.0], [0.0, 0.0, 1.0], atol=1e-15)


@pytest.mark.parametrize("name", NAMES)
def test_single_equals_batched_bitwise_across_autoresets(name):
    factory, kw = SYSTEMS[name]
    kw = {**kw, "max_episode_steps": 40, "perturbation": 0.1}
    n_envs = 3
    m = factory().m
    actions = np.random.default_rng(1).uniform(-1.5, 1.5, (100, n_envs, m)).astype(np.float32)
    vec = ReleqVectorEnv(factory(), n_envs, **kw)
    singles = {i: ReleqEnv(factory(), **kw) for i in range(n_envs)}
    first, records = next_step_records(singles, 10, actions)
    vo, _ = vec.reset(seed=10)
    for i in singles:
        np.testing.assert_array_equal(vo[i], first[i][0])
    ends = 0
    for a, step in zip(actions, records, strict=True):
        vo, vr, vte, vtr, vinfo = vec.step(a)
        for i in singles:
            o, r, te, tr, info = step[i]
            np.testing.assert_array_equal(vo[i], o)
            assert vr[i] == r and vte[i] == te and vtr[i] == tr
            for key in ("g", "xi", "pose_error", "force"):
                np.testing.assert_array_equal(vinfo[key][i], info[key])
        ends += int(vte.sum() + vtr.sum())
    assert ends >= n_envs


@pytest.mark.parametrize("name", NAMES)
def test_render_rgb_array_for_every_group(name):
    pytest.importorskip("matplotlib")
    env = _make(name, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


def test_a_system_failing_an_assumption_is_rejected_naming_it():
    # the satellite with J1 = J2: <b1 : b2> = 0, Assumption 2 fails
    bad = MechanicalSystem(
        SO3, np.diag([1.0, 1.0, 2.0]), np.eye(3)[:, :2], np.array([0.0, 0.0, 1.0]), name="sym"
    )
    with pytest.raises(ValueError, match="assumption 2"):
        ReleqEnv(bad)
    with pytest.raises(ValueError, match="assumption 2"):
        ReleqVectorEnv(bad, 2)
    # three inputs on SO(3): m != n - 1
    full = MechanicalSystem(SO3, np.diag([1.0, 2.0, 3.0]), np.eye(3), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="standing fails"):
        ReleqEnv(full)
    with pytest.raises(TypeError, match="system"):
        ReleqEnv("satellite")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="pose_limit"):
        ReleqEnv(underwater_vehicle(), pose_limit=(1.0, 1.0))
    with pytest.raises(ValueError, match=r"options\['xi'\]"):
        ReleqEnv(underwater_vehicle()).reset(options={"xi": np.zeros(3)})
    with pytest.raises(ValueError, match=r"options\['g'\]"):
        ReleqEnv(underwater_vehicle()).reset(options={"g": np.eye(3)})


@pytest.mark.parametrize("env_id", list(releq_gym.env_ids()) + NAMES)
@pytest.mark.parametrize("agent", ["zero", "random"])
def test_zero_and_random_baselines_run(env_id, agent):
    """The untrained baselines on every registered id and on the user-defined systems."""
    from agents.registry import make_agent

    env = (
        gym.make(env_id, max_episode_steps=60)
        if env_id in releq_gym.env_ids()
        else (_make(env_id, max_episode_steps=60))
    )
    policy = make_agent(agent, env, seed=0)
    obs, info = env.reset(seed=0)
    if hasattr(policy, "reset"):
        policy.reset(obs, info)
    total, done, steps = 0.0, False, 0
    while not done:
        action = policy.act(obs, info)
        assert env.action_space.contains(np.asarray(action, np.float32))
        obs, r, te, tr, info = env.step(action)
        total += r
        steps += 1
        done = te or tr
    assert steps == 60 and math.isfinite(total) and total <= 0.0


@pytest.mark.parametrize("name", NAMES)
def test_scripted_agent_changes_the_speed_on_user_defined_systems(name):
    """The scripted agent (agents/speed_control.py, unchanged) through the generic env: two
    primitives (8 pi) change the speed by 2 eps^2 rho_max = 0.04 within 1e-3."""
    from agents.speed_control import SpeedControlAgent

    env = _make(name, duration=8 * math.pi, initial_speed=0.25, target_speed=0.29)
    agent = SpeedControlAgent(env, epsilon=0.1)
    obs, info = env.reset(seed=0)
    agent.reset(obs, info)
    done = False
    while not done:
        obs, _, te, tr, info = env.step(agent.act(obs, info))
        done = te or tr
    assert not te and abs(info["speed"] - 0.29) < 2e-3
    assert np.linalg.norm(info["pose_error"]) < 0.05


def test_info_builders_follow_the_table_of_any_layout(info_reference):
    """The layout-generic row_info (a dict literal), batched_info and row_infos hold exactly the
    keys, columns and shapes of TaskLayout.info_fields (here n = 6, m = 5, 4x4)."""
    from releq_gym.envs.info import batched_info, make_row_info, row_infos

    lay = lay_module.task_layout(6, 5, 4)
    fields = lay.info_fields()
    state = np.random.default_rng(0).normal(size=(6, lay.state_width))
    state[:, lay.col_diverged] = [0.0, 1.0, 0.0, 1.0, 0.0, 0.0]
    dt = 0.25
    one = make_row_info(lay)
    batched = batched_info(state, dt, lay)
    every = row_infos(state, dt, layout=lay)
    few = row_infos(state, dt, [4, 1], layout=lay)
    for i in range(6):
        info, values = one(state[i], dt)
        assert values == state[i].tolist()
        assert tuple(info) == lay_module.INFO_KEYS == tuple(every[i]) == tuple(few[0])
        for key, col, shape, kind in fields:
            expected = info_reference(state[i], col, shape, kind, dt)
            for got in (info[key], every[i][key], batched[key][i]):
                np.testing.assert_array_equal(got, expected)
                assert np.shape(got) == shape
            assert type(info[key]) is type(every[i][key])
