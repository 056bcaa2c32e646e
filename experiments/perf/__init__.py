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

from typing import Any

from .command import DEFAULT_MARKDOWN, main, run
from .measure import bench_batched, bench_memory, bench_ppo, bench_single, memory_probe
from .report import machine_info, print_tables, tables, targets, to_markdown
from .settings import (
    BATCH_REFERENCE,
    PPO_REFERENCE,
    SECTIONS,
    SINGLE_REFERENCES,
    TARGETS,
    Settings,
    default_ids,
)

__all__ = [
    "BATCH_REFERENCE",
    "DEFAULT_MARKDOWN",
    "OUR_IDS",
    "PPO_REFERENCE",
    "SECTIONS",
    "SINGLE_REFERENCES",
    "TARGETS",
    "Settings",
    "bench_batched",
    "bench_memory",
    "bench_ppo",
    "bench_single",
    "default_ids",
    "machine_info",
    "main",
    "memory_probe",
    "print_tables",
    "run",
    "tables",
    "targets",
    "to_markdown",
]


def __getattr__(name: str) -> Any:
    if name == "OUR_IDS":  # the ids a default run measures (read from the registry)
        return default_ids()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
