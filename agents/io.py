"""Files that are never half-written: atomic writes and YAML reading with errors that name the file.

Every file the project writes goes through :func:`atomic_write_bytes`: the data is written to a
temporary file in the same folder, flushed to disk and moved into place with :func:`os.replace`, so
a reader sees either the old or the new content, never a partial one, whatever interrupts the
writer.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError

__all__ = [
    "atomic_savefig",
    "atomic_write_bytes",
    "atomic_write_text",
    "read_json",
    "read_yaml",
]


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and :func:`os.replace`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_savefig(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> None:
    """``fig.savefig(path, **kwargs)`` atomically (the format follows ``path``'s suffix)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format=Path(path).suffix.lstrip(".") or "png", **kwargs)
    atomic_write_bytes(path, buffer.getvalue())


def read_yaml(file: str | os.PathLike[str], what: str) -> Any:
    """Parse a YAML file; :class:`ConfigError` naming the file if it is missing or invalid."""
    file = Path(file)
    if not file.is_file():
        raise ConfigError(f"{what} not found: {file}")
    try:
        return yaml.safe_load(file.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        first = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ConfigError(f"{file}: invalid YAML ({first})") from error


def read_json(file: str | os.PathLike[str], what: str, recovery: str = "") -> Any:
    """Parse a JSON file; :class:`ConfigError` naming the file (and ``recovery``, how to recover)
    if it is missing, unreadable or invalid."""
    file = Path(file)
    hint = f"; {recovery}" if recovery else ""
    if not file.is_file():
        raise ConfigError(f"{what} not found: {file}{hint}")
    try:
        return json.loads(file.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ConfigError(f"{file}: invalid {what} ({error}){hint}") from None
    except OSError as error:
        raise ConfigError(f"{file}: cannot read {what} ({error.strerror}){hint}") from None
