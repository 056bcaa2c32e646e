"""Running a study: the objective (one short training run per trial), the storage (SQLite in
``--out``, a shared RDB URL or a journal file) and the local worker processes that share it."""

from __future__ import annotations

import os
import platform
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from agents.errors import ConfigError

from .report import write_report
from .space import sample_ppo_params

__all__ = ["objective", "open_storage", "run_study", "study_location"]


def objective(
    trial: Any,
    env_id: str,
    timesteps: int,
    n_evaluations: int,
    eval_episodes: int,
    seed: int,
    work_dir: Path,
    env_kwargs: dict[str, Any] | None = None,
    n_envs: int = 8,
) -> float:
    """Train one trial and return its last mean validation return (pruned on the way)."""
    import optuna

    from agents.training import train

    hyperparams = sample_ppo_params(trial, n_envs=n_envs)
    trial.set_user_attr("hyperparams", hyperparams)
    trial.set_user_attr("worker", f"{platform.node()}:{os.getpid()}")  # who ran it
    eval_freq = max(1, timesteps // n_evaluations)
    step = {"i": 0}
    last = {"value": float("nan")}

    def report(steps: int, mean_return: float) -> None:
        last["value"] = mean_return
        if steps == 0:
            return
        step["i"] += 1
        trial.report(mean_return, step["i"])
        if trial.should_prune():
            raise optuna.TrialPruned()

    out = Path(tempfile.mkdtemp(prefix=f"trial{trial.number}_", dir=work_dir))
    try:
        train(
            "ppo",
            env_id,
            out,
            timesteps=timesteps,
            seed=seed,
            hyperparams=hyperparams,
            eval_freq=eval_freq,
            eval_episodes=eval_episodes,
            checkpoint_freq=0,
            env_kwargs=env_kwargs,
            on_validation=report,
        )
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return last["value"]


def study_location(out: str | Path, env_id: str) -> tuple[str, str]:
    """``(study name, storage URL)`` of the study of ``env_id`` in ``out``: one SQLite file per id."""
    return f"ppo_{env_id}", f"sqlite:///{Path(out) / f'study_{env_id}.db'}"


def _import_optuna() -> Any:
    try:
        import optuna
    except ImportError as error:
        raise ConfigError(
            f'tuning needs Optuna, which is not installed ({error}): pip install "releq_gym[train]"'
        ) from None
    return optuna


def open_storage(storage: str) -> Any:
    """An Optuna storage from ``--storage``: an RDB URL (``scheme://...``) or a journal file.

    Raises:
        ConfigError: Naming the storage, if it cannot be opened.
    """
    optuna = _import_optuna()
    if "://" in storage:
        import sqlalchemy.exc

        try:
            return optuna.storages.RDBStorage(storage)
        except (ImportError, OSError, ValueError, sqlalchemy.exc.SQLAlchemyError) as error:
            first = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise ConfigError(
                f"--storage {storage!r}: cannot open the database ({type(error).__name__}: {first})"
            ) from None
    from optuna.storages.journal import JournalFileBackend

    path = Path(storage)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(JournalFileBackend(str(path)))
    except OSError as error:
        raise ConfigError(
            f"--storage {storage!r}: cannot open the journal file ({error})"
        ) from None


def _split(trials: int, workers: int) -> list[int]:
    """``trials`` shared out over ``workers`` (the first ones take the remainder)."""
    return [trials // workers + (i < trials % workers) for i in range(workers)]


def _sampler_seed(seed: int, worker: int, shared: bool) -> int:
    """``seed + worker``; for a shared storage also the host and process (see :func:`run_study`)."""
    if not shared:
        return seed + worker
    import hashlib

    key = f"{seed}:{worker}:{platform.node()}:{os.getpid()}".encode()
    return int.from_bytes(hashlib.sha256(key).digest()[:4], "little")


def _optimize(
    env_id: str,
    trials: int,
    timesteps: int,
    work: Path,
    storage: str,
    study_name: str,
    n_evaluations: int,
    eval_episodes: int,
    seed: int,
    sampler_seed: int,
    startup_trials: int,
    timeout: float | None,
    env_kwargs: dict[str, Any] | None,
    n_envs: int,
) -> None:
    """One worker: load the shared study and run ``trials`` trials of it."""
    optuna = _import_optuna()
    study = optuna.load_study(
        study_name=study_name,
        storage=open_storage(storage),
        # the zoo's choices: random start-up trials, then TPE; median pruning after a third
        # of the validations
        sampler=optuna.samplers.TPESampler(seed=sampler_seed, n_startup_trials=startup_trials),
        pruner=optuna.pruners.MedianPruner(
            n_startup_trials=5, n_warmup_steps=max(1, n_evaluations // 3)
        ),
    )
    study.optimize(
        lambda trial: objective(
            trial, env_id, timesteps, n_evaluations, eval_episodes, seed, work, env_kwargs, n_envs
        ),
        n_trials=trials,
        timeout=timeout,
        catch=(ValueError, RuntimeError),
    )


def run_study(
    env_id: str,
    trials: int,
    timesteps: int,
    out: str | Path,
    n_evaluations: int = 4,
    eval_episodes: int = 3,
    seed: int = 0,
    timeout: float | None = None,
    env_kwargs: dict[str, Any] | None = None,
    n_envs: int = 8,
    storage: str | None = None,
    study_name: str | None = None,
    n_workers: int = 1,
) -> Any:
    """Run (or resume) a study and write its report into ``out``.

    Args:
        env_id: Environment id.
        trials: Trials this call runs (shared out over the workers).
        timesteps: Training timesteps per trial.
        out: Report folder (and the default storage's).
        n_evaluations: Validations per trial (the pruner's steps).
        eval_episodes: Episodes per validation.
        seed: Training seed of every trial. With the default storage worker ``i``'s sampler is
            seeded ``seed + i`` (a study of one worker is reproducible); with an explicit
            ``storage`` each worker's sampler seed also mixes in the host name and process id, so
            that workers on several machines started with the same flags sample different
            start-up trials.
        timeout: Seconds per worker.
        env_kwargs: Environment keywords.
        n_envs: Training environments per trial.
        storage: RDB URL or journal file (default: ``out/study_<env_id>.db``).
        study_name: Study name (default ``ppo_<env_id>``).
        n_workers: Local worker processes (1: this process).

    Returns:
        The study, loaded from the storage after every worker finished.

    Raises:
        ConfigError: For a storage that cannot be opened.
        RuntimeError: If a worker process fails.
    """
    optuna = _import_optuna()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    default_name, default_storage = study_location(out, env_id)
    name = study_name or default_name
    shared = storage is not None
    storage = storage or default_storage
    optuna.create_study(
        study_name=name, storage=open_storage(storage), load_if_exists=True, direction="maximize"
    )
    work = out / f"work_{name}"  # per study: two studies may share ``out``
    work.mkdir(exist_ok=True)
    common = dict(
        env_id=env_id,
        timesteps=timesteps,
        work=work,
        storage=storage,
        study_name=name,
        n_evaluations=n_evaluations,
        eval_episodes=eval_episodes,
        seed=seed,
        startup_trials=min(8, trials),
        timeout=timeout,
        env_kwargs=env_kwargs,
        n_envs=n_envs,
    )
    start = time.perf_counter()
    shares = [k for k in _split(trials, max(1, n_workers)) if k > 0]
    if len(shares) <= 1:
        _optimize(trials=trials, sampler_seed=_sampler_seed(seed, 0, shared), **common)  # type: ignore[arg-type]
    else:
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        workers = [
            context.Process(
                target=_optimize,
                kwargs={**common, "trials": share, "sampler_seed": _sampler_seed(seed, i, shared)},
                name=f"tune-worker-{i}",
            )
            for i, share in enumerate(shares)
        ]
        for worker in workers:
            worker.start()
        try:
            for worker in workers:
                worker.join()
        except BaseException:
            for worker in workers:
                worker.terminate()
            raise
        failed = [w.name for w in workers if w.exitcode != 0]
        if failed:
            raise RuntimeError(f"tuning workers failed: {', '.join(failed)} (see their output)")
    study = optuna.load_study(study_name=name, storage=open_storage(storage))
    study.set_user_attr(
        f"session_{int(time.time())}",
        {
            "trials": trials,
            "timesteps": timesteps,
            "workers": len(shares),
            "seconds": time.perf_counter() - start,
        },
    )
    shutil.rmtree(work, ignore_errors=True)
    write_report(study, out, env_id, timesteps, n_evaluations, eval_episodes)
    return study
