"""The benchmark's output directory: which cells are done, the session log, the failure list.

Layout of ``--out``::

    config.yaml                      the config of the last session (copied)
    runs/<label>/<env>/seed_<s>/     a trained agent's training run, plus evaluation.json
    runs/<label>/<env>/evaluation.json   an agent without training
    sessions.json                    one entry per session, its wall time updated as it goes
    failures.json                    the cells that raised in the last session
    benchmark.csv, benchmark.md, episodes.csv   the tables

Every file is written atomically (:mod:`agents.io`), by the driving process only (the cells write
inside their own run directory), so backends that run cells elsewhere see the same layout.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.errors import ConfigError
from agents.io import atomic_write_text

from .config import RunSpec

__all__ = [
    "SessionLog",
    "evaluation_file",
    "load_evaluations",
    "read_failures",
    "read_sessions",
    "run_done",
    "wall_note",
    "write_failures",
]


def evaluation_file(spec: RunSpec, out: Path) -> Path:
    """The ``evaluation.json`` of a cell."""
    return spec.directory(out) / "evaluation.json"


def run_done(spec: RunSpec, out: Path) -> bool:
    """Whether ``spec``'s evaluation exists with the same fingerprint."""
    file = evaluation_file(spec, out)
    if not file.is_file():
        return False
    try:
        record = json.loads(file.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError):
        return False  # rerun: the cell rewrites it
    return isinstance(record, dict) and record.get("fingerprint") == spec.fingerprint()


def load_evaluations(runs: Sequence[RunSpec], out: Path) -> list[dict[str, Any]]:
    """The evaluation records of the cells that are done, in the order of ``runs``."""
    records = []
    for spec in runs:
        if run_done(spec, out):
            record = json.loads(evaluation_file(spec, out).read_text(encoding="utf-8"))
            record["trained"] = spec.agent.trained
            records.append(record)
    return records


def _read_json_list(file: Path) -> list[Any]:
    if not file.is_file():
        return []
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ConfigError(
            f"{file}: not valid JSON ({error}); delete it to start its record afresh"
        ) from None
    if not isinstance(data, list):
        raise ConfigError(f"{file}: expected a JSON list; delete it to start its record afresh")
    return data


def read_sessions(out: Path) -> list[dict[str, Any]]:
    """The session log of ``out`` (empty if there is none)."""
    return _read_json_list(out / "sessions.json")


def read_failures(out: Path) -> list[dict[str, str]]:
    """The failures of the last session (empty if there is none)."""
    return _read_json_list(out / "failures.json")


def write_failures(out: Path, failures: Sequence[Mapping[str, str]]) -> None:
    """Replace ``failures.json``."""
    atomic_write_text(out / "failures.json", json.dumps(list(failures), indent=1))


def wall_note(sessions: Sequence[Mapping[str, Any]]) -> str:
    """``"12.3 min over 2 sessions (1 interrupted) with --jobs [2]"`` (seconds under a minute), or
    ``""`` without sessions."""
    if not sessions:
        return ""
    seconds = float(sum(float(s.get("seconds", 0.0)) for s in sessions))
    jobs = sorted({int(s.get("jobs", 1)) for s in sessions})
    backends = sorted({str(s.get("backend", "local")) for s in sessions})
    interrupted = sum(not s.get("finished", True) for s in sessions)
    n = len(sessions)
    took = f"{seconds / 60:.1f} min" if seconds >= 60 else f"{seconds:.1f} s"
    note = f"{took} over {n} session{'s' if n != 1 else ''}"
    if interrupted:
        note += f" ({interrupted} interrupted)"
    note += f" with --jobs {jobs}"
    if backends != ["local"]:
        note += f", backend {', '.join(backends)}"
    return note


class SessionLog:
    """This session's entry in ``sessions.json``, rewritten atomically as the session goes.

    :meth:`start` appends the entry; :meth:`update` (after each cell, and every
    ``heartbeat`` seconds from a background thread) records the wall time so far; :meth:`finish`
    marks it finished. A session that is interrupted or killed keeps the time it had recorded,
    so the benchmark's wall time counts every session that did work.
    """

    def __init__(self, out: Path, jobs: int, backend: str, heartbeat: float = 15.0) -> None:
        self.file = out / "sessions.json"
        self.jobs = jobs
        self.backend = backend
        self.heartbeat = heartbeat
        self.executed = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._start = 0.0
        self._sessions: list[dict[str, Any]] = []
        self._entry: dict[str, Any] = {}

    def start(self, planned: int) -> None:
        """Append this session's entry and start the heartbeat."""
        self._sessions = read_sessions(self.file.parent)
        self._start = time.perf_counter()
        self._entry = {
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "seconds": 0.0,
            "runs_planned": planned,
            "runs_executed": 0,
            "jobs": self.jobs,
            "backend": self.backend,
            "finished": False,
        }
        self._sessions.append(self._entry)
        self._write()
        if self.heartbeat > 0:
            self._thread = threading.Thread(target=self._beat, daemon=True)
            self._thread.start()

    def _beat(self) -> None:
        while not self._stop.wait(self.heartbeat):
            self.update()

    def _write(self) -> None:
        atomic_write_text(self.file, json.dumps(self._sessions, indent=1))

    def update(self, executed: int | None = None) -> None:
        """Record the wall time so far (and the number of cells executed, if given)."""
        with self._lock:
            if executed is not None:
                self.executed = executed
            self._entry["seconds"] = round(time.perf_counter() - self._start, 1)
            self._entry["runs_executed"] = self.executed
            self._write()

    def finish(self, finished: bool) -> None:
        """Stop the heartbeat and write the final entry (``finished=False``: interrupted)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        with self._lock:
            self._entry["finished"] = finished
        self.update()
