"""Helpers shared by the ``releq`` subcommands: the usage error, ``key:value`` lists, env-id checks.

Nothing here imports Gymnasium, Stable-Baselines3 or torch at module level.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Sequence
from typing import Any

__all__ = [
    "UsageError",
    "add_common_arguments",
    "check_env_id",
    "finite_or_none",
    "parse_key_values",
    "progress_enabled",
]


class UsageError(ValueError):
    """A bad argument of the command line: reported in one line with exit status 2."""


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    """``--no-progress`` on a subcommand's parser."""
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def progress_enabled(args: argparse.Namespace) -> bool:
    """Whether progress bars are shown (``--no-progress`` not given)."""
    return not getattr(args, "no_progress", False)


#: A number in exponent notation without a dot (``1e-3``, ``5E8``), which YAML 1.1 reads as a string.
_EXPONENT_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def parse_key_values(items: Sequence[str] | None, option: str) -> dict[str, Any]:
    """Parse zoo-style ``key:value`` items; values are read as YAML (``0.5``, ``true``, ``[1, 2]``).

    A value in exponent notation (``1e-3``, ``1e308``) is a float, as in YAML 1.2 and Python.

    Args:
        items: The items as given on the command line (``None``: none).
        option: The option's name, for the error message.

    Raises:
        UsageError: Naming the option and the item, for an item without ``:`` or a key given twice
            or a value that is not valid YAML.
    """
    import yaml

    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition(":")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"{option} expects key:value pairs, got {item!r}")
        if key in out:
            raise UsageError(f"{option}: key {key!r} given twice")
        if _EXPONENT_NUMBER.match(value.strip()):
            out[key] = float(value)
            continue
        try:
            out[key] = yaml.safe_load(value)
        except yaml.YAMLError as error:
            raise UsageError(f"{option} {key}: cannot parse {value!r}") from error
    return out


def check_env_id(env_id: str, option: str = "--env") -> None:
    """Raise :class:`UsageError` unless ``env_id`` is a registered Gymnasium id.

    The message lists the project's ids.
    """
    import gymnasium as gym

    import releq_gym

    if env_id not in gym.registry:
        known = ", ".join(releq_gym.env_ids())
        raise UsageError(f"{option}: unknown environment id {env_id!r} (releq ids: {known})")


def finite_or_none(value: Any) -> Any:
    """``None`` for a non-finite float (JSON has no ``inf``/``nan``), the value otherwise."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
