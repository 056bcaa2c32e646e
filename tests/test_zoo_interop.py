"""Runs exchanged with rl-baselines3-zoo in both directions, for real (short runs).

* A run written by :func:`agents.training.train` at ``<logs>/ppo/<env>_1`` is read by
  ``rl_zoo3.enjoy``, ``rl_zoo3.plots.all_plots`` and ``rl_zoo3.record_video``.
* A run written by ``rl_zoo3.train`` (with our ids and our YAML) is loaded by
  :func:`agents.loading.load_sb3_agent` with its VecNormalize statistics applied.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rl_zoo3")
pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402

import releq_gym  # noqa: E402,F401 - registers the ids
from agents.env_factory import make_eval_env  # noqa: E402
from agents.evaluation import evaluate, evaluation_seeds  # noqa: E402
from agents.loading import load_sb3_agent  # noqa: E402
from agents.training import train  # noqa: E402
from agents.zoo import next_zoo_run_dir, read_zoo_yaml  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV = "ReleqSatellite-v0"
DURATION = 8 * math.pi  # 256 steps
HP = {
    "policy": "MlpPolicy",
    "n_envs": 2,
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 1,
    "gamma": 0.99,
    "normalize": "dict(norm_obs=True, norm_reward=False)",
    "policy_kwargs": "dict(net_arch=[16], activation_fn=nn.Tanh)",
}

ALL_PLOTS = """
import importlib.util, sys, types
import matplotlib
matplotlib.use("Agg")
try:
    import pandas, seaborn  # noqa: F401  (rl_zoo3's plots extra)
    from rl_zoo3.plots.all_plots import all_plots
except ImportError:
    # without the plots extra: the module itself, with seaborn's style call stubbed
    sys.modules.setdefault("seaborn", types.SimpleNamespace(set=lambda *a, **k: None))
    import rl_zoo3, pathlib
    file = pathlib.Path(rl_zoo3.__file__).parent / "plots" / "all_plots.py"
    spec = importlib.util.spec_from_file_location("zoo_all_plots", file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    all_plots = module.all_plots
sys.argv = ["all_plots", *sys.argv[1:]]
all_plots()
"""


@pytest.fixture(scope="module")
def our_logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    logs = tmp_path_factory.mktemp("logs")
    run = next_zoo_run_dir(logs, "ppo", ENV)
    assert run == logs / "ppo" / f"{ENV}_1"
    train(
        "ppo",
        ENV,
        run,
        timesteps=256,
        hyperparams=HP,
        env_kwargs={"duration": DURATION},
        eval_freq=128,
        eval_episodes=2,
        checkpoint_freq=128,
    )
    return logs


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


def test_our_run_has_the_zoo_files_beside_ours(our_logs: Path) -> None:
    run = our_logs / "ppo" / f"{ENV}_1"
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "evaluations.npz", "run.json"):
        assert (run / name).is_file(), name
    assert (run / f"{ENV}.zip").read_bytes() == (run / "model.zip").read_bytes()
    stats = run / ENV
    assert (stats / "vecnormalize.pkl").read_bytes() == (run / "vecnormalize.pkl").read_bytes()
    config = read_zoo_yaml(stats / "config.yml")
    assert config["normalize"] == {"norm_obs": True, "norm_reward": False}
    assert config["n_steps"] == 64
    args = read_zoo_yaml(stats / "args.yml")
    assert args["algo"] == "ppo" and args["env"] == ENV
    assert args["env_kwargs"] == {"duration": pytest.approx(DURATION)}
    assert next_zoo_run_dir(our_logs, "ppo", ENV).name == f"{ENV}_2"


def test_zoo_enjoy_loads_our_run(our_logs: Path, tmp_path: Path) -> None:
    out = _run(
        "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", ENV, "-f", str(our_logs),
        "--gym-packages", "releq_gym", "-n", "50", "--no-render",
        cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    model = our_logs / "ppo" / f"{ENV}_1" / f"{ENV}.zip"
    assert f"Loading {model}" in out.stdout
    assert "Loading running average" in out.stdout  # our vecnormalize.pkl applied


def test_zoo_all_plots_reads_our_evaluations(our_logs: Path, tmp_path: Path) -> None:
    out = _run(
        "-c", ALL_PLOTS, "-a", "ppo", "-e", ENV, "-f", str(our_logs), "--no-display",
        "-o", str(tmp_path / "plots"),
        cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    row = re.search(rf"\|{re.escape(ENV)}\|\s*(-?[\d.e+-]+) \+/- ([\d.e+-]+)", out.stdout)
    assert row is not None, out.stdout
    evaluations = np.load(our_logs / "ppo" / f"{ENV}_1" / "evaluations.npz")
    assert float(row.group(1)) != 0.0
    last_mean = float(np.mean(evaluations["results"][-1]))
    assert float(row.group(1)) == pytest.approx(last_mean, rel=0.05, abs=0.5)


@pytest.mark.slow
def test_zoo_record_video_reads_our_run(our_logs: Path, tmp_path: Path) -> None:
    pytest.importorskip("moviepy")
    # record_video has no --gym-packages: import releq_gym first, then run the module
    code = "import releq_gym, runpy; runpy.run_module('rl_zoo3.record_video', run_name='__main__')"
    out = _run(
        "-c", code, "--algo", "ppo", "--env", ENV, "-f", str(our_logs), "-n", "20",
        "-o", str(tmp_path / "video"),
        cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert list((tmp_path / "video").glob("*.mp4"))


@pytest.fixture(scope="module")
def zoo_logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    logs = tmp_path_factory.mktemp("zoo")
    out = _run(
        "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV, "-n", "512",
        "--gym-packages", "releq_gym",
        "--conf-file", str(ROOT / "experiments" / "hyperparams" / "ppo.yml"),
        "-f", str(logs), "--seed", "0",
        "--hyperparams", "n_envs:2", "n_steps:128", "batch_size:64", "n_epochs:1",
        "--env-kwargs", f"duration:{DURATION}",
        cwd=logs,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    return logs


def test_zoo_run_is_loaded_with_its_vecnormalize(zoo_logs: Path) -> None:
    import pickle

    run = zoo_logs / "ppo" / f"{ENV}_1"
    assert (run / f"{ENV}.zip").is_file() and (run / ENV / "vecnormalize.pkl").is_file()
    env = make_eval_env(ENV, {"duration": DURATION})
    with open(run / ENV / "vecnormalize.pkl", "rb") as handle:
        saved = pickle.load(handle)
    for path in (zoo_logs, zoo_logs / "ppo", run, run / f"{ENV}.zip"):
        agent = load_sb3_agent(path, env, algo="ppo")
        assert agent.describe()["layout"] == "zoo"
        assert agent.describe()["normalization"] == str(run / ENV / "vecnormalize.pkl")
        assert agent.describe()["trained_env_id"] == ENV
        np.testing.assert_array_equal(agent.normalizer.obs_rms.mean, saved.obs_rms.mean)
        obs, info = env.reset(seed=10_000)
        expected, _ = agent.model.predict(
            saved.normalize_obs(np.asarray(obs, dtype=np.float32)[None])[0], deterministic=True
        )
        np.testing.assert_array_equal(agent.act(obs, info), expected)
    # the algorithm and the env are taken from the zoo's args.yml
    agent = load_sb3_agent(run, env)
    assert agent.describe()["algo"] == "ppo"
    result = evaluate(env, agent, evaluation_seeds(0, 1))
    assert result.agent_info["normalization"].endswith("vecnormalize.pkl")
    assert np.isfinite(result.column("return")).all()


def test_zoo_run_on_another_env_is_refused(zoo_logs: Path) -> None:
    from agents.errors import ConfigError

    run = zoo_logs / "ppo" / f"{ENV}_1"
    other = gym.make("ReleqPlanarBody-v0")
    with pytest.raises(ConfigError, match="trained on ReleqSatellite-v0, not ReleqPlanarBody-v0"):
        load_sb3_agent(run / f"{ENV}.zip", other, algo="ppo")
