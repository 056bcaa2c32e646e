"""The exceptions of the upper layer that the CLI reports in one line (exit status 2)."""

from __future__ import annotations

__all__ = ["ConfigError", "RunLockedError"]


class ConfigError(ValueError):
    """A configuration (hyperparameter file, benchmark config, run directory) is invalid.

    The message names the file or key and says what is wrong with it.
    """


class RunLockedError(ConfigError):
    """Another live process is training into the same run directory (``train.lock``)."""
