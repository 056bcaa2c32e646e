"""The battery's outputs: per-cell statistics with intervals, scores, CSV, Markdown, plots.

Per cell (agent, id, perturbation kind, size), over its episodes:

* ``success``: the fraction of episodes that did not diverge and ended with
  ``|speed - target| <= success_tolerance``, with its 95% Wilson score interval;
* ``final_speed_error``, ``control_effort`` (integral of ``|u|^2 dt``) and ``peak_force``: the
  median with its 95% bootstrap percentile interval (:func:`experiments.stats.median_ci`, the
  episode as the unit of resampling, trained agents' runs pooled);
* ``diverged``: the fraction of episodes that left the velocity box.

Scores (RealAIGym's robustness score): per agent and id, the mean success fraction over every
(kind, size) row of the grid (0 to 1; the nominal cell counts once in each kind's row); per kind the
same mean over that kind's sizes.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.io import atomic_savefig, atomic_write_text, read_json

from .cell import success
from .config import KINDS, CellSpec, Perturbation, RobustnessConfig

__all__ = ["grid_rows", "scores", "wilson_interval", "write_outputs"]

_METRICS = ("final_speed_error", "control_effort", "peak_force")


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a binomial fraction (95% by default); ``(nan, nan)`` if
    ``n == 0``."""
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def _cell_for(cells: Sequence[CellSpec], env_id: str, label: str, p: Perturbation, size: float):
    kind = "nominal" if p.is_nominal(size) else p.kind
    for c in cells:
        if c.env_id == env_id and c.agent.label == label and c.kind == kind:
            if kind == "nominal" or c.size == size:
                return c
    return None


def grid_rows(
    config: RobustnessConfig, cells: Sequence[CellSpec], out: Path, reps: int = 10_000
) -> list[dict[str, Any]]:
    """One row per (id, agent, kind, size) of the grid whose cell has a result file."""
    from experiments.stats import median_ci

    rows: list[dict[str, Any]] = []
    cache: dict[Path, Any] = {}
    env_ids = sorted({c.env_id for c in cells}, key=[c.env_id for c in cells].index)
    for env_id in env_ids:
        for agent in config.agents:
            for p in config.perturbations:
                for size in p.sizes:
                    cell = _cell_for(cells, env_id, agent.label, p, size)
                    if cell is None:
                        continue
                    file = cell.file(out)
                    if not file.is_file():
                        continue
                    if file not in cache:
                        cache[file] = read_json(file, "cell result")
                    episodes = cache[file]["episodes"]
                    n = len(episodes)
                    ok = sum(success(e, config.success_tolerance) for e in episodes)
                    low, high = wilson_interval(ok, n)
                    row: dict[str, Any] = {
                        "env_id": env_id,
                        "agent": agent.label,
                        "kind": p.kind,
                        "size": p.size_label(size),
                        "cell": cell.kind,
                        "episodes": n,
                        "success": ok / n if n else math.nan,
                        "success_low": low,
                        "success_high": high,
                        "diverged": float(np.mean([e.get("diverged", 0.0) for e in episodes]))
                        if n
                        else math.nan,
                    }
                    for metric in _METRICS:
                        values = np.array(
                            [e.get(metric, math.nan) for e in episodes], dtype=np.float64
                        )
                        interval = median_ci(values, reps=reps, seed=0)
                        row[f"{metric}_median"] = interval.point
                        row[f"{metric}_low"] = interval.low
                        row[f"{metric}_high"] = interval.high
                    rows.append(row)
    return rows


def scores(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, str], dict[str, float]]:
    """``(id, agent) -> {"score": mean success over the grid, "cells": rows behind it,
    <kind>: mean over its sizes}``."""
    out: dict[tuple[str, str], dict[str, float]] = {}
    groups: dict[tuple[str, str], dict[str, list[float]]] = {}
    for r in rows:
        by_kind = groups.setdefault((r["env_id"], r["agent"]), {})
        by_kind.setdefault(r["kind"], []).append(float(r["success"]))
    for key, by_kind in groups.items():
        everything = [x for values in by_kind.values() for x in values]
        entry = {"score": float(np.mean(everything)), "cells": float(len(everything))}
        for kind, values in by_kind.items():
            entry[kind] = float(np.mean(values))
        out[key] = entry
    return out


def _fmt(x: float, digits: int = 3) -> str:
    if isinstance(x, float) and math.isnan(x):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:.{digits}g}"


def _interval(row: dict[str, Any], metric: str) -> str:
    point = row[f"{metric}_median"]
    return f"{_fmt(point)} [{_fmt(row[f'{metric}_low'])}, {_fmt(row[f'{metric}_high'])}]"


def markdown(config: RobustnessConfig, rows: Sequence[dict[str, Any]]) -> str:
    """The Markdown report: the scores, then per id and kind the per-cell table."""
    lines = [
        f"# Robustness battery `{config.name}`",
        "",
        f"Success: no divergence and final `|speed - target| <= {config.success_tolerance:g}`; "
        "the fraction with its 95% Wilson interval. Final speed error, control effort "
        "(integral of `|u|^2 dt`) and peak force: median [95% bootstrap interval] over the "
        "cell's episodes. Score: mean success over the grid (RealAIGym's robustness score, "
        "0 to 1; `cells`: the grid rows behind it, fewer where a config excludes cells or a cell "
        "has not run).",
        "",
        "Perturbation sizes:",
        "",
    ]
    for p in config.perturbations:
        lines.append(f"* `{p.kind}`: {KINDS[p.kind]}; sizes {[p.size_label(s) for s in p.sizes]}")
    kinds = [p.kind for p in config.perturbations]
    table = scores(rows)
    env_ids = list(dict.fromkeys(r["env_id"] for r in rows))
    lines += ["", "## Scores", "", "| id | agent | score | cells | " + " | ".join(kinds) + " |"]
    lines.append("|" + "---|" * (4 + len(kinds)))
    for env_id in env_ids:
        for agent in config.agents:
            entry = table.get((env_id, agent.label))
            if entry is None:
                continue
            per_kind = " | ".join(_fmt(entry.get(k, math.nan), 2) for k in kinds)
            count = int(entry["cells"])
            lines.append(
                f"| {env_id} | {agent.label} | {entry['score']:.2f} | {count} | {per_kind} |"
            )
    for env_id in env_ids:
        lines += ["", f"## {env_id}", ""]
        for kind in kinds:
            lines += [
                f"### {kind}",
                "",
                "| size | agent | n | success | final speed error | effort | peak force |",
                "|---|---|---|---|---|---|---|",
            ]
            for r in rows:
                if r["env_id"] != env_id or r["kind"] != kind:
                    continue
                lines.append(
                    f"| {r['size']} | {r['agent']} | {r['episodes']} | {r['success']:.2f} "
                    f"[{_fmt(r['success_low'], 2)}, {_fmt(r['success_high'], 2)}] | "
                    f"{_interval(r, 'final_speed_error')} | {_interval(r, 'control_effort')} | "
                    f"{_interval(r, 'peak_force')} |"
                )
            lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def _csv(rows: Sequence[dict[str, Any]]) -> str:
    if not rows:
        return ""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buffer.getvalue()


def plot_id(config: RobustnessConfig, rows: Sequence[dict[str, Any]], env_id: str, file: Path):
    """Success against perturbation size, a panel per kind, a line per agent (Wilson bars)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = [p.kind for p in config.perturbations]
    columns = min(3, len(kinds))
    lines = math.ceil(len(kinds) / columns)
    fig, axes = plt.subplots(
        lines, columns, figsize=(4.2 * columns, 3.2 * lines), squeeze=False, sharey=True
    )
    for index, p in enumerate(config.perturbations):
        ax = axes[index // columns][index % columns]
        for agent in config.agents:
            mine = [r for r in rows if r["env_id"] == env_id and r["agent"] == agent.label]
            mine = [r for r in mine if r["kind"] == p.kind]
            if not mine:
                continue
            x = np.array([float(r["size"]) for r in mine])
            y = np.array([r["success"] for r in mine])
            err = np.array(
                [
                    [r["success"] - r["success_low"] for r in mine],
                    [r["success_high"] - r["success"] for r in mine],
                ]
            ).clip(min=0.0)  # fmt: skip (rounding: the Wilson bound may be 1 - 1e-16)
            ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=agent.label)
        if p.kind == "steps_per_period":
            ax.set_xscale("log", base=2)
            ax.invert_xaxis()
        elif p.kind != "action_delay":
            positive = [s for s in p.sizes if s > 0]
            ax.set_xscale("symlog", linthresh=min(positive) if positive else 1.0)
        ax.set_title(p.kind)
        ax.set_xlabel("size")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    for index in range(len(kinds), lines * columns):
        axes[index // columns][index % columns].set_visible(False)
    axes[0][0].set_ylabel("success fraction")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=max(1, len(labels)), frameon=False)
    fig.suptitle(f"{env_id}: success under perturbations ({config.name})")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    atomic_savefig(fig, file, dpi=110)
    plt.close(fig)


def write_outputs(
    config: RobustnessConfig, cells: Sequence[CellSpec], out: Path, reps: int = 10_000
) -> list[dict[str, Any]]:
    """Write ``robustness.csv``, ``robustness.md`` and ``<id>.png`` per id into ``out``."""
    rows = grid_rows(config, cells, out, reps=reps)
    atomic_write_text(out / "robustness.csv", _csv(rows))
    atomic_write_text(out / "robustness.md", markdown(config, rows))
    for env_id in dict.fromkeys(r["env_id"] for r in rows):
        plot_id(config, rows, env_id, out / f"{env_id}.png")
    return rows
