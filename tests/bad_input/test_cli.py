"""Bad input to every ``releq`` command: exit status 2, one line on stderr naming the input, no
traceback (``--debug`` shows one).

Most cases call :func:`experiments.cli.main` in this process (an exception escaping it fails the
test); :func:`test_no_traceback_in_a_real_process` runs a sample through ``python -m experiments``,
where warnings and tracebacks would reach stderr.
"""

# ruff: noqa: E501

from __future__ import annotations

import math
import os
import subprocess
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from experiments.cli import main

ENV = "ReleqSatellite-v0"
OTHER = "ReleqPlanarBody-v0"
SHORT = ["--env-kwargs", f"duration:{8 * math.pi}"]
TINY = ["--override", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"]
QUIET = ["--eval-freq", "0", "--checkpoint-freq", "256", "--no-progress"]


def _train(out: Path, *extra: str) -> list[str]:
    return ["train", "--algo", "ppo", "--env", ENV, "-n", "256", "--out", str(out), *QUIET, *extra]


def _evaluate(*extra: str, agent: str = "zero", env: str = ENV) -> list[str]:
    return ["evaluate", "--agent", agent, "--env", env, "--episodes", "1", "--no-progress", *extra]


@pytest.fixture(scope="module")
def files(tmp_path_factory: Any) -> dict[str, Path]:
    """A tiny trained run and damaged copies of it, plus bad configuration files."""
    root = tmp_path_factory.mktemp("bad_cli")
    run = root / "run"
    assert main(_train(run, *SHORT, *TINY)) == 0
    made: dict[str, Path] = {"root": root, "run": run}

    def copy_of(name: str) -> Path:
        target = root / name
        target.mkdir()
        for item in ("model.zip", "vecnormalize.pkl", "config.yml"):
            (target / item).write_bytes((run / item).read_bytes())
        return target

    made["bad_config_run"] = copy_of("bad_config_run")
    (made["bad_config_run"] / "config.yml").write_text("algo: [ppo\n")
    made["bad_resume_run"] = root / "bad_resume_run"
    made["bad_resume_run"].mkdir()
    (made["bad_resume_run"] / "config.yml").write_text("seed: [\n")
    made["missing_member_run"] = copy_of("missing_member_run")
    with (
        zipfile.ZipFile(run / "model.zip") as source,
        zipfile.ZipFile(made["missing_member_run"] / "model.zip", "w") as target,
    ):
        for name in source.namelist():
            if name != "policy.pth":
                target.writestr(name, source.read(name))
    made["bare_zip"] = root / "bare" / "model.zip"
    made["bare_zip"].parent.mkdir()
    made["bare_zip"].write_bytes((run / "model.zip").read_bytes())
    made["bad_stats_run"] = copy_of("bad_stats_run")
    (made["bad_stats_run"] / "vecnormalize.pkl").write_bytes(b"not a pickle")
    made["fake_zip"] = root / "fake.zip"
    made["fake_zip"].write_text("not a zip")
    made["a_file"] = root / "a_file"
    made["a_file"].write_text("x")
    made["bad_mpc_yaml"] = root / "bad_mpc.yaml"
    made["bad_mpc_yaml"].write_text("horizon: [1\n")
    made["bad_mpc_value"] = root / "bad_mpc_value.yaml"
    made["bad_mpc_value"].write_text("horizon: -3\n")
    made["bad_bench_yaml"] = root / "bad_bench.yaml"
    made["bad_bench_yaml"].write_text("envs: [ReleqSatellite-v0\n")
    made["conf_a"] = root / "a.yml"
    made["conf_a"].write_text(f"{ENV}: {{n_timesteps: 256}}\n")
    made["conf_b"] = root / "b.yml"
    made["conf_b"].write_text(f"{ENV}: {{n_timesteps: 256}}\n")
    return made


Case = Callable[[dict[str, Path]], tuple[list[str], list[str]]]

#: id -> (files -> (argv, substrings the one-line message must contain))
CASES: dict[str, Case] = {
    # ---------------------------------------------------------------------------- train
    "train unknown --env-kwargs key": lambda f: (
        _train(f["root"] / "t1", "--env-kwargs", "bogus_key:1"),
        ["bogus_key"],
    ),
    "train --override n_steps:-4": lambda f: (
        _train(f["root"] / "t2", "--override", "n_steps:-4"),
        ["n_steps"],
    ),
    "train --out below a file": lambda f: (_train(f["a_file"] / "run"), [str(f["a_file"] / "run")]),
    "train --out is a file": lambda f: (_train(f["a_file"]), [str(f["a_file"])]),
    "train --resume with a corrupt config.yml": lambda f: (
        _train(f["bad_resume_run"], "--resume"),
        ["config.yml"],
    ),
    "train --timesteps 0": lambda f: (
        _train(f["root"] / "t6", "--timesteps", "0"),
        ["--timesteps"],
    ),
    "train --eval-freq -1": lambda f: (
        _train(f["root"] / "t7", "--eval-freq", "-1"),
        ["--eval-freq"],
    ),
    "train --eval-episodes 0": lambda f: (
        _train(f["root"] / "t8", "--eval-episodes", "0"),
        ["--eval-episodes"],
    ),
    "train --threads 0": lambda f: (_train(f["root"] / "t9", "--threads", "0"), ["--threads"]),
    "train --hyperparams neither file nor key:value": lambda f: (
        _train(f["root"] / "t10", "--hyperparams", "n_steps"),
        ["--hyperparams", "'n_steps'"],
    ),
    "train --hyperparams FILE and --conf-file FILE": lambda f: (
        _train(
            f["root"] / "t11", "--hyperparams", str(f["conf_a"]), "--conf-file", str(f["conf_b"])
        ),
        ["--conf-file", "a.yml"],
    ),
    "train --conf-file missing": lambda f: (
        _train(f["root"] / "t12", "--conf-file", str(f["root"] / "missing.yml")),
        ["missing.yml"],
    ),
    "train --hyperparams missing .yml": lambda f: (
        _train(f["root"] / "t12b", "--hyperparams", str(f["root"] / "none.yaml")),
        ["none.yaml"],
    ),
    "train code in --override": lambda f: (
        _train(f["root"] / "t13", "--override", "policy_kwargs:__import__('os').system('true')"),
        ["policy_kwargs"],
    ),
    "train --env-kwargs without colon": lambda f: (
        _train(f["root"] / "t14", "--env-kwargs", "duration"),
        ["--env-kwargs", "'duration'"],
    ),
    "train --env-kwargs key twice": lambda f: (
        _train(f["root"] / "t15", "--env-kwargs", "duration:10", "duration:20"),
        ["duration", "twice"],
    ),
    "train --hyperparams and --override set one key": lambda f: (
        _train(f["root"] / "t16", "--hyperparams", "n_steps:64", "--override", "n_steps:32"),
        ["n_steps"],
    ),
    "train --out and -f": lambda f: (
        _train(f["root"] / "t17", "-f", str(f["root"] / "logs")),
        ["-f/--log-folder"],
    ),
    "train --algo dqn": lambda f: (
        ["train", "--algo", "dqn", "--env", ENV, "--out", str(f["root"] / "t18")],
        ["dqn"],
    ),
    "train --seed -1": lambda f: (_train(f["root"] / "t19", "--seed", "-1"), ["seed -1"]),
    "train --override learning_rate:abc": lambda f: (
        _train(f["root"] / "t20", "--override", "learning_rate:abc"),
        ["learning_rate"],
    ),
    "train --env-kwargs duration:1e300": lambda f: (
        _train(f["root"] / "t21", "--env-kwargs", "duration:1e300"),
        ["duration"],
    ),
    "train unknown --env": lambda f: (
        ["train", "--algo", "ppo", "--env", "Pendulum-v9", "--out", str(f["root"] / "t22")],
        ["Pendulum-v9"],
    ),
    # ------------------------------------------------------------------------- evaluate
    "evaluate scripted on Pendulum-v1": lambda f: (
        _evaluate(agent="scripted", env="Pendulum-v1"),
        ["Pendulum-v1"],
    ),
    "evaluate mpc on Pendulum-v1": lambda f: (
        _evaluate(agent="mpc", env="Pendulum-v1"),
        ["Pendulum-v1"],
    ),
    "evaluate --tolerance nan": lambda f: (_evaluate("--tolerance", "nan"), ["--tolerance", "nan"]),
    "evaluate --tolerance negative": lambda f: (
        _evaluate("--tolerance", "-0.5"),
        ["--tolerance", "-0.5"],
    ),
    "evaluate --episodes 0": lambda f: (_evaluate("--episodes", "0"), ["--episodes"]),
    "evaluate --episodes 1001": lambda f: (_evaluate("--episodes", "1001"), ["--episodes"]),
    "evaluate --episodes many": lambda f: (
        _evaluate("--episodes", "many"),
        ["--episodes", "'many'"],
    ),
    "evaluate --seed -2": lambda f: (_evaluate("--seed", "-2"), ["--seed"]),
    "evaluate unknown --env-kwargs key": lambda f: (
        _evaluate("--env-kwargs", "bogus_key:1"),
        ["bogus_key"],
    ),
    "evaluate --env-kwargs max_force:1e308": lambda f: (
        _evaluate("--env-kwargs", "max_force:1e308"),
        ["max_force"],
    ),
    "evaluate --env-kwargs reward_weights:1234": lambda f: (
        _evaluate("--env-kwargs", "reward_weights:1234"),
        ["reward_weights"],
    ),
    "evaluate --env-kwargs perturbation:100": lambda f: (
        _evaluate("--env-kwargs", "perturbation:100"),
        ["perturbation"],
    ),
    "evaluate a run with a corrupt config.yml": lambda f: (
        _evaluate("--model", str(f["bad_config_run"]), agent="ppo"),
        [str(f["bad_config_run"] / "config.yml")],
    ),
    "evaluate a zip missing members": lambda f: (
        _evaluate("--model", str(f["missing_member_run"]), agent="ppo"),
        [str(f["missing_member_run"] / "model.zip")],
    ),
    "evaluate a file that is not a zip": lambda f: (
        _evaluate("--model", str(f["fake_zip"]), "--allow-unnormalized", agent="ppo"),
        [str(f["fake_zip"])],
    ),
    "evaluate damaged vecnormalize.pkl": lambda f: (
        _evaluate("--model", str(f["bad_stats_run"]), agent="ppo"),
        [str(f["bad_stats_run"] / "vecnormalize.pkl")],
    ),
    "evaluate a bare model.zip without its statistics": lambda f: (
        _evaluate("--model", str(f["bare_zip"]), agent="ppo"),
        ["vecnormalize.pkl", "--allow-unnormalized"],
    ),
    "evaluate a PPO model as SAC without config.yml": lambda f: (
        _evaluate("--model", str(f["bare_zip"]), agent="sac"),
        [str(f["bare_zip"]), "sac"],
    ),
    "evaluate a model on another env": lambda f: (
        _evaluate("--model", str(f["run"]), agent="ppo", env=OTHER),
        [OTHER, "--allow-env-mismatch"],
    ),
    "evaluate a missing model": lambda f: (
        _evaluate("--model", str(f["root"] / "nothing"), agent="ppo"),
        [str(f["root"] / "nothing")],
    ),
    "evaluate ppo without --model": lambda f: (_evaluate(agent="ppo"), ["--model"]),
    "evaluate --model for the zero agent": lambda f: (
        _evaluate("--model", str(f["run"])),
        ["--model"],
    ),
    "evaluate --epsilon for the zero agent": lambda f: (
        _evaluate("--epsilon", "0.2"),
        ["--epsilon", "zero"],
    ),
    "evaluate --allow-env-mismatch for the zero agent": lambda f: (
        _evaluate("--allow-env-mismatch"),
        ["--allow-env-mismatch"],
    ),
    "evaluate --epsilon -1": lambda f: (
        _evaluate("--epsilon", "-1", agent="scripted"),
        ["epsilon"],
    ),
    "evaluate bad MPC YAML": lambda f: (
        _evaluate("--mpc-config", str(f["bad_mpc_yaml"]), agent="mpc"),
        [str(f["bad_mpc_yaml"])],
    ),
    "evaluate MPC YAML with a bad value": lambda f: (
        _evaluate("--mpc-config", str(f["bad_mpc_value"]), agent="mpc"),
        ["horizon"],
    ),
    "evaluate missing MPC YAML": lambda f: (
        _evaluate("--mpc-config", str(f["root"] / "none.yaml"), agent="mpc"),
        [str(f["root"] / "none.yaml")],
    ),
    # ------------------------------------------- benchmark, tune, robustness, figures
    "benchmark unknown --config name": lambda f: (
        ["benchmark", "--config", "nosuch", "--out", str(f["root"] / "b1")],
        ["nosuch", "smoke"],
    ),
    "benchmark --config missing path": lambda f: (
        ["benchmark", "--config", str(f["root"] / "none.yaml"), "--out", str(f["root"] / "b2")],
        [str(f["root"] / "none.yaml")],
    ),
    "benchmark invalid YAML": lambda f: (
        ["benchmark", "--config", str(f["bad_bench_yaml"]), "--out", str(f["root"] / "b3")],
        [str(f["bad_bench_yaml"])],
    ),
    "benchmark --jobs 0": lambda f: (
        ["benchmark", "--config", "smoke", "--out", str(f["root"] / "b4"), "--jobs", "0"],
        ["--jobs"],
    ),
    "benchmark without --config": lambda f: (
        ["benchmark", "--out", str(f["root"] / "b5")],
        ["--config"],
    ),
    "tune --trials 0": lambda f: (
        ["tune", "--env", ENV, "--trials", "0", "--out", str(f["root"] / "tu1")],
        ["--trials"],
    ),
    "tune unknown --env": lambda f: (
        ["tune", "--env", "Nope-v0", "--out", str(f["root"] / "tu2")],
        ["Nope-v0"],
    ),
    "robustness unknown --config name": lambda f: (
        ["robustness", "--config", "nosuch", "--out", str(f["root"] / "r1")],
        ["nosuch"],
    ),
    "figures missing --benchmark": lambda f: (
        ["figures", "--skip-paper", "--benchmark", str(f["root"] / "none")],
        [str(f["root"] / "none")],
    ),
    "unknown command": lambda f: (["frobnicate"], ["frobnicate"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_user_error_is_one_line_naming_the_input(
    case: str, files: dict[str, Path], capsys: Any
) -> None:
    argv, names = CASES[case](files)
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse
        code = int(exit_.code or 0)
    _out, err = capsys.readouterr()
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("releq"), lines[0]
    assert "error:" in lines[0], lines[0]
    for name in names:
        assert name in lines[0], (name, lines[0])


def test_there_are_at_least_20_distinct_cases() -> None:
    assert len(CASES) >= 20


def _releq(*argv: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "experiments", *argv],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, **env},
    )


SUBPROCESS_CASES = [
    "evaluate scripted on Pendulum-v1",
    "evaluate --tolerance nan",
    "evaluate unknown --env-kwargs key",
    "evaluate a zip missing members",
    "train --override n_steps:-4",
    "benchmark unknown --config name",
]


def test_no_traceback_in_a_real_process(files: dict[str, Path]) -> None:
    for case in SUBPROCESS_CASES:
        argv, names = CASES[case](files)
        done = _releq(*argv)
        assert done.returncode == 2, (case, done.stderr)
        assert "Traceback" not in done.stderr, (case, done.stderr)
        assert len(done.stderr.strip().splitlines()) == 1, (case, done.stderr)
        assert all(name in done.stderr for name in names), (case, done.stderr)


@pytest.mark.parametrize("where", ["top", "command", "environment"])
def test_debug_shows_the_traceback(where: str) -> None:
    argv = _evaluate("--tolerance", "nan")
    if where == "top":
        done = _releq("--debug", *argv)
    elif where == "command":
        done = _releq(*argv, "--debug")
    else:
        done = _releq(*argv, RELEQ_DEBUG="1")
    assert done.returncode != 0
    assert "Traceback" in done.stderr and "--tolerance" in done.stderr
