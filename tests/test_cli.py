"""The ``releq`` CLI end to end: short training runs, resume, determinism, every bad argument."""

# ruff: noqa: E501

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from experiments.cli import main

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "experiments" / "configs" / "smoke.yaml"
ENV = "ReleqSatellite-v0"
# 256-step episodes, 2 envs x 128 steps per PPO update
SHORT = ["--env-kwargs", f"duration:{8 * math.pi}"]
TINY = ["--override", "n_envs:2", "n_steps:128", "batch_size:64", "n_epochs:2"]


def train_args(out: Path, timesteps: int = 1024, seed: int = 0, *extra: str) -> list[str]:
    return [
        "train", "--algo", "ppo", "--env", ENV, "--timesteps", str(timesteps), "--seed", str(seed),
        "--out", str(out), "--eval-freq", "512", "--eval-episodes", "1", "--checkpoint-freq", "256",
        "--no-progress", *SHORT, *TINY, *extra,
    ]  # fmt: skip


def run_cli(capsys: Any, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exit_:  # argparse
        code = int(exit_.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def assert_usage_error(capsys: Any, *argv: str, match: str) -> None:
    code, _out, err = run_cli(capsys, *argv)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "error:" in lines[0] and match in lines[0], lines[0]


@pytest.fixture(scope="module")
def trained(tmp_path_factory: Any) -> Path:
    out = tmp_path_factory.mktemp("cli") / "run"
    assert main(train_args(out)) == 0
    return out


# ------------------------------------------------------------------------------ help
@pytest.mark.parametrize("command", [[], ["train"], ["evaluate"], ["benchmark"], ["figures"]])
def test_help(capsys: Any, command: list[str]) -> None:
    code, out, _err = run_cli(capsys, *command, "--help")
    assert code == 0 and "usage: releq" in out


def test_console_script_is_installed() -> None:
    script = Path(sys.executable).with_name("releq")
    assert script.is_file()
    done = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "benchmark" in done.stdout


# ----------------------------------------------------------------------------- train
def test_train_writes_model_stats_config_and_logs(trained: Path) -> None:
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "evaluations.npz", "run.json"):
        assert (trained / name).is_file(), name
    assert list((trained / "tb").rglob("events.out.tfevents.*"))
    checkpoint = json.loads((trained / "checkpoints" / "checkpoint.json").read_text())
    assert checkpoint["timesteps"] == 1024
    assert {"model", "vecnormalize"} <= set(checkpoint["files"])
    assert not list((trained / "checkpoints").glob(".*tmp*"))  # no temporary files left
    config = yaml.safe_load((trained / "config.yml").read_text())
    assert config["algo"] == "ppo" and config["env_id"] == ENV and config["seed"] == 0
    assert config["hyperparams"]["n_steps"] == 128  # the override, as used
    file = yaml.safe_load((ROOT / "experiments" / "hyperparams" / "ppo.yml").read_text())
    assert config["hyperparams"]["gamma"] == file[ENV]["gamma"]  # the rest from the file
    assert config["env_kwargs"]["duration"] == pytest.approx(8 * math.pi)
    assert "stable_baselines3" in config["versions"] and "torch" in config["versions"]
    assert len(config["git_commit"]) == 40
    status = json.loads((trained / "run.json").read_text())
    assert status["complete"] and status["timesteps"] == 1024
    evaluations = np.load(trained / "evaluations.npz")
    assert evaluations["timesteps"].tolist() == [0, 512, 1024]


def test_identical_seeds_give_identical_results(capsys: Any, tmp_path: Path, trained: Path) -> None:
    again = tmp_path / "again"
    assert main(train_args(again)) == 0
    a, b = np.load(trained / "evaluations.npz"), np.load(again / "evaluations.npz")
    np.testing.assert_array_equal(a["results"], b["results"])
    capsys.readouterr()
    outputs = []
    for model in (trained, again):
        code, out, _ = run_cli(
            capsys, "evaluate", "--agent", "ppo", "--model", str(model), "--env", ENV,
            "--episodes", "2", "--seed", "1", "--json", "--no-progress", *SHORT,
        )  # fmt: skip
        assert code == 0
        outputs.append(json.loads(out))
    assert [e["return"] for e in outputs[0]["episodes"]] == [
        e["return"] for e in outputs[1]["episodes"]
    ]
    assert outputs[0]["episode_seeds"] == [11_000, 11_001]


def test_evaluate_prints_per_episode_metrics(capsys: Any, trained: Path) -> None:
    code, out, _ = run_cli(
        capsys, "evaluate", "--agent", "zero", "--env", ENV, "--episodes", "2", "--json",
        "--no-progress", *SHORT,
    )  # fmt: skip
    assert code == 0
    payload = json.loads(out)
    episode = payload["episodes"][0]
    for key in (
        "return", "final_speed_error", "time_to_target", "final_transverse_velocity",
        "final_pose_error", "control_effort", "peak_force", "saturation_fraction",
    ):  # fmt: skip
        assert key in episode
    code, out, _ = run_cli(
        capsys, "evaluate", "--agent", "ppo", "--model", str(trained / "model.zip"), "--env", ENV,
        "--episodes", "1", "--no-progress", *SHORT,
    )  # fmt: skip
    assert code == 0 and "speed err" in out and "mean return" in out


def test_resume_after_interruption(tmp_path: Path) -> None:
    out = tmp_path / "interrupted"
    command = [sys.executable, "-m", "experiments", *train_args(out, timesteps=6144)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    checkpoint = out / "checkpoints" / "checkpoint.json"
    deadline = time.time() + 300  # generous: the machine may be loaded
    while time.time() < deadline and process.poll() is None:
        if checkpoint.is_file() and json.loads(checkpoint.read_text())["timesteps"] >= 512:
            break
        time.sleep(0.05)
    assert process.poll() is None, process.communicate()
    assert checkpoint.is_file(), "no checkpoint within the deadline"
    # SIGTERM takes the same path as Ctrl-C (experiments.cli); SIGINT itself is ignored by processes
    # started from a background job of a non-interactive shell, as CI runners may do
    process.send_signal(signal.SIGTERM)
    _stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "--resume" in stderr
    status = json.loads((out / "run.json").read_text())
    assert not status["complete"]
    reached = json.loads(checkpoint.read_text())["timesteps"]
    assert 512 <= reached < 6144
    # without --resume the directory is protected
    assert main(train_args(out, 6144)) == 2
    assert main(train_args(out, 6144, 0, "--resume")) == 0
    status = json.loads((out / "run.json").read_text())
    assert status["complete"] and status["timesteps"] == 6144
    assert status["sessions"][-1]["from"] == reached
    steps = np.load(out / "evaluations.npz")["timesteps"]
    assert steps.tolist() == sorted(set(steps.tolist())) and steps[-1] == 6144
    # a complete run is not retrained
    assert main(train_args(out, 6144, 0, "--resume")) == 0


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_train_resume_keeps_the_replay_buffer(
    capsys: Any, tmp_path: Path, algo: str
) -> None:
    import pickle

    out = tmp_path / algo

    def args(timesteps: int, *extra: str) -> list[str]:
        return [
            "train", "--algo", algo, "--env", ENV, "--timesteps", str(timesteps), "--seed", "0",
            "--out", str(out), "--eval-freq", "256", "--eval-episodes", "1",
            "--checkpoint-freq", "256", "--no-progress", *SHORT, "--override",
            "learning_starts:128", "batch_size:32", "buffer_size:2000", "gradient_steps:1", *extra,
        ]  # fmt: skip

    assert main(args(512)) == 0
    checkpoint = json.loads((out / "checkpoints" / "checkpoint.json").read_text())
    assert checkpoint["files"]["replay_buffer"] == "replay_buffer_512.pkl"
    assert main(args(768, "--resume")) == 0  # continue a finished run to a larger budget
    status = json.loads((out / "run.json").read_text())
    assert status["complete"] and [s["from"] for s in status["sessions"]] == [0, 512]
    checkpoint = json.loads((out / "checkpoints" / "checkpoint.json").read_text())
    with (out / "checkpoints" / checkpoint["files"]["replay_buffer"]).open("rb") as handle:
        buffer = pickle.load(handle)
    assert buffer.size() == 768  # the first session's transitions came back with the resume
    capsys.readouterr()
    code, out_text, err = run_cli(
        capsys, "evaluate", "--agent", algo, "--model", str(out), "--env", ENV, "--episodes", "1",
        "--json", "--no-progress", *SHORT,
    )  # fmt: skip
    assert code == 0, err
    assert math.isfinite(json.loads(out_text)["episodes"][0]["return"])


# ------------------------------------------------------------------------- benchmark
def test_benchmark_smoke_resumes_and_plots(capsys: Any, tmp_path: Path) -> None:
    out = tmp_path / "bench"
    code, _, err = run_cli(
        capsys, "benchmark", "--config", str(SMOKE), "--out", str(out), "--no-progress"
    )
    assert code == 0, err
    table = (out / "benchmark.md").read_text()
    config = yaml.safe_load(SMOKE.read_text())
    rows = (out / "benchmark.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + len(config["agents"]) * len(config["envs"])
    assert "Git commit" in table and "Machine" in table and "IQM" in table
    assert "| ppo | ReleqSatellite-v0 | 2 seeds |" in table
    assert "| zero | ReleqSatellite-v0 | 2 episodes |" in table
    stamp = {p: p.stat().st_mtime_ns for p in out.glob("runs/**/evaluation.json")}
    start = time.perf_counter()
    code, _, _ = run_cli(
        capsys, "benchmark", "--config", str(SMOKE), "--out", str(out), "--no-progress"
    )
    assert code == 0 and time.perf_counter() - start < 20
    assert stamp == {p: p.stat().st_mtime_ns for p in out.glob("runs/**/evaluation.json")}
    png = tmp_path / "curves.png"
    code, outp, err = run_cli(
        capsys, "figures", "--skip-paper", "--benchmark", str(out), "--out", str(png)
    )
    assert code == 0, err
    assert png.is_file() and png.stat().st_size > 10_000


# ----------------------------------------------------------------------- bad arguments
def test_bad_arguments(capsys: Any, tmp_path: Path, trained: Path) -> None:
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("envs: [ReleqSatellite-v0\n")
    unknown_agent = tmp_path / "agent.yaml"
    unknown_agent.write_text("envs: [ReleqSatellite-v0]\nagents: [{name: dqn}]\n")
    unknown_env = tmp_path / "env.yaml"
    unknown_env.write_text("envs: [Nope-v0]\nagents: [zero]\n")
    unknown_key = tmp_path / "key.yaml"
    unknown_key.write_text("envs: [ReleqSatellite-v0]\nagents: [zero]\nepisodes: 3\n")
    no_entry = tmp_path / "ppo.yml"
    no_entry.write_text("CartPole-v1: {n_timesteps: 10}\n")
    ev = ["evaluate", "--env", ENV, "--no-progress"]
    cases: list[tuple[list[str], str]] = [
        (["train", "--algo", "ppo", "--env", "Nope-v0", "--out", str(tmp_path / "x")], "unknown environment id"),
        (["train", "--algo", "dqn", "--env", ENV, "--out", str(tmp_path / "x")], "invalid choice"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "x"), "--hyperparams", str(tmp_path / "none.yml")], "not found"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "x"), "--hyperparams", str(no_entry)], "no hyperparameters"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "x"), "--timesteps", "0"], "positive"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "x"), "--seed", "-1"], "training range"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "x"), "--env-kwargs", "duration"], "key:value"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "x"), "--env-kwargs", "duration:-1"], "duration"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(tmp_path / "x"), "--override", "policy_kwargs:dict(oops"], "policy_kwargs"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(trained)], "--resume"),
        (["train", "--algo", "ppo", "--env", ENV, "--out", str(trained), "--seed", "3", "--resume", *SHORT, *TINY], "seed differs"),
        ([*ev, "--agent", "ppo"], "needs --model"),
        ([*ev, "--agent", "ppo", "--model", str(tmp_path / "missing.zip")], "model file not found"),
        ([*ev, "--agent", "ppo", "--model", str(tmp_path)], "no model.zip"),
        ([*ev, "--agent", "sac", "--model", str(trained)], "trained with ppo"),
        ([*ev, "--agent", "zero", "--model", str(trained)], "only for trained agents"),
        ([*ev, "--agent", "alien"], "invalid choice"),
        ([*ev, "--agent", "zero", "--episodes", "0"], "--episodes"),
        ([*ev, "--agent", "zero", "--seed", "-2"], "--seed"),
        ([*ev, "--agent", "zero", "--episodes", "many"], "invalid int"),
        (["evaluate", "--agent", "zero", "--env", "Pendulum-v9"], "unknown environment id"),
        (["benchmark", "--config", str(tmp_path / "none.yaml"), "--out", str(tmp_path)], "config file not found"),
        (["benchmark", "--config", str(bad_yaml), "--out", str(tmp_path)], "invalid YAML"),
        (["benchmark", "--config", str(unknown_agent), "--out", str(tmp_path)], "unknown agent"),
        (["benchmark", "--config", str(unknown_env), "--out", str(tmp_path)], "unknown environment id"),
        (["benchmark", "--config", str(unknown_key), "--out", str(tmp_path)], "unknown keys"),
        (["benchmark", "--config", str(SMOKE), "--out", str(tmp_path), "--jobs", "0"], "--jobs"),
        (["figures", "--skip-paper", "--benchmark", str(tmp_path / "none")], "not found"),
        (["frobnicate"], "invalid choice"),
    ]  # fmt: skip
    for argv, match in cases:
        assert_usage_error(capsys, *argv, match=match)


def test_python_dash_m_entry_point_reports_errors_in_one_line() -> None:
    env = dict(os.environ)
    done = subprocess.run(
        [sys.executable, "-m", "experiments", "evaluate", "--agent", "zero", "--env", "X-v0"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "unknown environment id" in done.stderr


# ------------------------------------------------------------------- zoo spellings, zoo runs
def _zoo_train(*extra: str) -> list[str]:
    return [
        "train", "--algo", "ppo", "--env", ENV, "-n", "256", "--eval-freq", "0",
        "--checkpoint-freq", "256", "--no-progress", *SHORT, *extra,
    ]  # fmt: skip


ZOO_TINY = ["n_envs:2", "n_steps:128", "batch_size:64", "n_epochs:1"]


@pytest.fixture(scope="module")
def zoo_logs(tmp_path_factory: Any) -> Path:
    """``releq train -f LOGS`` twice: the zoo's ``--hyperparams k:v`` and ``--conf-file``."""
    logs = tmp_path_factory.mktemp("zoo") / "logs"
    conf = logs.parent / "mine.yml"
    entries = yaml.safe_load((ROOT / "experiments" / "hyperparams" / "ppo.yml").read_text())
    conf.write_text(yaml.safe_dump({ENV: {**entries[ENV], "gamma": 0.9}}))
    assert main(_zoo_train("-f", str(logs), "--hyperparams", *ZOO_TINY)) == 0
    assert (
        main(_zoo_train("-f", str(logs), "--conf-file", str(conf), "--hyperparams", *ZOO_TINY)) == 0
    )
    return logs


def test_log_folder_numbers_runs_as_the_zoo(zoo_logs: Path) -> None:
    runs = sorted(p.name for p in (zoo_logs / "ppo").iterdir())
    assert runs == [f"{ENV}_1", f"{ENV}_2"]
    first = yaml.safe_load((zoo_logs / "ppo" / f"{ENV}_1" / "config.yml").read_text())
    second = yaml.safe_load((zoo_logs / "ppo" / f"{ENV}_2" / "config.yml").read_text())
    assert first["hyperparams"]["n_steps"] == second["hyperparams"]["n_steps"] == 128
    file = yaml.safe_load((ROOT / "experiments" / "hyperparams" / "ppo.yml").read_text())
    assert first["hyperparams"]["gamma"] == file[ENV]["gamma"]
    assert second["hyperparams"]["gamma"] == 0.9  # from --conf-file
    assert first["timesteps"] == 256  # -n


def test_log_folder_resume_continues_the_latest_run(zoo_logs: Path) -> None:
    assert main(_zoo_train("-f", str(zoo_logs), "--hyperparams", *ZOO_TINY, "--resume")) == 2
    # the latest run (_2) was trained from --conf-file: resuming it without the file is refused
    conf = zoo_logs.parent / "mine.yml"
    argv = _zoo_train("-f", str(zoo_logs), "--hyperparams", str(conf), "--override", *ZOO_TINY)
    assert main([*argv, "--resume"]) == 0  # --hyperparams FILE: the same as --conf-file
    assert sorted(p.name for p in (zoo_logs / "ppo").iterdir()) == [f"{ENV}_1", f"{ENV}_2"]


def test_hyperparams_argument_forms(tmp_path: Path) -> None:
    import argparse

    from experiments.commands.common import UsageError
    from experiments.commands.train import hyperparams_file_and_overrides

    plain = tmp_path / "params"  # an existing file without a YAML suffix
    plain.write_text(f"{ENV}: {{}}\n")

    def forms(
        hyperparams: list[str] | None, conf: str | None = None, override: list[str] | None = None
    ) -> Any:
        args = argparse.Namespace(hyperparams=hyperparams, conf_file=conf, override=override)
        return hyperparams_file_and_overrides(args)

    assert forms([str(plain)]) == (str(plain), {})
    assert forms(["n_steps:64", "gamma:0.9"]) == (None, {"n_steps": 64, "gamma": 0.9})
    assert forms(["learning_rate:3e-4"])[1] == {"learning_rate": 3e-4}  # a float, not a string
    assert forms(None, str(plain), ["n_steps:8"]) == (str(plain), {"n_steps": 8})
    with pytest.raises(UsageError, match="not found"):
        forms([str(tmp_path / "missing.yaml")])
    with pytest.raises(UsageError, match="--conf-file"):
        forms([str(plain)], str(plain))
    with pytest.raises(UsageError, match="'oops'"):
        forms(["n_steps:64", "oops"])


def test_rl_zoo3_enjoy_reads_a_run_of_releq_train(zoo_logs: Path) -> None:
    pytest.importorskip("rl_zoo3")
    done = subprocess.run(
        [
            sys.executable, "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", ENV, "-f",
            str(zoo_logs), "--exp-id", "1", "-n", "300", "--no-render", "--gym-packages",
            "releq_gym",
        ],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Episode Length 256" in done.stdout  # the run's env_kwargs (duration 8 pi) were applied


def test_evaluate_a_run_of_rl_zoo3_train(capsys: Any, tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    logs = tmp_path / "zoo_logs"
    done = subprocess.run(
        [
            sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV, "-n", "256",
            "-f", str(logs), "--gym-packages", "releq_gym", "-conf",
            str(ROOT / "experiments" / "hyperparams" / "ppo.yml"), "--eval-freq", "-1",
            "--hyperparams", *ZOO_TINY, "--env-kwargs", f"duration:{8 * math.pi}",
        ],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    run_dir = logs / "ppo" / f"{ENV}_1"
    capsys.readouterr()
    code, out, err = run_cli(
        capsys, "evaluate", "--agent", "ppo", "--model", str(run_dir), "--env", ENV,
        "--episodes", "1", "--json", "--no-progress", *SHORT,
    )  # fmt: skip
    assert code == 0, err
    payload = json.loads(out)
    assert payload["agent_info"]["layout"] == "zoo"
    assert payload["agent_info"]["normalization"] == str(run_dir / ENV / "vecnormalize.pkl")
    assert math.isfinite(payload["episodes"][0]["return"])


def test_benchmark_configs_by_name_from_another_directory(tmp_path: Path) -> None:
    script = Path(sys.executable).with_name("releq")
    listing = subprocess.run(
        [str(script), "benchmark", "--list-configs"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    assert listing.returncode == 0, listing.stderr
    names = [line.split()[0] for line in listing.stdout.splitlines() if line.strip()]
    assert {"smoke", "standard"} <= set(names)
    done = subprocess.run(
        [str(script), "benchmark", "--config", "smoke", "--out", "bench", "--no-progress"],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    table = (tmp_path / "bench" / "benchmark.md").read_text()
    assert "| zero | ReleqSatellite-v0 | 2 episodes |" in table
