"""``python -m experiments.perf``: run the sections, print the tables, write Markdown and JSON."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.io import atomic_write_text

from .measure import bench_batched, bench_memory, bench_ppo, bench_single, memory_probe
from .report import machine_info, print_tables, targets, to_markdown
from .settings import BATCH_VARIANTS, SECTIONS, SINGLE_REFERENCES, Settings, default_ids

__all__ = ["DEFAULT_MARKDOWN", "main", "run"]

DEFAULT_MARKDOWN = Path(__file__).resolve().parents[1] / "results" / "perf.md"


def run(
    settings: Settings, ids: Sequence[str], quick: bool, sections: Sequence[str], progress: bool
) -> dict[str, Any]:
    import gymnasium  # noqa: F401

    import releq_gym  # noqa: F401 - registers the ids

    missing = [env_id for env_id in ids if env_id not in gymnasium.registry]
    if missing:
        raise ValueError(f"--ids: not registered: {', '.join(missing)}")
    started = time.time()
    results: dict[str, Any] = {
        "machine": machine_info(),
        "started_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime(started)),
        "settings": {
            "quick": quick,
            "sections": list(sections),
            "repeats": settings.repeats,
            "single_steps": settings.single_steps,
            "batch_sizes": list(settings.batch_sizes),
            "batch_seconds": settings.batch_seconds,
            "variant_sizes": list(settings.variant_sizes),
            "ppo_timesteps": settings.ppo_timesteps,
            "ppo_repeats": settings.ppo_repeats,
            "ppo_envs": settings.ppo_envs,
            "ppo_overrides": settings.ppo_overrides,
            "memory_n": settings.memory_n,
            "memory_processes": settings.memory_processes,
            "ids": list(ids),
        },
        "single": [],
        "batched": [],
        "ppo": [],
        "memory": [],
        "breakdown": [],
    }
    n_ids = len(ids)
    total = 0
    if "single" in sections:
        total += settings.repeats * (n_ids + len(SINGLE_REFERENCES))
    if "batched" in sections:
        total += settings.repeats * (n_ids + 1) * len(settings.batch_sizes)
        variants = [n for n in settings.batch_sizes if n in settings.variant_sizes]
        total += settings.repeats * n_ids * (len(BATCH_VARIANTS) - 1) * len(variants)
    if "ppo" in sections:
        total += settings.ppo_repeats * 2 * (2 * n_ids)  # each run paired with a reference run
    if "memory" in sections:
        total += n_ids + 1
    if "breakdown" in sections:
        total += 1
    from agents.progress import progress_bar

    with progress_bar(progress, transient=True) as bar:
        task = bar.add_task("perf", total=total)

        def tick(description: str) -> None:
            bar.update(task, advance=1, description=description)

        if "single" in sections:
            results["single"] = bench_single(ids, settings, tick)
        if "batched" in sections:
            results["batched"] = bench_batched(ids, settings, tick)
        if "breakdown" in sections:
            from .breakdown import breakdown

            results["breakdown"] = breakdown(
                ids, settings.breakdown_n, repeats=max(settings.repeats, 3), calls=30
            )
            tick("breakdown")
        if "ppo" in sections:
            results["ppo"] = bench_ppo(ids, settings, tick)
        if "memory" in sections:
            results["memory"] = bench_memory(ids, settings, tick)
    results["duration_s"] = time.time() - started
    results["targets"] = targets(results, ids)
    return results


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m experiments.perf",
        description="Performance of the releq_gym environments against Gymnasium's own.",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="tiny workloads (tests/CI): checks the pipeline, not the speed",
    )
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        metavar="PATH",
        help="write all results (with every repeat) as JSON, atomically",
    )
    parser.add_argument(
        "--markdown",
        type=Path,
        default=None,
        metavar="PATH",
        help="Markdown tables (default: experiments/results/perf.md, written only by a full "
        "default run; partial or --quick runs write none unless asked)",
    )
    parser.add_argument(
        "--ids",
        nargs="+",
        default=None,
        help="environment ids to measure (default: every releq id)",
    )
    parser.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument("--repeats", type=int, default=None, help="override the number of repeats")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--memory-probe", nargs="+", metavar="N STEPS ENV_ID", help=argparse.SUPPRESS
    )
    args = parser.parse_args(argv)
    ids = list(args.ids) if args.ids is not None else list(default_ids())

    if args.memory_probe:
        num_envs, steps, *env_ids = args.memory_probe
        print(json.dumps([memory_probe(env_id, int(num_envs), int(steps)) for env_id in env_ids]))
        return 0

    settings = Settings.quick() if args.quick else Settings.full()
    if args.repeats is not None:
        settings = Settings(
            **{**settings.__dict__, "repeats": args.repeats, "ppo_repeats": args.repeats}
        )
    progress = not args.no_progress and sys.stderr.isatty()
    try:
        results = run(settings, ids, args.quick, args.sections, progress)
    except ValueError as error:
        parser.error(str(error))
    print_tables(results)
    complete = not args.quick and set(args.sections) == set(SECTIONS) and args.repeats is None
    markdown_path = args.markdown
    if markdown_path is None and complete and args.ids is None:
        markdown_path = DEFAULT_MARKDOWN  # only a full default run replaces the committed table
    if markdown_path is not None:
        atomic_write_text(markdown_path, to_markdown(results) + "\n")
        print(f"Markdown: {markdown_path}")
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(results, indent=2) + "\n")
        print(f"JSON: {args.json}")
    return 0
