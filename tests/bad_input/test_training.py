"""Bad input and faults for training, run directories, resume, concurrency and model files.

Each case asserts the error type and that the message names the offending file or argument; the
fault cases (damaged checkpoints, run files) assert the warning naming the file and that the rerun
completes.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402

import releq_gym  # noqa: E402,F401 - registers the ids
from agents.errors import ConfigError, RunLockedError  # noqa: E402
from agents.loading import load_sb3_agent  # noqa: E402
from agents.runs import RunLock, RunRecoveryWarning, run_is_complete  # noqa: E402
from agents.training import train  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV = "ReleqSatellite-v0"
OTHER = "ReleqPlanarBody-v0"
SHORT: dict[str, Any] = {"duration": 8 * math.pi}  # 256 steps
HP: dict[str, Any] = {
    "policy": "MlpPolicy",
    "n_envs": 2,
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 1,
    "gamma": 0.99,
    "normalize": "dict(norm_obs=True, norm_reward=False)",
    "policy_kwargs": "dict(net_arch=[16])",
}


def _train(out: Path, **overrides: Any) -> Any:
    kwargs: dict[str, Any] = {
        "timesteps": 256,
        "hyperparams": HP,
        "env_kwargs": SHORT,
        "eval_freq": 0,
        "checkpoint_freq": 128,
    }
    kwargs.update(overrides)
    env_id = kwargs.pop("env_id", ENV)
    return train(kwargs.pop("algo", "ppo"), env_id, out, **kwargs)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete 256-step PPO run with checkpoints at 128 and 256 timesteps."""
    out = tmp_path_factory.mktemp("run") / "run"
    _train(out)
    return out


@pytest.fixture
def copy(trained: Path, tmp_path: Path) -> Path:
    """A private copy of the trained run (resuming it with timesteps=384 trains 128 more)."""
    out = tmp_path / "run"
    shutil.copytree(trained, out)
    (out / "train.lock").unlink(missing_ok=True)
    return out


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


# ------------------------------------------------------------------------- arguments of train
def test_train_without_hyperparameters(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="hyperparams_file"):
        train("ppo", ENV, tmp_path / "x", timesteps=64)


def test_train_missing_hyperparameter_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="none.yml"):
        train("ppo", ENV, tmp_path / "x", hyperparams_file=tmp_path / "none.yml")


@pytest.mark.parametrize("timesteps", [0, -5, "100", 1.5, True])
def test_train_bad_timesteps(tmp_path: Path, timesteps: Any) -> None:
    with pytest.raises(ConfigError, match="timesteps"):
        _train(tmp_path / "x", timesteps=timesteps)
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("name", ["eval_freq", "checkpoint_freq", "eval_episodes", "threads"])
def test_train_negative_frequencies(tmp_path: Path, name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        _train(tmp_path / "x", **{name: -1})


def test_train_seed_outside_the_training_range(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="training seed 4999 with n_envs=2"):
        _train(tmp_path / "x", seed=4999)


@pytest.mark.parametrize("seed", ["3", 1.0, None])
def test_train_seed_of_the_wrong_type(tmp_path: Path, seed: Any) -> None:
    with pytest.raises(ConfigError, match="seed must be an integer"):
        _train(tmp_path / "x", seed=seed)


def test_train_unknown_algorithm(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown algorithm 'dqn'"):
        _train(tmp_path / "x", algo="dqn")


def test_train_negative_n_steps_names_the_key(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="'n_steps' must lie in"):
        _train(tmp_path / "x", hyperparams={**HP, "n_steps": -4})


def test_train_unknown_algorithm_keyword_names_it(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="bad hyperparameters for ppo.*n_stepz"):
        _train(tmp_path / "x", hyperparams={**HP, "n_stepz": 8})


def test_train_code_in_a_hyperparameter_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    payload = "().__class__.__bases__[0].__subclasses__()"
    with pytest.raises(ConfigError, match="'policy_kwargs'"):
        _train(tmp_path / "x", hyperparams={**HP, "policy_kwargs": payload})
    assert not (tmp_path / "x").exists()


def test_train_unknown_env_kwarg_names_it(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="env_kwargs for ReleqSatellite-v0.*no_such_key"):
        _train(tmp_path / "x", env_kwargs={"no_such_key": 1})


def test_train_unknown_env_id(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="NoSuchEnv-v0"):
        _train(tmp_path / "x", env_id="NoSuchEnv-v0")


def test_train_out_is_a_file(tmp_path: Path) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(ConfigError, match="--out .*file: exists and is not a directory"):
        _train(target)


def test_train_out_cannot_be_created(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="--out .*file/run: cannot create"):
        _train(tmp_path / "file" / "run")


# ------------------------------------------------------------------------- run directories
def test_train_into_a_run_without_resume(trained: Path) -> None:
    before = _snapshot(trained)
    with pytest.raises(ConfigError, match="already holds a run; pass --resume"):
        _train(trained)
    assert _snapshot(trained) == before


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"seed": 3}, "seed differs from its config.yml (saved 0, given 3)"),
        ({"hyperparams": {**HP, "n_epochs": 2}}, "hyperparams differs from its config.yml (keys n_epochs)"),
        ({"env_kwargs": {"duration": 4 * math.pi}}, "env_kwargs differs from its config.yml (keys duration)"),
        ({"env_id": OTHER}, "env_id differs from its config.yml (saved 'ReleqSatellite-v0'"),
    ],
)  # fmt: skip
def test_resume_a_complete_run_with_other_settings(
    trained: Path, change: dict[str, Any], named: str
) -> None:
    before = _snapshot(trained)
    with pytest.raises(ConfigError) as info:
        _train(trained, resume=True, **change)
    assert named in str(info.value) and str(trained) in str(info.value)
    assert _snapshot(trained) == before


def test_resume_a_complete_run_with_the_same_settings_is_a_no_op(trained: Path) -> None:
    before = _snapshot(trained)
    result = _train(trained, resume=True)
    assert result.timesteps == 256
    assert _snapshot(trained) == before


def test_a_second_training_into_a_locked_directory_fails_at_once(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with RunLock(out):
        start = time.perf_counter()
        with pytest.raises(RunLockedError, match="train.lock"):
            _train(out)
        assert time.perf_counter() - start < 5.0
    assert not (out / "config.yml").exists()


@pytest.mark.slow
def test_two_trainings_started_together(tmp_path: Path) -> None:
    out = tmp_path / "run"
    code = (
        f"import math, sys; sys.path.insert(0, {str(ROOT)!r}); "
        "from agents.training import train; from agents.errors import RunLockedError; "
        f"hp = {HP!r}\n"
        "try:\n"
        f"    train('ppo', {ENV!r}, {str(out)!r}, timesteps=1024, hyperparams=hp, "
        "env_kwargs={'duration': 8 * math.pi}, eval_freq=0, checkpoint_freq=0)\n"
        "except RunLockedError as error:\n"
        "    print('LOCKED', error); sys.exit(3)\n"
    )
    procs = [
        subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, cwd=ROOT)
        for _ in range(2)
    ]
    outputs = [p.communicate(timeout=600)[0] for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes == [0, 3], outputs
    assert any("LOCKED" in o and "train.lock" in o for o in outputs)
    assert run_is_complete(out) and not (out / "train.lock").exists()


@pytest.mark.slow
def test_killed_training_resumes_from_its_last_checkpoint(tmp_path: Path) -> None:
    import signal

    out = tmp_path / "run"
    code = (
        f"import math, sys; sys.path.insert(0, {str(ROOT)!r}); "
        "from agents.training import train; "
        f"train('ppo', {ENV!r}, {str(out)!r}, timesteps=100000, hyperparams={HP!r}, "
        "env_kwargs={'duration': 8 * math.pi}, eval_freq=0, checkpoint_freq=128)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT)
    checkpoint = out / "checkpoints" / "checkpoint.json"
    deadline = time.time() + 300
    while time.time() < deadline:
        if checkpoint.is_file() and json.loads(checkpoint.read_text())["timesteps"] >= 256:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (out / "train.lock").is_file()  # left behind by the killed process
    reached = json.loads(checkpoint.read_text())["timesteps"]
    with pytest.warns(RunRecoveryWarning, match=f"stale lock .*process {proc.pid}"):
        result = _train(out, resume=True, timesteps=reached + 128)
    assert result.resumed_from is not None and result.resumed_from >= 256
    assert run_is_complete(out) and not (out / "train.lock").exists()


def test_stale_lock_of_a_dead_process_is_taken_over(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    pid = int(dead.stdout)
    import socket

    (out / "train.lock").write_text(json.dumps({"pid": pid, "host": socket.gethostname()}))
    with pytest.warns(RunRecoveryWarning, match=f"stale lock .*process {pid}"):
        _train(out, timesteps=128)
    assert run_is_complete(out) and not (out / "train.lock").exists()


# ------------------------------------------------------------------------------ damaged files
def _resume(out: Path) -> Any:
    return _train(out, resume=True, timesteps=384)


def test_damaged_checkpoint_json_resumes_from_the_files(copy: Path) -> None:
    (copy / "checkpoints" / "checkpoint.json").write_text("{half")
    with pytest.warns(RunRecoveryWarning, match="checkpoint.json is damaged"):
        result = _resume(copy)
    assert result.resumed_from == 256 and result.timesteps == 384


def test_damaged_last_checkpoint_model_falls_back_to_the_previous(copy: Path) -> None:
    (copy / "checkpoints" / "model_256.zip").write_bytes(b"garbage")
    with pytest.warns(RunRecoveryWarning, match="model_256.zip.*falling back"):
        result = _resume(copy)
    assert result.resumed_from == 128 and run_is_complete(copy)


def test_last_checkpoint_zip_missing_members_falls_back(copy: Path) -> None:
    source = copy / "checkpoints" / "model_256.zip"
    with zipfile.ZipFile(source) as archive:
        members = {n: archive.read(n) for n in archive.namelist() if n != "policy.pth"}
    with zipfile.ZipFile(source, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    with pytest.warns(RunRecoveryWarning, match="model_256.zip: not a complete .*policy.pth"):
        result = _resume(copy)
    assert result.resumed_from == 128


def test_damaged_checkpoint_statistics_fall_back(copy: Path) -> None:
    (copy / "checkpoints" / "vecnormalize_256.pkl").write_bytes(b"\x80\x04garbage")
    with pytest.warns(RunRecoveryWarning, match="vecnormalize_256.pkl: damaged VecNormalize"):
        result = _resume(copy)
    assert result.resumed_from == 128


def test_every_checkpoint_damaged_restarts_from_scratch(copy: Path) -> None:
    for name in ("model_128.zip", "model_256.zip"):
        (copy / "checkpoints" / name).write_bytes(b"garbage")
    with pytest.warns(RunRecoveryWarning) as caught:
        result = _resume(copy)
    messages = [str(w.message) for w in caught]
    assert any("model_256.zip" in m and "falling back to the previous" in m for m in messages)
    assert any("model_128.zip" in m and "falling back to nothing" in m for m in messages)
    assert result.resumed_from is None and result.timesteps == 384


def test_damaged_run_json_is_set_aside_on_resume(copy: Path) -> None:
    (copy / "run.json").write_text("{{{")
    with pytest.warns(RunRecoveryWarning, match="run.json is damaged"):
        result = _resume(copy)
    assert result.resumed_from == 256 and (copy / "run.json.damaged").is_file()


def test_damaged_config_yml_on_resume_names_it(copy: Path) -> None:
    (copy / "config.yml").write_text("algo: [ppo\n")
    with pytest.raises(ConfigError, match="config.yml: invalid YAML"):
        _resume(copy)


# ----------------------------------------------------------------------------- model files
def test_model_on_another_env_is_refused_unless_allowed(trained: Path) -> None:
    other = gym.make(OTHER, **SHORT)
    with pytest.raises(ConfigError, match="trained on ReleqSatellite-v0, not ReleqPlanarBody-v0"):
        load_sb3_agent(trained, other)
    if other.observation_space.shape == gym.make(ENV).observation_space.shape:
        agent = load_sb3_agent(trained, other, allow_env_mismatch=True)
        assert agent.describe()["trained_env_id"] == ENV


def test_bare_model_without_statistics_is_refused_unless_allowed(
    trained: Path, tmp_path: Path
) -> None:
    bare = tmp_path / "model.zip"
    shutil.copy(trained / "model.zip", bare)
    env = gym.make(ENV, **SHORT)
    with pytest.raises(ConfigError, match="statistics not found: .*vecnormalize.pkl.*unknown"):
        load_sb3_agent(bare, env, algo="ppo")
    agent = load_sb3_agent(bare, env, algo="ppo", allow_unnormalized=True)
    assert agent.describe()["normalization"] is None and agent.normalizer is None


def test_run_without_its_statistics_is_refused(copy: Path) -> None:
    (copy / "vecnormalize.pkl").unlink()
    with pytest.raises(ConfigError, match="vecnormalize.pkl \\(the run used VecNormalize\\)"):
        load_sb3_agent(copy, gym.make(ENV, **SHORT))


def test_the_record_names_the_statistics(trained: Path) -> None:
    from agents.evaluation import evaluate, evaluation_seeds

    env = gym.make(ENV, **SHORT)
    result = evaluate(env, load_sb3_agent(trained, env), evaluation_seeds(0, 1))
    assert result.agent_info["normalization"] == str(trained / "vecnormalize.pkl")
    assert result.agent_info["model"] == str(trained / "model.zip")


def test_damaged_statistics_name_the_file(copy: Path) -> None:
    (copy / "vecnormalize.pkl").write_bytes(b"not a pickle")
    with pytest.raises(ConfigError, match="vecnormalize.pkl: damaged VecNormalize statistics"):
        load_sb3_agent(copy, gym.make(ENV, **SHORT))


def test_statistics_file_of_another_kind(copy: Path) -> None:
    import pickle

    (copy / "vecnormalize.pkl").write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(ConfigError, match="vecnormalize.pkl: does not hold VecNormalize"):
        load_sb3_agent(copy, gym.make(ENV, **SHORT))


def test_model_zip_missing_members(copy: Path) -> None:
    model = copy / "model.zip"
    with zipfile.ZipFile(model) as archive:
        members = {n: archive.read(n) for n in archive.namelist() if n != "data"}
    with zipfile.ZipFile(model, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    with pytest.raises(ConfigError, match="model.zip: not a complete Stable-Baselines3 model"):
        load_sb3_agent(copy, gym.make(ENV, **SHORT))


def test_model_that_is_not_a_zip(copy: Path) -> None:
    (copy / "model.zip").write_text("hello")
    with pytest.raises(ConfigError, match="model.zip: not a zip file"):
        load_sb3_agent(copy, gym.make(ENV, **SHORT))


def test_model_of_one_algorithm_loaded_as_another_without_config(
    trained: Path, tmp_path: Path
) -> None:
    bare = tmp_path / "model.zip"
    shutil.copy(trained / "model.zip", bare)
    with pytest.raises(ConfigError, match="model.zip holds a ppo model .*not sac"):
        load_sb3_agent(bare, gym.make(ENV, **SHORT), algo="sac", allow_unnormalized=True)


def test_run_of_one_algorithm_loaded_as_another(trained: Path) -> None:
    with pytest.raises(ConfigError, match="was trained with ppo, not td3"):
        load_sb3_agent(trained, gym.make(ENV, **SHORT), algo="td3")


def test_damaged_run_config_next_to_the_model(copy: Path) -> None:
    (copy / "config.yml").write_text("algo: [\n")
    with pytest.raises(ConfigError, match="config.yml: invalid YAML"):
        load_sb3_agent(copy, gym.make(ENV, **SHORT))


def test_missing_model_path(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nothing.zip"):
        load_sb3_agent(tmp_path / "nothing.zip", gym.make(ENV, **SHORT), algo="ppo")
    with pytest.raises(FileNotFoundError, match="no model.zip in run directory"):
        load_sb3_agent(tmp_path, gym.make(ENV, **SHORT), algo="ppo")


def test_model_with_other_observation_shape(trained: Path) -> None:
    env = gym.make("Pendulum-v1")
    with pytest.raises(ConfigError, match="observation shape"):
        load_sb3_agent(trained, env, allow_env_mismatch=True)
