"""The Optuna search (``experiments.tune``): its space is valid, a study runs, reports and resumes."""

from __future__ import annotations

import json
import math
import sqlite3
from pathlib import Path

import pytest
import yaml

optuna = pytest.importorskip("optuna")

from agents.hyperparams import preprocess_hyperparams  # noqa: E402
from experiments.tune import run_study, sample_ppo_params  # noqa: E402

ENV = "ReleqSatellite-v0"


@pytest.mark.parametrize("use_sde", [False, True])
@pytest.mark.parametrize(("n_steps", "batch_size"), [(256, 512), (1024, 256)])
def test_sampled_entry_is_a_valid_zoo_entry(use_sde: bool, n_steps: int, batch_size: int) -> None:
    params = {
        "n_steps": n_steps, "batch_size": batch_size, "gamma": 0.999, "learning_rate": 3e-4,
        "ent_coef": 1e-4, "clip_range": 0.2, "n_epochs": 10, "gae_lambda": 0.95,
        "log_std_init": -1.5, "net_arch": "medium", "norm_reward": False,
        "activation_fn": "relu", "use_sde": use_sde, "sde_sample_freq": 8,
    }  # fmt: skip
    if not use_sde:
        del params["sde_sample_freq"]
    entry = sample_ppo_params(optuna.trial.FixedTrial(params), n_envs=1)
    hp = preprocess_hyperparams(entry)
    assert hp.n_envs == 1
    assert hp.normalize and hp.normalize_kwargs == {
        "norm_obs": True,
        "norm_reward": False,
        "gamma": 0.999,
    }
    kwargs = hp.algo_kwargs
    # a minibatch never exceeds the rollout
    assert kwargs["batch_size"] == min(batch_size, n_steps)
    assert kwargs.get("use_sde", False) is use_sde
    assert kwargs.get("sde_sample_freq") == (8 if use_sde else None)
    policy = kwargs["policy_kwargs"]
    assert policy["log_std_init"] == -1.5
    assert policy["net_arch"] == {"pi": [128, 128], "vf": [128, 128]}
    assert policy["activation_fn"].__name__ == "ReLU"


def test_study_runs_reports_and_resumes(tmp_path: Path) -> None:
    short = {"duration": 8 * math.pi}  # 256-step episodes
    kwargs = dict(n_evaluations=1, eval_episodes=1, env_kwargs=short, n_envs=2)
    study = run_study(ENV, trials=2, timesteps=512, out=tmp_path, **kwargs)
    assert len(study.trials) == 2
    summary = json.loads((tmp_path / f"summary_{ENV}.json").read_text())
    assert summary["trials"] == 2 and summary["complete"] + summary["pruned"] == 2
    assert summary["timesteps_per_trial"] == 512
    best = yaml.safe_load((tmp_path / f"best_{ENV}.yml").read_text())[ENV]
    assert best == study.best_trial.user_attrs["hyperparams"]
    preprocess_hyperparams(best)  # the best entry can be pasted into ppo.yml
    rows = (tmp_path / f"trials_{ENV}.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[0].startswith("number,state,value,seconds")
    assert math.isfinite(study.best_value)
    assert (tmp_path / f"history_{ENV}.png").stat().st_size > 0
    assert not (tmp_path / f"work_{ENV}").exists()  # trial directories are cleaned up

    # a second session continues the stored study
    study = run_study(ENV, trials=1, timesteps=512, out=tmp_path, **kwargs)
    assert len(study.trials) == 3
    with sqlite3.connect(tmp_path / f"study_{ENV}.db") as db:
        (count,) = db.execute("select count(*) from trials").fetchone()
    assert count == 3
    assert json.loads((tmp_path / f"summary_{ENV}.json").read_text())["trials"] == 3


def test_report_only_needs_a_stored_study(tmp_path: Path) -> None:
    from experiments.tune import main

    with pytest.raises(SystemExit) as error:
        main(["--env", ENV, "--out", str(tmp_path), "--report-only"])
    assert error.value.code == 2
