"""Bad input to the perturbation wrappers and the robustness battery: errors that name the input."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest

import releq_gym  # noqa: F401 - registers the ids
from agents.errors import ConfigError
from experiments.robustness.config import load_config, parse_config
from experiments.robustness.runner import run_battery
from releq_gym.wrappers import ActionDelay, ActionNoise, ExternalDisturbance, ObservationNoise


@pytest.fixture(scope="module")
def env() -> gym.Env[Any, Any]:
    return gym.make("ReleqSatellite-v0")


# ------------------------------------------------------------------------------------ wrappers
@pytest.mark.parametrize("group", ["xi", "target", "phase", "pose"])
def test_negative_observation_std(env: gym.Env[Any, Any], group: str) -> None:
    kwargs: dict[str, Any] = {group: -0.1}
    with pytest.raises(ValueError, match=f"^{group} must be non-negative"):
        ObservationNoise(env, **kwargs)


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_observation_std(env: gym.Env[Any, Any], value: float) -> None:
    with pytest.raises(ValueError, match="^pose must be finite"):
        ObservationNoise(env, pose=value)


def test_observation_std_not_a_number(env: gym.Env[Any, Any]) -> None:
    with pytest.raises(TypeError, match="^xi must be finite and a number"):
        ObservationNoise(env, xi="0.1")  # type: ignore[arg-type]


def test_perturb_info_not_a_bool(env: gym.Env[Any, Any]) -> None:
    with pytest.raises(TypeError, match="perturb_info must be a bool"):
        ObservationNoise(env, perturb_info="yes")  # type: ignore[arg-type]


def test_observation_noise_on_another_env() -> None:
    with pytest.raises(TypeError, match="env must be a releq_gym environment"):
        ObservationNoise(gym.make("CartPole-v1"), xi=0.1)


@pytest.mark.parametrize("value, error", [(-0.1, ValueError), (math.nan, ValueError)])
def test_bad_action_noise(env: gym.Env[Any, Any], value: float, error: type) -> None:
    with pytest.raises(error, match="^std must be"):
        ActionNoise(env, std=value)


@pytest.mark.parametrize("steps", [1.5, 2.0, True, "2"])
def test_delay_not_an_integer(env: gym.Env[Any, Any], steps: Any) -> None:
    with pytest.raises(TypeError, match="^steps must be an integer"):
        ActionDelay(env, steps=steps)


def test_negative_delay(env: gym.Env[Any, Any]) -> None:
    with pytest.raises(ValueError, match="^steps must be >= 0, got -1"):
        ActionDelay(env, steps=-1)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"magnitude": -1.0}, "^magnitude must be non-negative"),
        ({"magnitude": math.nan}, "^magnitude must be finite"),
        ({"walk_std": -0.5}, "^walk_std must be non-negative"),
        ({"magnitude": 0.1, "direction": [0.0, 0.0]}, "^direction must be a non-zero vector"),
        ({"magnitude": 0.1, "direction": [1.0, 0.0, 0.0]}, "^direction must be a finite array"),
        ({"magnitude": 0.1, "direction": [1.0, math.nan]}, "^direction must be a finite array"),
    ],
)
def test_bad_disturbance(env: gym.Env[Any, Any], kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ExternalDisturbance(env, **kwargs)


# ------------------------------------------------------------------------------------ configs
def _config(**changes: Any) -> dict[str, Any]:
    raw: dict[str, Any] = {
        "envs": ["ReleqSatellite-v0"],
        "episodes": 1,
        "perturbations": {"action_noise": {"sizes": [0, 0.1]}},
        "agents": [{"name": "zero"}],
    }
    raw.update(changes)
    return raw


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"perturbations": {"wind": {"sizes": [0, 1]}}}, "unknown perturbation kind 'wind'"),
        ({"perturbations": {"action_noise": {"sizes": 0.1}}}, r"action_noise\.sizes must be a non-empty list"),
        ({"perturbations": {"action_noise": {"sizes": []}}}, r"action_noise\.sizes must be a non-empty list"),
        ({"perturbations": {"action_noise": {"sizes": [0, "big"]}}}, r"action_noise\.sizes\[1\] must be a number"),
        ({"perturbations": {"action_noise": {"sizes": [0, None]}}}, r"action_noise\.sizes\[1\] must be a number"),
        ({"perturbations": {"action_noise": {"sizes": [0, True]}}}, r"action_noise\.sizes\[1\] must be a number"),
        ({"perturbations": {"action_noise": {"sizes": [0, -0.1]}}}, r"action_noise\.sizes\[1\] must be non-negative"),
        ({"perturbations": {"action_noise": {"sizes": [0, math.nan]}}}, r"action_noise\.sizes\[1\] must be finite"),
        ({"perturbations": {"action_noise": {"sizes": [0.1, 0.1]}}}, "repeated values"),
        ({"perturbations": {"action_delay": {"sizes": [0, 1.5]}}}, r"action_delay\.sizes\[1\] must be an integer"),
        ({"perturbations": {"action_delay": {"sizes": [0, -2]}}}, r"action_delay\.sizes\[1\] must be >= 0"),
        ({"perturbations": {"steps_per_period": {"sizes": [64, 0]}}}, r"steps_per_period\.sizes\[1\] must be >= 1"),
        ({"perturbations": {"action_noise": {"sizes": [0], "groups": {"xi": 1}}}}, r"perturbations\.action_noise: unknown keys \['groups'\]"),
        ({"perturbations": {"observation_noise": {"sizes": [0], "groups": {"speed": 1}}}}, r"groups: unknown keys \['speed'\]"),
        ({"perturbations": {"observation_noise": {"sizes": [0], "groups": {"xi": -1}}}}, "weights must be >= 0"),
        ({"perturbations": {}}, "perturbations: at least one kind"),
        ({"agents": [{"name": "genius"}]}, r"agents\[0\]\.name: unknown agent 'genius'"),
        ({"agents": [{"name": "ppo"}]}, r"agents\[0\]\.runs: agent 'ppo' needs the folder"),
        ({"agents": [{"name": "zero", "runs": "x"}]}, r"agents\[0\]\.runs: only trained agents"),
        ({"agents": [{"name": "zero"}, {"name": "zero"}]}, "labels must be unique"),
        ({"agents": [{"name": "mpc", "exclude": {"wind": [1]}}]}, r"agents\[0\]\.exclude: unknown perturbation kind"),
        ({"episodes": 0}, "episodes must be >= 1"),
        ({"episodes": 2.5}, "episodes must be an integer"),
        ({"success_tolerance": -1}, "success_tolerance must be positive"),
        ({"envs": "ReleqSatellite-v0"}, "envs must be 'all' or a non-empty list"),
        ({"env_kwargs": {"steps_per_period": 32}}, r"env_kwargs\.steps_per_period"),
        ({"colour": "blue"}, r"unknown keys \['colour'\]"),
    ],
)  # fmt: skip
def test_bad_config(changes: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_config(_config(**changes))


def test_config_not_a_mapping() -> None:
    with pytest.raises(ConfigError, match="must be a mapping"):
        parse_config([1, 2, 3])


def test_unknown_env_id_is_named(tmp_path: Path) -> None:
    config = parse_config(_config(envs=["ReleqNothing-v9"]))
    with pytest.raises(ConfigError, match=r"envs: unknown ids \['ReleqNothing-v9'\]"):
        run_battery(config, tmp_path, progress=False)


def test_unknown_config_name() -> None:
    with pytest.raises(ConfigError, match="--config 'no_such_battery'"):
        load_config("no_such_battery")


def test_invalid_yaml_file_is_named(tmp_path: Path) -> None:
    file = tmp_path / "bad.yaml"
    file.write_text("perturbations: [1\n")
    with pytest.raises(ConfigError, match="bad.yaml: invalid YAML"):
        load_config(file)


@pytest.mark.parametrize("jobs", [0, -1, 1.5, True])
def test_bad_jobs(tmp_path: Path, jobs: Any) -> None:
    with pytest.raises(ConfigError, match="--jobs must be a positive integer"):
        run_battery(parse_config(_config()), tmp_path, jobs=jobs, progress=False)


def test_command_line_errors_exit_2_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    from experiments.robustness import main

    with pytest.raises(SystemExit) as stop:
        main(["--config", "no_such_battery", "--out", "/nonexistent/x"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no_such_battery" in err


@pytest.mark.parametrize(
    "widths, match",
    [
        ({"inertia": -0.1}, r"^widths\['inertia'\] must be non-negative"),
        ({"inertia": math.nan}, r"^widths\['inertia'\] must be finite"),
        ({"inertia": 1.0}, r"^widths\['inertia'\] must be < 1"),
        (
            {"max_force": 0.1},
            "widths: 'max_force' is not a physical parameter of ReleqSatellite-v0",
        ),
        ({"mass": 0.1}, "widths: 'mass' is not a physical parameter"),
    ],
)
def test_bad_parameter_widths(env: gym.Env[Any, Any], widths: dict[str, Any], match: str) -> None:
    from releq_gym.wrappers import RandomizedParameters

    with pytest.raises(ValueError, match=match):
        RandomizedParameters(env, widths)
