"""Settings of the performance benchmark: the ids compared, the references, the targets and how
much work each section does (full or ``--quick``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = [
    "BATCHED_TARGETS",
    "BATCH_REFERENCE",
    "BATCH_VARIANTS",
    "SE3_RELATIVE_TARGET",
    "SE3_TARGET_FACTOR",
    "PPO_REFERENCE",
    "SECTIONS",
    "SINGLE_REFERENCES",
    "TARGETS",
    "Settings",
    "default_ids",
]

SINGLE_REFERENCES = ("Pendulum-v1", "CartPole-v1")
BATCH_REFERENCE = "CartPole-v1"  # CartPoleVectorEnv through its vector_entry_point
PPO_REFERENCE = "Pendulum-v1"
TARGETS = {"single": 1.5, "ppo": 0.95}
#: An SE(3) id's env-steps/s over each SE(2) and SO(3) id's, same run and case (single and every
#: batched cell): at least this.
SE3_RELATIVE_TARGET = 0.5
#: The batched variants measured: ``default`` (a plain ``envs.step(actions)``: info built only
#: when read, the default threads), ``one_thread`` (``num_threads=1``), ``full_info``
#: (``info="full"``: the batched info built every step).
BATCH_VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "one_thread": {"num_threads": 1},
    "full_info": {"info": "full"},
}
#: Batched targets, x CartPoleVectorEnv at N, per variant (SE(2), SO(3) ids); SE(3) ids: times
#: :data:`SE3_TARGET_FACTOR`.
BATCHED_TARGETS: dict[str, dict[int, float]] = {
    "default": {1024: 1.0, 8192: 0.65},
    "one_thread": {1024: 0.8, 8192: 0.5},
    "full_info": {1024: 0.75, 8192: 0.45},
}
SE3_TARGET_FACTOR = 0.5
SECTIONS = ("single", "batched", "breakdown", "ppo", "memory")


def default_ids() -> tuple[str, ...]:
    """The releq ids measured by default: every registered id (``releq_gym.env_ids()``)."""
    import releq_gym

    return tuple(releq_gym.env_ids())


@dataclass(frozen=True)
class Settings:
    """How much work each section does."""

    repeats: int
    single_steps: int
    batch_sizes: tuple[int, ...]
    batch_seconds: float  # target duration of one batched repeat
    variant_sizes: tuple[int, ...]  # batch sizes at which every BATCH_VARIANTS entry is measured
    ppo_timesteps: int
    ppo_repeats: int
    ppo_envs: int
    ppo_overrides: dict[str, Any]  # empty = SB3 defaults
    memory_n: int
    memory_steps: int
    memory_processes: str  # "each": one fresh process per id (clean RSS); "one": all in one
    breakdown_n: int  # batch size of the time breakdown (experiments.perf.breakdown)

    @classmethod
    def full(cls) -> Settings:
        return cls(
            repeats=5,
            single_steps=20_000,
            # 4096: where a thread's rows (2048) still fit a 2 MiB L2 cache for every id
            batch_sizes=(1, 64, 1024, 4096, 8192),
            batch_seconds=0.3,
            variant_sizes=(1024, 8192),
            ppo_timesteps=4096,
            ppo_repeats=3,  # paired with a reference run each (experiments.perf.measure.bench_ppo)
            ppo_envs=1,
            ppo_overrides={},
            memory_n=8192,
            memory_steps=50,
            memory_processes="each",
            breakdown_n=1024,
        )

    @classmethod
    def quick(cls) -> Settings:
        return cls(
            repeats=2,
            single_steps=300,
            batch_sizes=(1, 64),
            batch_seconds=0.01,
            variant_sizes=(64,),
            ppo_timesteps=64,
            ppo_repeats=1,
            ppo_envs=1,
            # quick mode only checks that the pipeline runs: one tiny rollout and update
            ppo_overrides={"n_steps": 64, "batch_size": 32, "n_epochs": 1},
            memory_n=256,
            memory_steps=5,
            memory_processes="one",
            breakdown_n=64,
        )
