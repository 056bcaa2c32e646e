"""Bad input to the scripted (speed_control) and MPC agents and to the MPC settings (issue 12)."""

from __future__ import annotations

import ast
from pathlib import Path

import gymnasium as gym
import pytest

import releq_gym  # noqa: F401 - registers the ids
from agents.errors import ConfigError
from agents.mpc import load_config
from agents.speed_control import SpeedControlAgent, SpeedControlPolicy

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def env():
    return gym.make("ReleqSatellite-v0")


# ------------------------------------------------------------------ wrong environment
@pytest.mark.parametrize("other", ["Pendulum-v1", "CartPole-v1"])
def test_scripted_agent_on_a_non_releq_env(other):
    with pytest.raises(TypeError, match=f"env.*{other}"):
        SpeedControlAgent(gym.make(other))
    with pytest.raises(TypeError, match="env"):
        SpeedControlPolicy(gym.make(other))


def test_scripted_policy_on_a_non_releq_vec_env():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env

    with pytest.raises(TypeError, match="env"):
        SpeedControlPolicy(make_vec_env("Pendulum-v1", n_envs=2))


def test_mpc_agent_on_a_non_releq_env():
    pytest.importorskip("casadi")
    from agents.mpc import MPCAgent

    with pytest.raises(TypeError, match="env.*Pendulum-v1"):
        MPCAgent(gym.make("Pendulum-v1"))


# ------------------------------------------------------------------ scripted agent parameters
@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"epsilon": None}, TypeError, "epsilon"),
        ({"epsilon": "0.1"}, TypeError, "epsilon"),
        ({"epsilon": 1.5}, ValueError, "epsilon"),
        ({"rho": "x"}, TypeError, "rho"),
        ({"rho": float("nan")}, ValueError, "rho"),
        ({"rho_max": -1.0}, ValueError, "rho_max"),
        ({"rho_max": None}, TypeError, "rho_max"),
        ({"sampling": 3}, ValueError, "sampling"),
    ],
)
def test_bad_scripted_parameters_are_named(env, kwargs, error, match):
    with pytest.raises(error, match=match):
        SpeedControlAgent(env, **kwargs)


# ------------------------------------------------------------------ MPC settings
@pytest.mark.parametrize(
    "text, match",
    [
        ("horizon: [1, 2\n", "not valid YAML"),
        ("- 1\n- 2\n", "mapping"),
        ("horizn: 7\n", "horizn"),
        ("solver: {max_iterations: 3}\n", "max_iterations"),
        ("horizon: '25'\n", "horizon"),
        ("horizon: 0\n", "horizon"),
        ("solver: {max_cpu_time: -1}\n", "solver.max_cpu_time"),
        ("solver: {max_iter: 2.5}\n", "solver.max_iter"),
        ("solver: {warm_start_init_point: 'yes'}\n", "solver.warm_start_init_point"),
        ("cost: {weights: {w_speed: abc}}\n", "cost.weights.w_speed"),
        ("cost: {weights: {speed: 1.0}}\n", "cost.weights"),
        ("cost: {scale: {w_pose: .nan}}\n", "cost.scale.w_pose"),
        ("cost: 5\n", "cost"),
        ("fallback: retry\n", "fallback"),
        ("replan_every: 1000\n", "replan_every"),
        ("seed: {frequency: 0}\n", "seed.frequency"),
    ],
)
def test_bad_mpc_yaml_names_the_file_and_the_key(tmp_path, text, match):
    path = tmp_path / "bad_mpc.yml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as caught:
        load_config(path)
    assert "bad_mpc.yml" in str(caught.value)


def test_bad_mpc_mapping_and_arguments():
    with pytest.raises(ConfigError, match="horizon"):
        load_config({"horizon": -3})
    with pytest.raises(TypeError, match="config"):
        load_config(42)  # type: ignore[arg-type]
    with pytest.raises(FileNotFoundError, match="no_such.yml"):
        load_config("no_such.yml")


def test_agents_import_no_experiments():
    """The MPC default is in code: agents/ never imports the experiments package."""
    for name in ("mpc.py", "speed_control.py"):
        tree = ast.parse((ROOT / "agents" / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                assert not any(a.name.split(".")[0] == "experiments" for a in node.names), name
            if isinstance(node, ast.ImportFrom) and node.module:
                assert node.module.split(".")[0] != "experiments", name
