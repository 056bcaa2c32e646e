"""The robustness battery's configuration: which agents, ids, perturbation kinds and sizes.

A configuration is a YAML mapping (packaged ones in ``experiments/robustness_configs/``, reachable
by name; see ``smoke.yaml`` and ``standard.yaml`` there for commented examples)::

    name: standard
    envs: all                      # or a list of ids; "all": every registered releq_gym id
    env_kwargs: {}                 # keywords of every environment
    episodes: 10                   # per cell (an agent may set its own)
    seed: 0                        # evaluation seed S: episode k starts from 10000 + 1000 S + k
    success_tolerance: 0.01        # success: final |speed - target| <= this and no divergence
    perturbations:                 # kind -> {sizes: [...], ...}; see KINDS
      observation_noise: {sizes: [0, 0.01], groups: {xi: 1.0, pose: 1.0}}
      action_noise: {sizes: [0, 0.1]}
    agents:
      - name: scripted
        kwargs: {epsilon: 0.1}
      - name: ppo
        runs: experiments/results/standard/runs/ppo   # <runs>/<env id>/seed_*/

Every size of a kind is one cell per (agent, id). A size that leaves the world nominal (0, or
``steps_per_period`` equal to the environment's) is the same experiment for every kind: it runs
once, as the ``nominal`` cell, and appears in every kind's row.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.errors import ConfigError

__all__ = [
    "KINDS",
    "AgentSpec",
    "CellSpec",
    "Perturbation",
    "RobustnessConfig",
    "load_config",
    "parse_config",
]

#: Perturbation kind -> (meaning of a size, its units).
KINDS: dict[str, str] = {
    "observation_noise": (
        "std of the measurement noise, times each group's weight (groups: xi, target, phase, pose; "
        "default xi and pose with weight 1): velocity units / radians or length units"
    ),
    "action_noise": "std of the Gaussian action noise, in action units (1 = max_force)",
    "action_delay": "delay of the actions, in control steps (integer)",
    "disturbance": (
        "magnitude of a constant matched force in a random direction per episode, as a fraction "
        "of max_force"
    ),
    "disturbance_walk": (
        "intensity of a random-walk matched force starting at 0, as a fraction of max_force per "
        "sqrt(time unit)"
    ),
    "disturbance_unmatched": (
        "magnitude of a constant body force along +-I xi_re (the relative equilibrium's direction, "
        "outside the inputs' span; sign random per episode), as a fraction of max_force"
    ),
    "steps_per_period": "control steps per 2 pi time units (the environment's keyword; 64 nominal)",
    "parameters": (
        "relative half-width of the per-episode physical parameters (every physical keyword of "
        "the id, each component drawn in nominal * (1 +- size)); the agents keep the nominal model"
    ),
}

#: The defaults of the observation-noise groups (weight per group).
DEFAULT_NOISE_GROUPS: dict[str, float] = {"xi": 1.0, "pose": 1.0}
_NOMINAL_STEPS_PER_PERIOD = 64
_AGENTS_UNTRAINED = ("zero", "random", "scripted", "mpc")
_AGENTS_TRAINED = ("ppo", "sac", "td3", "a2c", "ddpg")


def _check_keys(where: str, value: Mapping[str, Any], known: Sequence[str]) -> None:
    unknown = sorted(set(value) - set(known))
    if unknown:
        raise ConfigError(f"{where}: unknown keys {unknown}; known: {', '.join(known)}")


def _mapping(where: str, value: Any) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise ConfigError(f"{where} must be a mapping with string keys, got {value!r}")
    return dict(value)


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{where} must be finite, got {value!r}")
    return x


def _count(where: str, value: Any, minimum: int = 1, maximum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where} must be an integer, got {value!r}")
    if value < minimum or (maximum is not None and value > maximum):
        upper = f" and <= {maximum}" if maximum is not None else ""
        raise ConfigError(f"{where} must be >= {minimum}{upper}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Perturbation:
    """One kind of perturbation with its grid of sizes.

    Attributes:
        kind: One of :data:`KINDS`.
        sizes: The grid, in the kind's units (:data:`KINDS`).
        groups: Observation-noise weights per group (only for ``observation_noise``).
    """

    kind: str
    sizes: tuple[float, ...]
    groups: tuple[tuple[str, float], ...] = ()

    def is_nominal(self, size: float) -> bool:
        """Whether ``size`` leaves the world as the model (the shared nominal cell)."""
        if self.kind == "steps_per_period":
            return int(size) == _NOMINAL_STEPS_PER_PERIOD
        return size == 0.0

    def size_label(self, size: float) -> str:
        """The size as written in file names and tables (``0.01``, ``4``)."""
        if self.kind in ("action_delay", "steps_per_period"):
            return str(int(size))
        return f"{size:g}"


def _perturbation(kind: str, value: Any) -> Perturbation:
    where = f"perturbations.{kind}"
    if kind not in KINDS:
        raise ConfigError(
            f"perturbations: unknown perturbation kind {kind!r}; known: {', '.join(KINDS)}"
        )
    spec = _mapping(where, value)
    _check_keys(where, spec, ("sizes", "groups") if kind == "observation_noise" else ("sizes",))
    sizes = spec.get("sizes")
    if not isinstance(sizes, list) or not sizes:
        raise ConfigError(f"{where}.sizes must be a non-empty list of numbers, got {sizes!r}")
    grid: list[float] = []
    for i, item in enumerate(sizes):
        x = _number(f"{where}.sizes[{i}]", item)
        if kind in ("action_delay", "steps_per_period"):
            minimum = 0 if kind == "action_delay" else 1
            if isinstance(item, float) and not item.is_integer():
                raise ConfigError(f"{where}.sizes[{i}] must be an integer, got {item!r}")
            _count(f"{where}.sizes[{i}]", int(x), minimum)
        elif x < 0.0:
            raise ConfigError(f"{where}.sizes[{i}] must be non-negative, got {item!r}")
        grid.append(x)
    if len(set(grid)) != len(grid):
        raise ConfigError(f"{where}.sizes has repeated values: {sizes!r}")
    groups: tuple[tuple[str, float], ...] = ()
    if kind == "observation_noise":
        raw = _mapping(f"{where}.groups", spec.get("groups", DEFAULT_NOISE_GROUPS))
        from releq_gym.wrappers import OBSERVATION_GROUPS

        _check_keys(f"{where}.groups", raw, OBSERVATION_GROUPS)
        weights = {g: _number(f"{where}.groups.{g}", w) for g, w in raw.items()}
        if any(w < 0.0 for w in weights.values()) or not any(weights.values()):
            raise ConfigError(f"{where}.groups: weights must be >= 0, not all 0; got {raw!r}")
        groups = tuple(sorted(weights.items()))
    return Perturbation(kind, tuple(grid), groups)


@dataclass(frozen=True)
class AgentSpec:
    """One agent of the battery.

    Attributes:
        name: Registry name (``scripted``, ``mpc``, ``zero``, ``random``, ``ppo``, ...).
        label: Name in tables (default ``name``).
        kwargs: Agent options (``epsilon`` for scripted, ...).
        episodes: Episodes per cell (default: the configuration's).
        runs: For trained agents: the folder holding ``<env id>/seed_*/`` runs.
        exclude: ``(kind, size)`` pairs of the grid this agent does not run (its score is then
            the mean over the cells it ran; the tables say how many).
    """

    name: str
    label: str
    kwargs: tuple[tuple[str, Any], ...] = ()
    episodes: int | None = None
    runs: str | None = None
    exclude: tuple[tuple[str, float], ...] = ()

    @property
    def trained(self) -> bool:
        return self.name in _AGENTS_TRAINED

    def models(self, env_id: str, root: Path) -> list[Path]:
        """The finished run folders of ``env_id`` (``<runs>/<env id>/seed_*`` holding a
        ``model.zip``, sorted by seed), ``[]`` if none (a run still training has no
        ``model.zip`` and is left out)."""
        if self.runs is None:
            return []
        base = Path(self.runs)
        if not base.is_absolute():
            base = root / base
        folder = base / env_id
        if not folder.is_dir():
            return []
        return sorted(
            (p for p in folder.glob("seed_*") if (p / "model.zip").is_file()),
            key=lambda p: _seed_key(p.name),
        )


def model_name(path: str | os.PathLike[str]) -> str:
    """A trained run's name in fingerprints and tables: ``<env id>/<run folder>``."""
    p = Path(path)
    return f"{p.parent.name}/{p.name}"


def _seed_key(name: str) -> tuple[int, str]:
    tail = name.removeprefix("seed_")
    return (int(tail), name) if tail.isdigit() else (1 << 30, name)


def _agent(i: int, value: Any) -> AgentSpec:
    where = f"agents[{i}]"
    spec = _mapping(where, value)
    _check_keys(where, spec, ("name", "label", "kwargs", "episodes", "runs", "exclude"))
    name = spec.get("name")
    known = (*_AGENTS_UNTRAINED, *_AGENTS_TRAINED)
    if name not in known:
        raise ConfigError(f"{where}.name: unknown agent {name!r}; known: {', '.join(known)}")
    label = spec.get("label", name)
    if not isinstance(label, str) or not label or "/" in label:
        raise ConfigError(f"{where}.label must be a non-empty name without '/', got {label!r}")
    kwargs = _mapping(f"{where}.kwargs", spec.get("kwargs"))
    episodes = spec.get("episodes")
    if episodes is not None:
        episodes = _count(f"{where}.episodes", episodes, 1, 1000)
    runs = spec.get("runs")
    if name in _AGENTS_TRAINED:
        if not isinstance(runs, str) or not runs:
            raise ConfigError(f"{where}.runs: agent {name!r} needs the folder of its trained runs")
    elif runs is not None:
        raise ConfigError(f"{where}.runs: only trained agents take runs, not {name!r}")
    exclude: list[tuple[str, float]] = []
    for kind, sizes in _mapping(f"{where}.exclude", spec.get("exclude")).items():
        if kind not in KINDS:
            raise ConfigError(
                f"{where}.exclude: unknown perturbation kind {kind!r}; known: {', '.join(KINDS)}"
            )
        if not isinstance(sizes, list):
            raise ConfigError(f"{where}.exclude.{kind} must be a list of sizes, got {sizes!r}")
        for j, size in enumerate(sizes):
            exclude.append((kind, _number(f"{where}.exclude.{kind}[{j}]", size)))
    return AgentSpec(
        str(name), label, tuple(sorted(kwargs.items())), episodes, runs, tuple(exclude)
    )


@dataclass(frozen=True)
class CellSpec:
    """One cell: an agent on an id under one perturbation (or the nominal world)."""

    agent: AgentSpec
    env_id: str
    kind: str  # a KINDS key, or "nominal"
    size: float
    groups: tuple[tuple[str, float], ...]
    env_kwargs: tuple[tuple[str, Any], ...]
    episodes: int
    seed: int
    models: tuple[str, ...] = ()
    #: Only for the per-episode ``success`` flag of the cell file (not part of the fingerprint:
    #: the tables recompute success from the episodes with the configuration's tolerance).
    success_tolerance: float = 0.01

    @property
    def size_label(self) -> str:
        if self.kind in ("action_delay", "steps_per_period"):
            return str(int(self.size))
        return f"{self.size:g}"

    def relative_dir(self) -> Path:
        """``cells/<env id>/<agent label>/`` (the cell's file is ``<kind>_<size>.json``)."""
        return Path("cells") / self.env_id / self.agent.label

    def file(self, out: Path) -> Path:
        return out / self.relative_dir() / f"{self.kind}_{self.size_label}.json"

    def fingerprint(self) -> str:
        """A hash of everything that determines the cell's result (resume compares it)."""
        data = {
            "agent": [self.agent.name, self.agent.label, [list(kv) for kv in self.agent.kwargs]],
            "env_id": self.env_id,
            "kind": self.kind,
            "size": self.size,
            "groups": [list(g) for g in self.groups],
            "env_kwargs": [list(kv) for kv in self.env_kwargs],
            "episodes": self.episodes,
            "seed": self.seed,
            # the runs by name (<id>/seed_k), so that a moved checkout keeps its finished cells
            "models": [model_name(m) for m in self.models],
        }
        text = json.dumps(data, sort_keys=True, default=str)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


@dataclass
class RobustnessConfig:
    """A validated battery configuration (see the module docstring for the YAML form)."""

    name: str
    envs: list[str] | None  # None: every registered releq_gym id
    env_kwargs: dict[str, Any]
    episodes: int
    seed: int
    success_tolerance: float
    perturbations: list[Perturbation]
    agents: list[AgentSpec]
    raw: dict[str, Any] = field(default_factory=dict, repr=False)

    def env_ids(self) -> list[str]:
        """The ids of the battery (``envs: all`` resolved against the registry)."""
        registered = registered_ids()
        if self.envs is None:
            return registered
        missing = [e for e in self.envs if e not in registered]
        if missing:
            raise ConfigError(f"envs: unknown ids {missing}; registered: {', '.join(registered)}")
        return list(self.envs)

    def cells(self, root: Path) -> list[CellSpec]:
        """Every cell, nominal ones once per (agent, id), in a stable order."""
        out: list[CellSpec] = []
        kwargs = tuple(sorted(self.env_kwargs.items()))
        for env_id in self.env_ids():
            for agent in self.agents:
                models: tuple[str, ...] = ()
                if agent.trained:
                    models = tuple(str(p) for p in agent.models(env_id, root))
                    if not models:
                        continue  # no trained run of this agent for this id
                episodes = agent.episodes or self.episodes
                seen_nominal = False
                for p in self.perturbations:
                    for size in p.sizes:
                        if (p.kind, size) in agent.exclude:
                            continue
                        nominal = p.is_nominal(size)
                        if nominal and seen_nominal:
                            continue
                        seen_nominal = seen_nominal or nominal
                        out.append(
                            CellSpec(
                                agent=agent,
                                env_id=env_id,
                                kind="nominal" if nominal else p.kind,
                                size=0.0 if nominal else size,
                                groups=p.groups if not nominal else (),
                                env_kwargs=kwargs,
                                episodes=episodes,
                                seed=self.seed,
                                models=models,
                            )
                        )
        return out


def registered_ids() -> list[str]:
    """Every registered releq_gym id (``releq_gym.env_ids()`` when the package provides it)."""
    import releq_gym

    ids = getattr(releq_gym, "env_ids", None)
    if callable(ids):
        return list(ids())
    import gymnasium as gym

    return sorted(
        k
        for k, spec in gym.envs.registry.items()
        if isinstance(spec.entry_point, str) and spec.entry_point.startswith("releq_gym.")
    )


def parse_config(raw: Any, source: str = "config") -> RobustnessConfig:
    """Validate a configuration mapping.

    Raises:
        ConfigError: Naming the offending key, for anything unknown, missing or ill-typed.
    """
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{source}: a robustness configuration must be a mapping, got {raw!r}")
    known = (
        "name", "envs", "env_kwargs", "episodes", "seed", "success_tolerance",
        "perturbations", "agents",
    )  # fmt: skip
    _check_keys(source, raw, known)
    name = raw.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise ConfigError(f"name must be a non-empty string, got {name!r}")
    envs_raw = raw.get("envs", "all")
    envs: list[str] | None
    if envs_raw == "all":
        envs = None
    elif isinstance(envs_raw, list) and envs_raw and all(isinstance(e, str) for e in envs_raw):
        envs = list(envs_raw)
    else:
        raise ConfigError(f"envs must be 'all' or a non-empty list of ids, got {envs_raw!r}")
    env_kwargs = _mapping("env_kwargs", raw.get("env_kwargs"))
    if "steps_per_period" in env_kwargs:
        raise ConfigError(
            "env_kwargs.steps_per_period: the nominal control step is 64 steps per period; vary it "
            "with the steps_per_period perturbation instead"
        )
    episodes = _count("episodes", raw.get("episodes", 10), 1, 1000)
    seed = _count("seed", raw.get("seed", 0), 0)
    tolerance = _number("success_tolerance", raw.get("success_tolerance", 0.01))
    if tolerance <= 0.0:
        raise ConfigError(f"success_tolerance must be positive, got {tolerance!r}")
    perturbations_raw = _mapping("perturbations", raw.get("perturbations"))
    if not perturbations_raw:
        raise ConfigError("perturbations: at least one kind with its sizes is required")
    perturbations = [_perturbation(k, v) for k, v in perturbations_raw.items()]
    agents_raw = raw.get("agents")
    if not isinstance(agents_raw, list) or not agents_raw:
        raise ConfigError(f"agents must be a non-empty list, got {agents_raw!r}")
    agents = [_agent(i, a) for i, a in enumerate(agents_raw)]
    labels = [a.label for a in agents]
    if len(set(labels)) != len(labels):
        raise ConfigError(f"agents: labels must be unique, got {labels}")
    return RobustnessConfig(
        name=name,
        envs=envs,
        env_kwargs=env_kwargs,
        episodes=episodes,
        seed=seed,
        success_tolerance=tolerance,
        perturbations=perturbations,
        agents=agents,
        raw=dict(raw),
    )


def load_config(name_or_path: str | os.PathLike[str]) -> RobustnessConfig:
    """A packaged configuration by name (``smoke``, ``standard``) or a YAML file by path.

    Raises:
        ConfigError: For an unknown name, a missing or invalid file, or an invalid configuration.
    """
    from agents.io import read_yaml
    from experiments.data import resolve_config

    file = resolve_config(name_or_path, kind="robustness_configs")
    raw = read_yaml(file, "robustness configuration")
    return parse_config(raw, str(file))
