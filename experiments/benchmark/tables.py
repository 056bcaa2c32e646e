"""The benchmark's tables: aggregation over units (seeds or episodes) and the written files.

Statistics (:mod:`experiments.stats`): for trained agents the unit is the training seed (score =
mean return over that seed's evaluation episodes; task metrics = the seed's median over its
episodes); for agents without training seeds it is the evaluation episode. Return: IQM with a
95% stratified-bootstrap percentile interval; task metrics: median with a 95% bootstrap interval.
All agents are evaluated on the same test seeds ``10_000 + 1_000 * seed + k``.

:func:`write_tables` rewrites ``benchmark.csv``, ``benchmark.md`` and ``episodes.csv``
(every episode's metrics) atomically from the cells' ``evaluation.json`` files.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.io import atomic_write_text
from agents.provenance import environment_info

from ..stats import Interval, iqm_ci, median_ci
from .config import BenchmarkConfig, plan_runs
from .store import load_evaluations, read_failures, read_sessions, run_done, wall_note

__all__ = ["TABLE_METRICS", "Row", "aggregate", "write_tables"]

#: Task metrics shown in the table: key -> column title.
TABLE_METRICS: dict[str, str] = {
    "final_speed_error": "final speed error",
    "time_to_target": "time to target",
    "final_transverse_velocity": "final transverse vel.",
    "final_pose_error": "final pose error",
    "control_effort": "effort ∫u²dt",
    "peak_force": "peak force",
    "saturation_fraction": "saturation",
    "wall_per_time_unit": "wall s / time unit",
    "agent_solve_seconds_mean": "s per re-plan (MPC)",
    "agent_build_seconds_mean": "s per primitive build (scripted)",
}


@dataclass
class Row:
    """One line of the table: an agent on an environment."""

    agent: str
    env_id: str
    unit: str
    n_units: int
    n_episodes: int
    timesteps: float
    train_minutes: float
    return_iqm: Interval
    metrics: dict[str, Interval]
    reached: float


def aggregate(records: Sequence[Mapping[str, Any]], reps: int = 50_000) -> list[Row]:
    """Rows of the table from the runs' evaluation records."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for record in records:
        groups.setdefault((record["agent"], record["env_id"]), []).append(record)
    rows: list[Row] = []
    for (agent, env_id), group in groups.items():
        trained = bool(group[0].get("trained"))
        episodes = [e for r in group for e in r["episodes"]]

        def per_unit(
            key: str,
            reduce: Callable[[np.ndarray], float],
            group: list[Mapping[str, Any]] = group,
            trained: bool = trained,
            episodes: list[Mapping[str, Any]] = episodes,
        ) -> np.ndarray:
            if trained:
                return np.array(
                    [
                        reduce(np.array([e.get(key, math.nan) for e in r["episodes"]], dtype=float))
                        for r in group
                    ]
                )
            return np.array([e.get(key, math.nan) for e in episodes], dtype=float)

        returns = per_unit("return", np.mean)
        metrics = {
            key: median_ci(per_unit(key, _median_or_inf), reps=reps) for key in TABLE_METRICS
        }
        reached = float(np.mean([np.isfinite(e["time_to_target"]) for e in episodes]))
        rows.append(
            Row(
                agent=agent,
                env_id=env_id,
                unit="seed" if trained else "episode",
                n_units=len(group) if trained else len(episodes),
                n_episodes=len(episodes),
                timesteps=float(np.mean([r.get("timesteps", 0) for r in group])),
                train_minutes=float(np.mean([r.get("train_seconds", 0.0) for r in group])) / 60,
                return_iqm=iqm_ci(returns, reps=reps),
                metrics=metrics,
                reached=reached,
            )
        )
    return rows


def _median_or_inf(values: np.ndarray) -> float:
    values = values[~np.isnan(values)]
    return float(np.median(values)) if values.size else math.nan


def _csv_text(rows: Sequence[Row]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    header = [
        "agent",
        "env_id",
        "unit",
        "n_units",
        "n_episodes",
        "timesteps",
        "train_minutes",
        "return_iqm",
        "return_iqm_low",
        "return_iqm_high",
        "reached_fraction",
    ]
    for key in TABLE_METRICS:
        header += [f"{key}_median", f"{key}_low", f"{key}_high"]
    writer.writerow(header)
    for row in rows:
        line: list[Any] = [
            row.agent,
            row.env_id,
            row.unit,
            row.n_units,
            row.n_episodes,
            int(row.timesteps),
            f"{row.train_minutes:.3f}",
            repr(row.return_iqm.point),
            repr(row.return_iqm.low),
            repr(row.return_iqm.high),
            f"{row.reached:.3f}",
        ]
        for key in TABLE_METRICS:
            m = row.metrics[key]
            line += [repr(m.point), repr(m.low), repr(m.high)]
        writer.writerow(line)
    return buffer.getvalue()


def _episodes_csv(records: Sequence[Mapping[str, Any]]) -> str:
    keys: list[str] = []
    for record in records:
        for episode in record["episodes"]:
            keys += [k for k in episode if k not in keys]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["agent", "env_id", "train_seed", *keys])
    for record in records:
        for episode in record["episodes"]:
            writer.writerow(
                [
                    record["agent"],
                    record["env_id"],
                    record.get("seed"),
                    *(episode.get(k, "") for k in keys),
                ]
            )
    return buffer.getvalue()


def _markdown(
    rows: Sequence[Row], config: BenchmarkConfig, meta: Mapping[str, Any], wall: str
) -> str:
    info = environment_info()
    machine = info["machine"]
    versions = ", ".join(f"{k} {v}" for k, v in info["versions"].items())
    lines = [
        f"# Benchmark `{config.name}`",
        "",
        f"- Config: `{config.path}`; environments {', '.join(f'`{e}`' for e in config.envs)}"
        + (f" with `{json.dumps(dict(config.env_kwargs))}`" if config.env_kwargs else ""),
        f"- Machine: {machine['cpu']}, {machine['cpu_count']} CPUs"
        f" ({machine['affinity']} usable), {machine['platform']}",
        f"- Versions: {versions}",
        f"- Git commit: `{info['git_commit']}`"
        + (" (with uncommitted changes)" if info["git_dirty"] else ""),
        f"- Date: {info['date']}" + (f"; benchmark wall time {wall}" if wall else ""),
        "- Trained agents are evaluated with their final model (no selection on validation).",
        f"- Test episodes: seeds `10000 + 1000*{config.seed} + k`, disjoint from training"
        f" (< 5000) and validation (5000 + k) seeds; time-to-target tolerance"
        f" |speed - target| <= {config.speed_tolerance:g}.",
        "",
        "Return: IQM with a 95% stratified-bootstrap percentile interval (rliable's method,"
        " 50,000 replicates). Task metrics: median [95% bootstrap interval]. **n** is the number of"
        " runs behind each number: training seeds for trained agents (each seed's score is the mean"
        " return / the median metric over its test episodes), test episodes for agents without"
        " training seeds. With 5 seeds an interval is wide: read it before the point estimate.",
        "",
    ]
    head = [
        "agent",
        "env",
        "n",
        "episodes",
        "train steps",
        "train min/seed",
        "return (IQM)",
        "reached",
        *TABLE_METRICS.values(),
    ]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for row in sorted(rows, key=lambda r: (r.env_id, r.agent)):
        cells = [
            row.agent,
            row.env_id,
            f"{row.n_units} {row.unit}{'s' if row.n_units != 1 else ''}",
            str(row.n_episodes),
            f"{row.timesteps:.3g}" if row.timesteps else "-",
            f"{row.train_minutes:.1f}" if row.timesteps else "-",
            row.return_iqm.format(),
            f"{100 * row.reached:.0f}%",
            *(row.metrics[k].format() for k in TABLE_METRICS),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Metric definitions (`agents.evaluation.METRIC_DOCS`):", ""]
    from agents.evaluation import METRIC_DOCS

    docs = {
        **METRIC_DOCS,
        "agent_solve_seconds_mean": "the MPC agent's mean wall seconds per re-plan "
        "(n/a: other agents)",
        "agent_build_seconds_mean": "the scripted agent's mean wall seconds to build one "
        "primitive's controls (both halves, sampled at the steps; n/a: other agents)",
    }
    for key in ("return", *TABLE_METRICS):
        lines.append(f"- `{key}`: {docs[key]}")
    lines.append(
        "- `reached`: fraction of test episodes with a finite time to target (pooled over seeds)."
    )
    if meta.get("missing"):
        lines += ["", f"**Incomplete**: {meta['missing']} runs of the grid have no evaluation yet."]
    for failure in meta.get("failures", []):
        lines.append(f"- failed in the last session: {failure['run']} ({failure['error']})")
    return "\n".join(lines) + "\n"


def write_tables(
    config: BenchmarkConfig,
    out: str | os.PathLike[str],
    wall: float | None = None,
    reps: int = 50_000,
) -> list[Row]:
    """Aggregate the runs in ``out``; write benchmark.csv, benchmark.md and episodes.csv.

    The wall time in benchmark.md is ``wall`` if given, else the sum over ``sessions.json``.
    """
    out = Path(out)
    runs = plan_runs(config)
    records = load_evaluations(runs, out)
    rows = aggregate(records, reps=reps)
    note = f"{wall / 60:.1f} min" if wall else wall_note(read_sessions(out))
    missing = sum(not run_done(spec, out) for spec in runs)
    failures = read_failures(out)
    atomic_write_text(out / "benchmark.csv", _csv_text(rows))
    atomic_write_text(out / "episodes.csv", _episodes_csv(records))
    atomic_write_text(
        out / "benchmark.md",
        _markdown(rows, config, {"missing": missing, "failures": failures}, note),
    )
    return rows
