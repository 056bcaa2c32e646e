"""Transitional re-exports of the names that moved out of this module (old signatures kept).

The homes are :mod:`agents.hyperparams`, :mod:`agents.env_factory`, :mod:`agents.loading`,
:mod:`agents.callbacks`, :mod:`agents.runs`, :mod:`agents.training`, :mod:`agents.io` and
:mod:`agents.provenance`; import from them. This module is removed once nothing imports it.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any

from .callbacks import frozen_copy as _frozen_copy
from .env_factory import make_eval_env, make_train_env
from .errors import ConfigError
from .hyperparams import LinearSchedule, ProcessedHyperparams, preprocess_hyperparams
from .hyperparams import load_hyperparams as _load_hyperparams_file
from .io import atomic_write_bytes, atomic_write_text, read_yaml
from .loading import SB3Agent, algo_class, load_sb3_agent, resolve_model_path
from .provenance import environment_info
from .runs import run_is_complete
from .training import TrainResult
from .training import train as _train

__all__ = [
    "ConfigError",
    "LinearSchedule",
    "ProcessedHyperparams",
    "SB3Agent",
    "TrainResult",
    "_frozen_copy",
    "algo_class",
    "atomic_write_bytes",
    "atomic_write_text",
    "environment_info",
    "load_hyperparams",
    "load_sb3_agent",
    "make_eval_env",
    "make_train_env",
    "preprocess_hyperparams",
    "read_yaml",
    "resolve_model_path",
    "run_is_complete",
    "train",
]


def _packaged_file(algo: str) -> Path:
    spec = importlib.util.find_spec("experiments")
    if spec is None or not spec.submodule_search_locations:
        raise ConfigError("no hyperparameter file given and the packaged files are not found")
    return Path(list(spec.submodule_search_locations)[0]) / "hyperparams" / f"{algo}.yml"


def load_hyperparams(
    algo: str, env_id: str, path: str | os.PathLike[str] | None = None
) -> dict[str, Any]:
    """The old signature of :func:`agents.hyperparams.load_hyperparams`."""
    return _load_hyperparams_file(path if path is not None else _packaged_file(algo), env_id)


def train(algo: str, env_id: str, out_dir: str | os.PathLike[str], **kwargs: Any) -> TrainResult:
    """:func:`agents.training.train`, reading the packaged file when none is given."""
    if kwargs.get("hyperparams") is None and kwargs.get("hyperparams_file") is None:
        kwargs["hyperparams_file"] = _packaged_file(algo)
    return _train(algo, env_id, out_dir, **kwargs)
