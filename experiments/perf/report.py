"""The performance benchmark's report: the targets met or not, tables on stdout and in Markdown,
and the machine the figures were measured on (from :func:`agents.provenance.environment_info`)."""

from __future__ import annotations

import os
import statistics
from collections.abc import Sequence
from typing import Any

from .settings import (
    BATCHED_TARGETS,
    SE3_RELATIVE_TARGET,
    SE3_TARGET_FACTOR,
    SECTIONS,
    TARGETS,
)

__all__ = ["machine_info", "print_tables", "se3_relative", "tables", "targets", "to_markdown"]


def machine_info() -> dict[str, Any]:
    """Processor, cores, load and the versions the figures depend on, flat, for the tables."""
    from agents.provenance import environment_info

    info = environment_info()
    machine = info["machine"]
    commit = info["git_commit"]
    return {
        "cpu": machine["cpu"],
        "logical_cores": machine["cpu_count"],
        "usable_cores": machine["affinity"],
        "load_average_1min": round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None,
        "platform": machine["platform"],
        "numba_vectors": machine["numba_vectors"],
        "caches": machine["caches"],
        **{name: version for name, version in info["versions"].items()},
        "git": None if commit is None else commit[:12] + ("-dirty" if info["git_dirty"] else ""),
    }


def _caches(machine: dict[str, Any]) -> str:
    """``"caches a core sees: L1d 48K, L2 1024K, L3 32768K"`` (what fits in them sets some
    ratios), or that a run did not record them."""
    caches = machine.get("caches") or {}
    if not caches:
        return "caches not recorded"
    return "caches a core sees: " + ", ".join(
        f"{name} {size}" for name, size in caches.items() if name != "L1i"
    )


def _paired(samples: Sequence[float], other: Sequence[float]) -> list[float]:
    """The per-round ratios of two ids' samples (rounds measured one id after the other, so that
    a change of the machine's speed between rounds cancels), or none when they do not pair."""
    if not samples or len(samples) != len(other):
        return []
    return [a / b for a, b in zip(samples, other, strict=True)]


def se3_relative(results: dict[str, Any]) -> list[dict[str, Any]]:
    """Each SE(3) id's env-steps/s over each SE(2) and SO(3) id's, in the same run and case: the
    single environment (section (a)) and every batched cell (variant and N, section (b)).

    ``ratio`` is the median over rounds of the ratio within each round (the ids of a case are
    measured one after the other in every round); ``of_medians`` the ratio of the two medians;
    ``low``/``high`` the least and greatest round's ratio."""
    groups = {r["env_id"]: r.get("group", "-") for r in results.get("batched", [])}
    rates: dict[tuple[str, int], dict[str, tuple[float, list[float]]]] = {}
    for r in results.get("single", []):
        rates.setdefault(("single", 1), {})[r["env_id"]] = (r["steps_per_s"], r.get("samples", []))
    for r in results.get("batched", []):
        cell = (str(r.get("variant", "default")), int(r["num_envs"]))
        rates.setdefault(cell, {})[r["env_id"]] = (r["steps_per_s"], r.get("samples", []))
    rows = []
    for (case, num_envs), by_id in rates.items():
        for env_id, (rate, samples) in by_id.items():
            if groups.get(env_id) != "SE(3)":
                continue
            for other, (other_rate, other_samples) in by_id.items():
                if groups.get(other) in ("SE(2)", "SO(3)"):
                    paired = _paired(samples, other_samples)
                    of_medians = rate / other_rate
                    rows.append(
                        {
                            "env_id": env_id,
                            "over": other,
                            "case": case,
                            "num_envs": num_envs,
                            "ratio": statistics.median(paired) if paired else of_medians,
                            "of_medians": of_medians,
                            "low": min(paired) if paired else None,
                            "high": max(paired) if paired else None,
                        }
                    )
    return rows


def targets(results: dict[str, Any], ids: Sequence[str]) -> list[dict[str, Any]]:
    targets = []
    for row in results["single"]:
        if row["env_id"] in ids:
            targets.append(
                {
                    "name": f"(a) {row['env_id']} single vs Pendulum-v1",
                    "value": row["ratio_pendulum"],
                    "target": TARGETS["single"],
                }
            )
    for row in results["batched"]:
        sizes = BATCHED_TARGETS.get(row.get("variant", "default"), {})
        if row["env_id"] in ids and row["num_envs"] in sizes:
            factor = SE3_TARGET_FACTOR if row.get("group") == "SE(3)" else 1.0
            targets.append(
                {
                    "name": f"(b) {row['env_id']} batched N={row['num_envs']} "
                    f"{row.get('variant', 'default')} ({row.get('cores_used', 1)} thread"
                    f"{'s' if row.get('cores_used', 1) > 1 else ''}) vs CartPoleVectorEnv",
                    "value": row["ratio_cartpole"],
                    "target": round(sizes[row["num_envs"]] * factor, 3),
                }
            )
    for row in results["ppo"]:
        if row["env_id"] in ids and row["vec_env"] == "releq_gym.sb3.make_vec_env":
            targets.append(
                {
                    "name": f"(c) {row['env_id']} PPO vs Pendulum-v1",
                    "value": row["ratio_pendulum"],
                    "target": TARGETS["ppo"],
                }
            )
    for row in se3_relative(results):
        if row["env_id"] in ids and row["over"] in ids:
            where = (
                "single"
                if row["case"] == "single"
                else f"batched N={row['num_envs']} {row['case']}"
            )
            targets.append(
                {
                    "name": f"(e) {row['env_id']} {where} over {row['over']}",
                    "value": row["ratio"],
                    "target": SE3_RELATIVE_TARGET,
                }
            )
    for target in targets:
        target["met"] = bool(target["value"] >= target["target"])
    return targets


def _fmt(value: float | None, digits: int = 2) -> str:
    if value is None:
        return "-"
    if abs(value) >= 1e5:
        return f"{value:,.0f}"
    return f"{value:,.{digits}f}"


def tables(results: dict[str, Any]) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, rows) for each section."""
    out = []
    out.append(
        (
            "(a) Single environment through gym.make, random actions",
            ["env", "steps/s", "us/step", "x Pendulum-v1", "x CartPole-v1"],
            [
                [
                    r["env_id"],
                    _fmt(r["steps_per_s"], 0),
                    _fmt(r["us_per_step"], 1),
                    _fmt(r["ratio_pendulum"]),
                    _fmt(r["ratio_cartpole"]),
                ]
                for r in results["single"]
            ],
        )
    )
    out.append(
        (
            "(b) Batched environment (gym.make_vec, vector_entry_point), env steps/s; flops per "
            "env-step counted from the kernels' source, GFLOP/s and % of the float64 peak of "
            "the threads used",
            [
                "env",
                "variant",
                "N",
                "threads",
                "info",
                "env steps/s",
                "us/batch step",
                "x CartPoleVectorEnv",
                "flops/step",
                "GFLOP/s",
                "% peak",
            ],  # fmt: skip
            [
                [
                    r["env_id"],
                    r.get("variant", "default"),
                    str(r["num_envs"]),
                    str(r.get("cores_used", 1)),
                    str(r.get("info", "-")),
                    _fmt(r["steps_per_s"], 0),
                    _fmt(r["us_per_batch_step"], 1),
                    _fmt(r["ratio_cartpole"]),
                    _fmt(r.get("flops_per_step"), 0),
                    _fmt(r.get("gflops"), 1),
                    _fmt(None if r.get("peak_fraction") is None else 100 * r["peak_fraction"], 1),
                ]
                for r in results["batched"]
            ],
        )
    )
    out.append(
        (
            "(b') Where a batched step's time goes (one thread, ns per env-step; step = kernel + "
            "Python, kernel = integrator + evaluation + autoreset + rows; "
            "experiments.perf.breakdown)",
            [
                "env",
                "N",
                "step",
                "kernel",
                "integrator",
                "evaluation",
                "autoreset",
                "rows",
                "Python",
            ],
            [
                [
                    r["env_id"],
                    str(r["num_envs"]),
                    *(
                        _fmt(r[key], 1)
                        for key in (
                            "step_ns",
                            "kernel_ns",
                            "integrator_ns",
                            "evaluation_ns",
                            "autoreset_ns",
                            "rows_ns",
                            "python_ns",
                        )
                    ),  # fmt: skip
                ]
                for r in results.get("breakdown", [])
            ],
        )
    )
    out.append(
        (
            "(e) SE(3) against SE(2) and SO(3): an SE(3) id's env-steps/s over each other id's, "
            "same run and case (single: section (a); batched: section (b)); ratio: the median "
            "over rounds of the ratio within a round (the ids measured one after the other), "
            "with the least and greatest round's and the ratio of the medians",
            ["env", "over", "case", "N", "ratio", "least", "greatest", "of medians"],
            [
                [
                    r["env_id"],
                    r["over"],
                    r["case"],
                    str(r["num_envs"]),
                    _fmt(r["ratio"]),
                    _fmt(r["low"]),
                    _fmt(r["high"]),
                    _fmt(r["of_medians"]),
                ]  # fmt: skip
                for r in se3_relative(results)
            ],
        )
    )
    out.append(
        (
            "(c) SB3 PPO training throughput (default hyperparameters, 1 torch thread)",
            ["env", "vec env", "env steps/s", "x Pendulum-v1"],
            [
                [r["env_id"], r["vec_env"], _fmt(r["steps_per_s"], 0), _fmt(r["ratio_pendulum"])]
                for r in results["ppo"]
            ],
        )
    )
    memory_rows = []
    for r in results["memory"]:
        if "error" in r:
            memory_rows.append([r["env_id"], "-", str(r["num_envs"]), "error", "-", "-"])
        else:
            memory_rows.append(
                [
                    r["env_id"],
                    r["vector_env"],
                    str(r["num_envs"]),
                    _fmt(r["tracemalloc_peak_mib"]),
                    _fmt(r["rss_delta_mib"]) + ("" if r["rss_is_peak"] else " (final)"),
                    _fmt(r["bytes_per_env"], 0),
                ]
            )
    out.append(
        (
            "(d) Peak memory of the batched environment (fresh process, after JIT warm-up)",
            ["env", "vector env", "N", "tracemalloc peak MiB", "RSS growth MiB", "bytes/env"],
            memory_rows,
        )
    )
    out.append(
        (
            "Targets",
            ["target", "measured", "required", "met"],
            [
                [t["name"], _fmt(t["value"]), f">= {t['target']}", "yes" if t["met"] else "NO"]
                for t in results["targets"]
            ],
        )
    )
    return out


def to_markdown(results: dict[str, Any]) -> str:
    machine = results["machine"]
    settings = results["settings"]
    command = "python -m experiments.perf" + (" --quick" if settings["quick"] else "")
    sections = settings.get("sections")
    if sections is not None and list(sections) != list(SECTIONS):
        command += " --sections " + " ".join(sections)
    lines = [
        "# Performance benchmark",
        "",
        f"`{command}`, {results['started_utc']} UTC, {results['duration_s']:.0f} s. Medians over "
        f"{settings['repeats']} interleaved repeats (PPO: {settings['ppo_repeats']} runs, each after a "
        f"reference run, "
        f"{settings['ppo_timesteps']} timesteps, {settings['ppo_envs']} env).",
        "",
        f"Machine: {machine['cpu']}, {machine['logical_cores']} logical cores "
        f"({_caches(machine)}; load {machine['load_average_1min']} at start), "
        f"{machine['platform']}; "
        f"Python {machine['python']}, NumPy {machine['numpy']}, numba {machine.get('numba')} "
        f"(vectors: {machine.get('numba_vectors', 'not recorded')}), "
        f"Gymnasium {machine['gymnasium']}, SB3 {machine.get('stable_baselines3')}, "
        f"torch {machine.get('torch')}; code at `{machine.get('git')}`.",
        "",
    ]
    for title, header, rows in tables(results):
        if not rows:
            continue
        lines += [f"## {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        lines.append("")
    return "\n".join(lines)


def print_tables(results: dict[str, Any]) -> None:
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:  # pragma: no cover
        print(to_markdown(results))
        return
    console = Console(width=160)
    machine = results["machine"]
    console.print(
        "Machine: " + ", ".join(f"{key}={value}" for key, value in machine.items()), highlight=False
    )
    for title, header, rows in tables(results):
        if not rows:
            continue
        table = Table(title=title, title_justify="left")
        for index, column in enumerate(header):
            table.add_column(column, justify="left" if index == 0 else "right")
        for row in rows:
            table.add_row(*row)
        console.print(table)
