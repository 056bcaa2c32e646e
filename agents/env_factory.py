"""The environments of training and evaluation, made in one place.

* :func:`make_train_env` -- the training ``VecEnv`` (:func:`releq_gym.sb3.make_vec_env`); with the
  hyperparameter ``env_wrapper``, every sub-environment is a single environment in those wrappers.
* :func:`make_eval_env` -- one evaluation environment (``gym.make``), raw rewards, no
  normalisation, no training wrapper; every evaluation and validation runs in it.
* :func:`resolve_wrapper` / :class:`WrapperChain` -- the names of ``env_wrapper`` as classes.

Wrapper names (the zoo's ``env_wrapper``) are resolved without evaluating any text:

* a short name of :data:`WRAPPERS` (the perturbation wrappers of :mod:`releq_gym.wrappers`:
  ``ObservationNoise``, ``ActionNoise``, ``ActionDelay``, ``ExternalDisturbance``,
  ``RandomizedParameters``);
* a full dotted name ``package.module.Class`` (as the zoo writes them, e.g.
  ``releq_gym.wrappers.ObservationNoise`` or ``gymnasium.wrappers.TimeAwareObservation``): the
  module is imported with :func:`importlib.import_module` and the attribute must be a subclass of
  :class:`gymnasium.Wrapper`.

Anything else is a :class:`~agents.errors.ConfigError` naming ``env_wrapper`` and the name.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym

from .errors import ConfigError

__all__ = [
    "WRAPPERS",
    "WrapperChain",
    "make_eval_env",
    "make_train_env",
    "resolve_wrapper",
    "wrapper_provenance",
]


def _releq_wrappers() -> dict[str, type[gym.Wrapper[Any, Any, Any, Any]]]:
    from releq_gym import wrappers as module

    out: dict[str, type[gym.Wrapper[Any, Any, Any, Any]]] = {}
    for name in module.__all__:
        value = getattr(module, name)
        if inspect.isclass(value) and issubclass(value, gym.Wrapper):
            out[name] = value
    return out


#: The short wrapper names ``env_wrapper`` accepts: the wrapper classes of
#: :mod:`releq_gym.wrappers`.
WRAPPERS: dict[str, type[gym.Wrapper[Any, Any, Any, Any]]] = _releq_wrappers()


def resolve_wrapper(name: str) -> type[gym.Wrapper[Any, Any, Any, Any]]:
    """The wrapper class of an ``env_wrapper`` name (short or full dotted, see the module).

    Raises:
        ConfigError: Naming ``env_wrapper`` and ``name``, for a name that is not in
            :data:`WRAPPERS` and not the dotted name of an importable
            :class:`gymnasium.Wrapper` subclass.
    """
    if not isinstance(name, str) or not name:
        raise ConfigError(f"hyperparameter 'env_wrapper': bad wrapper name {name!r}")
    if name in WRAPPERS:
        return WRAPPERS[name]
    known = ", ".join(sorted(WRAPPERS))
    module_name, _, class_name = name.rpartition(".")
    if not module_name or not class_name.isidentifier():
        raise ConfigError(
            f"hyperparameter 'env_wrapper': unknown wrapper {name!r}; known: {known}, or the full "
            "dotted name of a gymnasium.Wrapper subclass (package.module.Class)"
        )
    if not all(part.isidentifier() for part in module_name.split(".")):
        raise ConfigError(f"hyperparameter 'env_wrapper': {name!r} is not a dotted class name")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ConfigError(
            f"hyperparameter 'env_wrapper': cannot import module {module_name!r} of {name!r} "
            f"({error})"
        ) from None
    value = getattr(module, class_name, None)
    if value is None:
        raise ConfigError(
            f"hyperparameter 'env_wrapper': module {module_name!r} has no {class_name!r}"
        )
    if not (inspect.isclass(value) and issubclass(value, gym.Wrapper)):
        raise ConfigError(
            f"hyperparameter 'env_wrapper': {name!r} is not a gymnasium.Wrapper subclass"
        )
    return value


def _dotted(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


class WrapperChain:
    """Callable ``env -> env`` applying ``env_wrapper``'s wrappers, the first one innermost.

    Picklable (it holds the names, not the classes), so it can travel to subprocesses.

    Args:
        specs: ``((name, kwargs), ...)`` (:func:`agents.hyperparams.parse_env_wrapper`).

    Raises:
        ConfigError: For a name :func:`resolve_wrapper` refuses (at construction).
    """

    def __init__(self, specs: Sequence[tuple[str, Mapping[str, Any]]]) -> None:
        self.specs: tuple[tuple[str, dict[str, Any]], ...] = tuple(
            (str(name), dict(kwargs)) for name, kwargs in specs
        )
        for name, _kwargs in self.specs:
            resolve_wrapper(name)

    def __call__(self, env: gym.Env[Any, Any]) -> gym.Env[Any, Any]:
        """Wrap ``env``.

        Raises:
            ConfigError: Naming ``env_wrapper`` and the wrapper, when a wrapper refuses its
                keywords or the environment (its ``TypeError`` / ``ValueError``).
        """
        for i, (name, kwargs) in enumerate(self.specs):
            cls = resolve_wrapper(name)
            try:
                env = cls(env, **kwargs)
            except (TypeError, ValueError) as error:
                raise ConfigError(
                    f"hyperparameter 'env_wrapper'[{i}] {name} with {kwargs!r}: {error}"
                ) from None
        return env

    def __repr__(self) -> str:
        return f"WrapperChain({list(self.specs)!r})"


def wrapper_provenance(specs: Sequence[tuple[str, Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """``[{"name": <full dotted class name>, "kwargs": {...}}, ...]`` for a run's config."""
    return [
        {"name": _dotted(resolve_wrapper(name)), "kwargs": dict(kwargs)} for name, kwargs in specs
    ]


def make_train_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: Mapping[str, Any],
    wrappers: Sequence[tuple[str, Mapping[str, Any]]] = (),
) -> Any:
    """The training VecEnv: :func:`releq_gym.sb3.make_vec_env`, with Monitor-style episode
    statistics.

    Without ``wrappers``: the native batched env for releq ids (Gymnasium's ``SyncVectorEnv``
    otherwise). With ``wrappers`` (the hyperparameter ``env_wrapper``): a ``SyncVectorEnv`` of
    single environments ``gym.make(env_id, **env_kwargs)``, each wrapped by
    :class:`WrapperChain` (the first wrapper innermost), behind the same adapter.

    Sub-environment ``rank`` is seeded ``seed + rank`` on the first reset in both cases. Only the
    keys SB3 needs are kept in the per-environment infos (``info_keys=()``): training never reads
    the task's info.

    Args:
        env_id: Environment id.
        n_envs: Number of environments.
        seed: Training seed.
        env_kwargs: Environment keywords.
        wrappers: ``((name, kwargs), ...)`` (:func:`agents.hyperparams.parse_env_wrapper`).

    Returns:
        A ``VecEnv``.

    Raises:
        ConfigError: For a wrapper name or keywords that are refused (naming ``env_wrapper``).
    """
    import releq_gym  # noqa: F401 - registers the ids
    from releq_gym.sb3 import make_vec_env

    if not wrappers:
        return make_vec_env(env_id, n_envs, seed, env_kwargs=dict(env_kwargs), info_keys=())
    chain = WrapperChain(wrappers)
    return make_vec_env(
        env_id, n_envs, seed, env_kwargs=dict(env_kwargs), info_keys=(), wrapper_class=chain
    )


def make_eval_env(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    wrappers: Sequence[tuple[str, Mapping[str, Any]]] = (),
) -> gym.Env[Any, Any]:
    """A single evaluation environment (``gym.make(env_id, **env_kwargs)``), raw rewards; in
    ``wrappers`` (:class:`WrapperChain`) when given (none by default: evaluation is nominal)."""
    import releq_gym  # noqa: F401 - registers the ids

    env: gym.Env[Any, Any] = gym.make(env_id, **dict(env_kwargs))
    if wrappers:
        try:
            env = WrapperChain(wrappers)(env)
        except ConfigError:
            env.close()
            raise
    return env
