"""The files of one training run directory, its lock, and the checks made on resume.

Run directory (``releq train --out DIR``)
-----------------------------------------
* ``config.yml`` -- the exact configuration: algorithm, env id, seed, timesteps, the hyperparameters
  as read and as used, env kwargs, evaluation settings, package versions, git commit, command.
* ``model.zip`` and ``vecnormalize.pkl`` -- the final model and normalisation statistics.
* ``best_model.zip`` / ``best_vecnormalize.pkl`` -- best mean validation return (zoo convention).
* ``evaluations.npz`` -- periodic validation: ``timesteps``, ``results`` (returns, one row per
  evaluation), ``ep_lengths``, ``final_speed_errors``.
* ``checkpoints/`` -- ``model_<n>.zip``, ``vecnormalize_<n>.pkl``, ``replay_buffer_<n>.pkl`` (off-
  policy algorithms) of the last two checkpoints, and ``checkpoint.json`` naming the last one.
  Every file is written to a temporary name and moved into place with :func:`os.replace`;
  ``checkpoint.json`` is replaced last, so it never names a partial file.
* ``tb/`` -- TensorBoard logs; ``run.json`` -- status (``complete``), timesteps and wall time.
* ``train.lock`` -- present while a training process works in the directory.
* the zoo's files (:mod:`agents.zoo`): ``<env>.zip``, ``<env>/config.yml``, ``<env>/args.yml``,
  ``<env>/vecnormalize.pkl``.

Guarantees
----------
* One training process per directory: :class:`RunLock` creates ``train.lock`` with
  ``O_CREAT | O_EXCL``; a second process fails at once with :class:`~agents.errors.RunLockedError`
  naming the holder's pid. The lock is removed on exit; a lock left by a process that no longer
  runs (same host) is taken over.
* Resume compares the algorithm, env id, seed, hyperparameters and env kwargs with ``config.yml``
  and refuses (naming what differs) if any differs -- also for a complete run.
* Damaged files are named with the way to recover; a damaged last checkpoint makes resume fall back
  to the previous complete one with a warning (:class:`RunRecoveryWarning`).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import socket
import time
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .errors import ConfigError, RunLockedError
from .io import atomic_write_bytes, atomic_write_text, read_yaml

__all__ = [
    "IDENTITY_KEYS",
    "RunLock",
    "RunRecoveryWarning",
    "TrainingRun",
    "jsonable",
    "run_is_complete",
]

#: The keys of ``config.yml`` a resumed run must match.
IDENTITY_KEYS: tuple[str, ...] = ("algo", "env_id", "seed", "hyperparams", "env_kwargs")
#: Checkpoints kept on disk (the last one and its predecessor, the fallback).
KEEP_CHECKPOINTS: int = 2
_EVALUATION_KEYS = ("timesteps", "results", "ep_lengths", "final_speed_errors")


class RunRecoveryWarning(UserWarning):
    """A damaged run file was skipped or replaced; the message names it."""


def jsonable(value: Any) -> Any:
    """``value`` with tuples as lists, numpy scalars as numbers and other objects as ``repr``."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    return repr(value)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunLock:
    """``<run>/train.lock``: exclusive ownership of a run directory by one process.

    Use as a context manager; :meth:`acquire` raises :class:`RunLockedError` if another live
    process holds it.
    """

    #: Seconds after which an unreadable lock file counts as stale.
    STALE_UNREADABLE_SECONDS: float = 30.0

    def __init__(self, run_dir: str | os.PathLike[str]) -> None:
        self.path = Path(run_dir) / "train.lock"
        self.held = False

    def _holder(self) -> tuple[int | None, str | None]:
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            return int(data["pid"]), str(data["host"])
        except (OSError, ValueError, KeyError, TypeError):
            return None, None

    def acquire(self) -> None:
        """Take the lock (or raise :class:`RunLockedError`)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        record = json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "time": time.time()})
        for _attempt in range(3):
            try:
                handle = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                pid, host = self._holder()
                if pid is not None and host == socket.gethostname() and not _pid_alive(pid):
                    self._remove_stale(f"of process {pid}, which no longer runs")
                    continue
                if pid is None:
                    with contextlib.suppress(OSError):
                        age = time.time() - self.path.stat().st_mtime
                        if age > self.STALE_UNREADABLE_SECONDS:
                            self._remove_stale("that is unreadable")
                            continue
                who = f"process {pid} on {host}" if pid is not None else "another process"
                raise RunLockedError(
                    f"{self.path.parent} is in use by {who} (lock file {self.path}); wait for it "
                    "to finish or choose another --out"
                ) from None
            with os.fdopen(handle, "w", encoding="utf-8") as stream:
                stream.write(record)
            self.held = True
            return
        raise RunLockedError(f"cannot take the lock {self.path}; another process keeps taking it")

    def _remove_stale(self, why: str) -> None:
        warnings.warn(
            f"removing the stale lock {self.path} {why}", RunRecoveryWarning, stacklevel=3
        )
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()

    def release(self) -> None:
        """Remove the lock file if this process holds it."""
        if self.held:
            pid, _host = self._holder()
            if pid in (None, os.getpid()):
                with contextlib.suppress(FileNotFoundError):
                    self.path.unlink()
            self.held = False

    def __enter__(self) -> RunLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


class TrainingRun:
    """The files of one run directory (see the module docstring)."""

    def __init__(self, out_dir: str | os.PathLike[str]) -> None:
        self.out_dir = Path(out_dir)
        self.ckpt_dir = self.out_dir / "checkpoints"
        self.config_file = self.out_dir / "config.yml"
        self.evaluations: dict[str, list[Any]] = {key: [] for key in _EVALUATION_KEYS}

    # -- config
    def read_config(self) -> dict[str, Any] | None:
        """``config.yml`` (``None`` if absent); :class:`ConfigError` naming it if damaged."""
        if not self.config_file.is_file():
            return None
        data = read_yaml(self.config_file, "run config")
        if not isinstance(data, dict):
            raise ConfigError(
                f"{self.config_file}: damaged run config (not a mapping); restore it or start "
                "a new run in another --out"
            )
        return data

    def write_config(self, config: Mapping[str, Any]) -> None:
        """Write ``config.yml`` atomically."""
        atomic_write_text(self.config_file, yaml.safe_dump(dict(config), sort_keys=False))

    def check_identity(self, identity: Mapping[str, Any]) -> None:
        """Raise :class:`ConfigError` naming every key of ``identity`` that differs from
        ``config.yml``."""
        saved = self.read_config()
        if saved is None:
            return
        differences = []
        for key, value in identity.items():
            old = saved.get(key)
            if old == value:
                continue
            if isinstance(old, dict) and isinstance(value, dict):
                keys = sorted(k for k in set(old) | set(value) if old.get(k) != value.get(k))
                detail = f"keys {', '.join(map(str, keys))}"
            else:
                detail = f"saved {old!r}, given {value!r}"
            differences.append(f"{key} differs from its config.yml ({detail})")
        if differences:
            raise ConfigError(
                f"cannot resume {self.out_dir}: {'; '.join(differences)}; use the run's settings "
                "or choose another --out"
            )

    # -- status
    def read_status(self) -> dict[str, Any]:
        """``run.json`` (``{}`` if absent; a damaged one is set aside with a warning)."""
        file = self.out_dir / "run.json"
        if not file.is_file():
            return {}
        try:
            data = json.loads(file.read_text(encoding="utf-8"))
            if not isinstance(data, dict):
                raise ValueError("not a mapping")
            return data
        except (ValueError, UnicodeDecodeError) as error:
            aside = file.with_name("run.json.damaged")
            os.replace(file, aside)
            warnings.warn(
                f"{file} is damaged ({error}); moved to {aside.name} and continuing from the "
                "checkpoint (the wall time of earlier sessions is not counted)",
                RunRecoveryWarning,
                stacklevel=2,
            )
            return {}

    def write_status(self, status: Mapping[str, Any]) -> None:
        """Write ``run.json`` atomically."""
        atomic_write_text(self.out_dir / "run.json", json.dumps(dict(status), indent=2))

    # -- evaluations
    def load_evaluations(self, up_to: int) -> None:
        """Load ``evaluations.npz`` keeping evaluations at or before ``up_to`` timesteps."""
        file = self.out_dir / "evaluations.npz"
        if not file.is_file():
            return
        try:
            with np.load(file) as data:
                keep = data["timesteps"] <= up_to
                loaded = {k: data[k][keep] for k in _EVALUATION_KEYS if k in data}
        except (OSError, ValueError, KeyError, EOFError) as error:
            aside = file.with_name("evaluations.npz.damaged")
            os.replace(file, aside)
            warnings.warn(
                f"{file} is damaged ({type(error).__name__}); moved to {aside.name}, the "
                "validation history restarts",
                RunRecoveryWarning,
                stacklevel=2,
            )
            return
        for key, rows in loaded.items():
            self.evaluations[key] = [np.asarray(row) for row in rows]
        self.evaluations["timesteps"] = [int(t) for t in loaded["timesteps"]]

    def save_evaluations(self) -> None:
        """Write ``evaluations.npz`` atomically."""
        buffer = io.BytesIO()
        arrays: dict[str, Any] = {k: np.asarray(v) for k, v in self.evaluations.items()}
        np.savez(buffer, **arrays)
        atomic_write_bytes(self.out_dir / "evaluations.npz", buffer.getvalue())

    # -- checkpoints
    def write_checkpoint(self, steps: int, files: Mapping[str, str]) -> None:
        """Name ``files`` (already in ``checkpoints/``) as the last checkpoint; keep the one
        before it and delete older ones."""
        atomic_write_text(
            self.ckpt_dir / "checkpoint.json",
            json.dumps({"timesteps": int(steps), "files": dict(files)}, indent=2),
        )
        kept = sorted(self._checkpoint_steps(), reverse=True)[:KEEP_CHECKPOINTS]
        if steps not in kept:
            kept = [steps, *kept[: KEEP_CHECKPOINTS - 1]]
        for path in self.ckpt_dir.iterdir():
            match = re.fullmatch(r"(model|vecnormalize|replay_buffer)_(\d+)\.(zip|pkl)", path.name)
            if match and int(match.group(2)) not in kept:
                path.unlink(missing_ok=True)

    def _checkpoint_steps(self) -> set[int]:
        if not self.ckpt_dir.is_dir():
            return set()
        return {
            int(m.group(1))
            for p in self.ckpt_dir.iterdir()
            if (m := re.fullmatch(r"model_(\d+)\.zip", p.name))
        }

    def read_checkpoint(self) -> dict[str, Any] | None:
        """The record of ``checkpoint.json`` (``None`` if absent or damaged, with a warning)."""
        file = self.ckpt_dir / "checkpoint.json"
        if not file.is_file():
            return None
        try:
            data = json.loads(file.read_text(encoding="utf-8"))
            int(data["timesteps"])
            if not isinstance(data["files"], dict) or "model" not in data["files"]:
                raise ValueError("no model file named")
            return dict(data)
        except (ValueError, KeyError, TypeError, UnicodeDecodeError) as error:
            warnings.warn(
                f"{file} is damaged ({error}); looking for the checkpoint files themselves",
                RunRecoveryWarning,
                stacklevel=2,
            )
            return None

    def checkpoint_candidates(self) -> list[dict[str, Any]]:
        """The checkpoints to resume from, best first: the one ``checkpoint.json`` names, then
        every ``model_<n>.zip`` in ``checkpoints/`` by decreasing ``n``, with its companions."""
        candidates: list[dict[str, Any]] = []
        named = self.read_checkpoint()
        if named is not None:
            candidates.append(named)
        for steps in sorted(self._checkpoint_steps(), reverse=True):
            if named is not None and int(named["timesteps"]) == steps:
                continue
            files = {"model": f"model_{steps}.zip"}
            for kind in ("vecnormalize", "replay_buffer"):
                if (self.ckpt_dir / f"{kind}_{steps}.pkl").is_file():
                    files[kind] = f"{kind}_{steps}.pkl"
            candidates.append({"timesteps": steps, "files": files})
        return candidates

    def clear_partial(self) -> None:
        """Remove the validation files of a run that has no checkpoint (a fresh start)."""
        import shutil

        for stale in ("evaluations.npz", "best_model.zip", "best_vecnormalize.pkl", "tb"):
            target = self.out_dir / stale
            if target.is_dir():
                shutil.rmtree(target)
            else:
                target.unlink(missing_ok=True)


def run_is_complete(out_dir: str | os.PathLike[str]) -> bool:
    """Whether ``out_dir`` holds a finished training run (``run.json`` says ``complete``)."""
    file = Path(out_dir) / "run.json"
    if not file.is_file():
        return False
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError, OSError):
        return False
    return isinstance(data, dict) and bool(data.get("complete"))
