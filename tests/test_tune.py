"""The Optuna search (``experiments.tune``): its space is valid, a study runs, reports and resumes."""

from __future__ import annotations

import json
import math
import sqlite3
import sys
from pathlib import Path
from typing import Any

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
    kwargs: dict[str, Any] = dict(n_evaluations=1, eval_episodes=1, env_kwargs=short, n_envs=2)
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


# ------------------------------------------------------------------------- shared storage
@pytest.mark.slow
def test_two_workers_share_one_journal_study(tmp_path: Path) -> None:
    """``--storage FILE --n-workers 2``: two processes run one study; every trial is recorded
    once, both workers ran trials, and the report covers the whole study."""
    from experiments.tune import main

    journal = tmp_path / "shared" / "study.log"
    out = tmp_path / "report"
    argv = [
        "--env", ENV, "--trials", "4", "--timesteps", "256", "--evaluations", "1",
        "--eval-episodes", "1", "--n-envs", "2", "--env-kwargs", f"duration:{8 * math.pi}",
        "--storage", str(journal), "--study-name", "shared", "--n-workers", "2", "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    study = optuna.load_study(
        study_name="shared", storage=JournalStorage(JournalFileBackend(str(journal)))
    )
    assert sorted(t.number for t in study.trials) == [0, 1, 2, 3]
    assert {t.state.name for t in study.trials} <= {"COMPLETE", "PRUNED"}
    assert len({t.user_attrs["worker"] for t in study.trials}) == 2
    summary = json.loads((out / f"summary_{ENV}.json").read_text())
    assert summary["trials"] == 4
    rows = (out / f"trials_{ENV}.csv").read_text().strip().splitlines()
    assert len(rows) == 5
    # another command joining the same study adds its trials to it
    assert (
        main([*argv[:2], *argv[4:-4], "--trials", "1", "--n-workers", "1", "--out", str(out)]) == 0
    )
    again = optuna.load_study(
        study_name="shared", storage=JournalStorage(JournalFileBackend(str(journal)))
    )
    assert sorted(t.number for t in again.trials) == [0, 1, 2, 3, 4]


@pytest.mark.parametrize(
    ("storage", "words"),
    [
        ("sqlite:////nonexistent-folder/x/study.db", ("cannot open the database",)),
        ("nosuchdialect://host/db", ("cannot open the database",)),
        ("postgresql://user@127.0.0.1:1/db", ("cannot open the database",)),
        ("/proc/no/such/study.log", ("cannot open the journal file",)),
    ],
    ids=["sqlite-missing-folder", "unknown-dialect", "postgres-unreachable", "journal-unwritable"],
)
def test_storage_that_cannot_be_opened(
    tmp_path: Path, storage: str, words: tuple[str, ...]
) -> None:
    from agents.errors import ConfigError
    from experiments.tune import main, open_storage

    with pytest.raises(ConfigError) as error:
        open_storage(storage)
    assert f"--storage {storage!r}" in str(error.value)
    for word in words:
        assert word in str(error.value)
    with pytest.raises(SystemExit) as exit_:
        main(["--env", ENV, "--trials", "1", "--storage", storage, "--out", str(tmp_path)])
    assert exit_.value.code == 2


def test_bad_tune_flags(tmp_path: Path) -> None:
    import argparse

    from agents.errors import ConfigError
    from experiments.tune import add_arguments, run_from_args

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    for argv, word in [
        (["--env", ENV, "--n-workers", "0"], "--n-workers"),
        (["--env", ENV, "--trials", "0"], "--trials"),
        (["--env", "ReleqNothing-v0"], "--env 'ReleqNothing-v0'"),
        (["--env", ENV, "--env-kwargs", "duration"], "--env-kwargs"),
        (["--env", ENV, "--report-only", "--storage", str(tmp_path / "j.log"),
          "--study-name", "absent"], "--study-name 'absent'"),
    ]:  # fmt: skip
        with pytest.raises(ConfigError, match=word):
            run_from_args(parser.parse_args([*argv, "--out", str(tmp_path)]))


def test_missing_optuna_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    from agents.errors import ConfigError
    from experiments.tune import open_storage

    monkeypatch.setitem(sys.modules, "optuna", None)
    with pytest.raises(ConfigError, match=r'pip install "releq_gym\[train\]"'):
        open_storage("study.log")
