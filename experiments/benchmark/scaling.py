"""The measured speed-up of the benchmark's backends: ``experiments/results/scaling.md``.

``python -m experiments.benchmark.scaling`` runs each config (default: ``smoke`` and the reduced
standard ``scaling``) from scratch as a user would, one fresh ``python -m experiments.benchmark``
command per measurement, on the local backend and on a local Ray instance, with 1 and 2 workers
(``--jobs``), all in one run on one machine. It reports the command's wall time, the speed-up
over the local backend with one worker, the Ray/local ratio at the same number of workers, and
the Ray overhead per cell: ``(ray wall - local wall) / cells`` at one worker, with and without the
measured start and stop of the Ray instance. Every figure is the median of ``--repeats``
measurements, taken round-robin over the setups.
The machine (processor, usable cores, load average before and after) is named in the report.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["main", "measure", "ray_start_stop_seconds", "to_markdown"]

#: (backend, workers) of every measurement, in the order they are run.
SETUPS: tuple[tuple[str, int], ...] = (("local", 1), ("local", 2), ("ray", 1), ("ray", 2))
DEFAULT_MARKDOWN = Path(__file__).resolve().parents[1] / "results" / "scaling.md"


def _run(config: str, backend: str, jobs: int, root: Path) -> dict[str, Any]:
    out = Path(tempfile.mkdtemp(prefix=f"{config}_{backend}{jobs}_", dir=root))
    command = [
        sys.executable, "-m", "experiments.benchmark", "--config", config, "--out", str(out),
        "--jobs", str(jobs), "--backend", backend, "--no-progress",
    ]  # fmt: skip
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _stdout, stderr = process.communicate()
    except BaseException:
        process.send_signal(signal.SIGINT)  # the command stops its Ray instance on Ctrl-C
        process.communicate(timeout=120)
        raise
    wall = time.perf_counter() - start
    cpu = sum(
        float(json.loads(file.read_text()).get("cpu_seconds", 0.0))
        for file in (out / "runs").rglob("evaluation.json")
    )
    if process.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed ({process.returncode}): {stderr[-500:]}")
    sessions = json.loads((out / "sessions.json").read_text())
    return {
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "session_seconds": float(sessions[-1]["seconds"]),
        "cells": int(sessions[-1]["runs_executed"]),
    }


def ray_start_stop_seconds(repeats: int = 2) -> float:
    """Median seconds to start and stop a local Ray instance (as the command does), no tasks."""
    from .backends import ray_session

    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        with ray_session(num_cpus=2):
            pass
        samples.append(time.perf_counter() - start)
    return float(statistics.median(samples))


def measure(configs: Sequence[str], repeats: int = 1, progress: bool = True) -> dict[str, Any]:
    """Every config on every setup of :data:`SETUPS`; the results as a JSON-able dict."""
    from agents.provenance import environment_info

    results: dict[str, Any] = {
        "environment": environment_info(),
        "load_before": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "repeats": repeats,
        "configs": {},
    }
    results["ray_start_stop_seconds"] = ray_start_stop_seconds()
    with tempfile.TemporaryDirectory(prefix="releq_scaling_") as root:
        for config in configs:
            samples: dict[tuple[str, int], list[dict[str, Any]]] = {setup: [] for setup in SETUPS}
            for _ in range(repeats):  # round-robin, so that a change of load hits every setup
                for backend, jobs in SETUPS:
                    run = _run(config, backend, jobs, Path(root))
                    samples[(backend, jobs)].append(run)
                    if progress:
                        print(
                            f"{config} {backend} x{jobs}: {run['wall_seconds']:.1f} s",
                            file=sys.stderr,
                            flush=True,
                        )
            results["configs"][config] = [
                {
                    "backend": backend,
                    "workers": jobs,
                    "cells": runs[0]["cells"],
                    "wall_seconds": statistics.median(r["wall_seconds"] for r in runs),
                    "session_seconds": statistics.median(r["session_seconds"] for r in runs),
                    "cpu_seconds": statistics.median(r["cpu_seconds"] for r in runs),
                    "samples": [r["wall_seconds"] for r in runs],
                }
                for (backend, jobs), runs in samples.items()
            ]
    results["load_after"] = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    return results


def _row(rows: Sequence[dict[str, Any]], backend: str, workers: int) -> dict[str, Any]:
    return next(r for r in rows if r["backend"] == backend and r["workers"] == workers)


def to_markdown(results: dict[str, Any]) -> str:
    """The report (see the module docstring)."""
    info = results["environment"]
    machine = info["machine"]
    start_stop = results["ray_start_stop_seconds"]
    lines = [
        "# Scaling: local process pool against Ray",
        "",
        "Written by `python -m experiments.benchmark.scaling` "
        f"({info['date']}, commit `{info['git_commit']}`"
        + (", uncommitted changes" if info["git_dirty"] else "")
        + ").",
        "",
        f"- Machine: {machine['cpu']}, {machine['cpu_count']} logical CPUs "
        f"({machine['affinity']} usable), {machine['platform']}; load average "
        f"{results['load_before']:.2f} before, {results['load_after']:.2f} after.",
        f"- Versions: {', '.join(f'{k} {v}' for k, v in info['versions'].items())}"
        + (f", ray {_ray_version()}" if _ray_version() else ""),
        "- Each figure: the wall time of one fresh `python -m experiments.benchmark --config C "
        "--out NEW --jobs W --backend B` command (interpreter start, imports, every cell, the "
        f"tables), median of {results['repeats']}; the same cells, computed from scratch.",
        f"- Starting and stopping a local Ray instance alone: {start_stop:.1f} s (median of 2).",
    ]
    usable = machine["affinity"] or machine["cpu_count"] or 1
    load = max(results["load_before"] or 0.0, results["load_after"] or 0.0)
    if load > usable:
        lines.append(
            f"- The machine was shared: load average up to {load:.1f} on {usable} usable CPUs. "
            "The cells obtained the parallelism in the column CPUs busy; speed-ups are bounded "
            "by it, not by the backends, and differences smaller than the spread between "
            "repeats are noise."
        )
    lines.append("")
    for config, rows in results["configs"].items():
        base = _row(rows, "local", 1)["wall_seconds"]
        cells = rows[0]["cells"]
        lines += [
            f"## `{config}` ({cells} cells)",
            "",
            "| backend | workers | wall s | repeats s | in-session s | cell CPU s | CPUs busy | "
            "speed-up vs local x1 | ray / local |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for row in rows:
            local = _row(rows, "local", row["workers"])["wall_seconds"]
            ratio = f"{row['wall_seconds'] / local:.2f}" if row["backend"] == "ray" else "-"
            lines.append(
                f"| {row['backend']} | {row['workers']} | {row['wall_seconds']:.1f} | "
                f"{', '.join(f'{x:.1f}' for x in row['samples'])} | "
                f"{row['session_seconds']:.1f} | {row['cpu_seconds']:.1f} | "
                f"{row['cpu_seconds'] / row['session_seconds']:.2f} | "
                f"{base / row['wall_seconds']:.2f} | {ratio} |"
            )
        overhead = (_row(rows, "ray", 1)["wall_seconds"] - base) / cells
        net = (_row(rows, "ray", 1)["wall_seconds"] - base - start_stop) / cells
        lines += [
            "",
            f"Ray overhead per cell at 1 worker: {overhead:.2f} s of wall time; without the "
            f"instance's start and stop: {net:.2f} s.",
            "",
        ]
    return "\n".join(lines)


def _ray_version() -> str | None:
    try:
        from importlib import metadata

        return metadata.version("ray")
    except Exception:  # noqa: BLE001 - not installed
        return None


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m experiments.benchmark.scaling [--configs smoke scaling] [--repeats N]``."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.benchmark.scaling", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--configs", nargs="+", default=["smoke", "scaling"])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--markdown", type=Path, default=DEFAULT_MARKDOWN)
    parser.add_argument("--json", type=Path, default=None, help="also write the raw results")
    parser.add_argument(
        "--from-json", type=Path, default=None, help="only rewrite the report from saved results"
    )
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    from agents.io import atomic_write_text

    if args.from_json is not None:
        results = json.loads(args.from_json.read_text())
    else:
        results = measure(args.configs, repeats=args.repeats)
    text = to_markdown(results)
    atomic_write_text(args.markdown, text)
    if args.json is not None and args.from_json is None:
        atomic_write_text(args.json, json.dumps(results, indent=1, default=str))
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
