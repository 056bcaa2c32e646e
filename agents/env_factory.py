"""The environments of training and evaluation, made in one place.

* :func:`make_train_env` -- the training ``VecEnv`` (:func:`releq_gym.sb3.make_vec_env`).
* :func:`make_eval_env` -- one evaluation environment (``gym.make``), raw rewards, no
  normalisation; every evaluation and validation runs in it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym

__all__ = ["make_eval_env", "make_train_env"]


def make_train_env(env_id: str, n_envs: int, seed: int, env_kwargs: Mapping[str, Any]) -> Any:
    """The training VecEnv: :func:`releq_gym.sb3.make_vec_env` (the native batched env for releq
    ids, Gymnasium's ``SyncVectorEnv`` otherwise), with Monitor-style episode statistics.

    Sub-environment ``rank`` is seeded ``seed + rank``. Only the keys SB3 needs are kept in the
    per-environment infos (``info_keys=()``): training never reads the task's info.

    Args:
        env_id: Environment id.
        n_envs: Number of environments.
        seed: Training seed.
        env_kwargs: Environment keywords.

    Returns:
        A ``VecEnv``.
    """
    import releq_gym  # noqa: F401 - registers the ids
    from releq_gym.sb3 import make_vec_env

    return make_vec_env(env_id, n_envs, seed, env_kwargs=dict(env_kwargs), info_keys=())


def make_eval_env(env_id: str, env_kwargs: Mapping[str, Any]) -> gym.Env:
    """A single evaluation environment (``gym.make(env_id, **env_kwargs)``), raw rewards."""
    import releq_gym  # noqa: F401 - registers the ids

    return gym.make(env_id, **dict(env_kwargs))
