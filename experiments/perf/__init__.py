"""Performance benchmark of the releq_gym environments against Gymnasium's own, in one run.

Run ``python -m experiments.perf`` (about 5 minutes on 2 cores) or ``python -m experiments.perf
--quick`` (seconds; checks that everything runs, the figures mean nothing). Every figure is a
median over repeats, and the repeats of the environments being compared are interleaved, so
that the ratios stay meaningful on a shared, noisy machine. Sections:

(a) single environment through ``gym.make`` (all default wrappers), random actions drawn before
    the clock starts, ``reset()`` when an episode ends: steps per second next to ``Pendulum-v1``
    and ``CartPole-v1``. Target: at least 1.5x Pendulum-v1.
(b) batched environment (``gym.make_vec(..., vectorization_mode=None)``, i.e. the id's
    ``vector_entry_point``) at N = 1, 64, 1024, 4096, 8192, environment steps per second (N per
    ``step()``), next to ``CartPoleVectorEnv`` at the same N; at N = 1024 and 8192 also on one
    thread (``num_threads=1``) and with the full ``info`` every step (``info="full"``), with the
    flops per env-step and the GFLOP/s against the machine's float64 peak. Targets
    (``settings.BATCHED_TARGETS``): 1.0x / 0.65x at N = 1024 / 8192 by default, 0.8x / 0.5x on
    one thread, 0.75x / 0.45x with the full info; half of those for an SE(3) id.
(b') where a batched step's time goes on one thread (:mod:`experiments.perf.breakdown`).
(c) SB3 PPO training throughput: wall-clock environment steps per second of ``PPO.learn`` with
    default hyperparameters, ``torch.set_num_threads(1)``, the same timesteps, on our ids through
    ``releq_gym.sb3.make_vec_env`` (and through SB3's own ``make_vec_env``, DummyVecEnv over
    Monitor-wrapped single environments) against ``Pendulum-v1`` through SB3's ``make_vec_env``.
    Each candidate run comes right after a run of the reference, and its ratio is the median of
    those pairs (a run takes seconds; the machine's speed drifts over minutes). Target: at least
    0.95x Pendulum-v1 (the environment is never the bottleneck).
(d) peak memory of the batched environment at N = 8192 (creation, reset and steps), in a fresh
    subprocess after a warm-up at N = 2 (so JIT compilation is not counted): ``tracemalloc`` peak
    and resident-set growth (peak RSS minus RSS before creation), next to ``CartPoleVectorEnv``.
(e) an SE(3) id's env-steps/s over each SE(2) and SO(3) id's in the same run and case (the
    single environment and every batched cell). Target: at least 0.5
    (``settings.SE3_RELATIVE_TARGET``).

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
