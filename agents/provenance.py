"""Provenance collected in one place: machine, processor, package versions, git commit, command.

Every record the project writes (run configs, evaluation records, benchmark tables, performance
tables) takes its provenance from :func:`environment_info`.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["environment_info"]


def _git(*args: str) -> str | None:
    root = Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(
            ["git", *args], cwd=root, capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def cpu_caches(root: str = "/sys/devices/system/cpu/cpu0/cache") -> dict[str, str]:
    """The first processor's caches as Linux reports them (``{"L1d": "48K", "L1i": "32K", "L2":
    "1024K", "L3": "32768K"}``; each the size one core sees, so that benchmark ratios that depend
    on what fits in a cache can be read), or ``{}`` where ``root`` does not exist."""
    caches: dict[str, str] = {}
    try:
        entries = sorted(Path(root).glob("index*"))
        for entry in entries:
            level = (entry / "level").read_text(encoding="utf-8").strip()
            kind = (entry / "type").read_text(encoding="utf-8").strip()
            size = (entry / "size").read_text(encoding="utf-8").strip()
            suffix = {"Data": "d", "Instruction": "i"}.get(kind, "")
            caches[f"L{level}{suffix}"] = size
    except OSError:
        return {}
    return caches


def environment_info() -> dict[str, Any]:
    """Machine, package versions and git commit, for configs and benchmark tables."""
    from importlib import metadata

    from releq_gym._numba import vector_width

    versions: dict[str, str] = {"python": platform.python_version()}
    for dist in (
        "releq_gym",
        "stable_baselines3",
        "torch",
        "gymnasium",
        "numpy",
        "scipy",
        "numba",
        "optuna",
    ):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no")
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "machine": {
            "hostname": platform.node(),
            "platform": platform.platform(),
            "cpu": cpu,
            "cpu_count": os.cpu_count(),
            "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
            "numba_vectors": vector_width(),
            "caches": cpu_caches(),
        },
        "versions": versions,
        "git_commit": commit,
        "git_dirty": bool(status) if status is not None else None,
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }
