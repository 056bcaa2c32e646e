"""Benchmark configurations: reading, validating and planning the grid of cells.

Config (YAML)::

    name: standard
    description: "one line, shown by --list-configs"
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
        hyperparams: null           # default: the packaged experiments/hyperparams/ppo.yml
        overrides: {}               # replace entries of the file (zoo's --hyperparams k:v)
        eval_freq: 25000            # validation during training (seeds 5000 + k)
        eval_episodes: 3
        checkpoint_freq: 25000

``label`` (default: ``name``) names the row; ``episodes`` overrides the evaluation's per agent.
Every value is checked when the file is read: a bad one raises :class:`agents.errors.ConfigError`
naming the file and the key. A trained agent's hyperparameter entry (file entry plus
``overrides``) goes through the same parser as ``releq train``'s (no code is evaluated).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from agents.errors import ConfigError
from agents.evaluation import SPEED_TOLERANCE
from agents.io import read_yaml
from agents.registry import AGENT_NAMES, SB3_ALGOS, agent_entry
from releq_gym import validation

__all__ = [
    "AgentSpec",
    "BenchmarkConfig",
    "RunSpec",
    "hyperparams_entry",
    "load_config",
    "plan_runs",
]

_TOP_KEYS = {"name", "description", "envs", "env_kwargs", "evaluation", "agents"}
_EVALUATION_KEYS = {"episodes", "seed", "speed_tolerance"}
_AGENT_KEYS = {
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


@dataclass(frozen=True)
class AgentSpec:
    """One agent of the grid.

    Attributes:
        name: Agent name (:data:`agents.registry.AGENT_NAMES`).
        label: Row label (unique).
        kwargs: Constructor keywords (scripted, mpc) or loading keywords (SB3).
        seeds: Training seeds (trained agents only).
        timesteps: Training budget (``None``: the hyperparameter file's).
        hyperparams: Hyperparameter file (``None``: the packaged ``hyperparams/<name>.yml``).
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


def hyperparams_entry(agent: AgentSpec, env_id: str) -> dict[str, Any]:
    """The hyperparameter entry of a trained agent on ``env_id``: the file's (``hyperparams``, or
    the packaged ``hyperparams/<name>.yml``), then ``overrides``."""
    from agents.hyperparams import load_hyperparams
    from experiments.data import hyperparams_file

    file = agent.hyperparams if agent.hyperparams is not None else hyperparams_file(agent.name)
    return {**load_hyperparams(file, env_id), **dict(agent.overrides)}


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

    def describe(self) -> str:
        """``<label> on <env>[ seed <s>]``, for progress lines and failure notes."""
        seed = f" seed {self.seed}" if self.seed is not None else ""
        return f"{self.agent.label} on {self.env_id}{seed}"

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
            content["hyperparams"] = hyperparams_entry(self.agent, self.env_id)
        data = json.dumps(content, sort_keys=True, default=str)
        return hashlib.sha256(data.encode()).hexdigest()[:16]


# ------------------------------------------------------------------------------ validation
def _require(cond: bool, where: str, message: str) -> None:
    if not cond:
        raise ConfigError(f"{where}: {message}")


def _checked(check: Any, where: str, key: str, value: Any, *args: Any) -> Any:
    """``check(key, value, *args)`` of :mod:`releq_gym.validation`, as a ConfigError naming the
    file and the key."""
    try:
        return check(key, value, *args)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"{where}: {error}") from None


def _int(value: Any, where: str, key: str, minimum: int = 0) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)  # 5.0e5 in YAML is a float
    return int(_checked(validation.integer, where, key, value, minimum))


def _check_hyperparams(agent: AgentSpec, env_id: str, where: str) -> None:
    """Parse the agent's entry on ``env_id`` as training would (the safe parser, no code run)."""
    from agents.hyperparams import preprocess_hyperparams

    entry = hyperparams_entry(agent, env_id)
    try:
        preprocess_hyperparams(entry, n_actions=1)
    except ConfigError as error:
        raise ConfigError(
            f"{where}: hyperparameters of {agent.label!r} on {env_id}: {error}"
        ) from None


def load_config(
    path: str | os.PathLike[str], check_envs: bool = True, check_hyperparams: bool = True
) -> BenchmarkConfig:
    """Read and validate a benchmark config.

    Args:
        path: YAML file.
        check_envs: Also check that every environment id is registered.
        check_hyperparams: Also parse every trained agent's hyperparameter entry.

    Returns:
        The configuration.

    Raises:
        ConfigError: Naming the file and key, for a missing file, invalid YAML, unknown keys,
            agents or env ids, and values of the wrong type or range.
    """
    file = Path(path)
    data = read_yaml(file, "config file")
    where = str(file)
    _require(isinstance(data, dict), where, "expected a mapping")
    unknown = set(data) - _TOP_KEYS
    _require(not unknown, where, f"unknown keys {sorted(unknown)}")
    envs = data.get("envs")
    _require(
        isinstance(envs, list) and bool(envs) and all(isinstance(e, str) for e in envs),
        where,
        "'envs' must be a non-empty list of environment ids",
    )
    _require(len(set(envs)) == len(envs), where, f"duplicate environment ids in {envs}")
    if check_envs:
        import gymnasium as gym

        import releq_gym  # noqa: F401 - registers the ids

        for env_id in envs:
            _require(env_id in gym.registry, where, f"unknown environment id {env_id!r}")
    env_kwargs = data.get("env_kwargs") or {}
    _require(isinstance(env_kwargs, dict), where, "'env_kwargs' must be a mapping")
    evaluation = data.get("evaluation") or {}
    _require(isinstance(evaluation, dict), where, "'evaluation' must be a mapping")
    unknown = set(evaluation) - _EVALUATION_KEYS
    _require(not unknown, where, f"unknown evaluation keys {sorted(unknown)}")
    episodes = _int(evaluation.get("episodes", 10), where, "evaluation.episodes", 1)
    seed = _int(evaluation.get("seed", 0), where, "evaluation.seed", 0)
    tolerance = _checked(
        validation.positive,
        where,
        "evaluation.speed_tolerance",
        evaluation.get("speed_tolerance", SPEED_TOLERANCE),
    )
    raw_agents = data.get("agents")
    _require(
        isinstance(raw_agents, list) and bool(raw_agents),
        where,
        "'agents' must be a non-empty list",
    )
    agents = [_agent(raw, where, i) for i, raw in enumerate(raw_agents)]
    labels = [a.label for a in agents]
    _require(len(set(labels)) == len(labels), where, f"duplicate agent labels {labels}")
    if check_hyperparams:
        for agent in agents:
            if agent.trained:
                for env_id in envs:
                    _check_hyperparams(
                        agent, env_id, f"{where}: agents[{labels.index(agent.label)}]"
                    )
    return BenchmarkConfig(
        name=str(data.get("name", file.stem)),
        envs=tuple(envs),
        env_kwargs=dict(env_kwargs),
        episodes=episodes,
        seed=seed,
        speed_tolerance=float(tolerance),
        agents=tuple(agents),
        path=str(file),
    )


def _agent(raw: Any, where: str, i: int) -> AgentSpec:
    at = f"{where}: agents[{i}]"
    if isinstance(raw, str):
        raw = {"name": raw}
    _require(isinstance(raw, dict) and "name" in raw, at, "expected a mapping with 'name'")
    unknown = set(raw) - _AGENT_KEYS
    _require(not unknown, at, f"unknown keys {sorted(unknown)}")
    name = raw["name"]
    _require(name in AGENT_NAMES, at, f"unknown agent {name!r} (known: {', '.join(AGENT_NAMES)})")
    label = raw.get("label", name)
    _require(isinstance(label, str) and bool(label), at, f"'label' must be a string, got {label!r}")
    _require("/" not in label and label not in (".", ".."), at, f"'label' {label!r} names a path")
    kwargs = raw.get("kwargs") or {}
    _require(isinstance(kwargs, dict), at, "'kwargs' must be a mapping")
    options = {option.name for option in agent_entry(name).options}
    unknown = set(kwargs) - options
    _require(
        not unknown,
        at,
        f"unknown kwargs {sorted(unknown)} of agent {name!r} "
        f"(options: {', '.join(sorted(options)) or 'none'})",
    )
    trained = name in SB3_ALGOS
    seeds_raw = raw.get("seeds", [0] if trained else [])
    _require(isinstance(seeds_raw, list), at, "'seeds' must be a list")
    _require(trained or not seeds_raw, at, f"agent {name!r} is not trained: no 'seeds'")
    _require(not trained or bool(seeds_raw), at, "a trained agent needs at least one seed")
    seeds = tuple(_int(s, at, "seeds", 0) for s in seeds_raw)
    _require(len(set(seeds)) == len(seeds), at, f"duplicate seeds {list(seeds)}")
    hyperparams = raw.get("hyperparams")
    _require(
        hyperparams is None or isinstance(hyperparams, str),
        at,
        f"'hyperparams' must be a file name, got {hyperparams!r}",
    )
    if hyperparams is not None and not Path(hyperparams).is_absolute():
        hyperparams = str(Path(where).parent / hyperparams)  # relative to the config file
    overrides = raw.get("overrides") or {}
    _require(isinstance(overrides, dict), at, "'overrides' must be a mapping")
    _require(trained or not overrides, at, f"agent {name!r} is not trained: no 'overrides'")
    timesteps = raw.get("timesteps")
    episodes = raw.get("episodes")
    return AgentSpec(
        name=name,
        label=label,
        kwargs=dict(kwargs),
        seeds=seeds,
        timesteps=None if timesteps is None else _int(timesteps, at, "timesteps", 1),
        hyperparams=hyperparams,
        overrides=dict(overrides),
        episodes=None if episodes is None else _int(episodes, at, "episodes", 1),
        eval_freq=_int(raw.get("eval_freq", 50_000), at, "eval_freq", 0),
        eval_episodes=_int(raw.get("eval_episodes", 3), at, "eval_episodes", 1),
        checkpoint_freq=_int(raw.get("checkpoint_freq", 50_000), at, "checkpoint_freq", 0),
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
