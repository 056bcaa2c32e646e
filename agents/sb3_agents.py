"""Stable-Baselines3 training, checkpoints and loading, in rl-baselines3-zoo conventions.

Hyperparameters
---------------
``experiments/hyperparams/<algo>.yml`` holds one entry per environment id, in the zoo's format::

    ReleqSatellite-v0:
      n_timesteps: !!float 2e5
      policy: MlpPolicy
      n_envs: 8
      normalize: "dict(norm_obs=True, norm_reward=True)"   # or true / false
      env_kwargs: {}                                       # passed to the environment
      policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
      learning_rate: lin_3e-4                              # zoo's linear schedule
      gamma: 0.999
      ...                                                  # any other algorithm keyword

As in the zoo, ``policy_kwargs`` and ``normalize`` may be Python expressions in strings (evaluated
with ``nn``/``th`` = ``torch.nn``/``torch`` and ``dict`` only), ``lin_<x>`` gives a linear
schedule, ``noise_type``/``noise_std`` build the action noise of the off-policy algorithms and the
VecNormalize discount is the algorithm's ``gamma``.

Run directory (``releq train --out DIR``)
-----------------------------------------
* ``config.yml`` -- the exact configuration: algorithm, env id, seed, timesteps, the hyperparameters
  as read and as used, env kwargs, evaluation settings, package versions, git commit, command.
* ``model.zip`` and ``vecnormalize.pkl`` -- the final model and normalisation statistics.
* ``best_model.zip`` / ``best_vecnormalize.pkl`` -- best mean validation return (zoo convention).
* ``evaluations.npz`` -- periodic validation: ``timesteps``, ``results`` (returns, one row per
  evaluation), ``ep_lengths``, ``final_speed_errors``.
* ``checkpoints/`` -- ``checkpoint.json`` names the last complete checkpoint (model, VecNormalize
  statistics, replay buffer for off-policy algorithms). Every file is written to a temporary name
  and moved into place with :func:`os.replace`; ``checkpoint.json`` is replaced last, so it never
  names a partial file.
* ``tb/`` -- TensorBoard logs; ``run.json`` -- status (``complete``), timesteps and wall time.

Resuming (``--resume``) loads the last checkpoint and trains the remaining timesteps. It is
**not** bitwise identical to an uninterrupted run: the environments are re-created (their episodes
restart from the training seeds), the torch and numpy generator states are not restored, and a
partial PPO rollout after the checkpoint is collected again.

Evaluation seeds, and the adapter :class:`SB3Agent` used by :mod:`agents.evaluation`, report raw
returns: the adapter normalises observations with frozen statistics and never normalises rewards.
"""

from __future__ import annotations

import io
import json
import math
import os
import pickle
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from .errors import ConfigError
from .evaluation import (
    SB3_ALGOS,
    check_training_seed,
    evaluate,
    validation_seeds,
)
from .io import atomic_write_bytes, atomic_write_text, read_yaml
from .provenance import environment_info

__all__ = [
    "ConfigError",
    "LinearSchedule",
    "SB3Agent",
    "TrainResult",
    "algo_class",
    "atomic_write_bytes",
    "atomic_write_text",
    "environment_info",
    "hyperparams_dir",
    "load_hyperparams",
    "load_sb3_agent",
    "make_train_env",
    "preprocess_hyperparams",
    "train",
]


def _save_model(model: Any, path: Path) -> None:
    buffer = io.BytesIO()
    model.save(buffer)
    atomic_write_bytes(path, buffer.getvalue())


def _save_pickle(obj: Any, path: Path) -> None:
    atomic_write_bytes(path, pickle.dumps(obj))


def _save_replay_buffer(model: Any, path: Path) -> None:
    buffer = io.BytesIO()
    model.save_replay_buffer(buffer)
    atomic_write_bytes(path, buffer.getvalue())


# ----------------------------------------------------------------------------- hyperparams
def hyperparams_dir() -> Path:
    """The directory ``experiments/hyperparams`` of the installed (or editable) package."""
    import importlib.util

    spec = importlib.util.find_spec("experiments")
    if spec is None or not spec.submodule_search_locations:
        raise ConfigError("the 'experiments' package is not importable; install releq_gym")
    return Path(list(spec.submodule_search_locations)[0]) / "hyperparams"


def load_hyperparams(
    algo: str, env_id: str, path: str | os.PathLike[str] | None = None
) -> dict[str, Any]:
    """Read the hyperparameters of ``env_id`` from a zoo-format YAML file.

    Args:
        algo: Algorithm name (``ppo``, ``sac``, ...); selects ``<algo>.yml``.
        env_id: Environment id, the key in the file.
        path: A specific file instead of ``experiments/hyperparams/<algo>.yml``.

    Returns:
        The entry, unprocessed (strings kept), as a plain dict.

    Raises:
        ConfigError: If the file is missing or malformed or has no entry for ``env_id``.
    """
    file = Path(path) if path is not None else hyperparams_dir() / f"{algo}.yml"
    data = read_yaml(file, "hyperparameter file")
    if not isinstance(data, dict):
        raise ConfigError(f"{file}: expected a mapping of env ids to hyperparameters")
    if env_id not in data:
        known = ", ".join(sorted(map(str, data))) or "none"
        raise ConfigError(f"{file}: no hyperparameters for {env_id!r} (has: {known})")
    entry = data[env_id]
    if not isinstance(entry, dict):
        raise ConfigError(f"{file}: entry {env_id!r} must be a mapping")
    return dict(entry)


class LinearSchedule:
    """The zoo's ``lin_<x>`` schedule: ``progress_remaining * initial_value`` (picklable).

    Args:
        initial_value: Value at the start of training.
    """

    def __init__(self, initial_value: float) -> None:
        self.initial_value = float(initial_value)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial_value

    def __repr__(self) -> str:
        return f"lin_{self.initial_value:g}"


def _eval_expression(text: str, what: str) -> Any:
    import torch
    from torch import nn

    try:
        return eval(
            text, {"__builtins__": {}}, {"dict": dict, "nn": nn, "th": torch, "torch": torch}
        )  # noqa: S307
    except Exception as error:  # noqa: BLE001 - reported as a config error
        raise ConfigError(f"cannot evaluate {what} {text!r}: {error}") from error


_UNSUPPORTED = ("frame_stack", "env_wrapper", "vec_env_wrapper", "callback", "eval_env_wrapper")


@dataclass
class ProcessedHyperparams:
    """Zoo hyperparameters split into their roles.

    Attributes:
        n_timesteps: Default training budget.
        policy: Policy name.
        n_envs: Number of training environments.
        normalize: Whether to wrap in ``VecNormalize``.
        normalize_kwargs: ``VecNormalize`` keywords.
        env_kwargs: Environment keywords.
        algo_kwargs: Keywords of the algorithm's constructor.
    """

    n_timesteps: int
    policy: str
    n_envs: int
    normalize: bool
    normalize_kwargs: dict[str, Any]
    env_kwargs: dict[str, Any]
    algo_kwargs: dict[str, Any]


def preprocess_hyperparams(
    raw: Mapping[str, Any], n_actions: int | None = None
) -> ProcessedHyperparams:
    """Turn a zoo entry into constructor arguments (as the zoo's ``_preprocess_hyperparams``).

    Args:
        raw: The entry from :func:`load_hyperparams`.
        n_actions: Action dimension, needed for ``noise_type``.

    Returns:
        The processed hyperparameters.

    Raises:
        ConfigError: For unsupported keys or values that do not parse.
    """
    params = dict(raw)
    for key in _UNSUPPORTED:
        if key in params:
            raise ConfigError(f"hyperparameter {key!r} is not supported by releq train")
    try:
        n_timesteps = int(float(params.pop("n_timesteps", 100_000)))
        n_envs = int(params.pop("n_envs", 1))
    except (TypeError, ValueError) as error:
        raise ConfigError(f"n_timesteps/n_envs must be numbers: {error}") from error
    if n_envs < 1 or n_timesteps < 1:
        raise ConfigError("n_envs and n_timesteps must be positive")
    policy = str(params.pop("policy", "MlpPolicy"))
    normalize = params.pop("normalize", False)
    normalize_kwargs: dict[str, Any] = {}
    if isinstance(normalize, str):
        value = _eval_expression(normalize, "normalize")
        if not isinstance(value, dict):
            raise ConfigError(f"normalize must be a bool or a dict expression, got {normalize!r}")
        normalize_kwargs = value
        normalize = True
    elif isinstance(normalize, dict):
        normalize_kwargs = dict(normalize)
        normalize = True
    elif not isinstance(normalize, bool):
        raise ConfigError(f"normalize must be a bool or a dict, got {normalize!r}")
    if normalize and "gamma" in params and "gamma" not in normalize_kwargs:
        normalize_kwargs["gamma"] = float(params["gamma"])
    env_kwargs = params.pop("env_kwargs", None) or {}
    if isinstance(env_kwargs, str):
        env_kwargs = _eval_expression(env_kwargs, "env_kwargs")
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"env_kwargs must be a mapping, got {env_kwargs!r}")
    if isinstance(params.get("policy_kwargs"), str):
        params["policy_kwargs"] = _eval_expression(params["policy_kwargs"], "policy_kwargs")
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        value = params.get(key)
        if isinstance(value, str):
            if not value.startswith("lin_"):
                raise ConfigError(f"{key}: expected a number or 'lin_<x>', got {value!r}")
            try:
                params[key] = LinearSchedule(float(value[4:]))
            except ValueError as error:
                raise ConfigError(f"{key}: cannot parse {value!r}") from error
    if isinstance(params.get("train_freq"), list):
        params["train_freq"] = tuple(params["train_freq"])
    noise_type = params.pop("noise_type", None)
    noise_std = float(params.pop("noise_std", 0.1))
    if noise_type is not None:
        from stable_baselines3.common.noise import (
            NormalActionNoise,
            OrnsteinUhlenbeckActionNoise,
        )

        if n_actions is None:
            raise ConfigError("noise_type needs the action dimension")
        mean, sigma = np.zeros(n_actions), noise_std * np.ones(n_actions)
        if noise_type == "normal":
            params["action_noise"] = NormalActionNoise(mean, sigma)
        elif noise_type == "ornstein-uhlenbeck":
            params["action_noise"] = OrnsteinUhlenbeckActionNoise(mean, sigma)
        else:
            raise ConfigError(f"unknown noise_type {noise_type!r}")
    return ProcessedHyperparams(
        n_timesteps=n_timesteps,
        policy=policy,
        n_envs=n_envs,
        normalize=bool(normalize),
        normalize_kwargs=normalize_kwargs,
        env_kwargs=dict(env_kwargs),
        algo_kwargs=params,
    )


def algo_class(algo: str) -> type:
    """The SB3 class of an algorithm name (``ppo`` -> ``PPO``)."""
    import stable_baselines3 as sb3

    if algo not in SB3_ALGOS:
        raise ValueError(f"unknown algorithm {algo!r} (known: {', '.join(SB3_ALGOS)})")
    return getattr(sb3, algo.upper())


# ----------------------------------------------------------------------------- environments
def make_train_env(env_id: str, n_envs: int, seed: int, env_kwargs: Mapping[str, Any]) -> Any:
    """The training VecEnv: :func:`releq_gym.sb3.make_vec_env` (the native batched env for releq
    ids, Gymnasium's ``SyncVectorEnv`` otherwise), with Monitor-style episode statistics.

    Sub-environment ``rank`` is seeded ``seed + rank``. Only the keys SB3 needs are kept in the
    per-environment infos (``info_keys=()``): training never reads the task's info.

    Args:
        env_id: Environment id.
        n_envs: Number of environments.
        seed: Training seed.
        env_kwargs: Environment keywords.

    Returns:
        A ``VecEnv``.
    """
    import releq_gym  # noqa: F401 - registers the ids
    from releq_gym.sb3 import make_vec_env

    return make_vec_env(env_id, n_envs, seed, info_keys=(), **dict(env_kwargs))


def make_eval_env(env_id: str, env_kwargs: Mapping[str, Any]) -> gym.Env:
    """A single evaluation environment (``gym.make``), raw rewards."""
    import releq_gym  # noqa: F401

    return gym.make(env_id, **dict(env_kwargs))


# ---------------------------------------------------------------------------------- adapter
class SB3Agent:
    """Adapter giving an SB3 model the project's agent interface.

    Observations are normalised with frozen ``VecNormalize`` statistics (``training=False``);
    rewards are never touched, so the evaluation loop reports raw returns.

    Args:
        model: A trained SB3 model.
        normalizer: A ``VecNormalize`` (its ``normalize_obs`` is used, its statistics are not
            updated) or ``None``.
        deterministic: Use the deterministic policy (default, as the zoo evaluates).
    """

    def __init__(self, model: Any, normalizer: Any = None, deterministic: bool = True) -> None:
        self.model = model
        self.normalizer = normalizer
        self.deterministic = deterministic
        if normalizer is not None:
            normalizer.training = False
            normalizer.norm_reward = False

    def reset(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Start an episode (feed-forward policies keep no state)."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Return the policy's action for ``obs``."""
        if self.normalizer is not None and getattr(self.normalizer, "norm_obs", True):
            obs = self.normalizer.normalize_obs(np.asarray(obs, dtype=np.float32)[None])[0]
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float32)


def _normalizer_path(model_path: Path) -> Path:
    stem = model_path.stem
    name = stem.replace("model", "vecnormalize") if "model" in stem else f"{stem}_vecnormalize"
    return model_path.with_name(f"{name}.pkl")


def resolve_model_path(path: str | os.PathLike[str]) -> Path:
    """A run directory -> its ``model.zip``; a file -> itself (``.zip`` appended if needed).

    Raises:
        FileNotFoundError: If nothing loadable is there.
    """
    path = Path(path)
    if path.is_dir():
        candidate = path / "model.zip"
        if not candidate.is_file():
            raise FileNotFoundError(f"no model.zip in run directory {path}")
        return candidate
    if path.is_file():
        return path
    if path.with_suffix(".zip").is_file() and path.suffix != ".zip":
        return path.with_suffix(".zip")
    raise FileNotFoundError(f"model file not found: {path}")


def load_sb3_agent(
    path: str | os.PathLike[str],
    env: gym.Env | None = None,
    algo: str | None = None,
    deterministic: bool = True,
) -> SB3Agent:
    """Load a trained model and its normalisation statistics (evaluation mode) as an agent.

    Args:
        path: Run directory or model file. Statistics are read from the matching
            ``*vecnormalize*.pkl`` next to it (``model.zip`` -> ``vecnormalize.pkl``).
        env: The evaluation environment (its observation space is checked).
        algo: Expected algorithm; read from ``config.yml`` next to the model when omitted.
        deterministic: Use the deterministic policy.

    Returns:
        The agent.

    Raises:
        FileNotFoundError: If the model or required statistics are missing.
        ConfigError: If the run's algorithm differs from ``algo``.
    """
    model_path = resolve_model_path(path)
    config: dict[str, Any] = {}
    # the run directory's config.yml: next to model.zip / best_model.zip, or above checkpoints/
    for config_file in (model_path.parent / "config.yml", model_path.parent.parent / "config.yml"):
        if config_file.is_file():
            config = yaml.safe_load(config_file.read_text(encoding="utf-8")) or {}
            break
    saved_algo = config.get("algo")
    if algo is not None and saved_algo is not None and saved_algo != algo:
        raise ConfigError(f"{model_path} was trained with {saved_algo}, not {algo}")
    algo = algo or saved_algo
    if algo is None:
        raise ConfigError(f"cannot tell the algorithm of {model_path}; pass it explicitly")
    cls = algo_class(algo)
    model = cls.load(model_path, device="cpu")
    norm_path = _normalizer_path(model_path)
    normalizer = None
    if norm_path.is_file():
        with open(norm_path, "rb") as handle:
            normalizer = pickle.load(handle)
    elif config.get("normalize"):
        raise FileNotFoundError(f"normalisation statistics not found: {norm_path}")
    if env is not None and env.observation_space.shape != model.observation_space.shape:
        raise ConfigError(
            f"model observation shape {model.observation_space.shape} does not match the "
            f"environment's {env.observation_space.shape}"
        )
    return SB3Agent(model, normalizer, deterministic=deterministic)


# ---------------------------------------------------------------------------------- callback
def _training_callback_class() -> type:
    from stable_baselines3.common.callbacks import BaseCallback

    class TrainingCallback(BaseCallback):
        """Periodic validation with the project's loop, best model, atomic checkpoints.

        Both happen at the start of a rollout (after the previous update), when
        ``num_timesteps`` has passed the next multiple of the frequency, so a checkpoint always
        holds a model trained on every step it counts.
        """

        def __init__(
            self,
            run: TrainingRun,
            eval_freq: int,
            eval_episodes: int,
            checkpoint_freq: int,
        ) -> None:
            super().__init__(verbose=0)
            self.run = run
            self.eval_freq = eval_freq
            self.eval_episodes = eval_episodes
            self.checkpoint_freq = checkpoint_freq
            self.next_eval = 0
            self.next_checkpoint = 0

        def _on_training_start(self) -> None:
            steps = self.num_timesteps
            done = self.run.evaluations["timesteps"]
            self.next_eval = (max(done) + self.eval_freq) if done else 0
            self.next_eval = max(self.next_eval, 0)
            self.next_checkpoint = steps + self.checkpoint_freq

        def _on_rollout_start(self) -> None:
            if self.eval_freq > 0 and self.num_timesteps >= self.next_eval:
                self.run.validate(self.model, self.eval_episodes, self.logger)
                while self.next_eval <= self.num_timesteps:
                    self.next_eval += self.eval_freq
            if self.checkpoint_freq > 0 and self.num_timesteps >= self.next_checkpoint:
                self.run.checkpoint(self.model)
                while self.next_checkpoint <= self.num_timesteps:
                    self.next_checkpoint += self.checkpoint_freq

        def _on_step(self) -> bool:
            return True

    return TrainingCallback


@dataclass
class TrainResult:
    """Outcome of :func:`train`.

    Attributes:
        out_dir: The run directory.
        timesteps: Timesteps trained in total.
        train_seconds: Wall time of training, summed over resumed sessions.
        resumed_from: Timesteps of the checkpoint the run resumed from (``None`` if fresh).
    """

    out_dir: Path
    timesteps: int
    train_seconds: float
    resumed_from: int | None


class TrainingRun:
    """The files of one run directory; used by the training callback."""

    def __init__(self, out_dir: Path, env_id: str, env_kwargs: Mapping[str, Any], algo: str):
        self.out_dir = out_dir
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.algo = algo
        self.ckpt_dir = out_dir / "checkpoints"
        self.eval_env: gym.Env | None = None
        self.on_validation: Callable[[int, float], None] | None = None
        self.best_return = -math.inf
        self.evaluations: dict[str, list[Any]] = {
            "timesteps": [],
            "results": [],
            "ep_lengths": [],
            "final_speed_errors": [],
        }

    # -- validation
    def load_evaluations(self, up_to: int) -> None:
        """Load ``evaluations.npz`` keeping evaluations at or before ``up_to`` timesteps."""
        file = self.out_dir / "evaluations.npz"
        if not file.is_file():
            return
        data = np.load(file)
        keep = data["timesteps"] <= up_to
        for key in self.evaluations:
            if key in data:
                self.evaluations[key] = [np.asarray(row) for row in data[key][keep]]
        self.evaluations["timesteps"] = [int(t) for t in data["timesteps"][keep]]
        if self.evaluations["results"]:
            self.best_return = max(float(np.mean(r)) for r in self.evaluations["results"])

    def validate(self, model: Any, episodes: int, logger: Any) -> float:
        """Evaluate on the validation seeds, record, save the best model. Returns mean return."""
        if self.eval_env is None:
            self.eval_env = make_eval_env(self.env_id, self.env_kwargs)
        normalizer = model.get_vec_normalize_env()
        agent = SB3Agent(model, _frozen_copy(normalizer), deterministic=True)
        result = evaluate(self.eval_env, agent, validation_seeds(episodes), agent_name=self.algo)
        returns = result.column("return")
        errors = result.column("final_speed_error")
        self.evaluations["timesteps"].append(int(model.num_timesteps))
        self.evaluations["results"].append(returns)
        self.evaluations["ep_lengths"].append(result.column("length"))
        self.evaluations["final_speed_errors"].append(errors)
        buffer = io.BytesIO()
        np.savez(buffer, **{k: np.asarray(v) for k, v in self.evaluations.items()})
        atomic_write_bytes(self.out_dir / "evaluations.npz", buffer.getvalue())
        mean_return = float(np.mean(returns))
        logger.record("eval/mean_reward", mean_return)
        if np.any(np.isfinite(errors)):
            logger.record("eval/mean_final_speed_error", float(np.nanmean(errors)))
        if mean_return > self.best_return:
            self.best_return = mean_return
            _save_model(model, self.out_dir / "best_model.zip")
            if normalizer is not None:
                _save_pickle(normalizer, self.out_dir / "best_vecnormalize.pkl")
        if self.on_validation is not None:
            self.on_validation(int(model.num_timesteps), mean_return)
        return mean_return

    # -- checkpoints
    def checkpoint(self, model: Any) -> None:
        """Write an atomic checkpoint and drop the previous one."""
        steps = int(model.num_timesteps)
        self.ckpt_dir.mkdir(parents=True, exist_ok=True)
        files: dict[str, str] = {"model": f"model_{steps}.zip"}
        _save_model(model, self.ckpt_dir / files["model"])
        normalizer = model.get_vec_normalize_env()
        if normalizer is not None:
            files["vecnormalize"] = f"vecnormalize_{steps}.pkl"
            _save_pickle(normalizer, self.ckpt_dir / files["vecnormalize"])
        if hasattr(model, "replay_buffer") and getattr(model, "replay_buffer", None) is not None:
            files["replay_buffer"] = f"replay_buffer_{steps}.pkl"
            _save_replay_buffer(model, self.ckpt_dir / files["replay_buffer"])
        previous = self.read_checkpoint()
        atomic_write_text(
            self.ckpt_dir / "checkpoint.json",
            json.dumps({"timesteps": steps, "files": files}, indent=2),
        )
        if previous is not None and previous["timesteps"] != steps:
            for name in previous["files"].values():
                (self.ckpt_dir / name).unlink(missing_ok=True)

    def read_checkpoint(self) -> dict[str, Any] | None:
        """The last checkpoint's record, or ``None``."""
        file = self.ckpt_dir / "checkpoint.json"
        if not file.is_file():
            return None
        return json.loads(file.read_text(encoding="utf-8"))

    def read_status(self) -> dict[str, Any]:
        """``run.json`` (``{}`` if absent)."""
        file = self.out_dir / "run.json"
        return json.loads(file.read_text(encoding="utf-8")) if file.is_file() else {}

    def write_status(self, status: Mapping[str, Any]) -> None:
        """Write ``run.json`` atomically."""
        atomic_write_text(self.out_dir / "run.json", json.dumps(dict(status), indent=2))


def _frozen_copy(normalizer: Any) -> Any:
    """An in-memory copy of a ``VecNormalize`` in evaluation mode (never pickled again)."""
    if normalizer is None:
        return None
    clone = pickle.loads(pickle.dumps(normalizer))
    clone.training = False
    clone.norm_reward = False
    return clone


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    return repr(value)


def run_is_complete(out_dir: str | os.PathLike[str]) -> bool:
    """Whether ``out_dir`` holds a finished training run."""
    file = Path(out_dir) / "run.json"
    if not file.is_file():
        return False
    try:
        return bool(json.loads(file.read_text(encoding="utf-8")).get("complete"))
    except json.JSONDecodeError:
        return False


def train(
    algo: str,
    env_id: str,
    out_dir: str | os.PathLike[str],
    *,
    timesteps: int | None = None,
    seed: int = 0,
    hyperparams_file: str | os.PathLike[str] | None = None,
    hyperparams: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    resume: bool = False,
    eval_freq: int = 50_000,
    eval_episodes: int = 5,
    checkpoint_freq: int = 50_000,
    progress_bar: bool = False,
    verbose: int = 0,
    threads: int = 1,
    extra_callbacks: Sequence[Any] = (),
    on_validation: Callable[[int, float], None] | None = None,
    log: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train an SB3 agent with zoo hyperparameters into a run directory.

    Args:
        algo: ``ppo``, ``sac``, ``td3``, ...
        env_id: Environment id (releq ids use the native batched environment).
        out_dir: Run directory (see the module docstring for its files).
        timesteps: Training budget; defaults to the file's ``n_timesteps``.
        seed: Training seed; sub-environments get ``seed + rank`` (must stay below 5000).
        hyperparams_file: YAML file instead of ``experiments/hyperparams/<algo>.yml``.
        hyperparams: An entry given directly (overrides the file; used by tuning).
        env_kwargs: Environment keywords, applied over the file's ``env_kwargs``.
        resume: Continue from the last checkpoint in ``out_dir`` (fresh start if there is none).
        eval_freq: Validation every this many timesteps (0: never); also at step 0.
        eval_episodes: Validation episodes (seeds ``5000 + k``).
        checkpoint_freq: Checkpoint every this many timesteps (0: only at the end).
        progress_bar: Show SB3's progress bar.
        verbose: SB3 verbosity.
        threads: ``torch.set_num_threads``.
        extra_callbacks: More SB3 callbacks (e.g. a time limit).
        on_validation: Called as ``on_validation(timesteps, mean_return)`` after each validation
            (e.g. to report to an Optuna trial; raising stops training).
        log: Message sink (default: silent).

    Returns:
        What was trained.

    Raises:
        ConfigError: For bad hyperparameters, a run directory that holds another run, or a
            resumed run whose configuration differs.
    """
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecNormalize

    say = log or (lambda _msg: None)
    cls = algo_class(algo)
    out = Path(out_dir)
    raw = (
        dict(hyperparams)
        if hyperparams is not None
        else load_hyperparams(algo, env_id, hyperparams_file)
    )
    probe = make_eval_env(env_id, {**(raw.get("env_kwargs") or {}), **dict(env_kwargs or {})})
    n_actions = int(np.prod(probe.action_space.shape))
    probe.close()
    hp = preprocess_hyperparams(raw, n_actions=n_actions)
    all_env_kwargs = {**hp.env_kwargs, **dict(env_kwargs or {})}
    total = int(timesteps if timesteps is not None else hp.n_timesteps)
    if total < 1:
        raise ConfigError(f"timesteps must be positive, got {total}")
    check_training_seed(seed, hp.n_envs)
    torch.set_num_threads(max(1, threads))

    run = TrainingRun(out, env_id, all_env_kwargs, algo)
    run.on_validation = on_validation
    identity = {
        "algo": algo,
        "env_id": env_id,
        "seed": seed,
        "hyperparams": _jsonable(raw),
        "env_kwargs": _jsonable(all_env_kwargs),
    }
    checkpoint = run.read_checkpoint()
    config_file = out / "config.yml"
    status = run.read_status()
    if resume and status.get("complete") and int(status.get("timesteps", 0)) >= total:
        say(f"{out} is already complete ({status['timesteps']} timesteps)")
        return TrainResult(out, int(status["timesteps"]), float(status["train_seconds"]), None)
    if config_file.is_file():
        saved = yaml.safe_load(config_file.read_text(encoding="utf-8")) or {}
        if not resume:
            raise ConfigError(
                f"{out} already holds a run; pass --resume to continue it or choose another --out"
            )
        for key, value in identity.items():
            if saved.get(key) != value:
                raise ConfigError(f"cannot resume {out}: {key} differs from the saved config.yml")
    if resume and checkpoint is None:
        if config_file.is_file():
            say(f"no checkpoint in {out}; starting from scratch")
        # a stale partial directory without checkpoint: restart cleanly
        for stale in ("evaluations.npz", "best_model.zip", "best_vecnormalize.pkl", "tb"):
            target = out / stale
            if target.is_dir():
                shutil.rmtree(target)
            else:
                target.unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)

    venv = make_train_env(env_id, hp.n_envs, seed, all_env_kwargs)
    tb_dir = out / "tb"
    resumed_from: int | None = None
    if resume and checkpoint is not None:
        ckpt = run.ckpt_dir
        files = checkpoint["files"]
        if hp.normalize:
            venv = VecNormalize.load(str(ckpt / files["vecnormalize"]), venv)
            venv.training = True
        model = cls.load(ckpt / files["model"], env=venv, device="cpu")
        model.tensorboard_log = str(tb_dir)
        if "replay_buffer" in files:
            model.load_replay_buffer(ckpt / files["replay_buffer"])
        resumed_from = int(checkpoint["timesteps"])
        run.load_evaluations(resumed_from)
        say(f"resuming {out} from checkpoint at {resumed_from} timesteps")
    else:
        if hp.normalize:
            venv = VecNormalize(venv, **hp.normalize_kwargs)
        try:
            model = cls(
                hp.policy,
                venv,
                seed=seed,
                device="cpu",
                tensorboard_log=str(tb_dir),
                verbose=verbose,
                **hp.algo_kwargs,
            )
        except TypeError as error:
            raise ConfigError(f"bad hyperparameters for {algo}: {error}") from error
        status = {}
        config = {
            **identity,
            "timesteps": total,
            "n_envs": hp.n_envs,
            "normalize": hp.normalize,
            "normalize_kwargs": _jsonable(hp.normalize_kwargs),
            "policy": hp.policy,
            "algo_kwargs": _jsonable(hp.algo_kwargs),
            "eval": {"freq": eval_freq, "episodes": eval_episodes, "seeds": "5000 + k"},
            "checkpoint_freq": checkpoint_freq,
            "torch_threads": threads,
            **environment_info(),
        }
        atomic_write_text(config_file, yaml.safe_dump(config, sort_keys=False))

    callback = _training_callback_class()(run, eval_freq, eval_episodes, checkpoint_freq)
    remaining = total - int(model.num_timesteps)
    sessions = list(status.get("sessions", []))
    start = time.perf_counter()
    cpu_start = time.process_time()
    run.write_status({"complete": False, "sessions": sessions})
    if remaining > 0:
        try:
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList([callback, *extra_callbacks]),
                reset_num_timesteps=resumed_from is None,
                tb_log_name="run",
                progress_bar=progress_bar,
            )
        except BaseException:
            # record the interrupted session's wall time; the checkpoint stays as it was
            sessions.append(
                {
                    "from": resumed_from or 0,
                    "to": int(model.num_timesteps),
                    "seconds": time.perf_counter() - start,
                    "cpu_seconds": time.process_time() - cpu_start,
                    "interrupted": True,
                }
            )
            run.write_status({"complete": False, "sessions": sessions})
            raise
    seconds = time.perf_counter() - start
    if eval_freq > 0 and (
        not run.evaluations["timesteps"] or run.evaluations["timesteps"][-1] < model.num_timesteps
    ):
        from stable_baselines3.common.logger import Logger

        run.validate(model, eval_episodes, getattr(model, "_logger", None) or Logger(None, []))
    run.checkpoint(model)
    _save_model(model, out / "model.zip")
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        _save_pickle(normalizer, out / "vecnormalize.pkl")
    sessions.append(
        {
            "from": resumed_from or 0,
            "to": int(model.num_timesteps),
            "seconds": seconds,
            "cpu_seconds": time.process_time() - cpu_start,
        }
    )
    train_seconds = float(sum(s["seconds"] for s in sessions))
    run.write_status(
        {
            "complete": model.num_timesteps >= total,
            "timesteps": int(model.num_timesteps),
            "target_timesteps": total,
            "train_seconds": train_seconds,
            "sessions": sessions,
        }
    )
    venv.close()
    if run.eval_env is not None:
        run.eval_env.close()
    return TrainResult(out, int(model.num_timesteps), train_seconds, resumed_from)
