"""Performance benchmark of the releq_gym environments against Gymnasium's own, in one run.

Run ``python -m experiments.perf`` (about 5 minutes on 2 cores) or ``python -m experiments.perf
--quick`` (seconds; checks that everything runs, the figures mean nothing). Every figure is a
median over repeats, and the repeats of the environments being compared are interleaved, so
that the ratios stay meaningful on a shared, noisy machine. Sections:

(a) single environment through ``gym.make`` (all default wrappers), random actions drawn before
    the clock starts, ``reset()`` when an episode ends: steps per second next to ``Pendulum-v1``
    and ``CartPole-v1``. Target: at least 1.5x Pendulum-v1.
(b) batched environment (``gym.make_vec(..., vectorization_mode=None)``, i.e. the id's
    ``vector_entry_point``) at N = 1, 64, 1024, 8192, environment steps per second (N per
    ``step()``), next to ``CartPoleVectorEnv`` at the same N. Target: at least 0.35x at N = 1024.
(c) SB3 PPO training throughput: wall-clock environment steps per second of ``PPO.learn`` with
    default hyperparameters, ``torch.set_num_threads(1)``, the same timesteps, on our ids through
    ``releq_gym.sb3.make_vec_env`` (and through SB3's own ``make_vec_env``, DummyVecEnv over
    Monitor-wrapped single environments) against ``Pendulum-v1`` through SB3's ``make_vec_env``.
    Target: at least 0.95x Pendulum-v1 (the environment is never the bottleneck).
(d) peak memory of the batched environment at N = 8192 (creation, reset and steps), in a fresh
    subprocess after a warm-up at N = 2 (so JIT compilation is not counted): ``tracemalloc`` peak
    and resident-set growth (peak RSS minus RSS before creation), next to ``CartPoleVectorEnv``.

Outputs: a table on stdout, Markdown in ``experiments/results/perf.md`` (``--markdown``), and
JSON with every repeat (``--json PATH``, written atomically).
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

OUR_IDS = ("ReleqPlanarBody-v0", "ReleqSatellite-v0")
SINGLE_REFERENCES = ("Pendulum-v1", "CartPole-v1")
BATCH_REFERENCE = "CartPole-v1"  # CartPoleVectorEnv through its vector_entry_point
PPO_REFERENCE = "Pendulum-v1"
TARGETS = {"single": 1.5, "batched": 0.35, "batched_n": 1024, "ppo": 0.95}
DEFAULT_MARKDOWN = Path(__file__).resolve().parent / "results" / "perf.md"


@dataclass(frozen=True)
class Settings:
    """How much work each section does."""

    repeats: int
    single_steps: int
    batch_sizes: tuple[int, ...]
    batch_seconds: float  # target duration of one batched repeat
    ppo_timesteps: int
    ppo_repeats: int
    ppo_envs: int
    ppo_overrides: dict[str, Any]  # empty = SB3 defaults
    memory_n: int
    memory_steps: int
    memory_processes: str  # "each": one fresh process per id (clean RSS); "one": all in one

    @classmethod
    def full(cls) -> Settings:
        return cls(
            repeats=5,
            single_steps=20_000,
            batch_sizes=(1, 64, 1024, 8192),
            batch_seconds=0.3,
            ppo_timesteps=4096,
            ppo_repeats=3,
            ppo_envs=1,
            ppo_overrides={},
            memory_n=8192,
            memory_steps=50,
            memory_processes="each",
        )

    @classmethod
    def quick(cls) -> Settings:
        return cls(
            repeats=2,
            single_steps=300,
            batch_sizes=(1, 64),
            batch_seconds=0.01,
            ppo_timesteps=64,
            ppo_repeats=1,
            ppo_envs=1,
            # quick mode only checks that the pipeline runs: one tiny rollout and update
            ppo_overrides={"n_steps": 64, "batch_size": 32, "n_epochs": 1},
            memory_n=256,
            memory_steps=5,
            memory_processes="one",
        )


# ---------------------------------------------------------------------------- helpers
def _progress(total: int, enabled: bool) -> Any:
    """A rich progress bar on stderr when available and enabled, else a no-op."""

    class _NoProgress:
        def advance(self, description: str = "") -> None:
            pass

        def __enter__(self) -> _NoProgress:
            return self

        def __exit__(self, *exc: object) -> None:
            pass

    if not enabled:
        return _NoProgress()
    try:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    except ImportError:  # pragma: no cover
        return _NoProgress()

    class _RichProgress:
        def __init__(self) -> None:
            self.progress = Progress(
                TextColumn("{task.description:<48}"),
                BarColumn(),
                TextColumn("{task.completed}/{task.total}"),
                TimeElapsedColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self.task = self.progress.add_task("benchmark", total=total)

        def advance(self, description: str = "") -> None:
            self.progress.update(self.task, advance=1, description=description)

        def __enter__(self) -> _RichProgress:
            self.progress.__enter__()
            return self

        def __exit__(self, *exc: object) -> None:
            self.progress.__exit__(*exc)

    return _RichProgress()


def machine_info() -> dict[str, Any]:
    """CPU, cores, load and the versions the figures depend on."""
    import gymnasium

    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    info: dict[str, Any] = {
        "cpu": cpu,
        "logical_cores": os.cpu_count(),
        "usable_cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "load_average_1min": round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "gymnasium": gymnasium.__version__,
    }
    try:  # the code measured: commit, and whether the working tree had changes
        root = Path(__file__).resolve().parent.parent
        info["git"] = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        info["git"] = None
    for module in ("numba", "stable_baselines3", "torch", "releq_gym"):
        try:
            info[module] = __import__(module).__version__
        except Exception:  # noqa: BLE001 - optional
            info[module] = None
    return info


def _median(values: Sequence[float]) -> float:
    return float(statistics.median(values))


def _registered(env_id: str) -> bool:
    import gymnasium as gym

    try:
        gym.spec(env_id)
    except gym.error.Error:
        return False
    return True


def _interleaved(
    names: Sequence[str], repeats: int, measure: Callable[[str], float], tick: Callable[[str], None]
) -> dict[str, list[float]]:
    """Run measure(name) for each name, ``repeats`` rounds, round-robin."""
    samples: dict[str, list[float]] = {name: [] for name in names}
    for _ in range(repeats):
        for name in names:
            gc.collect()
            samples[name].append(measure(name))
            tick(name)
    return samples


# ---------------------------------------------------------------------------- (a) single
class _SingleBench:
    def __init__(self, env_id: str, steps: int) -> None:
        import gymnasium as gym

        self.env = gym.make(env_id)
        self.env.action_space.seed(0)
        self.actions = [self.env.action_space.sample() for _ in range(steps)]
        self.env.reset(seed=0)
        for action in self.actions[:200]:  # warm-up (JIT, caches)
            _, _, terminated, truncated, _ = self.env.step(action)
            if terminated or truncated:
                self.env.reset()

    def __call__(self) -> float:
        env, actions = self.env, self.actions
        env.reset()
        start = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return len(actions) / (time.perf_counter() - start)


def bench_single(
    ids: Sequence[str], settings: Settings, tick: Callable[[str], None]
) -> list[dict[str, Any]]:
    names = [env_id for env_id in (*ids, *SINGLE_REFERENCES)]
    benches = {name: _SingleBench(name, settings.single_steps) for name in names}
    samples = _interleaved(
        names, settings.repeats, lambda n: benches[n](), lambda n: tick(f"(a) single {n}")
    )
    for bench in benches.values():
        bench.env.close()
    reference = {name: _median(samples[name]) for name in SINGLE_REFERENCES}
    rows = []
    for name in names:
        value = _median(samples[name])
        rows.append(
            {
                "env_id": name,
                "steps_per_s": value,
                "us_per_step": 1e6 / value,
                "ratio_pendulum": value / reference["Pendulum-v1"],
                "ratio_cartpole": value / reference["CartPole-v1"],
                "samples": samples[name],
            }
        )
    return rows


# ---------------------------------------------------------------------------- (b) batched
class _BatchBench:
    POOL = 8  # distinct random action batches, cycled

    def __init__(self, env_id: str, num_envs: int, seconds: float) -> None:
        import gymnasium as gym

        self.env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode=None)
        self.mode = type(self.env.unwrapped).__name__
        self.num_envs = num_envs
        self.env.action_space.seed(0)
        self.actions = [self.env.action_space.sample() for _ in range(self.POOL)]
        self.env.reset(seed=0)
        for action in self.actions * 3:  # warm-up
            self.env.step(action)
        start = time.perf_counter()
        calibration = 0
        while calibration < 5 or time.perf_counter() - start < seconds / 10:
            self.env.step(self.actions[calibration % self.POOL])
            calibration += 1
        per_step = (time.perf_counter() - start) / calibration
        self.steps = int(min(max(seconds / per_step, 5), 200_000))

    def __call__(self) -> float:
        env, actions, pool = self.env, self.actions, self.POOL
        start = time.perf_counter()
        for index in range(self.steps):
            env.step(actions[index % pool])
        return self.steps * self.num_envs / (time.perf_counter() - start)


def bench_batched(
    ids: Sequence[str], settings: Settings, tick: Callable[[str], None]
) -> list[dict[str, Any]]:
    rows = []
    names = [*ids, BATCH_REFERENCE]
    for num_envs in settings.batch_sizes:
        benches = {name: _BatchBench(name, num_envs, settings.batch_seconds) for name in names}
        samples = _interleaved(
            names,
            settings.repeats,
            lambda n, benches=benches: benches[n](),
            lambda n, size=num_envs: tick(f"(b) batched {n} N={size}"),
        )
        reference = _median(samples[BATCH_REFERENCE])
        for name in names:
            value = _median(samples[name])
            rows.append(
                {
                    "env_id": name,
                    "vector_env": benches[name].mode,
                    "num_envs": num_envs,
                    "steps_per_s": value,
                    "us_per_batch_step": 1e6 * num_envs / value,
                    "ratio_cartpole": value / reference,
                    "samples": samples[name],
                }
            )
        for bench in benches.values():
            bench.env.close()
        del benches
        gc.collect()
    return rows


# ---------------------------------------------------------------------------- (c) PPO
def _ppo_env(name: str, settings: Settings) -> Any:
    """'ENV_ID' (releq_gym.sb3; SB3's make_vec_env for the reference) or 'ENV_ID@dummy' (SB3's)."""
    env_id, _, how = name.partition("@")
    if how == "dummy" or name == PPO_REFERENCE:
        from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

        # render_mode=None: SB3 defaults to "rgb_array", which may cost per step
        return sb3_make_vec_env(
            env_id, n_envs=settings.ppo_envs, seed=0, env_kwargs={"render_mode": None}
        )
    from releq_gym.sb3 import make_vec_env

    return make_vec_env(env_id, settings.ppo_envs, seed=0)


def _ppo_run(name: str, settings: Settings) -> float:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = _ppo_env(name, settings)
    model = PPO("MlpPolicy", env, seed=0, device="cpu", verbose=0, **settings.ppo_overrides)
    start = time.perf_counter()
    model.learn(total_timesteps=settings.ppo_timesteps)
    elapsed = time.perf_counter() - start
    steps = model.num_timesteps
    env.close()
    return steps / elapsed


def bench_ppo(
    ids: Sequence[str], settings: Settings, tick: Callable[[str], None]
) -> list[dict[str, Any]]:
    names = [PPO_REFERENCE, *ids, *(f"{env_id}@dummy" for env_id in ids)]
    _ppo_run(PPO_REFERENCE, Settings.quick())  # warm-up: torch kernels, imports
    samples = _interleaved(
        names, settings.ppo_repeats, lambda n: _ppo_run(n, settings), lambda n: tick(f"(c) PPO {n}")
    )
    reference = _median(samples[PPO_REFERENCE])
    rows = []
    for name in names:
        env_id, _, how = name.partition("@")
        vec_env = "SB3 make_vec_env (DummyVecEnv+Monitor)"
        if name != PPO_REFERENCE and how != "dummy":
            vec_env = "releq_gym.sb3.make_vec_env"
        value = _median(samples[name])
        rows.append(
            {
                "env_id": env_id,
                "vec_env": vec_env,
                "steps_per_s": value,
                "ratio_pendulum": value / reference,
                "samples": samples[name],
            }
        )
    return rows


# ---------------------------------------------------------------------------- (d) memory
def _status_kib(field: str) -> int | None:
    with contextlib.suppress(OSError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return None


def memory_probe(env_id: str, num_envs: int, steps: int) -> dict[str, Any]:
    """Memory of creating, resetting and stepping the batched env (run in a fresh process)."""
    import tracemalloc

    import gymnasium as gym

    import releq_gym  # noqa: F401 - registration

    warm = gym.make_vec(env_id, num_envs=2, vectorization_mode=None)
    warm.reset(seed=0)
    for _ in range(3):
        warm.step(warm.action_space.sample())
    warm.close()
    del warm
    gc.collect()
    # reset the peak-RSS counter (Linux: write 5 to clear_refs), then record the baseline
    hwm_reset = False
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")
        hwm_reset = True
    rss_before = _status_kib("VmRSS")
    tracemalloc.start()
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode=None)
    env.action_space.seed(0)
    action = env.action_space.sample()
    env.reset(seed=0)
    for _ in range(steps):
        env.step(action)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_peak = _status_kib("VmHWM") if hwm_reset else None
    rss_after = _status_kib("VmRSS")
    rss_delta = None
    if rss_before is not None:
        top = rss_peak if rss_peak is not None else rss_after
        rss_delta = None if top is None else (top - rss_before) / 1024
    row = {
        "env_id": env_id,
        "vector_env": type(env.unwrapped).__name__,
        "num_envs": num_envs,
        "tracemalloc_peak_mib": peak / 2**20,
        "tracemalloc_retained_mib": current / 2**20,
        "rss_delta_mib": rss_delta,
        "rss_is_peak": rss_peak is not None,
        "bytes_per_env": peak / num_envs,
    }
    env.close()
    del env
    gc.collect()
    return row


def bench_memory(
    ids: Sequence[str], settings: Settings, tick: Callable[[str], None]
) -> list[dict[str, Any]]:
    """Fresh subprocesses: one per id (full mode; the RSS growth is only clean there) or one for
    all ids in turn (quick mode; tracemalloc is per id either way, RSS reuses freed pages)."""
    names = [*ids, BATCH_REFERENCE]
    groups = [[name] for name in names] if settings.memory_processes == "each" else [names]
    root = Path(__file__).resolve().parent.parent
    rows: list[dict[str, Any]] = []
    for group in groups:
        command = [
            sys.executable,
            "-m",
            "experiments.perf",
            "--memory-probe",
            str(settings.memory_n),
            str(settings.memory_steps),
            *group,
        ]
        result = subprocess.run(command, capture_output=True, text=True, cwd=root, check=False)
        if result.returncode != 0:
            error = result.stderr[-2000:]
            rows += [
                {"env_id": name, "num_envs": settings.memory_n, "error": error} for name in group
            ]
        else:
            rows += json.loads(result.stdout.strip().splitlines()[-1])
        for name in group:
            tick(f"(d) memory {name}")
    return rows


# ---------------------------------------------------------------------------- report
def _targets(results: dict[str, Any], ids: Sequence[str]) -> list[dict[str, Any]]:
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
        if row["env_id"] in ids and row["num_envs"] == TARGETS["batched_n"]:
            targets.append(
                {
                    "name": f"(b) {row['env_id']} batched N={row['num_envs']} vs CartPoleVectorEnv",
                    "value": row["ratio_cartpole"],
                    "target": TARGETS["batched"],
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
            "(b) Batched environment (gym.make_vec, vector_entry_point), env steps/s",
            ["env", "vector env", "N", "env steps/s", "us/batch step", "x CartPoleVectorEnv"],
            [
                [
                    r["env_id"],
                    r["vector_env"],
                    str(r["num_envs"]),
                    _fmt(r["steps_per_s"], 0),
                    _fmt(r["us_per_batch_step"], 1),
                    _fmt(r["ratio_cartpole"]),
                ]
                for r in results["batched"]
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
    lines = [
        "# Performance benchmark",
        "",
        f"`{command}`, {results['started_utc']} UTC, {results['duration_s']:.0f} s. Medians over "
        f"{settings['repeats']} interleaved repeats (PPO: {settings['ppo_repeats']}, "
        f"{settings['ppo_timesteps']} timesteps, {settings['ppo_envs']} env).",
        "",
        f"Machine: {machine['cpu']}, {machine['logical_cores']} logical cores "
        f"(load {machine['load_average_1min']} at start), {machine['platform']}; "
        f"Python {machine['python']}, NumPy {machine['numpy']}, numba {machine['numba']}, "
        f"Gymnasium {machine['gymnasium']}, SB3 {machine['stable_baselines3']}, "
        f"torch {machine['torch']}; code at `{machine.get('git')}`.",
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


def write_atomic(path: Path, text: str) -> None:
    """Write text to path through a temporary file in the same folder and os.replace."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def run(
    settings: Settings, ids: Sequence[str], quick: bool, sections: Sequence[str], progress: bool
) -> dict[str, Any]:
    import gymnasium  # noqa: F401

    import releq_gym  # noqa: F401 - registers the ids

    missing = [env_id for env_id in ids if not _registered(env_id)]
    if missing:
        raise SystemExit(f"not registered: {', '.join(missing)}")
    started = time.time()
    results: dict[str, Any] = {
        "machine": machine_info(),
        "started_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime(started)),
        "settings": {
            "quick": quick,
            "repeats": settings.repeats,
            "single_steps": settings.single_steps,
            "batch_sizes": list(settings.batch_sizes),
            "batch_seconds": settings.batch_seconds,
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
    }
    n_ids = len(ids)
    total = 0
    if "single" in sections:
        total += settings.repeats * (n_ids + len(SINGLE_REFERENCES))
    if "batched" in sections:
        total += settings.repeats * (n_ids + 1) * len(settings.batch_sizes)
    if "ppo" in sections:
        total += settings.ppo_repeats * (1 + 2 * n_ids)
    if "memory" in sections:
        total += n_ids + 1
    with _progress(total, progress) as bar:
        tick = bar.advance
        if "single" in sections:
            results["single"] = bench_single(ids, settings, tick)
        if "batched" in sections:
            results["batched"] = bench_batched(ids, settings, tick)
        if "ppo" in sections:
            results["ppo"] = bench_ppo(ids, settings, tick)
        if "memory" in sections:
            results["memory"] = bench_memory(ids, settings, tick)
    results["duration_s"] = time.time() - started
    results["targets"] = _targets(results, ids)
    return results


SECTIONS = ("single", "batched", "ppo", "memory")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m experiments.perf", description=__doc__.split("\n\n")[0]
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
        "--ids", nargs="+", default=list(OUR_IDS), help="environment ids to measure"
    )
    parser.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument("--repeats", type=int, default=None, help="override the number of repeats")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--memory-probe", nargs="+", metavar="N STEPS ENV_ID", help=argparse.SUPPRESS
    )
    args = parser.parse_args(argv)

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
    results = run(settings, args.ids, args.quick, args.sections, progress)
    print_tables(results)
    complete = not args.quick and set(args.sections) == set(SECTIONS) and args.repeats is None
    markdown_path = args.markdown
    if markdown_path is None and complete and list(args.ids) == list(OUR_IDS):
        markdown_path = DEFAULT_MARKDOWN  # only a full default run replaces the committed table
    if markdown_path is not None:
        write_atomic(markdown_path, to_markdown(results) + "\n")
        print(f"Markdown: {markdown_path}")
    if args.json is not None:
        write_atomic(args.json, json.dumps(results, indent=2) + "\n")
        print(f"JSON: {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
