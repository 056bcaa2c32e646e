"""Optuna hyperparameter search for PPO on the releq tasks, in rl-baselines3-zoo style.

As the zoo's ``--optimize``: a TPE sampler over the zoo's PPO search space (narrowed where the
task demands, see :func:`sample_ppo_params`), a median pruner on intermediate validation returns,
each trial a short training run of :func:`agents.training.train` scored by the mean **raw**
return of its last validation (validation seeds ``5000 + k``, never the test seeds). The study is
stored (by default in SQLite in ``--out``) so that it can be resumed and inspected, and every trial
is written to a CSV.

Usage (``releq tune`` takes the same flags)::

    python -m experiments.tune --env ReleqSatellite-v0 --trials 12 --timesteps 60000 \\
        --out experiments/results/tune

Distributed: ``--storage`` names a shared Optuna storage, an RDB URL (``sqlite:///study.db``,
``postgresql://user:pw@host/db``) or a journal file (any other path; Optuna's
``JournalStorage`` with a ``JournalFileBackend``, safe for several processes on one machine or
on a shared file system), and ``--study-name`` the study; every command started with the same
pair joins one study, on any number of machines. ``--n-workers K`` starts K local worker
processes that share the trials of this command (``--trials`` in all). The sampler and the
median pruner read every worker's trials from the storage, so pruning compares across workers,
and the report is written from the whole study.

:func:`write_report` writes ``trials_<env>.csv``, ``summary_<env>.json`` and ``best_<env>.yml``;
the budget actually used for ``experiments/hyperparams/ppo.yml`` is stated in
``experiments/results/tune2/README.md`` (the search under the final reward).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import platform
import shutil
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.errors import ConfigError

__all__ = [
    "add_arguments",
    "main",
    "objective",
    "open_storage",
    "plot_history",
    "run_from_args",
    "run_study",
    "sample_ppo_params",
    "study_location",
    "write_report",
]


def sample_ppo_params(trial: Any, n_envs: int = 8) -> dict[str, Any]:
    """The zoo's PPO search space, as a zoo-format hyperparameter entry.

    Narrowed for long, slow episodes: gamma from 0.99 up (horizons of 100 to 2000 steps), rollouts
    of at least 256 steps per env, and a small initial action noise (``log_std_init`` in
    [-3, -0.5]) because a constant force bias is integrated over the whole episode. As in the
    zoo, generalized state-dependent exploration (``use_sde``, with ``sde_sample_freq``) and the
    activation function are searched too: gSDE's noise is a function of the observation, which
    holds the phase clock, so it can explore the phase-locked oscillations that change the speed
    along the unactuated direction; white per-step noise averages out of the Lie bracket.

    Args:
        trial: An ``optuna.Trial``.
        n_envs: Training environments.

    Returns:
        A hyperparameter entry for :func:`agents.training.train`.
    """
    n_steps = trial.suggest_categorical("n_steps", [256, 512, 1024, 2048])
    batch_size = trial.suggest_categorical("batch_size", [64, 128, 256, 512])
    gamma = trial.suggest_categorical("gamma", [0.99, 0.995, 0.999, 0.9995])
    learning_rate = trial.suggest_float("learning_rate", 1e-5, 2e-3, log=True)
    ent_coef = trial.suggest_float("ent_coef", 1e-8, 1e-2, log=True)
    clip_range = trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3])
    n_epochs = trial.suggest_categorical("n_epochs", [5, 10, 20])
    gae_lambda = trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98, 0.99])
    log_std_init = trial.suggest_float("log_std_init", -3.0, -0.5)
    net_arch = trial.suggest_categorical("net_arch", ["small", "medium"])
    norm_reward = trial.suggest_categorical("norm_reward", [True, False])
    activation = trial.suggest_categorical("activation_fn", ["tanh", "relu"])
    use_sde = trial.suggest_categorical("use_sde", [False, True])
    sde: dict[str, Any] = {}
    if use_sde:
        sde = {
            "use_sde": True,
            "sde_sample_freq": trial.suggest_categorical("sde_sample_freq", [-1, 8, 32, 128]),
        }
    layers = {"small": "[64, 64]", "medium": "[128, 128]"}[net_arch]
    activation_fn = {"tanh": "nn.Tanh", "relu": "nn.ReLU"}[activation]
    if batch_size > n_steps * n_envs:
        batch_size = n_steps * n_envs
    return {
        "policy": "MlpPolicy",
        "n_envs": n_envs,
        "normalize": f"dict(norm_obs=True, norm_reward={norm_reward})",
        "n_steps": n_steps,
        "batch_size": batch_size,
        "gamma": gamma,
        "learning_rate": learning_rate,
        "ent_coef": ent_coef,
        "clip_range": clip_range,
        "n_epochs": n_epochs,
        "gae_lambda": gae_lambda,
        "max_grad_norm": 0.5,
        **sde,
        "policy_kwargs": (
            f"dict(log_std_init={log_std_init:.4f}, net_arch=dict(pi={layers}, vf={layers}), "
            f"activation_fn={activation_fn})"
        ),
    }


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


def write_report(
    study: Any, out: Path, env_id: str, timesteps: int, n_evaluations: int, eval_episodes: int
) -> None:
    """Write ``trials_<env>.csv``, ``summary_<env>.json``, ``best_<env>.yml`` and ``history_<env>.png``."""
    import yaml

    from agents.io import atomic_write_text
    from agents.provenance import environment_info

    rows = []
    for t in study.trials:
        rows.append(
            {
                "number": t.number,
                "state": t.state.name,
                "value": t.value,
                "seconds": t.duration.total_seconds() if t.duration else None,
                **t.params,
            }
        )
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / f"trials_{env_id}.csv", buffer.getvalue())
    complete = [t for t in study.trials if t.state.name == "COMPLETE"]
    seconds = sum(t.duration.total_seconds() for t in study.trials if t.duration)
    summary = {
        "env_id": env_id,
        "trials": len(study.trials),
        "complete": len(complete),
        "pruned": sum(t.state.name == "PRUNED" for t in study.trials),
        "timesteps_per_trial": timesteps,
        "validations_per_trial": n_evaluations,
        "validation_episodes": eval_episodes,
        "wall_seconds": round(seconds, 1),
        **environment_info(),
    }
    if complete:
        best = study.best_trial
        summary["best_value"] = best.value
        summary["best_number"] = best.number
        atomic_write_text(
            out / f"best_{env_id}.yml",
            yaml.safe_dump({env_id: best.user_attrs["hyperparams"]}, sort_keys=False),
        )
    atomic_write_text(out / f"summary_{env_id}.json", json.dumps(summary, indent=2, default=str))
    plot_history(study, out / f"history_{env_id}.png", env_id)


def plot_history(study: Any, path: Path, env_id: str) -> None:
    """Validation return of every trial against its number (pruned trials at their last report)."""
    try:
        import matplotlib
    except ImportError:  # the plot is optional (extra "render")
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6), constrained_layout=True)
    best = -float("inf")
    for t in study.trials:
        if t.state.name == "COMPLETE":
            ax.plot(t.number, t.value, "o", color="C0", ms=4)
            best = max(best, t.value)
            ax.plot(t.number, best, "_", color="C3", ms=10)
        elif t.state.name == "PRUNED" and t.intermediate_values:
            last = t.intermediate_values[max(t.intermediate_values)]
            ax.plot(t.number, last, "x", color="0.5", ms=4)
    ax.plot([], [], "o", color="C0", label="complete: last validation")
    ax.plot([], [], "x", color="0.5", label="pruned: last report")
    ax.plot([], [], "_", color="C3", label="best so far")
    ax.set_yscale("symlog", linthresh=10.0)
    ax.set_xlabel("trial")
    ax.set_ylabel("mean validation return (raw)")
    ax.set_title(f"Optuna search, PPO on {env_id}")
    ax.legend(fontsize="small")
    from agents.io import atomic_savefig

    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flags of ``releq tune`` (``python -m experiments.tune``) to ``parser``."""
    parser.add_argument("--env", required=True, help="environment id, e.g. ReleqSatellite-v0")
    parser.add_argument(
        "--trials", type=int, default=12, help="trials of this command (all workers)"
    )
    parser.add_argument("--timesteps", type=int, default=60_000, help="training steps per trial")
    parser.add_argument("--evaluations", type=int, default=4, help="validations per trial")
    parser.add_argument("--eval-episodes", type=int, default=3)
    parser.add_argument("--n-envs", type=int, default=8, help="training environments per trial")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=None, help="seconds for the session")
    parser.add_argument(
        "--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE", help="environment keywords"
    )
    parser.add_argument("--out", default="experiments/results/tune", help="report folder")
    parser.add_argument(
        "--storage",
        default=None,
        help="shared study storage: an RDB URL (sqlite:///..., postgresql://...) or a journal "
        "file path (default: sqlite in --out, one file per id)",
    )
    parser.add_argument("--study-name", default=None, help="study name (default ppo_<env>)")
    parser.add_argument(
        "--n-workers", type=int, default=1, help="local worker processes joining the study"
    )
    parser.add_argument(
        "--report-only", action="store_true", help="rewrite the report of the stored study and stop"
    )


def _env_kwargs(items: Sequence[str] | None) -> dict[str, Any]:
    import yaml

    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise ConfigError(f"--env-kwargs expects key:value pairs, got {item!r}")
        try:
            out[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ConfigError(f"--env-kwargs {key}: cannot parse {value!r}") from None
    return out


def run_from_args(args: argparse.Namespace) -> int:
    """Run ``releq tune`` with parsed arguments; the exit status (0).

    Raises:
        ConfigError: For a bad flag, an unknown id, a storage that cannot be opened or a
            missing stored study (one line naming the input).
    """
    for flag, value in (
        ("--trials", args.trials),
        ("--timesteps", args.timesteps),
        ("--evaluations", args.evaluations),
        ("--eval-episodes", args.eval_episodes),
        ("--n-envs", args.n_envs),
        ("--n-workers", args.n_workers),
    ):
        if value < 1:
            raise ConfigError(f"{flag} must be >= 1, got {value}")
    if args.timeout is not None and not args.timeout > 0:
        raise ConfigError(f"--timeout must be a positive number of seconds, got {args.timeout}")
    import gymnasium as gym

    import releq_gym  # noqa: F401 - registers the ids

    if args.env not in gym.registry:
        raise ConfigError(f"--env {args.env!r}: unknown environment id")
    optuna = _import_optuna()
    out = Path(args.out)
    if args.report_only:
        name, default = study_location(out, args.env)
        name = args.study_name or name
        if args.storage is None and not Path(default.removeprefix("sqlite:///")).is_file():
            raise ConfigError(
                f"--report-only: no stored study {default.removeprefix('sqlite:///')}"
            )
        storage = open_storage(args.storage or default)
        try:
            study = optuna.load_study(study_name=name, storage=storage)
        except KeyError:
            raise ConfigError(
                f"--study-name {name!r}: no such study in {args.storage or default}"
            ) from None
        write_report(study, out, args.env, args.timesteps, args.evaluations, args.eval_episodes)
        return 0
    study = run_study(
        args.env,
        args.trials,
        args.timesteps,
        out,
        n_evaluations=args.evaluations,
        eval_episodes=args.eval_episodes,
        seed=args.seed,
        timeout=args.timeout,
        env_kwargs=_env_kwargs(args.env_kwargs) or None,
        n_envs=args.n_envs,
        storage=args.storage,
        study_name=args.study_name,
        n_workers=args.n_workers,
    )
    complete = [t for t in study.trials if t.state.name == "COMPLETE"]
    if complete:
        print(
            f"best value {study.best_value:.4g} with {study.best_trial.user_attrs['hyperparams']}"
        )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m experiments.tune --env ID --trials N --timesteps T --out DIR``; bad input ends
    with exit status 2 and one line."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.tune", description="Optuna search for PPO (zoo style)."
    )
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_from_args(args)
    except ConfigError as error:
        parser.error(str(error).splitlines()[0])


if __name__ == "__main__":
    raise SystemExit(main())
