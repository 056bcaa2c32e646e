"""The run layout of rl-baselines3-zoo, written beside ours and read back.

The zoo keeps a run in ``<log folder>/<algo>/<env id>_<n>/``::

    <env id>.zip                  final model
    best_model.zip                best validation model
    evaluations.npz               periodic validation (timesteps, results, ep_lengths)
    <env id>/config.yml           the unprocessed hyperparameters (``normalize`` among them)
    <env id>/args.yml             the command-line arguments (algo, env, env_kwargs, seed, ...)
    <env id>/vecnormalize.pkl     VecNormalize statistics (when ``normalize``)

``rl_zoo3.enjoy``, ``rl_zoo3.record_video`` and ``rl_zoo3.plots.all_plots`` find a run through this
layout. :func:`write_zoo_files` adds the zoo-named files to a run directory of
:func:`agents.training.train` (hard links where the file system allows, else copies), and
:func:`next_zoo_run_dir` gives the zoo's next ``<env id>_<n>`` folder. :func:`read_zoo_yaml` reads the
zoo's own YAML files, which it writes as tagged ``OrderedDict`` objects, without running any of
their tags other than that one.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError
from .io import atomic_write_text

__all__ = [
    "find_zoo_model",
    "next_zoo_run_dir",
    "read_zoo_yaml",
    "write_zoo_files",
    "zoo_run_env",
]

_ORDERED_DICT_TAG = "tag:yaml.org,2002:python/object/apply:collections.OrderedDict"


class _ZooLoader(yaml.SafeLoader):
    """A safe loader that also reads the zoo's ``!!python/object/apply:collections.OrderedDict``."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[Any, Any]:
    if not isinstance(node, yaml.SequenceNode) or len(node.value) != 1:
        raise yaml.constructor.ConstructorError(
            None, None, "malformed OrderedDict", node.start_mark
        )
    pairs = loader.construct_sequence(node.value[0], deep=True)
    out: dict[Any, Any] = {}
    for pair in pairs:
        if not (isinstance(pair, list) and len(pair) == 2):
            raise yaml.constructor.ConstructorError(
                None, None, "OrderedDict items must be [key, value] pairs", node.start_mark
            )
        out[pair[0]] = pair[1]
    return out


_ZooLoader.add_constructor(_ORDERED_DICT_TAG, _ordered_dict)


def read_zoo_yaml(file: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a zoo ``config.yml`` / ``args.yml`` (plain or ``OrderedDict``-tagged) as a dict.

    Raises:
        ConfigError: Naming the file, if it is unreadable, invalid, or not a mapping.
    """
    path = Path(file)
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=_ZooLoader)  # noqa: S506
    except OSError as error:
        raise ConfigError(f"{path}: cannot read ({error.strerror})") from None
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        first = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ConfigError(
            f"{path}: invalid YAML ({first}); restore the file or retrain the run"
        ) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping, got {type(data).__name__}")
    return data


def _largest_run_id(base: Path, env_id: str) -> int:
    pattern = re.compile(re.escape(env_id) + r"_(\d+)$")
    largest = 0
    if base.is_dir():
        for child in base.iterdir():
            match = pattern.match(child.name)
            if match and child.is_dir():
                largest = max(largest, int(match.group(1)))
    return largest


def next_zoo_run_dir(log_folder: str | os.PathLike[str], algo: str, env_id: str) -> Path:
    """The zoo's next run folder ``<log_folder>/<algo>/<env_id>_<n+1>`` (``n`` the largest so far)."""
    base = Path(log_folder) / algo
    return base / f"{env_id}_{_largest_run_id(base, env_id) + 1}"


def zoo_run_env(directory: Path, env_id: str | None = None) -> str | None:
    """The env id of a zoo-layout run directory (``<env>.zip`` beside a folder ``<env>/``)."""
    if not directory.is_dir():
        return None
    names = sorted(
        p.stem
        for p in directory.glob("*.zip")
        if (directory / p.stem).is_dir()
        and any((directory / p.stem / f).is_file() for f in ("config.yml", "args.yml"))
    )
    if env_id is not None:
        return env_id if env_id in names else None
    return names[0] if len(names) == 1 else None


def find_zoo_model(folder: Path, algo: str | None, env_id: str | None) -> tuple[Path, Path] | None:
    """A zoo model under ``folder``: the run itself, ``<folder>/<algo>/`` or ``<folder>`` as a log
    folder (the latest ``<env_id>_<n>``, as ``rl_zoo3.enjoy`` picks it).

    Returns:
        ``(model.zip, stats folder <run>/<env>)`` or ``None``.
    """
    env = zoo_run_env(folder, env_id)
    if env is not None:
        return folder / f"{env}.zip", folder / env
    if env_id is None:
        return None
    for base in ([folder / algo] if algo else []) + [folder]:
        number = _largest_run_id(base, env_id)
        run = base / f"{env_id}_{number}"
        if number >= 1 and zoo_run_env(run, env_id) is not None:
            return run / f"{env_id}.zip", run / env_id
    return None


def _link_or_copy(source: Path, target: Path) -> None:
    """Make ``target`` hold ``source``'s content atomically (a hard link, else a copy)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=".tmp", dir=target.parent
    )
    os.close(handle)
    try:
        os.unlink(temporary)
        try:
            os.link(source, temporary)
        except OSError:
            shutil.copyfile(source, temporary)
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return repr(value)


def write_zoo_files(
    run_dir: Path,
    *,
    algo: str,
    env_id: str,
    seed: int,
    timesteps: int,
    hyperparams: Mapping[str, Any],
    normalize_kwargs: Mapping[str, Any] | None,
    env_kwargs: Mapping[str, Any],
) -> None:
    """Add the zoo-named files of a finished run beside ours (see the module docstring).

    ``<env>.zip`` and ``<env>/vecnormalize.pkl`` hold the same bytes as ``model.zip`` and
    ``vecnormalize.pkl``. ``<env>/config.yml`` holds the hyperparameters as read, with
    ``normalize`` written as a mapping (or ``false``) so that the zoo never evaluates a string of
    ours; ``<env>/args.yml`` the arguments the zoo's scripts read.
    """
    stats = run_dir / env_id
    _link_or_copy(run_dir / "model.zip", run_dir / f"{env_id}.zip")
    if (run_dir / "vecnormalize.pkl").is_file():
        _link_or_copy(run_dir / "vecnormalize.pkl", stats / "vecnormalize.pkl")
    config = _plain(dict(hyperparams))
    config["normalize"] = (
        {k: v for k, v in _plain(dict(normalize_kwargs)).items() if k != "gamma"}
        if normalize_kwargs is not None
        else False
    )
    if normalize_kwargs is not None and not config["normalize"]:
        config["normalize"] = True
    config["env_kwargs"] = _plain(dict(env_kwargs))
    atomic_write_text(stats / "config.yml", yaml.safe_dump(config, sort_keys=True))
    args = {
        "algo": algo,
        "env": env_id,
        "env_kwargs": _plain(dict(env_kwargs)),
        "seed": seed,
        "n_timesteps": timesteps,
        "gym_packages": ["releq_gym"],
    }
    atomic_write_text(stats / "args.yml", yaml.safe_dump(args, sort_keys=True))
