"""The benchmark package: configs by name, session wall time, and the local and Ray backends.

The Ray tests start a local Ray instance (a few seconds each); the one that kills a worker
mid-cell is marked slow.
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from agents.errors import ConfigError
from experiments.benchmark import load_config, plan_runs, run_benchmark, write_tables
from experiments.benchmark.backends import DISTRIBUTED_HINT, check_address
from experiments.benchmark.store import SessionLog, read_sessions, wall_note

SHORT = {"duration": 8 * math.pi}  # 256-step episodes
#: Words in the names of the columns of episodes.csv that are wall-clock measurements.
TIMING = ("wall", "seconds")


def _config(tmp_path: Path, agents: list[Any], name: str = "cfg", **extra: Any) -> Path:
    data = {
        "name": name,
        "envs": ["ReleqPlanarBody-v0", "ReleqSatellite-v0"],
        "env_kwargs": SHORT,
        "evaluation": {"episodes": 2, "seed": 0},
        "agents": agents,
        **extra,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _episodes(out: Path) -> list[dict[str, str]]:
    with open(out / "episodes.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return [{k: v for k, v in row.items() if not any(w in k for w in TIMING)} for row in rows]


# ------------------------------------------------------------------------- configs by name
def test_packaged_configs_by_name_from_another_directory(tmp_path: Path) -> None:
    """``--config smoke`` and ``--list-configs`` work with the working directory elsewhere; a
    second run resumes (every cell skipped) and both sessions are recorded."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": ""}
    listing = subprocess.run(
        [sys.executable, "-m", "experiments.benchmark", "--list-configs"],
        cwd=elsewhere, capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert listing.returncode == 0, listing.stderr
    names = [line.split()[0] for line in listing.stdout.splitlines()]
    assert {"smoke", "standard", "scaling"} <= set(names)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "experiments.benchmark", "--config", "smoke", "--out", str(out),
               "--no-progress"]  # fmt: skip
    for _ in range(2):
        done = subprocess.run(command, cwd=elsewhere, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
    assert "8 rows" in done.stdout
    sessions = read_sessions(out)
    assert [s["runs_executed"] for s in sessions] == [10, 0]
    assert all(s["finished"] for s in sessions) and sessions[0]["seconds"] > 0


# ------------------------------------------------------------------------------- sessions
def test_interrupted_session_keeps_its_wall_time(tmp_path: Path) -> None:
    """Ctrl-C after the first cell: the session is recorded with its time and marked
    interrupted; benchmark.md counts it; the rerun completes the rest."""
    config = _config(tmp_path, ["zero", "scripted"])

    def interrupt(message: str, done: int, total: int) -> None:
        if done == 1 and "already complete" not in message:
            time.sleep(0.3)
            raise KeyboardInterrupt

    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(config, out, progress=interrupt, reps=200)
    (session,) = read_sessions(out)
    assert session["finished"] is False and session["runs_executed"] == 1
    assert session["seconds"] >= 0.3
    write_tables(load_config(config), out, reps=200)
    note = (out / "benchmark.md").read_text()
    assert "over 1 session (1 interrupted)" in note and "0.0 min" not in note
    assert "**Incomplete**: 3 runs" in note
    run_benchmark(config, out, reps=200)
    sessions = read_sessions(out)
    assert [s["runs_executed"] for s in sessions] == [1, 3] and sessions[1]["finished"]
    total = sum(s["seconds"] for s in sessions)
    assert f"{total:.1f} s over 2 sessions (1 interrupted)" in (out / "benchmark.md").read_text()


def test_session_heartbeat_records_time_while_a_cell_runs(tmp_path: Path) -> None:
    log = SessionLog(tmp_path, jobs=1, backend="local", heartbeat=0.1)
    log.start(planned=1)
    time.sleep(0.5)
    (running,) = read_sessions(tmp_path)  # what a SIGKILL now would leave behind
    assert running["finished"] is False and running["seconds"] >= 0.2
    log.finish(True)
    (final,) = read_sessions(tmp_path)
    assert final["finished"] is True and final["seconds"] >= running["seconds"]


def test_wall_note_formats() -> None:
    assert wall_note([]) == ""
    assert wall_note([{"seconds": 90, "jobs": 2}]) == "1.5 min over 1 session with --jobs [2]"
    note = wall_note([{"seconds": 3, "jobs": 1, "finished": False, "backend": "ray"}])
    assert note == "3.0 s over 1 session (1 interrupted) with --jobs [1], backend ray"


# ------------------------------------------------------------------------------------ ray
#: The deterministic agents, and PPO (deterministic given its seed and one torch thread).
COMPARED = [
    "zero",
    {"name": "scripted", "kwargs": {"epsilon": 0.1}},
    # MPC's per-solve CPU and wall-time limits make its result depend on the machine's load (a
    # solve cut short falls back): compared with budgets that never bind, it is deterministic
    {"name": "mpc", "episodes": 1,
     "kwargs": {"config": {"solver": {"max_cpu_time": 1e4, "max_wall_time": 1e4}}}},
    {"name": "ppo", "seeds": [0], "timesteps": 256, "eval_freq": 0, "checkpoint_freq": 0,
     "overrides": {"n_envs": 2, "n_steps": 128, "batch_size": 64, "n_epochs": 1}},
]  # fmt: skip


@pytest.mark.slow
def test_ray_backend_gives_the_local_numbers_and_resumes(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    pytest.importorskip("casadi")
    config = _config(tmp_path, COMPARED)
    local, on_ray = tmp_path / "local", tmp_path / "ray"
    messages: list[tuple[str, int, int]] = []
    run_benchmark(config, local, reps=500)
    run_benchmark(
        config, on_ray, jobs=2, backend="ray", reps=500, progress=lambda *m: messages.append(m)
    )
    assert _episodes(local) == _episodes(on_ray)
    assert len(_episodes(local)) == 2 * (2 + 2 + 1 + 2)
    assert (local / "benchmark.csv").read_text().count("\n") == 9
    # progress as with the local backend: one message per cell, counting up to the total
    assert [m[1] for m in messages] == list(range(9)) and {m[2] for m in messages} == {8}
    for spec in plan_runs(load_config(config)):
        record = json.loads((spec.directory(on_ray) / "evaluation.json").read_text())
        assert record["fingerprint"] == spec.fingerprint()
    # rerun on Ray: every cell is skipped, the tables keep their numbers
    before = _episodes(on_ray)
    run_benchmark(config, on_ray, jobs=2, backend="ray", reps=500)
    assert [s["runs_executed"] for s in read_sessions(on_ray)] == [8, 0]
    assert _episodes(on_ray) == before


def _ray_task_pids(name: str = "execute_run") -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if cmdline.startswith(f"ray::{name}"):
            pids.append(int(entry.name))
    return pids


@pytest.mark.slow
def test_ray_worker_killed_mid_cell_is_retried(tmp_path: Path) -> None:
    """SIGKILL the Ray worker while it trains a PPO cell: Ray retries the task, training resumes
    from its checkpoint, and the run ends with every cell evaluated once, no failure."""
    pytest.importorskip("ray")
    ppo = {
        "name": "ppo", "seeds": [0], "timesteps": 3072, "eval_freq": 0, "eval_episodes": 1,
        "checkpoint_freq": 512, "overrides": {"n_envs": 2, "n_steps": 128, "batch_size": 64,
                                              "n_epochs": 2},
    }  # fmt: skip
    config = _config(tmp_path, ["zero", ppo])
    config_data = yaml.safe_load(config.read_text())
    config_data["envs"] = ["ReleqSatellite-v0"]
    config.write_text(yaml.safe_dump(config_data))
    out = tmp_path / "out"
    killed: list[int] = []

    def killer() -> None:
        checkpoint = out / "runs/ppo/ReleqSatellite-v0/seed_0/checkpoints/checkpoint.json"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            pids = _ray_task_pids()
            if pids and checkpoint.is_file():
                os.kill(pids[0], signal.SIGKILL)  # mid-cell: after a checkpoint, before the end
                killed.append(pids[0])
            time.sleep(0.05)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    run_benchmark(config, out, jobs=1, backend="ray", reps=200, max_retries=2)
    thread.join(timeout=1)
    assert killed, "no Ray worker was seen running the cell"
    assert json.loads((out / "failures.json").read_text()) == []
    rows = _episodes(out)
    assert (
        sorted((r["agent"], r["train_seed"]) for r in rows)
        == [("ppo", "0")] * 2 + [("zero", "")] * 2
    )
    record = json.loads((out / "runs/ppo/ReleqSatellite-v0/seed_0/evaluation.json").read_text())
    assert record["timesteps"] >= 3072
    status = json.loads((out / "runs/ppo/ReleqSatellite-v0/seed_0/run.json").read_text())
    assert status["complete"] and status["sessions"][-1]["from"] > 0  # resumed from a checkpoint
    assert "**Incomplete**" not in (out / "benchmark.md").read_text()


# ---------------------------------------------------------------------------------- errors
def test_unreachable_address_is_a_clear_error(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    config = _config(tmp_path, ["zero"])
    for address in ("ray://127.0.0.1:1", "127.0.0.1:1"):
        with pytest.raises(ConfigError, match=r"--address .*127\.0\.0\.1:1.*cannot reach"):
            run_benchmark(config, tmp_path / "out", backend="ray", address=address)
    with pytest.raises(ConfigError, match="--address 'nowhere'"):
        check_address("nowhere")
    if "RAY_ADDRESS" not in os.environ:  # auto: no cluster runs here
        with pytest.raises(ConfigError, match="--address 'auto': cannot connect"):
            run_benchmark(config, tmp_path / "out", backend="ray", address="auto")
    assert not (tmp_path / "out" / "sessions.json").exists()  # no session was started


def test_missing_ray_names_the_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    config = _config(tmp_path, ["zero"])
    with pytest.raises(ConfigError) as error:
        run_benchmark(config, tmp_path / "out", backend="ray")
    assert DISTRIBUTED_HINT in str(error.value) and "--backend ray" in str(error.value)
    assert DISTRIBUTED_HINT == 'pip install "releq_gym[distributed]"'


def test_parser_modules_are_light() -> None:
    """Building the ``releq benchmark`` / ``releq tune`` parsers loads no heavy package."""
    code = (
        "import argparse, sys\n"
        "import experiments.benchmark as b, experiments.tune as t\n"
        "b.add_arguments(argparse.ArgumentParser()); t.add_arguments(argparse.ArgumentParser())\n"
        "heavy = ('gymnasium', 'torch', 'stable_baselines3', 'agents.evaluation', 'ray', 'optuna')\n"
        "print([m for m in heavy if m in sys.modules])\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


@pytest.mark.slow
def test_configs_by_name_in_a_non_editable_install(tmp_path: Path) -> None:
    """A copy installed with ``pip install --target`` (not editable) finds its packaged configs
    and hyperparameters from another working directory."""
    root = Path(__file__).resolve().parents[1]
    target = tmp_path / "site"
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index",
           "--no-build-isolation", "--target", str(target), str(root)]  # fmt: skip
    built = subprocess.run(pip, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    if built.returncode != 0:
        pytest.skip(f"cannot build the package here: {built.stderr[-300:]}")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(target)}
    where = subprocess.run(
        [sys.executable, "-c", "import experiments; print(experiments.__file__)"],
        cwd=elsewhere, env=env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert where.stdout.startswith(str(target)), where.stdout + where.stderr
    out = tmp_path / "out"
    for argv in (["--list-configs"], ["--config", "smoke", "--out", str(out), "--tables-only"]):
        done = subprocess.run(
            [sys.executable, "-m", "experiments.benchmark", *argv],
            cwd=elsewhere, env=env, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
    assert "smoke" in (out / "benchmark.md").read_text()
    assert str(target) in (out / "benchmark.md").read_text()  # the installed copy's config


def test_a_cell_whose_result_is_not_visible_is_a_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As on a cluster whose nodes do not share --out: the cell 'finishes' elsewhere."""
    from experiments.benchmark import backends

    def elsewhere(todo: Any, out: Any, done: Any, **kwargs: Any) -> None:
        kwargs["started"]()
        for spec in todo:
            done(spec, None)

    monkeypatch.setattr("experiments.benchmark.runner.run_cells", elsewhere)
    assert backends.run_cells is not elsewhere
    config = _config(tmp_path, ["zero"])
    run_benchmark(config, tmp_path / "out", reps=100)
    failures = json.loads((tmp_path / "out" / "failures.json").read_text())
    assert len(failures) == 2 and all("every node shares" in f["error"] for f in failures)
