"""Trained Stable-Baselines3 models as agents: finding the model, its statistics and its config.

:func:`load_sb3_agent` accepts

* a run directory of :func:`agents.training.train` (``model.zip``, ``vecnormalize.pkl``,
  ``config.yml``), or one of its model files (``model.zip``, ``best_model.zip``,
  ``checkpoints/model_<n>.zip``, each with its matching statistics);
* a run of ``rl_zoo3.train`` (``<env>.zip``, ``<env>/vecnormalize.pkl``, ``<env>/config.yml``,
  ``<env>/args.yml``), its ``best_model.zip`` or ``rl_model_<n>_steps.zip``, or a zoo log folder
  (``logs`` or ``logs/<algo>``: the latest ``<env>_<n>`` run, as ``rl_zoo3.enjoy`` picks it);
* a bare ``.zip``.

Checks, each a :class:`~agents.errors.ConfigError` naming the file:

* the algorithm: from the run's config, else from the model's saved attributes; a model of one
  algorithm is never loaded as another;
* the environment: a model trained on another env id than the evaluation env is refused unless
  ``allow_env_mismatch=True``; the observation shapes must match in any case;
* the statistics: when the run used ``VecNormalize`` -- or when it is unknown whether it did (a
  bare ``.zip``) -- and no statistics file is found, loading is refused unless
  ``allow_unnormalized=True``;
* damaged files (a zip missing members, an unreadable pickle or YAML) are named with a way to
  recover.

:meth:`SB3Agent.describe` says which model and which statistics were used; the evaluation
record carries it (:attr:`agents.evaluation.EvaluationResult.agent_info`).
"""

from __future__ import annotations

import json
import os
import pickle
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from .errors import ConfigError
from .hyperparams import preprocess_hyperparams
from .io import read_yaml
from .registry import SB3_ALGOS
from .zoo import find_zoo_model, read_zoo_yaml

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

__all__ = [
    "ModelFiles",
    "SB3Agent",
    "algo_class",
    "detect_algo",
    "load_normalizer",
    "load_sb3_agent",
    "locate_model",
    "resolve_model_path",
    "sb3_agent",
]


def algo_class(algo: str) -> type[BaseAlgorithm]:
    """The SB3 class of an algorithm name (``ppo`` -> ``PPO``)."""
    if algo not in SB3_ALGOS:
        raise ValueError(f"unknown algorithm {algo!r} (known: {', '.join(SB3_ALGOS)})")
    import stable_baselines3 as sb3

    cls: type[BaseAlgorithm] = getattr(sb3, algo.upper())
    return cls


class SB3Agent:
    """Adapter giving an SB3 model the project's agent interface.

    Observations are normalised with frozen ``VecNormalize`` statistics (``training=False``);
    rewards are never touched, so the evaluation loop reports raw returns.

    Args:
        model: A trained SB3 model.
        normalizer: A ``VecNormalize`` (its ``normalize_obs`` is used, its statistics are not
            updated) or ``None``.
        deterministic: Use the deterministic policy (default, as the zoo evaluates).
        info: What :meth:`describe` reports (model file, statistics file, trained env, ...).
    """

    def __init__(
        self,
        model: Any,
        normalizer: Any = None,
        deterministic: bool = True,
        info: dict[str, Any] | None = None,
    ) -> None:
        self.model = model
        self.normalizer = normalizer
        self.deterministic = deterministic
        self.info = dict(info or {})
        self.info.setdefault("normalization", "vecnormalize" if normalizer is not None else None)
        if normalizer is not None:
            normalizer.training = False
            normalizer.norm_reward = False

    def describe(self) -> dict[str, Any]:
        """The model and statistics used: ``model``, ``algo``, ``normalization`` (the statistics
        file, or ``None`` for raw observations), ``trained_env_id``, ``layout``."""
        return dict(self.info)

    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Start an episode (feed-forward policies keep no state)."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Return the policy's action for ``obs``."""
        if self.normalizer is not None and getattr(self.normalizer, "norm_obs", True):
            obs = self.normalizer.normalize_obs(np.asarray(obs, dtype=np.float32)[None])[0]
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float32)


@dataclass
class ModelFiles:
    """Where a model's pieces are.

    Attributes:
        model: The model ``.zip``.
        normalizer: The expected statistics file (it may not exist).
        config_file: The run's config (ours or the zoo's), if any.
        algo: Algorithm recorded by the run (``None``: unknown).
        env_id: Env id the model was trained on (``None``: unknown).
        env_kwargs: Env keywords of the training run.
        normalize: Whether the run used VecNormalize (``None``: unknown).
        layout: ``"releq"``, ``"zoo"`` or ``"file"``.
    """

    model: Path
    normalizer: Path
    config_file: Path | None = None
    algo: str | None = None
    env_id: str | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    normalize: bool | None = None
    layout: str = "file"


def _our_normalizer(model_path: Path) -> Path:
    stem = model_path.stem
    match = re.fullmatch(r"rl_model_(\d+)_steps", stem)
    if match:  # the zoo's checkpoints
        return model_path.with_name(f"rl_model_vecnormalize_{match.group(1)}_steps.pkl")
    name = stem.replace("model", "vecnormalize") if "model" in stem else f"{stem}_vecnormalize"
    return model_path.with_name(f"{name}.pkl")


def _read_our_config(file: Path) -> dict[str, Any]:
    data = read_yaml(file, "run config")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{file}: expected a mapping (the run's config.yml); restore it or retrain the run"
        )
    return data


def _zoo_files(model: Path, stats: Path) -> ModelFiles:
    config = read_zoo_yaml(stats / "config.yml") if (stats / "config.yml").is_file() else {}
    args = read_zoo_yaml(stats / "args.yml") if (stats / "args.yml").is_file() else {}
    normalize: bool | None = None
    if "normalize" in config:
        try:
            normalize = preprocess_hyperparams({"normalize": config["normalize"]}).normalize
        except ConfigError as error:
            raise ConfigError(f"{stats / 'config.yml'}: {error}") from None
    elif config:
        normalize = False
    env_kwargs = dict(config.get("env_kwargs") or {})
    env_kwargs.update(args.get("env_kwargs") or {})
    normalizer = _our_normalizer(model)
    if not normalizer.is_file():
        normalizer = stats / "vecnormalize.pkl"
    algo = args.get("algo")
    return ModelFiles(
        model=model,
        normalizer=normalizer,
        config_file=stats / "config.yml" if config else None,
        algo=str(algo) if algo is not None else None,
        env_id=str(args["env"]) if args.get("env") else stats.name,
        env_kwargs=env_kwargs,
        normalize=normalize,
        layout="zoo",
    )


def _releq_files(model: Path, config_file: Path) -> ModelFiles:
    config = _read_our_config(config_file)
    normalize = config.get("normalize")
    normalizer = _our_normalizer(model)
    zoo_named = model.with_suffix("") / "vecnormalize.pkl"  # <run>/<env>.zip of our zoo files
    if not normalizer.is_file() and zoo_named.is_file():
        normalizer = zoo_named
    return ModelFiles(
        model=model,
        normalizer=normalizer,
        config_file=config_file,
        algo=config.get("algo"),
        env_id=config.get("env_id"),
        env_kwargs=dict(config.get("env_kwargs") or {}),
        normalize=bool(normalize) if normalize is not None else None,
        layout="releq",
    )


def locate_model(
    path: str | os.PathLike[str], algo: str | None = None, env_id: str | None = None
) -> ModelFiles:
    """Find the model, statistics and config of ``path`` (see the module docstring).

    Raises:
        FileNotFoundError: If nothing loadable is there.
        ConfigError: If a config file next to the model is damaged.
    """
    path = Path(path)
    if path.is_dir():
        if (path / "model.zip").is_file():
            return _releq_files(path / "model.zip", path / "config.yml")
        zoo = find_zoo_model(path, algo, env_id)
        if zoo is not None:
            return _zoo_files(*zoo)
        where = f"{algo or '<algo>'}/{env_id or '<env>'}_<n>/"
        raise FileNotFoundError(
            f"no model.zip in run directory {path} (a releq run), nor an rl_zoo3 run in it "
            f"(<env>.zip with <env>/) or under it ({where})"
        )
    if not path.is_file():
        if path.suffix != ".zip" and path.with_suffix(".zip").is_file():
            path = path.with_suffix(".zip")
        else:
            raise FileNotFoundError(f"model file not found: {path}")
    for config_file in (path.parent / "config.yml", path.parent.parent / "config.yml"):
        run = config_file.parent
        if config_file.is_file() and any(
            (run / name).exists() for name in ("run.json", "model.zip", "checkpoints")
        ):
            return _releq_files(path, config_file)
    zoo_stats = [path.with_suffix(""), path.parent / (env_id or "")]
    zoo_stats += [d for d in path.parent.iterdir() if d.is_dir() and (d / "args.yml").is_file()]
    for stats in zoo_stats:
        if stats.is_dir() and any((stats / f).is_file() for f in ("config.yml", "args.yml")):
            return _zoo_files(path, stats)
    return ModelFiles(model=path, normalizer=_our_normalizer(path))


def resolve_model_path(path: str | os.PathLike[str], env_id: str | None = None) -> Path:
    """A run directory (ours or the zoo's) -> its model file; a file -> itself.

    Raises:
        FileNotFoundError: If nothing loadable is there.
    """
    return locate_model(path, env_id=env_id).model


# Attributes SB3 saves in the zip's ``data`` that tell the algorithms apart.
_SIGNATURES: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("ppo", ("clip_range", "n_epochs"), ()),
    ("a2c", ("n_steps", "gae_lambda"), ("clip_range", "n_epochs")),
    ("sac", ("target_entropy",), ()),
    ("td3", ("policy_delay", "target_policy_noise"), ()),
)


def _zip_data(model_path: Path) -> dict[str, Any]:
    try:
        with zipfile.ZipFile(model_path) as archive:
            names = set(archive.namelist())
            missing = {"data", "policy.pth"} - names
            if missing:
                raise ConfigError(
                    f"{model_path}: not a complete Stable-Baselines3 model (missing "
                    f"{', '.join(sorted(missing))}); use another checkpoint or retrain"
                )
            data = json.loads(archive.read("data"))
    except zipfile.BadZipFile:
        raise ConfigError(
            f"{model_path}: not a zip file (damaged or not a model); use another checkpoint "
            "or retrain"
        ) from None
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ConfigError(
            f"{model_path}: its 'data' member is not valid JSON (damaged model); retrain"
        ) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{model_path}: its 'data' member is not a mapping (damaged model)")
    return data


def detect_algo(model_path: str | os.PathLike[str]) -> str | None:
    """The algorithm of an SB3 model file from its saved attributes (``td3`` also for DDPG), or
    ``None`` if they do not tell."""
    data = _zip_data(Path(model_path))
    for name, present, absent in _SIGNATURES:
        if all(k in data for k in present) and not any(k in data for k in absent):
            return name
    return None


def _compatible(detected: str, algo: str) -> bool:
    return detected == algo or {detected, algo} == {"td3", "ddpg"}


def load_normalizer(file: Path) -> Any:
    """Unpickle VecNormalize statistics; :class:`ConfigError` naming the file if damaged.

    Pickle files can run code when loaded: load statistics only from runs you trust (as with
    any SB3 model).
    """
    try:
        with open(file, "rb") as handle:
            normalizer = pickle.load(handle)  # noqa: S301 - SB3's own format
    except OSError as error:
        raise ConfigError(f"{file}: cannot read the statistics ({error.strerror})") from None
    except Exception as error:  # noqa: BLE001 - any unpickling failure means a damaged file
        raise ConfigError(
            f"{file}: damaged VecNormalize statistics ({type(error).__name__}); restore it from "
            "the run's checkpoints/ or retrain"
        ) from None
    if not (hasattr(normalizer, "normalize_obs") and hasattr(normalizer, "obs_rms")):
        raise ConfigError(f"{file}: does not hold VecNormalize statistics")
    return normalizer


def _env_id_of(env: gym.Env | None) -> str | None:
    spec = getattr(env, "spec", None) if env is not None else None
    return spec.id if spec is not None else None


def load_sb3_agent(
    path: str | os.PathLike[str],
    env: gym.Env | None = None,
    algo: str | None = None,
    deterministic: bool = True,
    *,
    env_id: str | None = None,
    allow_env_mismatch: bool = False,
    allow_unnormalized: bool = False,
) -> SB3Agent:
    """Load a trained model and its normalisation statistics (evaluation mode) as an agent.

    Args:
        path: Run directory or model file (see the module docstring).
        env: The evaluation environment (its id and observation space are checked).
        algo: Expected algorithm; read from the run when omitted.
        deterministic: Use the deterministic policy.
        env_id: The evaluation env id (default: ``env.spec.id``).
        allow_env_mismatch: Accept a model trained on another env id.
        allow_unnormalized: Accept running on raw observations when the statistics are missing.

    Returns:
        The agent; :meth:`SB3Agent.describe` says what was loaded.

    Raises:
        FileNotFoundError: If there is no model at ``path``.
        ConfigError: For the refusals listed in the module docstring.
    """
    target_env = env_id or _env_id_of(env)
    files = locate_model(path, algo=algo, env_id=target_env)
    model_path = files.model
    detected = detect_algo(model_path)
    if algo is not None and files.algo is not None and files.algo != algo:
        raise ConfigError(f"{model_path} was trained with {files.algo}, not {algo}")
    chosen = algo or files.algo or detected
    if chosen is None:
        raise ConfigError(f"cannot tell the algorithm of {model_path}; pass it explicitly")
    if detected is not None and not _compatible(detected, chosen):
        raise ConfigError(
            f"{model_path} holds a {detected} model (by its saved attributes), not {chosen}"
        )
    if (
        target_env is not None
        and files.env_id is not None
        and files.env_id != target_env
        and not allow_env_mismatch
    ):
        raise ConfigError(
            f"{model_path} was trained on {files.env_id}, not {target_env}; evaluate it on "
            f"{files.env_id} or allow the mismatch explicitly (allow_env_mismatch / "
            "--allow-env-mismatch)"
        )
    normalizer = None
    if files.normalizer.is_file():
        normalizer = load_normalizer(files.normalizer)
    elif files.normalize is not False and not allow_unnormalized:
        reason = (
            "the run used VecNormalize"
            if files.normalize
            else "it is unknown whether the model was trained on normalised observations"
        )
        raise ConfigError(
            f"normalisation statistics not found: {files.normalizer} ({reason}); put the "
            "statistics there or allow raw observations explicitly (allow_unnormalized / "
            "--allow-unnormalized)"
        )
    cls = algo_class(chosen)
    try:
        model = cls.load(model_path, device="cpu")
    except (KeyError, ValueError, TypeError, RuntimeError, EOFError, pickle.UnpicklingError) as e:
        raise ConfigError(
            f"{model_path}: cannot load as {chosen} ({type(e).__name__}: {e}); check --agent or "
            "use another checkpoint"
        ) from None
    if env is not None and env.observation_space.shape != model.observation_space.shape:
        raise ConfigError(
            f"{model_path}: model observation shape {model.observation_space.shape} does not "
            f"match the environment's {env.observation_space.shape}"
        )
    if normalizer is not None:
        shape = np.shape(normalizer.obs_rms.mean)
        if env is not None and shape != env.observation_space.shape:
            raise ConfigError(
                f"{files.normalizer}: statistics of shape {shape} do not match the "
                f"environment's observations {env.observation_space.shape}"
            )
    info = {
        "model": str(model_path),
        "algo": chosen,
        "normalization": str(files.normalizer) if normalizer is not None else None,
        "trained_env_id": files.env_id,
        "layout": files.layout,
    }
    return SB3Agent(model, normalizer, deterministic=deterministic, info=info)


def sb3_agent(
    env: gym.Env,
    *,
    algo: str,
    model: str | os.PathLike[str] | None = None,
    deterministic: bool = True,
    allow_env_mismatch: bool = False,
    allow_unnormalized: bool = False,
) -> SB3Agent:
    """The registry's constructor of the SB3 agents (``model`` is required)."""
    if model is None:
        raise ValueError(f"agent {algo!r} needs --model PATH (a run directory or model .zip)")
    return load_sb3_agent(
        model,
        env,
        algo=algo,
        deterministic=deterministic,
        allow_env_mismatch=allow_env_mismatch,
        allow_unnormalized=allow_unnormalized,
    )
