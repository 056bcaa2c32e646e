"""The benchmark runner: a grid of agents x environments x seeds, resumable, with honest tables.

Usage::

    releq benchmark --config experiments/configs/standard.yaml --out results/standard [--jobs 2]
    python -m experiments.benchmark --config ... --out ...

Config (YAML)::

    name: standard
    envs: [ReleqPlanarBody-v0, ReleqSatellite-v0]
    env_kwargs: {}                  # every environment, training and evaluation alike
    evaluation: {episodes: 10, seed: 0, speed_tolerance: 0.01}
    agents:
      - {name: zero}
      - {name: random}
      - {name: scripted, kwargs: {epsilon: 0.1}, episodes: 20}
      - {name: mpc, label: mpc, kwargs: {config: {horizon: 25}}, episodes: 5}
      - name: ppo
        seeds: [0, 1, 2, 3, 4]
        timesteps: 300000           # default: the hyperparameter file's n_timesteps
        hyperparams: null           # default: experiments/hyperparams/ppo.yml
        overrides: {}               # replace entries of the file (zoo's --hyperparams k:v)
        eval_freq: 25000            # validation during training (seeds 5000 + k)
        eval_episodes: 3
        checkpoint_freq: 25000

``label`` (default: ``name``) names the row; ``episodes`` overrides the evaluation's per agent.

Layout of ``--out``: ``runs/<label>/<env>/seed_<s>/`` for trained agents (the training run
directory of :func:`agents.sb3_agents.train`, plus ``evaluation.json``) and
``runs/<label>/<env>/evaluation.json`` for the others. A run whose ``evaluation.json`` exists and
was made with the same specification is skipped, so an interrupted benchmark resumes (a partial
training run resumes from its last checkpoint). ``benchmark.csv``, ``benchmark.md`` and
``episodes.csv`` (every episode's metrics) are rewritten atomically at the end.

Statistics (:mod:`experiments.stats`): for trained agents the unit is the training seed (score =
mean return over that seed's evaluation episodes; task metrics = the seed's median over its
episodes); for agents without training seeds it is the evaluation episode. Return: IQM with a
95% stratified-bootstrap percentile interval; task metrics: median with a 95% bootstrap interval.
All agents are evaluated on the same test seeds ``10_000 + 1_000 * seed + k``.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation import (
    AGENT_NAMES,
    SB3_ALGOS,
    SPEED_TOLERANCE,
    evaluate,
    evaluation_seeds,
    make_agent,
)
from agents.sb3_agents import (
    ConfigError,
    atomic_write_text,
    environment_info,
    make_eval_env,
    read_yaml,
)

from .stats import Interval, iqm_ci, median_ci

__all__ = [
    "AgentSpec",
    "BenchmarkConfig",
    "RunSpec",
    "TABLE_METRICS",
    "aggregate",
    "load_config",
    "main",
    "plan_runs",
    "run_benchmark",
    "execute_run",
]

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


@dataclass(frozen=True)
class AgentSpec:
    """One agent of the grid.

    Attributes:
        name: Agent name (:data:`agents.evaluation.AGENT_NAMES`).
        label: Row label (unique).
        kwargs: Constructor keywords (scripted, mpc) or loading keywords (SB3).
        seeds: Training seeds (trained agents only).
        timesteps: Training budget (``None``: the hyperparameter file's).
        hyperparams: Hyperparameter file (``None``: ``experiments/hyperparams/<name>.yml``).
        overrides: Entries replacing the file's (as the zoo's ``--hyperparams key:value``).
        episodes: Evaluation episodes (``None``: the config's).
        eval_freq: Validation frequency during training.
        eval_episodes: Validation episodes.
        checkpoint_freq: Checkpoint frequency.
    """

    name: str
    label: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    seeds: tuple[int, ...] = ()
    timesteps: int | None = None
    hyperparams: str | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict)
    episodes: int | None = None
    eval_freq: int = 50_000
    eval_episodes: int = 3
    checkpoint_freq: int = 50_000

    @property
    def trained(self) -> bool:
        """Whether the agent is trained (an SB3 algorithm)."""
        return self.name in SB3_ALGOS


@dataclass(frozen=True)
class BenchmarkConfig:
    """A validated benchmark configuration (see the module docstring)."""

    name: str
    envs: tuple[str, ...]
    env_kwargs: Mapping[str, Any]
    episodes: int
    seed: int
    speed_tolerance: float
    agents: tuple[AgentSpec, ...]
    path: str = ""


@dataclass(frozen=True)
class RunSpec:
    """One cell of the grid: an agent, an environment and (for trained agents) a seed."""

    agent: AgentSpec
    env_id: str
    seed: int | None
    env_kwargs: Mapping[str, Any]
    episodes: int
    eval_seed: int
    speed_tolerance: float

    def directory(self, out: Path) -> Path:
        """Where this run's files live under ``out``."""
        base = out / "runs" / self.agent.label / self.env_id
        return base / f"seed_{self.seed}" if self.seed is not None else base

    def fingerprint(self) -> str:
        """Hash of everything that determines the run's result (for trained agents including
        the hyperparameter entry as resolved from the file, so editing the file reruns them)."""
        content: dict[str, Any] = {
            "agent": {k: v for k, v in asdict(self.agent).items() if k != "label"},
            "env_id": self.env_id,
            "seed": self.seed,
            "env_kwargs": self.env_kwargs,
            "episodes": self.episodes,
            "eval_seed": self.eval_seed,
            "speed_tolerance": self.speed_tolerance,
        }
        if self.agent.trained:
            from agents.sb3_agents import load_hyperparams

            content["hyperparams"] = {
                **load_hyperparams(self.agent.name, self.env_id, self.agent.hyperparams),
                **dict(self.agent.overrides),
            }
        data = json.dumps(content, sort_keys=True, default=str)
        return hashlib.sha256(data.encode()).hexdigest()[:16]


# ------------------------------------------------------------------------------------ config
def _require(cond: bool, where: str, message: str) -> None:
    if not cond:
        raise ConfigError(f"{where}: {message}")


def _int(value: Any, where: str, minimum: int = 0) -> int:
    _require(
        isinstance(value, int)
        and not isinstance(value, bool)
        or isinstance(value, float)
        and float(value).is_integer(),
        where,
        f"expected an integer, got {value!r}",
    )
    _require(int(value) >= minimum, where, f"must be >= {minimum}, got {value!r}")
    return int(value)


def load_config(path: str | os.PathLike[str], check_envs: bool = True) -> BenchmarkConfig:
    """Read and validate a benchmark config.

    Args:
        path: YAML file.
        check_envs: Also check that every environment id is registered.

    Returns:
        The configuration.

    Raises:
        ConfigError: For a missing file, invalid YAML, unknown keys, agents or env ids.
    """
    file = Path(path)
    data = read_yaml(file, "config file")
    where = str(file)
    _require(isinstance(data, dict), where, "expected a mapping")
    unknown = set(data) - {"name", "description", "envs", "env_kwargs", "evaluation", "agents"}
    _require(not unknown, where, f"unknown keys {sorted(unknown)}")
    envs = data.get("envs")
    _require(
        isinstance(envs, list) and envs and all(isinstance(e, str) for e in envs),
        where,
        "'envs' must be a non-empty list of environment ids",
    )
    if check_envs:
        import gymnasium as gym

        import releq_gym  # noqa: F401

        for env_id in envs:
            _require(env_id in gym.registry, where, f"unknown environment id {env_id!r}")
    env_kwargs = data.get("env_kwargs") or {}
    _require(isinstance(env_kwargs, dict), where, "'env_kwargs' must be a mapping")
    evaluation = data.get("evaluation") or {}
    _require(isinstance(evaluation, dict), where, "'evaluation' must be a mapping")
    unknown = set(evaluation) - {"episodes", "seed", "speed_tolerance"}
    _require(not unknown, where, f"unknown evaluation keys {sorted(unknown)}")
    episodes = _int(evaluation.get("episodes", 10), f"{where}: evaluation.episodes", 1)
    seed = _int(evaluation.get("seed", 0), f"{where}: evaluation.seed", 0)
    tolerance = float(evaluation.get("speed_tolerance", SPEED_TOLERANCE))
    raw_agents = data.get("agents")
    _require(
        isinstance(raw_agents, list) and raw_agents, where, "'agents' must be a non-empty list"
    )
    agents: list[AgentSpec] = []
    allowed = {
        "name",
        "label",
        "kwargs",
        "seeds",
        "timesteps",
        "hyperparams",
        "overrides",
        "episodes",
        "eval_freq",
        "eval_episodes",
        "checkpoint_freq",
    }
    for i, raw in enumerate(raw_agents):
        at = f"{where}: agents[{i}]"
        if isinstance(raw, str):
            raw = {"name": raw}
        _require(isinstance(raw, dict) and "name" in raw, at, "expected a mapping with 'name'")
        unknown = set(raw) - allowed
        _require(not unknown, at, f"unknown keys {sorted(unknown)}")
        name = raw["name"]
        _require(
            name in AGENT_NAMES, at, f"unknown agent {name!r} (known: {', '.join(AGENT_NAMES)})"
        )
        kwargs = raw.get("kwargs") or {}
        _require(isinstance(kwargs, dict), at, "'kwargs' must be a mapping")
        trained = name in SB3_ALGOS
        seeds_raw = raw.get("seeds", [0] if trained else [])
        _require(isinstance(seeds_raw, list), at, "'seeds' must be a list")
        _require(trained or not seeds_raw, at, f"agent {name!r} is not trained: no 'seeds'")
        _require(not trained or bool(seeds_raw), at, "a trained agent needs at least one seed")
        seeds = tuple(_int(s, f"{at}.seeds", 0) for s in seeds_raw)
        _require(len(set(seeds)) == len(seeds), at, "duplicate seeds")
        timesteps = raw.get("timesteps")
        agents.append(
            AgentSpec(
                name=name,
                label=str(raw.get("label", name)),
                kwargs=dict(kwargs),
                seeds=seeds,
                timesteps=None if timesteps is None else _int(timesteps, f"{at}.timesteps", 1),
                hyperparams=raw.get("hyperparams"),
                overrides=dict(raw.get("overrides") or {}),
                episodes=None
                if raw.get("episodes") is None
                else _int(raw["episodes"], f"{at}.episodes", 1),
                eval_freq=_int(raw.get("eval_freq", 50_000), f"{at}.eval_freq", 0),
                eval_episodes=_int(raw.get("eval_episodes", 3), f"{at}.eval_episodes", 1),
                checkpoint_freq=_int(
                    raw.get("checkpoint_freq", 50_000), f"{at}.checkpoint_freq", 0
                ),
            )
        )
    labels = [a.label for a in agents]
    _require(len(set(labels)) == len(labels), where, f"duplicate agent labels {labels}")
    return BenchmarkConfig(
        name=str(data.get("name", file.stem)),
        envs=tuple(envs),
        env_kwargs=dict(env_kwargs),
        episodes=episodes,
        seed=seed,
        speed_tolerance=tolerance,
        agents=tuple(agents),
        path=str(file),
    )


def plan_runs(config: BenchmarkConfig) -> list[RunSpec]:
    """Every (agent, env, seed) cell of the grid, in the config's order of agents.

    Trained agents run seed by seed over the environments (seed 0 on every env, then seed 1, ...),
    so that a benchmark stopped early still has every environment covered.
    """
    runs: list[RunSpec] = []
    for agent in config.agents:
        cells = (
            [(env_id, seed) for seed in agent.seeds for env_id in config.envs]
            if agent.trained
            else [(env_id, None) for env_id in config.envs]
        )
        for env_id, seed in cells:
            runs.append(
                RunSpec(
                    agent=agent,
                    env_id=env_id,
                    seed=seed,
                    env_kwargs=dict(config.env_kwargs),
                    episodes=agent.episodes or config.episodes,
                    eval_seed=config.seed,
                    speed_tolerance=config.speed_tolerance,
                )
            )
    return runs


# -------------------------------------------------------------------------------------- runs
def run_done(spec: RunSpec, out: Path) -> bool:
    """Whether ``spec``'s evaluation exists with the same fingerprint."""
    file = spec.directory(out) / "evaluation.json"
    if not file.is_file():
        return False
    try:
        return json.loads(file.read_text(encoding="utf-8")).get("fingerprint") == spec.fingerprint()
    except json.JSONDecodeError:
        return False


def execute_run(spec: RunSpec, out: str | os.PathLike[str], threads: int = 1) -> str:
    """Train (if needed, resuming) and evaluate one cell; write its ``evaluation.json``.

    Args:
        spec: The cell.
        out: Benchmark output directory.
        threads: Torch threads.

    Returns:
        The path of ``evaluation.json``.
    """
    out = Path(out)
    directory = spec.directory(out)
    directory.mkdir(parents=True, exist_ok=True)
    train_info: dict[str, Any] = {}
    agent_kwargs = dict(spec.agent.kwargs)
    if spec.agent.trained:
        from agents.sb3_agents import load_hyperparams, train

        assert spec.seed is not None
        hyperparams = {
            **load_hyperparams(spec.agent.name, spec.env_id, spec.agent.hyperparams),
            **dict(spec.agent.overrides),
        }
        result = train(
            spec.agent.name,
            spec.env_id,
            directory,
            timesteps=spec.agent.timesteps,
            seed=spec.seed,
            hyperparams=hyperparams,
            env_kwargs=spec.env_kwargs,
            resume=True,
            eval_freq=spec.agent.eval_freq,
            eval_episodes=spec.agent.eval_episodes,
            checkpoint_freq=spec.agent.checkpoint_freq,
            threads=threads,
        )
        train_info = {"timesteps": result.timesteps, "train_seconds": result.train_seconds}
    env = make_eval_env(spec.env_id, spec.env_kwargs)
    agent = make_agent(
        spec.agent.name,
        env,
        model=str(directory) if spec.agent.trained else None,
        seed=spec.eval_seed,
        **agent_kwargs,
    )
    start = time.perf_counter()
    evaluation = evaluate(
        env,
        agent,
        evaluation_seeds(spec.eval_seed, spec.episodes),
        agent_name=spec.agent.label,
        env_id=spec.env_id,
        speed_tolerance=spec.speed_tolerance,
    )
    env.close()
    record = {
        "fingerprint": spec.fingerprint(),
        "agent": spec.agent.label,
        "algo": spec.agent.name,
        "env_id": spec.env_id,
        "seed": spec.seed,
        "eval_seed": spec.eval_seed,
        "env_kwargs": dict(spec.env_kwargs),
        "eval_seconds": time.perf_counter() - start,
        **train_info,
        "episodes": evaluation.episodes,
    }
    file = directory / "evaluation.json"
    atomic_write_text(file, json.dumps(record, indent=1, default=_json_default))
    return str(file)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


# -------------------------------------------------------------------------------- aggregation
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


def _load_evaluations(config: BenchmarkConfig, out: Path) -> list[dict[str, Any]]:
    records = []
    for spec in plan_runs(config):
        file = spec.directory(out) / "evaluation.json"
        if file.is_file():
            record = json.loads(file.read_text(encoding="utf-8"))
            record["trained"] = spec.agent.trained
            records.append(record)
    return records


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
    """Aggregate the runs in ``out``; write benchmark.csv, benchmark.md and episodes.csv."""
    out = Path(out)
    records = _load_evaluations(config, out)
    rows = aggregate(records, reps=reps)
    sessions_file = out / "sessions.json"
    if wall is None and sessions_file.is_file():
        sessions = json.loads(sessions_file.read_text())
        wall = float(sum(x["seconds"] for x in sessions))
        jobs = sorted({x["jobs"] for x in sessions})
        wall_note = f"{wall / 60:.1f} min over {len(sessions)} session(s) with --jobs {jobs}"
    else:
        wall_note = f"{wall / 60:.1f} min" if wall else ""
    missing = sum(not run_done(spec, out) for spec in plan_runs(config))
    failures_file = out / "failures.json"
    failures = json.loads(failures_file.read_text()) if failures_file.is_file() else []
    atomic_write_text(out / "benchmark.csv", _csv_text(rows))
    atomic_write_text(out / "episodes.csv", _episodes_csv(records))
    atomic_write_text(
        out / "benchmark.md",
        _markdown(rows, config, {"missing": missing, "failures": failures}, wall_note),
    )
    return rows


def run_benchmark(
    config_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    jobs: int = 1,
    threads: int = 1,
    progress: Callable[[str, int, int], None] | None = None,
    reps: int = 50_000,
) -> list[Row]:
    """Run every missing cell of the grid, then write the tables.

    Args:
        config_path: Benchmark config.
        out: Output directory.
        jobs: Runs in parallel (processes).
        threads: Torch threads per run.
        progress: Called as ``progress(message, done, total)``.
        reps: Bootstrap replicates of the table's intervals.

    Returns:
        The table's rows. A run that raises is recorded in ``failures.json`` and in the table's
        notes; the other runs go on.
    """
    config = load_config(config_path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "config.yaml", Path(config_path).read_text(encoding="utf-8"))
    runs = plan_runs(config)
    todo = [spec for spec in runs if not run_done(spec, out)]
    done = len(runs) - len(todo)
    say = progress or (lambda _m, _d, _t: None)
    say(f"{done} of {len(runs)} runs already complete", done, len(runs))
    start = time.perf_counter()
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    failures: list[dict[str, str]] = []

    def failed(spec: RunSpec, error: BaseException) -> None:
        failures.append({"run": _describe(spec), "error": f"{type(error).__name__}: {error}"})
        say(f"FAILED {_describe(spec)}: {error}", done, len(runs))

    if jobs <= 1:
        for spec in todo:
            try:
                execute_run(spec, out, threads)
            except Exception as error:  # noqa: BLE001 - recorded, the grid goes on
                failed(spec, error)
                continue
            done += 1
            say(_describe(spec), done, len(runs))
    else:
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            futures = {pool.submit(execute_run, spec, str(out), threads): spec for spec in todo}
            for future in as_completed(futures):
                try:
                    future.result()
                except Exception as error:  # noqa: BLE001 - recorded, the grid goes on
                    failed(futures[future], error)
                    continue
                done += 1
                say(_describe(futures[future]), done, len(runs))
    atomic_write_text(out / "failures.json", json.dumps(failures, indent=1))
    sessions_file = out / "sessions.json"
    sessions = json.loads(sessions_file.read_text()) if sessions_file.is_file() else []
    sessions.append(
        {
            "started": started,
            "seconds": round(time.perf_counter() - start, 1),
            "runs_executed": len(todo),
            "jobs": jobs,
        }
    )
    atomic_write_text(sessions_file, json.dumps(sessions, indent=1))
    return write_tables(config, out, reps=reps)


def _describe(spec: RunSpec) -> str:
    seed = f" seed {spec.seed}" if spec.seed is not None else ""
    return f"{spec.agent.label} on {spec.env_id}{seed}"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m experiments.benchmark --config FILE --out DIR [--jobs N]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    try:
        run_benchmark(
            args.config,
            args.out,
            jobs=args.jobs,
            progress=lambda m, d, t: print(f"[{d}/{t}] {m}", flush=True),
        )
    except ConfigError as error:
        print(f"benchmark: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
