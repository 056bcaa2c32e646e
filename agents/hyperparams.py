"""Hyperparameters in rl-baselines3-zoo format: reading the YAML file and turning an entry into
Stable-Baselines3 constructor arguments.

A hyperparameter file holds one entry per environment id::

    ReleqSatellite-v0:
      n_timesteps: !!float 2e5
      policy: MlpPolicy
      n_envs: 8
      normalize: "dict(norm_obs=True, norm_reward=True)"   # or true / false / a mapping
      env_kwargs: {}                                       # passed to the environment
      policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
      learning_rate: lin_3e-4                              # the zoo's linear schedule
      gamma: 0.999
      env_wrapper:                                         # optional, the training env only
        - releq_gym.wrappers.RandomizedParameters: {widths: {inertia: 0.1}}
        - releq_gym.wrappers.ObservationNoise: {xi: 0.003, pose: 0.003}
      ...                                                  # any other algorithm keyword

As in the zoo, ``policy_kwargs``, ``replay_buffer_kwargs``, ``normalize`` and ``env_kwargs`` may be
strings of Python; they are read by :func:`agents.expressions.parse_expression`, which accepts the
zoo's forms only and never executes the text. ``lin_<x>`` (``x`` finite and positive) gives a
linear schedule for ``learning_rate``, ``clip_range`` and ``clip_range_vf``;
``env_wrapper`` (the zoo's forms: a wrapper name, or a list of names and ``{name: kwargs}``
mappings, applied innermost first) is read by :func:`parse_env_wrapper` into
:attr:`ProcessedHyperparams.env_wrapper`; the names are resolved when the training environment is
built (:func:`agents.env_factory.resolve_wrapper`);
``noise_type``/``noise_std`` build the action noise of the off-policy algorithms; the VecNormalize
discount is the algorithm's ``gamma``.

The file to read is always given by the caller (the packaged files are found by
``experiments.data.hyperparams_file``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .expressions import parse_expression
from .io import read_yaml

__all__ = [
    "BOUNDS",
    "EXPRESSION_KEYS",
    "LinearSchedule",
    "ProcessedHyperparams",
    "SCHEDULE_KEYS",
    "UNSUPPORTED_KEYS",
    "check_bounds",
    "WrapperSpec",
    "load_hyperparams",
    "parse_env_wrapper",
    "preprocess_hyperparams",
]

#: Keys whose string values are read by :func:`agents.expressions.parse_expression`.
EXPRESSION_KEYS: tuple[str, ...] = ("policy_kwargs", "replay_buffer_kwargs")
#: Keys that accept a ``lin_<x>`` schedule.
SCHEDULE_KEYS: tuple[str, ...] = ("learning_rate", "clip_range", "clip_range_vf")
#: Zoo keys that need code of the zoo and are refused.
UNSUPPORTED_KEYS: tuple[str, ...] = (
    "frame_stack",
    "vec_env_wrapper",
    "callback",
    "eval_env_wrapper",
    "replay_buffer_class",
)


def load_hyperparams(file: str | os.PathLike[str], env_id: str) -> dict[str, Any]:
    """Read the hyperparameters of ``env_id`` from a zoo-format YAML file.

    Args:
        file: The YAML file (e.g. ``experiments.data.hyperparams_file("ppo")``).
        env_id: Environment id, the key in the file.

    Returns:
        The entry, unprocessed (strings kept), as a plain dict.

    Raises:
        ConfigError: If the file is missing or malformed or has no entry for ``env_id``.
    """
    if file is None:
        raise ConfigError("load_hyperparams: the hyperparameter file must be given")
    path = Path(file)
    data = read_yaml(path, "hyperparameter file")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of env ids to hyperparameters")
    if env_id not in data:
        known = ", ".join(sorted(map(str, data))) or "none"
        raise ConfigError(f"{path}: no hyperparameters for {env_id!r} (has: {known})")
    entry = data[env_id]
    if not isinstance(entry, dict):
        raise ConfigError(f"{path}: entry {env_id!r} must be a mapping")
    return dict(entry)


class LinearSchedule:
    """The zoo's ``lin_<x>`` schedule: ``progress_remaining * initial_value`` (picklable).

    Args:
        initial_value: Value at the start of training.
    """

    def __init__(self, initial_value: float) -> None:
        self.initial_value = float(initial_value)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial_value

    def __repr__(self) -> str:
        return f"lin_{self.initial_value:g}"


#: One training-environment wrapper: ``(name, keywords)`` as written in ``env_wrapper``.
WrapperSpec = tuple[str, dict[str, Any]]


def parse_env_wrapper(value: Any) -> tuple[WrapperSpec, ...]:
    """The zoo's ``env_wrapper`` value as ``((name, kwargs), ...)``, innermost wrapper first.

    Accepted forms (those of rl-baselines3-zoo's ``get_wrapper_class``): ``None`` (no wrapper), a
    name, a ``{name: kwargs}`` mapping with one key, or a list of names and such mappings.
    ``kwargs`` is a mapping with string keys, or ``None`` for none. The names are not resolved
    here (see :func:`agents.env_factory.resolve_wrapper`).

    Raises:
        ConfigError: Naming ``env_wrapper`` and the item, for any other form.
    """
    if value is None:
        return ()
    items = value if isinstance(value, list) else [value]
    out: list[WrapperSpec] = []
    for i, item in enumerate(items):
        where = f"hyperparameter 'env_wrapper'[{i}]"
        if isinstance(item, str):
            name, kwargs = item, None
        elif isinstance(item, Mapping):
            if len(item) != 1:
                raise ConfigError(
                    f"{where}: a mapping must have exactly one key (the wrapper's name), "
                    f"got {dict(item)!r}"
                )
            ((name, kwargs),) = item.items()
        else:
            raise ConfigError(f"{where}: expected a wrapper name or {{name: kwargs}}, got {item!r}")
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(
                f"{where}: the wrapper's name must be a non-empty string, got {name!r}"
            )
        if kwargs is None:
            kwargs = {}
        if not isinstance(kwargs, Mapping) or not all(isinstance(k, str) for k in kwargs):
            raise ConfigError(
                f"{where}: the keywords of {name!r} must be a mapping with string keys, "
                f"got {kwargs!r}"
            )
        out.append((name.strip(), dict(kwargs)))
    return tuple(out)


@dataclass
class ProcessedHyperparams:
    """Zoo hyperparameters split into their roles.

    Attributes:
        n_timesteps: Default training budget.
        policy: Policy name.
        n_envs: Number of training environments.
        normalize: Whether to wrap in ``VecNormalize``.
        normalize_kwargs: ``VecNormalize`` keywords.
        env_kwargs: Environment keywords.
        algo_kwargs: Keywords of the algorithm's constructor.
        env_wrapper: Wrappers of every training environment (:func:`parse_env_wrapper`).
    """

    n_timesteps: int
    policy: str
    n_envs: int
    normalize: bool
    normalize_kwargs: dict[str, Any]
    env_kwargs: dict[str, Any]
    algo_kwargs: dict[str, Any]
    env_wrapper: tuple[WrapperSpec, ...] = ()


def _positive_int(params: dict[str, Any], key: str, default: int) -> int:
    value = params.pop(key, default)
    if isinstance(value, bool):
        raise ConfigError(f"hyperparameter {key!r} must be a positive number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(
            f"hyperparameter {key!r} must be a positive number, got {value!r}"
        ) from None
    if not math.isfinite(number) or number < 1 or number != int(number):
        raise ConfigError(f"hyperparameter {key!r} must be a positive integer, got {value!r}")
    return int(number)


def _schedule(key: str, value: str) -> LinearSchedule:
    if not value.startswith("lin_"):
        raise ConfigError(f"hyperparameter {key!r}: expected a number or 'lin_<x>', got {value!r}")
    try:
        initial = float(value[4:])
    except ValueError:
        raise ConfigError(f"hyperparameter {key!r}: cannot read {value!r} as lin_<x>") from None
    if not (math.isfinite(initial) and initial > 0):
        raise ConfigError(f"hyperparameter {key!r}: lin_<x> needs a finite x > 0, got {value!r}")
    return LinearSchedule(initial)


#: Algorithm keywords checked before they reach SB3: key -> (kind, lower bound, upper bound,
#: lower bound inclusive). ``int`` keys take integers, ``float`` keys numbers.
BOUNDS: dict[str, tuple[type, float, float, bool]] = {
    "n_steps": (int, 1, math.inf, True),
    "batch_size": (int, 1, math.inf, True),
    "n_epochs": (int, 1, math.inf, True),
    "buffer_size": (int, 1, math.inf, True),
    "learning_starts": (int, 0, math.inf, True),
    "policy_delay": (int, 1, math.inf, True),
    "target_update_interval": (int, 1, math.inf, True),
    "sde_sample_freq": (int, -1, math.inf, True),
    "gamma": (float, 0.0, 1.0, False),
    "gae_lambda": (float, 0.0, 1.0, True),
    "tau": (float, 0.0, 1.0, False),
    "learning_rate": (float, 0.0, math.inf, False),
    "clip_range": (float, 0.0, math.inf, False),
    "vf_coef": (float, 0.0, math.inf, True),
    "max_grad_norm": (float, 0.0, math.inf, False),
    "target_policy_noise": (float, 0.0, math.inf, True),
    "target_noise_clip": (float, 0.0, math.inf, True),
}


def check_bounds(params: Mapping[str, Any]) -> None:
    """Raise :class:`ConfigError` naming the key for a value of :data:`BOUNDS` that is of the wrong
    kind, not finite or out of range (schedules, strings such as ``ent_coef: auto`` and keys not
    in :data:`BOUNDS` are left to the algorithm)."""
    for key, (kind, low, high, low_inclusive) in BOUNDS.items():
        if (
            key not in params
            or isinstance(params[key], (LinearSchedule, str))
            or callable(params[key])
        ):
            continue
        value = params[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"hyperparameter {key!r} must be a number, got {value!r}")
        if kind is int and value != int(value):
            raise ConfigError(f"hyperparameter {key!r} must be an integer, got {value!r}")
        above = value >= low if low_inclusive else value > low
        if not (math.isfinite(value) and above and value <= high):
            bracket = "[" if low_inclusive else "("
            raise ConfigError(
                f"hyperparameter {key!r} must lie in {bracket}{low:g}, {high:g}], got {value!r}"
            )


def _normalize(value: Any) -> tuple[bool, dict[str, Any]]:
    if isinstance(value, str):
        parsed = parse_expression(value, "normalize")
        if isinstance(parsed, bool):
            return parsed, {}
        if not isinstance(parsed, dict):
            raise ConfigError(f"hyperparameter 'normalize' must be a bool or a dict, got {value!r}")
        return True, dict(parsed)
    if isinstance(value, dict):
        return True, dict(value)
    if isinstance(value, bool):
        return value, {}
    raise ConfigError(f"hyperparameter 'normalize' must be a bool or a dict, got {value!r}")


def preprocess_hyperparams(
    raw: Mapping[str, Any], n_actions: int | None = None
) -> ProcessedHyperparams:
    """Turn a zoo entry into constructor arguments (as the zoo's ``_preprocess_hyperparams``).

    Args:
        raw: The entry from :func:`load_hyperparams`.
        n_actions: Action dimension, needed for ``noise_type``.

    Returns:
        The processed hyperparameters.

    Raises:
        ConfigError: Naming the key, for unsupported keys or values that do not parse.
    """
    if not isinstance(raw, Mapping):
        raise ConfigError(f"hyperparameters must be a mapping, got {type(raw).__name__}")
    params = dict(raw)
    for key in UNSUPPORTED_KEYS:
        if key in params:
            raise ConfigError(f"hyperparameter {key!r} is not supported by releq train")
    n_timesteps = _positive_int(params, "n_timesteps", 100_000)
    n_envs = _positive_int(params, "n_envs", 1)
    policy = params.pop("policy", "MlpPolicy")
    if not isinstance(policy, str):
        raise ConfigError(f"hyperparameter 'policy' must be a policy name, got {policy!r}")
    normalize, normalize_kwargs = _normalize(params.pop("normalize", False))
    if normalize and "gamma" in params and "gamma" not in normalize_kwargs:
        gamma = params["gamma"]
        if isinstance(gamma, bool) or not isinstance(gamma, (int, float)):
            raise ConfigError(f"hyperparameter 'gamma' must be a number, got {gamma!r}")
        normalize_kwargs["gamma"] = float(gamma)
    env_kwargs = params.pop("env_kwargs", None) or {}
    if isinstance(env_kwargs, str):
        env_kwargs = parse_expression(env_kwargs, "env_kwargs")
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"hyperparameter 'env_kwargs' must be a mapping, got {env_kwargs!r}")
    env_wrapper = parse_env_wrapper(params.pop("env_wrapper", None))
    for key in EXPRESSION_KEYS:
        if isinstance(params.get(key), str):
            params[key] = parse_expression(params[key], key)
        if key in params and not isinstance(params[key], dict):
            raise ConfigError(f"hyperparameter {key!r} must be a mapping, got {params[key]!r}")
    for key in SCHEDULE_KEYS:
        value = params.get(key)
        if isinstance(value, str):
            params[key] = _schedule(key, value)
    check_bounds(params)
    for key, (kind, _low, _high, _inclusive) in BOUNDS.items():
        if kind is int and isinstance(params.get(key), float):
            params[key] = int(params[key])
    if isinstance(params.get("train_freq"), list):
        params["train_freq"] = tuple(params["train_freq"])
    noise_type = params.pop("noise_type", None)
    noise_std_value = params.pop("noise_std", 0.1)
    if noise_type is not None:
        import numpy as np
        from stable_baselines3.common.noise import (
            NormalActionNoise,
            OrnsteinUhlenbeckActionNoise,
        )

        try:
            noise_std = float(noise_std_value)
        except (TypeError, ValueError):
            raise ConfigError(
                f"hyperparameter 'noise_std' must be a number, got {noise_std_value!r}"
            ) from None
        if not (math.isfinite(noise_std) and noise_std >= 0):
            raise ConfigError(f"hyperparameter 'noise_std' must be >= 0, got {noise_std_value!r}")
        if n_actions is None:
            raise ConfigError("hyperparameter 'noise_type' needs the action dimension")
        mean, sigma = np.zeros(n_actions), noise_std * np.ones(n_actions)
        if noise_type == "normal":
            params["action_noise"] = NormalActionNoise(mean, sigma)
        elif noise_type == "ornstein-uhlenbeck":
            params["action_noise"] = OrnsteinUhlenbeckActionNoise(mean, sigma)
        else:
            raise ConfigError(
                f"hyperparameter 'noise_type': unknown {noise_type!r} "
                "(known: normal, ornstein-uhlenbeck)"
            )
    return ProcessedHyperparams(
        n_timesteps=n_timesteps,
        policy=policy,
        n_envs=n_envs,
        normalize=normalize,
        normalize_kwargs=normalize_kwargs,
        env_kwargs=dict(env_kwargs),
        algo_kwargs=params,
        env_wrapper=env_wrapper,
    )
