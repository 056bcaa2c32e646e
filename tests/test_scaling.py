"""experiments.benchmark.scaling: the report's arithmetic, and one real measurement end to end."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from experiments.benchmark import scaling

ENVIRONMENT = {
    "machine": {"cpu": "Test CPU 9000", "cpu_count": 2, "affinity": 2, "platform": "Linux"},
    "versions": {"python": "3.11"},
    "git_commit": "abc",
    "git_dirty": False,
    "date": "2026-01-01T00:00:00+00:00",
}


def _row(backend: str, workers: int, wall: float, cells: int = 10) -> dict[str, Any]:
    return {
        "backend": backend,
        "workers": workers,
        "cells": cells,
        "wall_seconds": wall,
        "session_seconds": wall - 2,
        "cpu_seconds": (wall - 2) * workers * 0.5,
        "samples": [wall],
    }


def test_report_ratios_and_overhead() -> None:
    results = {
        "environment": ENVIRONMENT,
        "load_before": 1.0,
        "load_after": 2.0,
        "repeats": 1,
        "ray_start_stop_seconds": 4.0,
        "configs": {
            "smoke": [
                _row("local", 1, 20.0),
                _row("local", 2, 12.0),
                _row("ray", 1, 30.0),
                _row("ray", 2, 15.0),
            ]
        },
    }
    text = scaling.to_markdown(results)
    assert "machine was shared" not in text  # load 2.0 on 2 CPUs
    results["load_after"] = 5.0
    assert "load average up to 5.0 on 2 usable CPUs" in scaling.to_markdown(results)
    assert "Test CPU 9000" in text and "## `smoke` (10 cells)" in text
    assert "| local | 1 | 20.0 | 20.0 | 18.0 | 9.0 | 0.50 | 1.00 | - |" in text
    assert "| local | 2 | 12.0 | 12.0 | 10.0 | 10.0 | 1.00 | 1.67 | - |" in text
    assert "| ray | 1 | 30.0 | 30.0 | 28.0 | 14.0 | 0.50 | 0.67 | 1.50 |" in text  # 20/30, 30/20
    assert "| ray | 2 | 15.0 | 15.0 | 13.0 | 13.0 | 1.00 | 1.33 | 1.25 |" in text  # 20/15, 15/12
    # (30 - 20) / 10 cells; without the 4 s start/stop: 0.6 s
    assert (
        "overhead per cell at 1 worker: 1.00 s of wall time; without the instance's start and "
        "stop: 0.60 s."
    ) in text


@pytest.mark.slow
def test_one_real_measurement(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("ray")
    config = tmp_path / "tiny.yaml"
    config.write_text(
        yaml.safe_dump(
            {
                "envs": ["ReleqSatellite-v0"],
                "env_kwargs": {"duration": 4 * math.pi},
                "evaluation": {"episodes": 1},
                "agents": ["zero", "scripted"],
            }
        )
    )
    monkeypatch.setattr(scaling, "SETUPS", (("local", 1), ("ray", 1)))
    results = scaling.measure([str(config)], repeats=1, progress=False)
    rows = results["configs"][str(config)]
    assert [(r["backend"], r["workers"], r["cells"]) for r in rows] == [
        ("local", 1, 2),
        ("ray", 1, 2),
    ]
    assert all(r["wall_seconds"] > r["session_seconds"] > 0 for r in rows)
    assert all(r["cpu_seconds"] > 0 for r in rows)
    assert results["ray_start_stop_seconds"] > 0
    text = scaling.to_markdown(results)
    assert results["environment"]["machine"]["cpu"] in text and "| ray | 1 |" in text
