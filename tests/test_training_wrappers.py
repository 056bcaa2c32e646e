"""Training in perturbation wrappers: the zoo's ``env_wrapper`` key, its resolution without eval,
the wrapped training VecEnv (seeding, episode statistics, zero sizes == no wrapper), provenance,
the robust PPO entry, and the battery's selection of cells."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml

import releq_gym  # noqa: F401 - registers the ids
from agents.env_factory import (
    WRAPPERS,
    WrapperChain,
    make_eval_env,
    make_train_env,
    resolve_wrapper,
    wrapper_provenance,
)
from agents.errors import ConfigError
from agents.hyperparams import load_hyperparams, parse_env_wrapper, preprocess_hyperparams
from releq_gym.wrappers import ObservationNoise, RandomizedParameters

ROOT = Path(__file__).resolve().parents[1]
SAT = "ReleqSatellite-v0"
SHORT: dict[str, Any] = {"duration": 2 * math.pi}  # 64 steps
ROBUST: tuple[tuple[str, dict[str, Any]], ...] = (
    ("RandomizedParameters", {"widths": {"inertia": 0.1}}),
    ("ObservationNoise", {"xi": 0.003, "pose": 0.003}),
)


# ----------------------------------------------------------------------------- the key
def test_parse_env_wrapper_accepts_the_zoo_forms() -> None:
    assert parse_env_wrapper(None) == ()
    assert parse_env_wrapper("ActionNoise") == (("ActionNoise", {}),)
    assert parse_env_wrapper({"ActionNoise": {"std": 0.1}}) == (("ActionNoise", {"std": 0.1}),)
    assert parse_env_wrapper(
        ["ActionDelay", {"ActionNoise": None}, {"ActionNoise": {"std": 1}}]
    ) == (
        ("ActionDelay", {}),
        ("ActionNoise", {}),
        ("ActionNoise", {"std": 1}),
    )


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (3, r"env_wrapper'\[0\].*wrapper name"),
        ([{"A": {}, "B": {}}], r"env_wrapper'\[0\].*exactly one key"),
        (["ActionNoise", {"ActionNoise": [0.1]}], r"env_wrapper'\[1\].*keywords of 'ActionNoise'"),
        ([""], r"env_wrapper'\[0\].*non-empty"),
        ([{"ActionNoise": {1: 2}}], r"env_wrapper'\[0\].*string keys"),
    ],
)
def test_parse_env_wrapper_refuses_other_forms(value: Any, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_env_wrapper(value)


def test_preprocess_keeps_the_wrappers_out_of_the_algorithm_keywords() -> None:
    hp = preprocess_hyperparams({"n_envs": 2, "env_wrapper": [{"ActionNoise": {"std": 0.1}}]})
    assert hp.env_wrapper == (("ActionNoise", {"std": 0.1}),)
    assert "env_wrapper" not in hp.algo_kwargs
    assert preprocess_hyperparams({}).env_wrapper == ()


# ----------------------------------------------------------------------------- resolution
def test_short_and_dotted_names_resolve_to_the_releq_wrappers() -> None:
    assert set(WRAPPERS) == {
        "ObservationNoise", "ActionNoise", "ActionDelay", "ExternalDisturbance",
        "RandomizedParameters",
    }  # fmt: skip
    assert resolve_wrapper("ObservationNoise") is ObservationNoise
    assert resolve_wrapper("releq_gym.wrappers.RandomizedParameters") is RandomizedParameters
    assert resolve_wrapper("gymnasium.wrappers.TimeAwareObservation") is (
        gym.wrappers.TimeAwareObservation
    )


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("NoSuchWrapper", "unknown wrapper 'NoSuchWrapper'; known: ActionDelay"),
        ("collections.OrderedDict", "not a gymnasium.Wrapper subclass"),
        ("gymnasium.make", "not a gymnasium.Wrapper subclass"),
        ("no_such_module_xyz.Wrapper", "cannot import module 'no_such_module_xyz'"),
        ("releq_gym.wrappers.Nope", "has no 'Nope'"),
        ("os.system('true').X", "not a dotted class name"),
        ("releq_gym.wrappers.Observation Noise", "unknown wrapper"),
    ],
)
def test_bad_names_are_config_errors_naming_the_key(name: str, match: str) -> None:
    with pytest.raises(ConfigError, match="env_wrapper") as error:
        resolve_wrapper(name)
    assert match in str(error.value)
    with pytest.raises(ConfigError, match="env_wrapper"):
        WrapperChain([(name, {})])


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        (("ActionNoise", {"sdt": 0.1}), "ActionNoise.*sdt"),
        (("ActionNoise", {"std": -1.0}), "ActionNoise.*std"),
        (("RandomizedParameters", {"widths": {"mass": 0.1}}), "'mass' is not a physical"),
        (("RandomizedParameters", {"widths": {"inertia": 1.5}}), "must be < 1"),
    ],
)
def test_bad_keywords_are_config_errors_naming_the_wrapper(
    spec: tuple[str, dict[str, Any]], match: str
) -> None:
    with pytest.raises(ConfigError, match=r"env_wrapper'\[0\]") as error:
        make_eval_env(SAT, SHORT, [spec])
    assert error.match(match)


def test_the_chain_applies_the_first_wrapper_innermost_and_pickles() -> None:
    import pickle

    chain = pickle.loads(pickle.dumps(WrapperChain(ROBUST)))
    env = chain(gym.make(SAT, **SHORT))
    assert isinstance(env, ObservationNoise) and isinstance(env.env, RandomizedParameters)
    env.close()
    assert wrapper_provenance(ROBUST) == [
        {"name": "releq_gym.wrappers.RandomizedParameters", "kwargs": {"widths": {"inertia": 0.1}}},
        {"name": "releq_gym.wrappers.ObservationNoise", "kwargs": {"xi": 0.003, "pose": 0.003}},
    ]


# ----------------------------------------------------------------------------- the VecEnv
def _rollout(venv: Any, steps: int, seed: int = 3) -> tuple[np.ndarray, list[dict[str, Any]]]:
    rng = np.random.default_rng(seed)
    observations = [venv.reset()]
    episodes: list[dict[str, Any]] = []
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (venv.num_envs, *venv.action_space.shape)).astype(np.float32)
        obs, _rewards, _dones, infos = venv.step(actions)
        observations.append(obs)
        episodes += [info["episode"] for info in infos if "episode" in info]
    return np.stack(observations), episodes


def test_wrapped_training_env_is_seeded_per_rank_and_reproducible() -> None:
    a = make_train_env(SAT, 3, 7, SHORT, ROBUST)
    b = make_train_env(SAT, 3, 7, SHORT, ROBUST)
    obs_a, episodes = _rollout(a, 70)
    obs_b, _ = _rollout(b, 70)
    assert np.array_equal(obs_a, obs_b)
    # sub-environment rank starts as the single wrapped environment reset with seed 7 + rank
    for rank in range(3):
        single = WrapperChain(ROBUST)(gym.make(SAT, **SHORT))
        first, _info = single.reset(seed=7 + rank)
        assert np.array_equal(obs_a[0, rank], first)
        single.close()
    assert not np.array_equal(obs_a[0, 0], obs_a[0, 1])
    # Monitor-style episode statistics: every sub-env finished one 64-step episode
    assert len(episodes) == 3 and all(e["l"] == 64 and np.isfinite(e["r"]) for e in episodes)
    a.close()
    b.close()


def test_zero_size_wrappers_train_in_the_nominal_world_bitwise() -> None:
    zero: tuple[tuple[str, dict[str, Any]], ...] = (
        ("RandomizedParameters", {"widths": {"inertia": 0.0}}),
        ("ObservationNoise", {}),
    )
    native = make_train_env(SAT, 2, 5, SHORT)
    wrapped = make_train_env(SAT, 2, 5, SHORT, zero)
    noisy = make_train_env(SAT, 2, 5, SHORT, ROBUST)
    obs_native, ep_native = _rollout(native, 70)
    obs_wrapped, ep_wrapped = _rollout(wrapped, 70)
    obs_noisy, _ = _rollout(noisy, 70)
    assert np.array_equal(obs_native, obs_wrapped)
    assert [e["r"] for e in ep_native] == [e["r"] for e in ep_wrapped]
    assert not np.array_equal(obs_native, obs_noisy)
    for venv in (native, wrapped, noisy):
        venv.close()


# ----------------------------------------------------------------------------- train()
def test_train_records_the_wrappers_and_validates_nominally(tmp_path: Path) -> None:
    from agents.training import train

    entry = {
        "policy": "MlpPolicy",
        "n_envs": 2,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "env_wrapper": [
            {"releq_gym.wrappers.RandomizedParameters": {"widths": {"inertia": 0.1}}},
            {"ObservationNoise": {"xi": 0.003, "pose": 0.003}},
        ],
    }
    out = tmp_path / "run"
    train("ppo", SAT, out, timesteps=128, hyperparams=entry, env_kwargs=SHORT, eval_freq=128,
          eval_episodes=1, zoo_layout=False)  # fmt: skip
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["env_wrapper"] == [
        {"name": "releq_gym.wrappers.RandomizedParameters", "kwargs": {"widths": {"inertia": 0.1}}},
        {"name": "releq_gym.wrappers.ObservationNoise", "kwargs": {"xi": 0.003, "pose": 0.003}},
    ]
    assert config["hyperparams"]["env_wrapper"] == entry["env_wrapper"]
    assert "env_wrapper" not in config["algo_kwargs"]
    from stable_baselines3 import PPO

    assert (out / "model.zip").is_file()
    PPO.load(out / "model.zip", device="cpu")
    plain = train("ppo", SAT, tmp_path / "plain", timesteps=64, hyperparams={
        k: v for k, v in entry.items() if k != "env_wrapper"}, env_kwargs=SHORT, eval_freq=0,
        zoo_layout=False)  # fmt: skip
    assert yaml.safe_load((plain.out_dir / "config.yml").read_text())["env_wrapper"] == []


def test_train_refuses_a_bad_wrapper_before_making_the_run(tmp_path: Path) -> None:
    from agents.training import train

    out = tmp_path / "run"
    with pytest.raises(ConfigError, match="env_wrapper.*NoSuchWrapper"):
        train("ppo", SAT, out, timesteps=64, hyperparams={"env_wrapper": "NoSuchWrapper"},
              env_kwargs=SHORT, eval_freq=0)  # fmt: skip
    with pytest.raises(ConfigError, match=r"env_wrapper'\[0\] ActionNoise"):
        train("ppo", SAT, out, timesteps=64, hyperparams={"env_wrapper": {"ActionNoise": {
            "std": "big"}}}, env_kwargs=SHORT, eval_freq=0)  # fmt: skip
    assert not out.exists()


def test_the_validator_uses_the_nominal_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import agents.callbacks as callbacks
    from agents.training import train

    made: list[tuple[Any, Any]] = []
    real = callbacks.make_eval_env

    def spy(env_id: str, env_kwargs: Any, *args: Any, **kwargs: Any) -> Any:
        made.append((args, kwargs))
        return real(env_id, env_kwargs, *args, **kwargs)

    monkeypatch.setattr(callbacks, "make_eval_env", spy)
    entry = {"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1,
             "env_wrapper": [{"ActionNoise": {"std": 0.1}}]}  # fmt: skip
    train("ppo", SAT, tmp_path / "r", timesteps=64, hyperparams=entry, env_kwargs=SHORT,
          eval_freq=64, eval_episodes=1, zoo_layout=False)  # fmt: skip
    assert made and all(not args and not kwargs for args, kwargs in made)


# ----------------------------------------------------------------------------- the robust entry
def test_the_robust_entry_is_the_standard_satellite_entry_plus_wrappers() -> None:
    hp_dir = ROOT / "experiments" / "hyperparams"
    robust = load_hyperparams(hp_dir / "ppo_robust.yml", SAT)
    standard = load_hyperparams(hp_dir / "ppo.yml", SAT)
    wrappers = robust.pop("env_wrapper")
    assert robust == standard
    assert float(standard["n_timesteps"]) == 5e5
    specs = parse_env_wrapper(wrappers)
    assert [resolve_wrapper(name) for name, _ in specs] == [RandomizedParameters, ObservationNoise]
    env = make_eval_env(SAT, {}, specs)
    assert isinstance(env, ObservationNoise) and env.std["xi"] == env.std["pose"] == 0.003
    assert isinstance(env.env, RandomizedParameters) and env.env.widths == {"inertia": 0.1}
    _obs, info = env.reset(seed=1)
    drawn = np.asarray(info["parameters"]["inertia"])
    assert np.all(np.abs(drawn / np.array([1.0, 2.0, 3.0]) - 1.0) <= 0.1) and not np.allclose(
        drawn, [1.0, 2.0, 3.0]
    )
    env.close()


# ----------------------------------------------------------------------------- the battery
def test_standard_battery_has_the_robust_row_beside_the_nominal_ppo() -> None:
    from experiments.robustness.config import load_config

    config = load_config("standard")
    rows = {a.label: a for a in config.agents}
    assert rows["ppo"].runs == "experiments/results/standard/runs/ppo"
    assert rows["ppo_robust"].name == "ppo"
    assert rows["ppo_robust"].runs == "experiments/results/robust_ppo/runs/ppo"


def test_runs_without_a_model_are_left_out(tmp_path: Path) -> None:
    from experiments.robustness.config import parse_config

    for seed, done in ((0, True), (1, False), (10, True)):
        run = tmp_path / "runs" / SAT / f"seed_{seed}"
        run.mkdir(parents=True)
        if done:
            (run / "model.zip").write_bytes(b"")
    config = parse_config({"envs": [SAT], "perturbations": {"action_noise": {"sizes": [0]}},
                           "agents": [{"name": "ppo", "runs": str(tmp_path / "runs")}]})  # fmt: skip
    assert [p.name for p in config.agents[0].models(SAT, tmp_path)] == ["seed_0", "seed_10"]


def test_a_selection_runs_only_its_cells_and_run_json_keeps_the_sessions(tmp_path: Path) -> None:
    from experiments.robustness.config import parse_config
    from experiments.robustness.runner import run_battery

    config = parse_config({
        "envs": [SAT], "env_kwargs": {"duration": 4.0}, "episodes": 1,
        "perturbations": {"action_noise": {"sizes": [0, 0.1]}},
        "agents": [{"name": "zero"}, {"name": "zero", "label": "zero2"}],
    })  # fmt: skip
    first = run_battery(config, tmp_path, progress=False, reps=50, agents=["zero2"])
    assert (first["ran"], first["not_selected"], first["missing"]) == (2, 2, 2)
    assert sorted(p.name for p in (tmp_path / "cells" / SAT).iterdir()) == ["zero2"]
    second = run_battery(config, tmp_path, progress=False, reps=50, env_ids=[SAT])
    assert (second["ran"], second["skipped"], second["not_selected"]) == (2, 2, 0)
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["selection"] == {"agents": "all", "env_ids": [SAT]}
    assert [p["selection"]["agents"] for p in record["previous"]] == [["zero2"]]
    assert "| ReleqSatellite-v0 | zero2 |" in (tmp_path / "robustness.md").read_text()
    with pytest.raises(ConfigError, match="--only-agents.*'nobody'"):
        run_battery(config, tmp_path, progress=False, agents=["nobody"])
    with pytest.raises(ConfigError, match="--only-envs.*ReleqPlanarBody-v0"):
        run_battery(config, tmp_path, progress=False, env_ids=["ReleqPlanarBody-v0"])
