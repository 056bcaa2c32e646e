"""The packaged data of the upper layer, found by name in any install (editable or not).

* ``hyperparams/<algo>.yml`` -- training hyperparameters keyed by env id (rl-baselines3-zoo format);
* ``configs/<name>.yaml`` -- benchmark configurations, reachable as ``--config <name>``;
* ``results/`` -- the committed results of the repository (in a checkout or an editable install;
  the figure scripts' default output folder, :func:`packaged_path`).

Files are located with :mod:`importlib.resources`, so they are found from any working directory.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from agents.errors import ConfigError

__all__ = ["config_names", "hyperparams_file", "packaged_path", "resolve_config"]


def packaged_path(*parts: str) -> Path:
    """The path of a file shipped inside the ``experiments`` package."""
    root = resources.files("experiments")
    return Path(str(root.joinpath(*parts)))


def hyperparams_file(algo: str) -> Path:
    """The packaged hyperparameter file of ``algo`` (``experiments/hyperparams/<algo>.yml``)."""
    return packaged_path("hyperparams", f"{algo}.yml")


def config_names(kind: str = "configs") -> list[str]:
    """Names of the packaged configurations in ``experiments/<kind>/`` (without ``.yaml``)."""
    folder = packaged_path(kind)
    if not folder.is_dir():
        return []
    return sorted(p.stem for p in folder.glob("*.yaml"))


def resolve_config(name_or_path: str | os.PathLike[str], kind: str = "configs") -> Path:
    """A configuration by packaged name (``smoke``) or by path (``my.yaml``).

    Raises:
        ConfigError: Naming the argument and the packaged names, if it is neither.
    """
    text = os.fspath(name_or_path)
    path = Path(text)
    if path.is_file():
        return path
    if path.suffix not in (".yaml", ".yml") and os.sep not in text:
        candidate = packaged_path(kind, f"{text}.yaml")
        if candidate.is_file():
            return candidate
    names = ", ".join(config_names(kind)) or "none"
    raise ConfigError(
        f"--config {text!r}: no such file and no packaged config of that name ({names})"
    )
