"""The four measurements of the performance benchmark: (a) single environment, (b) batched
environment, (c) SB3 PPO throughput, (d) peak memory in a fresh process. Every figure is a median
over repeats, interleaved round-robin between the environments compared."""

from __future__ import annotations

import contextlib
import gc
import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .settings import BATCH_REFERENCE, BATCH_VARIANTS, PPO_REFERENCE, SINGLE_REFERENCES, Settings

__all__ = ["bench_batched", "bench_memory", "bench_ppo", "bench_single", "memory_probe"]


def _median(values: Sequence[float]) -> float:
    return float(statistics.median(values))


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

    def __init__(self, env_id: str, num_envs: int, seconds: float, variant: str) -> None:
        import gymnasium as gym

        kwargs = BATCH_VARIANTS[variant] if env_id != BATCH_REFERENCE else {}
        self.env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode=None, **kwargs)
        native = self.env.unwrapped
        self.mode = type(native).__name__
        self.threads = getattr(native, "num_threads", 1)
        self.info = getattr(native, "info_mode", "-")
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


def _group(env_id: str) -> str:
    import gymnasium as gym

    env = gym.make(env_id)
    system = getattr(env.unwrapped, "system", None)
    env.close()
    return "-" if system is None else system.group.name


def bench_batched(
    ids: Sequence[str], settings: Settings, tick: Callable[[str], None]
) -> list[dict[str, Any]]:
    """Env-steps/s of every id and variant against CartPoleVectorEnv, interleaved per batch size;
    with each id's flop count per env-step, the achieved GFLOP/s and the fraction of the float64
    peak of the cores used (:mod:`experiments.perf.flops`)."""
    from releq_gym.envs.threads import PARALLEL_MIN_ROWS

    from .flops import flops_per_step, peak_gflops

    flops = {env_id: flops_per_step(env_id) for env_id in ids}
    groups = {env_id: _group(env_id) for env_id in ids}
    peak = peak_gflops(cores=1)
    rows = []
    for num_envs in settings.batch_sizes:
        variants = list(BATCH_VARIANTS) if num_envs in settings.variant_sizes else ["default"]
        # the ids of a variant one after the other (section (e) pairs them within a round)
        names = [f"{env_id}|{variant}" for variant in variants for env_id in ids]
        names.append(f"{BATCH_REFERENCE}|default")
        benches = {}
        for name in names:
            env_id, variant = name.split("|")
            benches[name] = _BatchBench(env_id, num_envs, settings.batch_seconds, variant)

        def measure(name: str, benches: dict[str, _BatchBench] = benches) -> float:
            return benches[name]()

        def ticked(name: str, size: int = num_envs) -> None:
            tick(f"(b) batched {name} N={size}")

        samples = _interleaved(names, settings.repeats, measure, ticked)
        reference = _median(samples[f"{BATCH_REFERENCE}|default"])
        table = [f"{env_id}|{variant}" for env_id in ids for variant in variants]
        for name in [*table, f"{BATCH_REFERENCE}|default"]:  # each id's variants together
            env_id, variant = name.split("|")
            bench = benches[name]
            value = _median(samples[name])
            count = flops.get(env_id, {}).get("flops")
            gflops = None if count is None else value * count / 1e9
            # the threads a step uses (releq_gym.envs.threads.run_step)
            cores_used = bench.threads if num_envs >= bench.threads * PARALLEL_MIN_ROWS else 1
            per_core = peak["per_core_gflops"]
            rows.append(
                {
                    "env_id": env_id,
                    "group": groups.get(env_id, "-"),
                    "variant": variant,
                    "vector_env": bench.mode,
                    "num_envs": num_envs,
                    "threads": bench.threads,
                    "cores_used": cores_used,
                    "info": bench.info,
                    "steps_per_s": value,
                    "us_per_batch_step": 1e6 * num_envs / value,
                    "ratio_cartpole": value / reference,
                    "flops_per_step": count,
                    "gflops": gflops,
                    "peak_fraction": None
                    if gflops is None or per_core is None
                    else gflops / (per_core * cores_used),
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
    """PPO throughput of each candidate against the reference, as paired runs.

    A run takes seconds and the machine's speed drifts over a round of all candidates, so every
    candidate run comes right after a run of the reference (``Pendulum-v1``): a candidate's ratio
    is the median over repeats of its run over the reference run just before it."""
    candidates = [*ids, *(f"{env_id}@dummy" for env_id in ids)]
    _ppo_run(PPO_REFERENCE, Settings.quick())  # warm-up: torch kernels, imports
    references: dict[str, list[float]] = {name: [] for name in candidates}
    samples: dict[str, list[float]] = {name: [] for name in candidates}
    for _ in range(settings.ppo_repeats):
        for name in candidates:
            gc.collect()
            references[name].append(_ppo_run(PPO_REFERENCE, settings))
            tick(f"(c) PPO {PPO_REFERENCE}")
            gc.collect()
            samples[name].append(_ppo_run(name, settings))
            tick(f"(c) PPO {name}")
    every_reference = [value for values in references.values() for value in values]
    rows = [
        {
            "env_id": PPO_REFERENCE,
            "vec_env": "SB3 make_vec_env (DummyVecEnv+Monitor)",
            "steps_per_s": _median(every_reference),
            "ratio_pendulum": 1.0,
            "samples": every_reference,
        }
    ]
    for name in candidates:
        env_id, _, how = name.partition("@")
        vec_env = "SB3 make_vec_env (DummyVecEnv+Monitor)"
        if how != "dummy":
            vec_env = "releq_gym.sb3.make_vec_env"
        pairs = [c / r for c, r in zip(samples[name], references[name], strict=True)]
        rows.append(
            {
                "env_id": env_id,
                "vec_env": vec_env,
                "steps_per_s": _median(samples[name]),
                "ratio_pendulum": _median(pairs),
                "samples": samples[name],
                "reference_samples": references[name],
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
    from releq_gym.envs.threads import PARALLEL_MIN_ROWS, max_threads

    # warm-up: load the compiled kernels of both the one-thread and the threaded step (a batch
    # large enough for the threads), so that what they allocate once is not counted per env
    for warm_n in (2, PARALLEL_MIN_ROWS * max(2, max_threads())):
        warm = gym.make_vec(env_id, num_envs=warm_n, vectorization_mode=None)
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
    root = Path(__file__).resolve().parents[2]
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
