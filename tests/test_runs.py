"""Run directories: the lock, checkpoint retention and fallback order, resume identity, zoo files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from agents.errors import ConfigError, RunLockedError
from agents.runs import (
    KEEP_CHECKPOINTS,
    RunLock,
    RunRecoveryWarning,
    TrainingRun,
    jsonable,
    run_is_complete,
)
from agents.zoo import next_zoo_run_dir, read_zoo_yaml, zoo_run_env


# ------------------------------------------------------------------------------------- lock
def test_lock_is_exclusive_and_released(tmp_path: Path) -> None:
    with RunLock(tmp_path) as lock:
        assert lock.path.is_file()
        assert json.loads(lock.path.read_text())["pid"] == os.getpid()
        with pytest.raises(RunLockedError, match=f"process {os.getpid()}.*train.lock"):
            RunLock(tmp_path).acquire()
    assert not (tmp_path / "train.lock").exists()


def test_lock_released_on_error(tmp_path: Path) -> None:
    with pytest.raises(KeyError), RunLock(tmp_path):
        raise KeyError("boom")
    assert not (tmp_path / "train.lock").exists()


def test_lock_of_another_live_process_blocks(tmp_path: Path) -> None:
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from agents.runs import RunLock; "
            f"lock = RunLock({str(tmp_path)!r}); lock.acquire(); print('held', flush=True); "
            "time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).resolve().parents[1],
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(RunLockedError, match=f"in use by process {holder.pid}"):
            RunLock(tmp_path).acquire()
    finally:
        holder.kill()
        holder.wait()
    # the holder was killed: its lock is stale and is taken over with a warning
    with pytest.warns(RunRecoveryWarning, match=f"stale lock .*process {holder.pid}"):
        with RunLock(tmp_path):
            pass


def test_unreadable_lock_is_stale_only_when_old(tmp_path: Path) -> None:
    lock = tmp_path / "train.lock"
    lock.write_text("garbage")
    with pytest.raises(RunLockedError, match="another process"):
        RunLock(tmp_path).acquire()
    old = time.time() - 3600
    os.utime(lock, (old, old))
    with pytest.warns(RunRecoveryWarning, match="unreadable"), RunLock(tmp_path):
        pass


# ------------------------------------------------------------------------------ checkpoints
def _fake_checkpoint(run: TrainingRun, steps: int, normalize: bool = True) -> None:
    run.ckpt_dir.mkdir(parents=True, exist_ok=True)
    files = {"model": f"model_{steps}.zip"}
    (run.ckpt_dir / files["model"]).write_bytes(b"zip")
    if normalize:
        files["vecnormalize"] = f"vecnormalize_{steps}.pkl"
        (run.ckpt_dir / files["vecnormalize"]).write_bytes(b"pkl")
    run.write_checkpoint(steps, files)


def test_the_last_two_checkpoints_are_kept(tmp_path: Path) -> None:
    run = TrainingRun(tmp_path)
    for steps in (100, 200, 300, 400):
        _fake_checkpoint(run, steps)
    names = sorted(p.name for p in run.ckpt_dir.iterdir())
    assert KEEP_CHECKPOINTS == 2
    assert names == [
        "checkpoint.json",
        "model_300.zip",
        "model_400.zip",
        "vecnormalize_300.pkl",
        "vecnormalize_400.pkl",
    ]
    assert run.read_checkpoint() == {
        "timesteps": 400,
        "files": {"model": "model_400.zip", "vecnormalize": "vecnormalize_400.pkl"},
    }
    assert [c["timesteps"] for c in run.checkpoint_candidates()] == [400, 300]


def test_damaged_checkpoint_json_falls_back_to_the_files(tmp_path: Path) -> None:
    run = TrainingRun(tmp_path)
    _fake_checkpoint(run, 100)
    _fake_checkpoint(run, 200)
    (run.ckpt_dir / "checkpoint.json").write_text("{not json")
    with pytest.warns(RunRecoveryWarning, match="checkpoint.json is damaged"):
        candidates = run.checkpoint_candidates()
    assert [c["timesteps"] for c in candidates] == [200, 100]
    assert candidates[0]["files"] == {
        "model": "model_200.zip",
        "vecnormalize": "vecnormalize_200.pkl",
    }


@pytest.mark.parametrize("text", ['{"timesteps": 5}', '{"timesteps": "x", "files": {}}', "[]"])
def test_checkpoint_json_without_a_model_is_damaged(tmp_path: Path, text: str) -> None:
    run = TrainingRun(tmp_path)
    run.ckpt_dir.mkdir(parents=True)
    (run.ckpt_dir / "checkpoint.json").write_text(text)
    with pytest.warns(RunRecoveryWarning, match="checkpoint.json"):
        assert run.read_checkpoint() is None


# ------------------------------------------------------------------------- status, identity
def test_damaged_run_json_is_set_aside(tmp_path: Path) -> None:
    run = TrainingRun(tmp_path)
    (tmp_path / "run.json").write_text("{oops")
    assert not run_is_complete(tmp_path)
    with pytest.warns(RunRecoveryWarning, match="run.json is damaged"):
        assert run.read_status() == {}
    assert (tmp_path / "run.json.damaged").read_text() == "{oops"
    run.write_status({"complete": True})
    assert run_is_complete(tmp_path)


def test_identity_differences_are_each_named(tmp_path: Path) -> None:
    run = TrainingRun(tmp_path)
    identity = {"algo": "ppo", "env_id": "E", "seed": 0, "hyperparams": {"a": 1, "b": 2}}
    run.write_config({**identity, "timesteps": 10})
    run.check_identity(identity)
    changed = {**identity, "seed": 3, "hyperparams": {"a": 1, "b": 5, "c": 0}}
    with pytest.raises(ConfigError) as info:
        run.check_identity(changed)
    message = str(info.value)
    assert "seed differs from its config.yml (saved 0, given 3)" in message
    assert "hyperparams differs from its config.yml (keys b, c)" in message
    assert "algo" not in message.split(":", 1)[1]


def test_damaged_config_is_named(tmp_path: Path) -> None:
    run = TrainingRun(tmp_path)
    (tmp_path / "config.yml").write_text("- a list\n")
    with pytest.raises(ConfigError, match="config.yml: damaged run config"):
        run.read_config()
    (tmp_path / "config.yml").write_text("a: [\n")
    with pytest.raises(ConfigError, match="config.yml: invalid YAML"):
        run.read_config()


def test_damaged_evaluations_are_set_aside(tmp_path: Path) -> None:
    run = TrainingRun(tmp_path)
    (tmp_path / "evaluations.npz").write_bytes(b"not a zip")
    with pytest.warns(RunRecoveryWarning, match="evaluations.npz is damaged"):
        run.load_evaluations(1000)
    assert run.evaluations["timesteps"] == []
    run.evaluations["timesteps"] = [0, 10, 20]
    run.evaluations["results"] = [np.zeros(2), np.ones(2), 2 * np.ones(2)]
    run.evaluations["ep_lengths"] = [np.ones(2)] * 3
    run.evaluations["final_speed_errors"] = [np.ones(2)] * 3
    run.save_evaluations()
    again = TrainingRun(tmp_path)
    again.load_evaluations(10)
    assert again.evaluations["timesteps"] == [0, 10]


def test_jsonable() -> None:
    assert jsonable({"a": (1, np.float64(2.5)), 3: object}) == {"a": [1, 2.5], "3": repr(object)}


# ------------------------------------------------------------------------------ zoo layout
def test_next_zoo_run_dir_counts_like_the_zoo(tmp_path: Path) -> None:
    assert next_zoo_run_dir(tmp_path, "ppo", "E-v0") == tmp_path / "ppo" / "E-v0_1"
    for name in ("E-v0_1", "E-v0_7", "E-v0_x", "F-v0_9", "E-v0_3"):
        (tmp_path / "ppo" / name).mkdir(parents=True)
    assert next_zoo_run_dir(tmp_path, "ppo", "E-v0") == tmp_path / "ppo" / "E-v0_8"


def test_read_zoo_yaml_reads_ordered_dicts_and_nothing_else(tmp_path: Path) -> None:
    file = tmp_path / "config.yml"
    file.write_text(
        "!!python/object/apply:collections.OrderedDict\n"
        "- - - n_envs\n    - 8\n  - - normalize\n    - dict(norm_obs=True)\n"
    )
    assert read_zoo_yaml(file) == {"n_envs": 8, "normalize": "dict(norm_obs=True)"}
    file.write_text("!!python/object/apply:os.system ['touch /tmp/releq_yaml_pwned']\n")
    with pytest.raises(ConfigError, match="config.yml: invalid YAML"):
        read_zoo_yaml(file)
    assert not Path("/tmp/releq_yaml_pwned").exists()
    file.write_text("[1, 2]\n")
    with pytest.raises(ConfigError, match="expected a mapping"):
        read_zoo_yaml(file)


def test_zoo_run_env_needs_the_stats_folder(tmp_path: Path) -> None:
    (tmp_path / "E-v0.zip").write_bytes(b"")
    assert zoo_run_env(tmp_path) is None
    (tmp_path / "E-v0").mkdir()
    (tmp_path / "E-v0" / "args.yml").write_text("algo: ppo\n")
    assert zoo_run_env(tmp_path) == "E-v0"
    assert zoo_run_env(tmp_path, "F-v0") is None
