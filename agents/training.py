"""Training a Stable-Baselines3 agent with zoo hyperparameters into a run directory.

:func:`train` writes the run directory described in :mod:`agents.runs` (and, by default, the zoo's
files of :mod:`agents.zoo`, so ``rl_zoo3.enjoy`` / ``record_video`` / ``plots.all_plots`` read the
run when it lies at ``<folder>/<algo>/<env id>_<n>``).

The hyperparameter ``env_wrapper`` wraps every training sub-environment
(:func:`agents.env_factory.make_train_env`); ``config.yml`` records the wrappers by full class name
with their keywords (key ``env_wrapper``, ``[]`` without). Validation episodes run in the nominal
environment (:func:`agents.env_factory.make_eval_env`, no wrapper).

Resuming (``resume=True``) first checks the run's identity (algorithm, env id, seed,
hyperparameters, env kwargs) against ``config.yml`` and refuses a different one, also for a complete
run; then it loads the last checkpoint -- or, if that is damaged, the previous one, with a
:class:`~agents.runs.RunRecoveryWarning` -- and trains the remaining timesteps. It is **not**
bitwise identical to an uninterrupted run: the environments are re-created (their episodes restart
from the training seeds), the torch and numpy generator states are not restored, and a partial PPO
rollout after the checkpoint is collected again.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from .env_factory import make_eval_env, make_train_env, wrapper_provenance
from .errors import ConfigError
from .evaluation import check_training_seed
from .hyperparams import load_hyperparams, preprocess_hyperparams
from .loading import algo_class, detect_algo, load_normalizer
from .provenance import environment_info
from .runs import RunLock, RunRecoveryWarning, TrainingRun, jsonable
from .zoo import write_zoo_files

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

__all__ = ["TrainResult", "train"]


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


def _load_checkpoint(
    run: TrainingRun,
    cls: type[BaseAlgorithm],
    venv: Any,
    normalize: bool,
    algo: str,
    say: Callable[[str], None],
) -> tuple[Any, Any, int] | None:
    """Load the best usable checkpoint: ``(model, venv, timesteps)`` or ``None`` if there is none.

    A checkpoint whose files are missing or damaged is skipped with a warning naming the file.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    candidates = run.checkpoint_candidates()
    for index, record in enumerate(candidates):
        files = record["files"]
        model_file = run.ckpt_dir / files["model"]
        try:
            if not model_file.is_file():
                raise ConfigError(f"{model_file}: missing")
            detected = detect_algo(model_file)
            if detected is not None and detected != algo and {detected, algo} != {"td3", "ddpg"}:
                raise ConfigError(f"{model_file}: holds a {detected} model, not {algo}")
            env = venv
            if normalize:
                if "vecnormalize" not in files:
                    raise ConfigError(f"{model_file}: no VecNormalize statistics beside it")
                stats_file = run.ckpt_dir / files["vecnormalize"]
                if not stats_file.is_file():
                    raise ConfigError(f"{stats_file}: missing")
                statistics = load_normalizer(stats_file)
                if not isinstance(statistics, VecNormalize):
                    raise ConfigError(f"{stats_file}: does not hold VecNormalize statistics")
                statistics.set_venv(venv)
                statistics.training = True
                env = statistics
            try:
                model: Any = cls.load(model_file, env=env, device="cpu")
            except (KeyError, ValueError, TypeError, RuntimeError, EOFError) as error:
                raise ConfigError(f"{model_file}: cannot be loaded ({error})") from None
            if "replay_buffer" in files:
                buffer_file = run.ckpt_dir / files["replay_buffer"]
                try:
                    model.load_replay_buffer(buffer_file)
                except Exception as error:  # noqa: BLE001 - any failure: a damaged buffer
                    raise ConfigError(
                        f"{buffer_file}: damaged replay buffer ({type(error).__name__})"
                    ) from None
        except ConfigError as error:
            later = "the previous checkpoint" if index + 1 < len(candidates) else "nothing"
            warnings.warn(
                f"skipping the checkpoint at {record['timesteps']} timesteps: {error}; "
                f"falling back to {later}",
                RunRecoveryWarning,
                stacklevel=3,
            )
            say(f"skipping damaged checkpoint: {error}")
            continue
        return model, env, int(record["timesteps"])
    return None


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
    zoo_layout: bool = True,
) -> TrainResult:
    """Train an SB3 agent with zoo hyperparameters into a run directory.

    Args:
        algo: ``ppo``, ``sac``, ``td3``, ...
        env_id: Environment id (releq ids use the native batched environment).
        out_dir: Run directory (its files: :mod:`agents.runs`).
        timesteps: Training budget; defaults to the entry's ``n_timesteps``.
        seed: Training seed; sub-environments get ``seed + rank`` (must stay below 5000).
        hyperparams_file: Zoo-format YAML file to read the ``env_id`` entry from.
        hyperparams: An entry given directly (instead of ``hyperparams_file``).
        env_kwargs: Environment keywords, applied over the entry's ``env_kwargs``.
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
        zoo_layout: Also write the zoo's files (:func:`agents.zoo.write_zoo_files`).

    Returns:
        What was trained.

    Raises:
        ConfigError: For bad hyperparameters or arguments, a run directory that holds another
            run, a resumed run whose configuration differs (naming what differs), or damaged run
            files without a usable fallback.
        RunLockedError: If another process trains into ``out_dir``.
    """
    say = log or (lambda _msg: None)
    cls = algo_class(algo)
    for name, value in (
        ("eval_freq", eval_freq),
        ("checkpoint_freq", checkpoint_freq),
        ("eval_episodes", eval_episodes),
        ("threads", threads),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"{name} must be a non-negative integer, got {value!r}")
    if eval_freq > 0 and eval_episodes < 1:
        raise ConfigError(f"eval_episodes must be at least 1, got {eval_episodes}")
    if hyperparams is not None:
        raw = dict(hyperparams)
    elif hyperparams_file is not None:
        raw = load_hyperparams(hyperparams_file, env_id)
    else:
        raise ConfigError("train: give hyperparams (a mapping) or hyperparams_file (a path)")
    if env_kwargs is not None and not isinstance(env_kwargs, Mapping):
        raise ConfigError(f"env_kwargs must be a mapping, got {env_kwargs!r}")
    hp_probe = preprocess_hyperparams({k: v for k, v in raw.items() if k != "noise_type"})
    all_env_kwargs = {**hp_probe.env_kwargs, **dict(env_kwargs or {})}
    try:
        probe = make_eval_env(env_id, all_env_kwargs)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"env_kwargs for {env_id}: {error}") from None
    except gym.error.Error as error:
        raise ConfigError(f"env_id {env_id!r}: {error}") from None
    n_actions = int(np.prod(probe.action_space.shape or ()))
    probe.close()
    if hp_probe.env_wrapper:
        # a bad wrapper name or keyword fails here, before the run directory is made
        make_eval_env(env_id, all_env_kwargs, hp_probe.env_wrapper).close()
    hp = preprocess_hyperparams(raw, n_actions=n_actions)
    if timesteps is not None and (isinstance(timesteps, bool) or not isinstance(timesteps, int)):
        raise ConfigError(f"timesteps must be an integer, got {timesteps!r}")
    total = int(timesteps if timesteps is not None else hp.n_timesteps)
    if total < 1:
        raise ConfigError(f"timesteps must be positive, got {total}")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ConfigError(f"seed must be an integer, got {seed!r}")
    check_training_seed(seed, hp.n_envs)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError(f"--out {out}: cannot create the run directory ({error})") from None
    if not os.access(out, os.W_OK):
        raise ConfigError(f"--out {out}: the run directory is not writable")
    with RunLock(out):
        return _train_locked(
            cls,
            algo,
            env_id,
            out,
            raw=raw,
            hp=hp,
            all_env_kwargs=all_env_kwargs,
            total=total,
            seed=seed,
            resume=resume,
            eval_freq=eval_freq,
            eval_episodes=eval_episodes,
            checkpoint_freq=checkpoint_freq,
            progress_bar=progress_bar,
            verbose=verbose,
            threads=threads,
            extra_callbacks=extra_callbacks,
            on_validation=on_validation,
            say=say,
            zoo_layout=zoo_layout,
        )


def _train_locked(
    cls: type[BaseAlgorithm],
    algo: str,
    env_id: str,
    out: Path,
    *,
    raw: dict[str, Any],
    hp: Any,
    all_env_kwargs: dict[str, Any],
    total: int,
    seed: int,
    resume: bool,
    eval_freq: int,
    eval_episodes: int,
    checkpoint_freq: int,
    progress_bar: bool,
    verbose: int,
    threads: int,
    extra_callbacks: Sequence[Any],
    on_validation: Callable[[int, float], None] | None,
    say: Callable[[str], None],
    zoo_layout: bool,
) -> TrainResult:
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecNormalize

    from .callbacks import TrainingCallback, Validator, save_model, save_pickle, write_checkpoint

    torch.set_num_threads(max(1, threads))
    run = TrainingRun(out)
    identity = {
        "algo": algo,
        "env_id": env_id,
        "seed": seed,
        "hyperparams": jsonable(raw),
        "env_kwargs": jsonable(all_env_kwargs),
    }
    saved = run.read_config()
    if saved is not None and not resume:
        raise ConfigError(
            f"{out} already holds a run; pass --resume to continue it or choose another --out"
        )
    if resume:
        run.check_identity(identity)
    status = run.read_status() if resume else {}
    if resume and status.get("complete") and int(status.get("timesteps", 0)) >= total:
        say(f"{out} is already complete ({status['timesteps']} timesteps)")
        return TrainResult(
            out, int(status["timesteps"]), float(status.get("train_seconds", 0.0)), None
        )

    venv = make_train_env(env_id, hp.n_envs, seed, all_env_kwargs, hp.env_wrapper)
    tb_dir = out / "tb"
    resumed_from: int | None = None
    loaded = _load_checkpoint(run, cls, venv, hp.normalize, algo, say) if resume else None
    if loaded is not None:
        model, venv, resumed_from = loaded
        model.tensorboard_log = str(tb_dir)
        run.load_evaluations(resumed_from)
        say(f"resuming {out} from checkpoint at {resumed_from} timesteps")
    else:
        if resume:
            if saved is not None:
                say(f"no usable checkpoint in {out}; starting from scratch")
            run.clear_partial()
            status = {}
        if hp.normalize:
            try:
                venv = VecNormalize(venv, **hp.normalize_kwargs)
            except TypeError as error:
                raise ConfigError(f"hyperparameter 'normalize': {error}") from None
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
        except (TypeError, ValueError, AssertionError, KeyError) as error:
            venv.close()
            raise ConfigError(f"bad hyperparameters for {algo}: {error}") from None
        config = {
            **identity,
            "timesteps": total,
            "n_envs": hp.n_envs,
            "normalize": hp.normalize,
            "normalize_kwargs": jsonable(hp.normalize_kwargs),
            "policy": hp.policy,
            "algo_kwargs": jsonable(hp.algo_kwargs),
            "env_wrapper": jsonable(wrapper_provenance(hp.env_wrapper)),
            "eval": {"freq": eval_freq, "episodes": eval_episodes, "seeds": "5000 + k"},
            "checkpoint_freq": checkpoint_freq,
            "torch_threads": threads,
            **environment_info(),
        }
        run.write_config(config)

    validator = Validator(run, env_id, all_env_kwargs, algo, on_validation)
    callback = TrainingCallback(run, validator, eval_freq, eval_episodes, checkpoint_freq)
    remaining = total - int(model.num_timesteps)
    sessions = list(status.get("sessions", []))
    start = time.perf_counter()
    cpu_start = time.process_time()
    run.write_status({"complete": False, "sessions": sessions})
    try:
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
        done = run.evaluations["timesteps"]
        if eval_freq > 0 and (not done or done[-1] < model.num_timesteps):
            from stable_baselines3.common.logger import Logger

            logger = getattr(model, "_logger", None) or Logger(None, [])
            validator.validate(model, eval_episodes, logger)
        write_checkpoint(run, model)
        save_model(model, out / "model.zip")
        normalizer = model.get_vec_normalize_env()
        if normalizer is not None:
            save_pickle(normalizer, out / "vecnormalize.pkl")
        if zoo_layout:
            write_zoo_files(
                out,
                algo=algo,
                env_id=env_id,
                seed=seed,
                timesteps=total,
                hyperparams=raw,
                normalize_kwargs=hp.normalize_kwargs if hp.normalize else None,
                env_kwargs=all_env_kwargs,
            )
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
    finally:
        venv.close()
        validator.close()
    return TrainResult(out, int(model.num_timesteps), train_seconds, resumed_from)
