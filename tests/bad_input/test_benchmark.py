"""Bad benchmark configs, flags and output folders: each is a ConfigError naming the input.

Every case asserts the error type (:class:`agents.errors.ConfigError`, a ``ValueError``) and that
the message names the file and the key (or the flag); the fault cases assert that the rerun
completes.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from agents.errors import ConfigError
from experiments.benchmark import add_arguments, load_config, run_benchmark, run_from_args

BASE: dict[str, Any] = {
    "name": "bad",
    "envs": ["ReleqSatellite-v0"],
    "env_kwargs": {"duration": 8 * math.pi},
    "evaluation": {"episodes": 1, "seed": 0, "speed_tolerance": 0.01},
    "agents": [
        {"name": "zero"},
        {"name": "ppo", "seeds": [0], "timesteps": 256, "overrides": {"n_envs": 1}},
    ],
}


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """A mutation of BASE: set the dotted ``path`` (list indices as integers) to ``value``."""

    def mutate(data: dict[str, Any]) -> None:
        *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        node: Any = data
        for part in parents:
            node = node[part]
        node[last] = value

    return mutate


#: (case id, mutation, words the message must contain besides the file name)
CASES: list[tuple[str, Callable[[dict[str, Any]], None], tuple[str, ...]]] = [
    ("tolerance-nan", _set("evaluation.speed_tolerance", math.nan), ("evaluation.speed_tolerance", "finite")),
    ("tolerance-inf", _set("evaluation.speed_tolerance", math.inf), ("evaluation.speed_tolerance", "finite")),
    ("tolerance-negative", _set("evaluation.speed_tolerance", -0.01), ("evaluation.speed_tolerance", "positive")),
    ("tolerance-zero", _set("evaluation.speed_tolerance", 0.0), ("evaluation.speed_tolerance", "positive")),
    ("tolerance-text", _set("evaluation.speed_tolerance", "abc"), ("evaluation.speed_tolerance", "'abc'")),
    ("tolerance-bool", _set("evaluation.speed_tolerance", True), ("evaluation.speed_tolerance",)),
    ("episodes-zero", _set("evaluation.episodes", 0), ("evaluation.episodes", ">= 1")),
    ("episodes-fraction", _set("evaluation.episodes", 2.5), ("evaluation.episodes", "integer")),
    ("episodes-bool", _set("evaluation.episodes", True), ("evaluation.episodes", "integer")),
    ("seed-negative", _set("evaluation.seed", -1), ("evaluation.seed", ">= 0")),
    ("unknown-evaluation-key", _set("evaluation.tolerance", 0.1), ("unknown evaluation keys", "tolerance")),
    ("unknown-top-key", _set("agent", []), ("unknown keys", "agent")),
    ("envs-empty", _set("envs", []), ("'envs'",)),
    ("envs-string", _set("envs", "ReleqSatellite-v0"), ("'envs'",)),
    ("envs-duplicate", _set("envs", ["ReleqSatellite-v0"] * 2), ("duplicate environment ids",)),
    ("env-unknown", _set("envs", ["ReleqNothing-v0"]), ("unknown environment id", "ReleqNothing-v0")),
    ("env-kwargs-list", _set("env_kwargs", [1]), ("'env_kwargs'",)),
    ("agents-empty", _set("agents", []), ("'agents'",)),
    ("agent-unknown", _set("agents.0.name", "alien"), ("agents[0]", "unknown agent 'alien'")),
    ("agent-unknown-key", _set("agents.0.gain", 2), ("agents[0]", "unknown keys", "gain")),
    ("agent-unknown-kwarg", _set("agents.0.kwargs", {"epsilon": 0.1}), ("agents[0]", "unknown kwargs", "epsilon")),
    ("label-duplicate", _set("agents.1.label", "zero"), ("duplicate agent labels",)),
    ("label-path", _set("agents.1.label", "../escape"), ("agents[1]", "'label'", "path")),
    ("seeds-untrained", _set("agents.0.seeds", [0]), ("agents[0]", "not trained", "seeds")),
    ("seeds-duplicate", _set("agents.1.seeds", [3, 3]), ("agents[1]", "duplicate seeds")),
    ("seeds-negative", _set("agents.1.seeds", [-1]), ("agents[1]", "seeds", ">= 0")),
    ("seeds-text", _set("agents.1.seeds", ["a"]), ("agents[1]", "seeds", "integer")),
    ("timesteps-zero", _set("agents.1.timesteps", 0), ("agents[1]", "timesteps", ">= 1")),
    ("timesteps-text", _set("agents.1.timesteps", "many"), ("agents[1]", "timesteps", "integer")),
    ("eval-episodes-zero", _set("agents.1.eval_episodes", 0), ("agents[1]", "eval_episodes")),
    ("overrides-untrained", _set("agents.0.overrides", {"n_envs": 2}), ("agents[0]", "not trained", "overrides")),
    ("overrides-list", _set("agents.1.overrides", ["n_envs"]), ("agents[1]", "'overrides'")),
    ("hyperparams-missing-file", _set("agents.1.hyperparams", "none.yml"), ("hyperparameter file not found", "none.yml")),
    ("hyperparams-not-a-name", _set("agents.1.hyperparams", 3), ("agents[1]", "'hyperparams'")),
]  # fmt: skip

#: Strings that escape ``eval(text, {"__builtins__": {}})``: each must be refused, naming the key.
PAYLOADS = [
    ("policy_kwargs", "__import__('os').system('touch {marker}')"),
    ("policy_kwargs", "[c for c in ().__class__.__base__.__subclasses__() if c.__name__ == "
     "'Popen'][0](['touch', '{marker}'])"),
    ("policy_kwargs", "dict(net_arch=(lambda: open('{marker}', 'w'))())"),
    ("normalize", "dict(norm_obs=__import__('os').system('touch {marker}'))"),
    ("env_kwargs", "().__class__.__mro__[1].__subclasses__()"),
]  # fmt: skip


def _write(tmp_path: Path, data: Any, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


@pytest.mark.parametrize(("case", "mutate", "words"), CASES, ids=[c[0] for c in CASES])
def test_bad_config_names_file_and_key(
    tmp_path: Path, case: str, mutate: Callable[[dict[str, Any]], None], words: tuple[str, ...]
) -> None:
    data = copy.deepcopy(BASE)
    mutate(data)
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as error:
        load_config(path)
    message = str(error.value)
    assert str(path) in message or "none.yml" in message, message
    for word in words:
        assert word in message, (case, message)
    assert "\n" not in message


@pytest.mark.parametrize(("key", "payload"), PAYLOADS)
def test_hyperparameter_payloads_are_refused_not_run(
    tmp_path: Path, key: str, payload: str
) -> None:
    marker = tmp_path / "PWNED"
    data = copy.deepcopy(BASE)
    data["agents"][1]["overrides"][key] = payload.format(marker=marker)
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as error:
        load_config(path)
    assert key in str(error.value) and str(path) in str(error.value)
    assert not marker.exists()


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("- just\n- a list\n", ("expected a mapping",)),
        ("envs: [unclosed\n", ("invalid YAML",)),
        ("agents:\n  - 42\n", ("agents[0]", "expected a mapping with 'name'")),
    ],
    ids=["not-a-mapping", "invalid-yaml", "agent-not-a-mapping"],
)
def test_malformed_config_files(tmp_path: Path, text: str, words: tuple[str, ...]) -> None:
    if "envs" not in text and "agents" in text:
        text = "envs: [ReleqSatellite-v0]\n" + text
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as error:
        load_config(path)
    assert str(path) in str(error.value)
    for word in words:
        assert word in str(error.value)


def test_missing_config_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="config file not found"):
        load_config(tmp_path / "none.yaml")


# ------------------------------------------------------------------------------------ flags
def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(list(argv))


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--out", "X"], ("--config", "required")),
        (["--config", "smoke"], ("--out", "required")),
        (["--config", "nosuch", "--out", "X"], ("--config 'nosuch'", "smoke", "standard")),
        (["--config", "nosuch.yaml", "--out", "X"], ("--config", "config file not found")),
        (["--config", "smoke", "--out", "X", "--jobs", "0"], ("--jobs", ">= 1")),
        (["--config", "smoke", "--out", "X", "--threads", "0"], ("--threads", ">= 1")),
        (["--config", "smoke", "--out", "X", "--max-retries", "-1"], ("--max-retries",)),
        (["--config", "smoke", "--out", "X", "--address", "auto"], ("--address", "--backend ray")),
    ],
    ids=["no-config", "no-out", "unknown-name", "missing-path", "jobs", "threads", "retries", "address-local"],
)  # fmt: skip
def test_bad_flags(tmp_path: Path, argv: list[str], words: tuple[str, ...]) -> None:
    argv = [str(tmp_path / a) if a == "X" else a for a in argv]
    with pytest.raises(ConfigError) as error:
        run_from_args(_args(*argv))
    for word in words:
        assert word in str(error.value), str(error.value)
    assert not (tmp_path / "X").exists()  # nothing was written


# ----------------------------------------------------------------------------------- faults
def _good(tmp_path: Path) -> Path:
    data = copy.deepcopy(BASE)
    data["agents"] = [{"name": "zero"}]
    return _write(tmp_path, data, "good.yaml")


def test_corrupt_session_log_names_the_file(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "sessions.json").write_text("{not json")
    with pytest.raises(ConfigError) as error:
        run_benchmark(_good(tmp_path), out, reps=100)
    assert "sessions.json" in str(error.value) and "delete it" in str(error.value)
    assert (out / "sessions.json").read_text() == "{not json"  # left for the user to inspect


def test_corrupt_failure_list_names_the_file(tmp_path: Path) -> None:
    config = _good(tmp_path)
    out = tmp_path / "out"
    run_benchmark(config, out, reps=100)
    (out / "failures.json").write_text('{"a": 1}')
    with pytest.raises(ConfigError, match="failures.json: expected a JSON list"):
        run_from_args(_args("--config", str(config), "--out", str(out), "--tables-only"))


def test_corrupt_evaluation_reruns_the_cell(tmp_path: Path) -> None:
    config = _good(tmp_path)
    out = tmp_path / "out"
    run_benchmark(config, out, reps=100)
    evaluation = out / "runs" / "zero" / "ReleqSatellite-v0" / "evaluation.json"
    good = json.loads(evaluation.read_text())
    evaluation.write_text(evaluation.read_text()[:40])  # a torn file (not written by us)
    run_benchmark(config, out, reps=100)
    again = json.loads(evaluation.read_text())
    assert [e["return"] for e in again["episodes"]] == [e["return"] for e in good["episodes"]]
    assert [s["runs_executed"] for s in json.loads((out / "sessions.json").read_text())] == [1, 1]
