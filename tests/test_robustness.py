"""The robustness battery: the smoke config end to end, resume, the statistics, a light parser."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from experiments.robustness.config import load_config, parse_config
from experiments.robustness.runner import pending_cells, run_battery
from experiments.robustness.tables import scores, wilson_interval

pytestmark = pytest.mark.filterwarnings("ignore::Warning")


def test_smoke_config_runs_resumes_and_writes_every_output(tmp_path: Path) -> None:
    config = load_config("smoke")
    start = time.perf_counter()
    summary = run_battery(config, tmp_path, progress=False, reps=500)
    # ~10 s on a warm numba cache; a cold cache (first run) or a loaded machine take longer
    assert time.perf_counter() - start < 180.0
    assert summary["failed"] == 0, (tmp_path / "failures.json").read_text()
    ids = config.env_ids()
    assert {"ReleqPlanarBody-v0", "ReleqSatellite-v0"} <= set(ids)
    # one nominal cell plus the non-nominal sizes, per agent and id
    per_agent = 1 + sum(1 for p in config.perturbations for s in p.sizes if not p.is_nominal(s))
    assert summary["cells"] == per_agent * len(config.agents) * len(ids)
    for env_id in ids:
        assert (tmp_path / f"{env_id}.png").stat().st_size > 10_000
    with open(tmp_path / "robustness.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == len(ids) * len(config.agents) * sum(
        len(p.sizes) for p in config.perturbations
    )
    for column in (
        "success", "success_low", "success_high", "final_speed_error_median",
        "final_speed_error_low", "final_speed_error_high", "control_effort_median",
        "peak_force_median", "peak_force_high",
    ):  # fmt: skip
        assert column in rows[0]
    by = {(r["env_id"], r["agent"], r["kind"], r["size"]): r for r in rows}
    for env_id in ids:
        # the nominal scripted agent reaches the target; the zero agent applies no force
        assert float(by[(env_id, "scripted", "action_noise", "0")]["success"]) == 1.0
        assert float(by[(env_id, "zero", "action_delay", "2")]["peak_force_median"]) == 0.0
        # the nominal cell is shared by every kind
        nominal = {by[(env_id, "scripted", p.kind, p.size_label(p.sizes[0]))]["success"]
                   for p in config.perturbations}  # fmt: skip
        assert len(nominal) == 1
    text = (tmp_path / "robustness.md").read_text()
    assert "## Scores" in text and "| ReleqSatellite-v0 | scripted |" in text
    # a rerun runs nothing; a damaged cell file is run again
    again = run_battery(config, tmp_path, progress=False, reps=500)
    assert again["ran"] == 0 and again["skipped"] == summary["cells"]
    cells = config.cells(Path.cwd())
    victim = cells[3].file(tmp_path)
    victim.write_text("{ not json")
    assert pending_cells(cells, tmp_path) == [cells[3]]
    third = run_battery(config, tmp_path, progress=False, reps=500)
    assert third["ran"] == 1
    assert json.loads(victim.read_text())["fingerprint"] == cells[3].fingerprint()


def test_cells_change_when_the_config_does(tmp_path: Path) -> None:
    raw = {
        "envs": ["ReleqSatellite-v0"],
        "env_kwargs": {"duration": 10.0},
        "episodes": 1,
        "perturbations": {"action_noise": {"sizes": [0, 0.2]}},
        "agents": [{"name": "zero"}],
    }
    config = parse_config(raw)
    run_battery(config, tmp_path, progress=False, reps=100)
    raw["episodes"] = 2
    changed = parse_config(raw)
    assert len(pending_cells(changed.cells(Path.cwd()), tmp_path)) == 2


def test_wilson_interval_known_values() -> None:
    low, high = wilson_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-4)
    low, high = wilson_interval(10, 10)
    assert (low, high) == pytest.approx((0.7225, 1.0), abs=1e-4)
    low, high = wilson_interval(5, 10)
    assert (low, high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_score_is_the_mean_success_over_the_grid() -> None:
    rows = [
        {"env_id": "E", "agent": "a", "kind": "k1", "success": 1.0},
        {"env_id": "E", "agent": "a", "kind": "k1", "success": 0.5},
        {"env_id": "E", "agent": "a", "kind": "k2", "success": 0.0},
        {"env_id": "E", "agent": "b", "kind": "k1", "success": 0.25},
    ]
    table = scores(rows)
    assert table[("E", "a")] == {"score": 0.5, "cells": 3.0, "k1": 0.75, "k2": 0.0}
    assert table[("E", "b")]["score"] == 0.25


def test_the_parser_module_is_light() -> None:
    code = (
        "import argparse, sys, experiments.robustness as r\n"
        "p = argparse.ArgumentParser(); r.add_arguments(p)\n"
        "a = p.parse_args(['--config', 'standard', '--jobs', '2'])\n"
        "assert a.config == 'standard' and a.jobs == 2\n"
        "heavy = [m for m in ('torch', 'stable_baselines3', 'agents.evaluation', 'matplotlib')"
        " if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).parents[1])


def test_list_configs_names_both(capsys: pytest.CaptureFixture[str]) -> None:
    from experiments.robustness import main

    assert main(["--list-configs"]) == 0
    names = capsys.readouterr().out.split()
    assert "smoke" in names and "standard" in names


def test_standard_config_is_valid() -> None:
    config = load_config("standard")
    assert {a.name for a in config.agents} == {"scripted", "mpc", "ppo", "zero"}
    assert all(4 <= len(p.sizes) <= 5 for p in config.perturbations)
    assert config.episodes == 10


def test_fingerprint_names_the_runs_not_their_location() -> None:
    import dataclasses

    config = load_config("standard")
    cells = [c for c in config.cells(Path(__file__).parents[1]) if c.agent.trained]
    assert cells, "the standard config finds the committed PPO runs"
    spec = cells[0]
    moved = dataclasses.replace(spec, models=tuple(f"/elsewhere/ppo/{Path(m).parent.name}/"
                                                  f"{Path(m).name}" for m in spec.models))  # fmt: skip
    assert moved.fingerprint() == spec.fingerprint()
    fewer = dataclasses.replace(spec, models=spec.models[:-1])
    assert fewer.fingerprint() != spec.fingerprint()
