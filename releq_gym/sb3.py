"""Stable-Baselines3 adapter: an SB3 ``VecEnv`` over a Gymnasium 1.x vector environment.

SB3 cannot consume a Gymnasium vector environment directly: Gymnasium 1.x vector environments
(``CartPoleVectorEnv``, ``SyncVectorEnv``, the native batched environments of this package) use
*next-step* autoreset (the step after an episode ends returns the first observation of the next
one and ignores the action), batched ``info`` dicts and ``(terminated, truncated)`` flags, while
SB3 expects *same-step* reset (the step that ends an episode already returns the first
observation of the next one, the last observation sits in ``info["terminal_observation"]``),
one ``info`` dict per environment and a single ``done`` flag.

:class:`VecEnvAdapter` converts between the two exactly as SB3's ``DummyVecEnv`` over
``Monitor``-wrapped single environments would behave, for the same seeds and actions:

- environments that finished are reset *in the same step* through
  ``reset(options={"reset_mask": done})`` (the Gymnasium 1.x partial reset), so the batched
  environment never performs its own next-step autoreset; ``SAME_STEP`` vector environments
  (``final_obs``/``final_info``) and ``DISABLED`` ones are handled as well;
- ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``
  (``truncated and not terminated``) as in ``DummyVecEnv``;
- ``Monitor``-style episode statistics ``infos[i]["episode"] = {"r", "l", "t"}`` (return
  rounded to 6 digits, length, seconds since creation), so no ``Monitor`` wrapper is needed and
  ``env_is_wrapped(Monitor)`` reports ``True`` (``evaluate_policy`` then reads them);
- seeding as ``DummyVecEnv``: ``seed(s)`` makes the next ``reset()`` seed sub-environment ``i``
  with ``s + i`` (one reset of the vector environment with ``seed=s``);
- rewards are returned as ``float32`` (as ``DummyVecEnv``), episode returns are summed in
  ``float64`` in the same order as ``Monitor``.

``releq_gym.sb3`` imports SB3 at import time; ``import releq_gym`` does not import this module,
so SB3 stays an optional dependency (``pip install "releq_gym[train]"``).
"""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from .validation import integer, positive_int

try:
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
    from stable_baselines3.common.vec_env.base_vec_env import (
        VecEnv,
        VecEnvIndices,
        VecEnvObs,
        VecEnvStepReturn,
    )
except ImportError as error:  # pragma: no cover - exercised in a subprocess test
    raise ImportError(
        "releq_gym.sb3 needs stable-baselines3, an optional dependency: "
        'pip install "releq_gym[train]"'
    ) from error

__all__ = ["VecEnvAdapter", "make_vec_env", "split_vector_info"]


def split_vector_info(
    info: dict[str, Any], num_envs: int, keys: Iterable[str] | None = None
) -> list[dict[str, Any]]:
    """Turn a Gymnasium vector ``info`` dict into one dict per sub-environment.

    A Gymnasium vector info holds, for each key ``k``, an array ``info[k]`` with one entry per
    sub-environment and a boolean mask ``info["_k"]`` telling which entries are set; nested
    dicts follow the same layout. One-dimensional arrays become Python scalars (as in a single
    environment's info); other arrays are copied once (batched environments may reuse their
    buffers from step to step), so the per-environment values never alias the environment.
    ``keys`` restricts the top-level keys that are kept (``None`` keeps all).
    """
    wanted = None if keys is None else set(keys)
    if wanted is not None and not wanted:
        return [{} for _ in range(num_envs)]
    names: list[str] = []
    columns: list[Sequence[Any]] = []
    presence: list[list[bool] | None] = []
    masks: dict[int, list[bool] | None] = {}  # vector envs often share one mask for all keys
    for key, value in info.items():
        if key[:1] == "_" or (wanted is not None and key not in wanted):
            continue
        values: Sequence[Any]
        if type(value) is np.ndarray:
            if value.dtype.kind == "O":
                values = list(value)
            elif value.ndim == 1:
                values = value.tolist()  # Python scalars, as in a single environment's info
            elif num_envs == 1:
                values = [value[0].copy()]
            else:
                values = list(value.copy())
        elif isinstance(value, dict):
            values = split_vector_info(value, num_envs)
        else:
            values = value
        if len(values) != num_envs:
            raise ValueError(
                f"info[{key!r}] has {len(values)} entries, expected one per sub-environment "
                f"({num_envs})"
            )
        mask = info.get("_" + key)
        present: list[bool] | None = None
        if mask is not None:
            if id(mask) in masks:
                present = masks[id(mask)]
            else:
                present = np.asarray(mask).tolist()
                if all(present):
                    present = None
                masks[id(mask)] = present
        names.append(key)
        columns.append(values)
        presence.append(present)
    if not any(present is not None for present in presence):
        # every key set for every environment: build the dicts row by row, in C loops
        if not names:
            return [{} for _ in range(num_envs)]
        return [dict(zip(names, row, strict=True)) for row in zip(*columns, strict=True)]
    infos: list[dict[str, Any]] = [{} for _ in range(num_envs)]
    for key, values, present in zip(names, columns, presence, strict=True):
        if present is None:
            for env_info, env_value in zip(infos, values, strict=True):
                env_info[key] = env_value
        else:
            for env_info, env_value, is_set in zip(infos, values, present, strict=True):
                if is_set:
                    env_info[key] = env_value
    return infos


def _select(info: dict[str, Any], indices: list[int]) -> dict[str, Any]:
    """The entries of a vector info for the given sub-environments only."""
    selected: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            selected[key] = _select(value, indices)
        elif isinstance(value, np.ndarray):
            selected[key] = value[indices]
        else:
            selected[key] = [value[index] for index in indices]
    return selected


def _same(a: Any, b: Any) -> bool:
    """Equality that also compares numpy arrays (inside dicts, lists and tuples)."""
    if a is b:
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _autoreset_mode(venv: VectorEnv) -> AutoresetMode:
    mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
    if isinstance(mode, AutoresetMode):
        return mode
    try:
        return AutoresetMode(mode)
    except ValueError:
        return AutoresetMode[str(mode).upper()]


class VecEnvAdapter(VecEnv):
    """An SB3 ``VecEnv`` over a Gymnasium 1.x ``VectorEnv`` (see the module docstring).

    :param venv: the Gymnasium vector environment. With ``NEXT_STEP`` (the default) or
        ``DISABLED`` autoreset it must accept ``reset(options={"reset_mask": mask})`` and clear
        its pending autoreset for the masked sub-environments (as ``SyncVectorEnv`` and the
        native environments of this package do; ``CartPoleVectorEnv`` does not).
    :param monitor: add ``Monitor``-style ``episode`` statistics to the infos.
    :param info_keys: top-level info keys passed on to SB3 (``None``: all). Splitting the
        batched info into one dict per environment costs a fraction of a microsecond per key and
        environment (about 30 us per step at N = 1, 3 us per environment at N = 1024 for the 14
        keys of the releq_gym environments on a slow 2-core machine); pass ``info_keys=()`` at
        large batch sizes if the infos are not needed (terminal observations, ``TimeLimit``
        flags and episode statistics are always there).
    """

    def __init__(
        self,
        venv: VectorEnv,
        *,
        monitor: bool = True,
        info_keys: Iterable[str] | None = None,
    ) -> None:
        self.venv = venv
        self.autoreset_mode = _autoreset_mode(venv)
        self.monitor = monitor
        self.info_keys = None if info_keys is None else tuple(info_keys)
        # the "sync"/"async" vectorizers hold real sub-environments
        self._sub_envs: list[gym.Env] | None = getattr(venv, "envs", None)
        # a releq_gym native vector env builds per-environment infos itself (one info builder)
        native = venv.unwrapped
        self._info_dicts = getattr(native, "info_dicts", None) if venv is native else None
        # SB3's VecEnv.__init__ reads render_mode through get_attr, so venv must be set first.
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.metadata = dict(venv.metadata)
        self.t_start = time.time()
        self._episode_returns = np.zeros(self.num_envs, dtype=np.float64)
        self._episode_lengths = np.zeros(self.num_envs, dtype=np.int64)
        self._actions: np.ndarray | None = None
        self._reset_mask_checked = False

    # ------------------------------------------------------------------ reset / step
    def _reset_arguments(self) -> dict[str, Any]:
        arguments: dict[str, Any] = {}
        seeds = self._seeds
        if any(seed is not None for seed in seeds):
            first = seeds[0]
            if first is not None and all(seed == first + index for index, seed in enumerate(seeds)):
                arguments["seed"] = int(first)  # sub-environment i gets first + i
            else:
                arguments["seed"] = [None if seed is None else int(seed) for seed in seeds]
        options = self._options
        if any(options):
            if not all(_same(option, options[0]) for option in options):
                raise ValueError(
                    "a batched environment is reset with one options dict for all "
                    "sub-environments; set_options() got different ones"
                )
            arguments["options"] = dict(options[0])
        return arguments

    def _split(
        self, info: dict[str, Any], indices: list[int] | None = None
    ) -> list[dict[str, Any]]:
        """Per-environment infos of the latest step/reset (all, or ``indices`` only)."""
        if self._info_dicts is not None:
            return list(self._info_dicts(indices, self.info_keys))
        if indices is None:
            return split_vector_info(info, self.num_envs, self.info_keys)
        return split_vector_info(_select(info, indices), len(indices), self.info_keys)

    def reset(self) -> VecEnvObs:
        observations, info = self.venv.reset(**self._reset_arguments())
        self.reset_infos = self._split(info)
        self._episode_returns[:] = 0.0
        self._episode_lengths[:] = 0
        self._reset_seeds()
        self._reset_options()
        return np.array(observations, copy=True)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        actions, self._actions = self._actions, None
        observations, rewards, terminated, truncated, info = self.venv.step(actions)
        # a copy: SB3 keeps the observations while batched envs may update buffers in place
        observations = np.array(observations, copy=True)
        rewards = np.asarray(rewards)
        terminated = np.asarray(terminated, dtype=np.bool_)
        truncated = np.asarray(truncated, dtype=np.bool_)
        dones = terminated | truncated
        finished = np.flatnonzero(dones).tolist() if np.count_nonzero(dones) else []

        terminal_observations: list[np.ndarray] = []
        if not finished:
            infos = self._split(info)
        elif self.autoreset_mode is AutoresetMode.SAME_STEP:
            # the vector env already reset them: the top-level info of a finished env is its
            # reset info, its step info is in final_info
            final_obs, final_info = info["final_obs"], info.get("final_info", {})
            info = {
                k: v for k, v in info.items() if k.lstrip("_") not in ("final_obs", "final_info")
            }
            infos = split_vector_info(info, self.num_envs, self.info_keys)
            step_infos = split_vector_info(
                _select(final_info, finished), len(finished), self.info_keys
            )
            for index, step_info in zip(finished, step_infos, strict=True):
                self.reset_infos[index] = infos[index]
                infos[index] = step_info
                terminal_observations.append(np.array(final_obs[index], copy=True))
        else:
            # NEXT_STEP / DISABLED: reset the finished ones now, in the same step (SB3 semantics)
            infos = self._split(info)  # before the reset changes the finished rows
            terminal_observations = list(observations[finished])
            reset_observations, reset_info = self.venv.reset(options={"reset_mask": dones.copy()})
            reset_observations = np.asarray(reset_observations)
            if not self._reset_mask_checked:
                self._check_reset_mask(observations, reset_observations, dones)
            observations[finished] = reset_observations[finished]
            reset_infos = self._split(reset_info, finished)
            for index, reset_info_i in zip(finished, reset_infos, strict=True):
                self.reset_infos[index] = reset_info_i

        self._episode_returns += rewards  # float64, summed in the same order as Monitor
        self._episode_lengths += 1
        for env_info, time_limit in zip(infos, (truncated & ~terminated).tolist(), strict=True):
            env_info["TimeLimit.truncated"] = time_limit
        if finished:
            now = round(time.time() - self.t_start, 6)
            returns = self._episode_returns[finished].tolist()
            lengths = self._episode_lengths[finished].tolist()
            for index, terminal_observation, episode_return, length in zip(
                finished, terminal_observations, returns, lengths, strict=True
            ):
                env_info = infos[index]
                env_info["terminal_observation"] = terminal_observation
                if self.monitor:
                    env_info["episode"] = {"r": round(episode_return, 6), "l": length, "t": now}
            self._episode_returns[finished] = 0.0
            self._episode_lengths[finished] = 0
        return observations, rewards.astype(np.float32), dones, infos

    def _check_reset_mask(
        self, observations: np.ndarray, reset_observations: np.ndarray, dones: np.ndarray
    ) -> None:
        """Once: a masked reset must leave the other sub-environments alone."""
        self._reset_mask_checked = True
        if dones.all() or reset_observations.shape != observations.shape:
            self._reset_mask_checked = False
            return
        if not np.array_equal(reset_observations[~dones], observations[~dones]):
            raise RuntimeError(
                f"{self.venv!r} ignored reset(options={{'reset_mask': ...}}): it reset "
                "sub-environments outside the mask. VecEnvAdapter needs partial resets "
                "(SyncVectorEnv and the releq_gym batched environments support them, "
                "CartPoleVectorEnv does not: use vectorization_mode='sync')."
            )

    def close(self) -> None:
        self.venv.close()

    # ------------------------------------------------------------------ attributes / methods
    def _indices(self, indices: VecEnvIndices) -> list[int]:
        return [int(index) for index in self._get_indices(indices)]

    def _covers_all(self, indices: VecEnvIndices) -> bool:
        return sorted(set(self._indices(indices))) == list(range(self.num_envs))

    def _vector_attr(self, attr_name: str) -> Any:
        try:
            return getattr(self.venv, attr_name)
        except AttributeError:
            return getattr(self.venv.unwrapped, attr_name)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute of each requested sub-environment.

        Over real sub-environments (``sync`` vectorization) each one is asked; a batched
        environment has one value for all of them (per-environment state is in the infos).
        """
        selected = self._indices(indices)
        if self._sub_envs is not None:
            return [self._sub_envs[index].get_wrapper_attr(attr_name) for index in selected]
        value = self._vector_attr(attr_name)
        return [value for _ in selected]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute; a batched environment only allows setting it for all indices."""
        selected = self._indices(indices)
        if self._sub_envs is not None:
            for index in selected:
                setattr(self._sub_envs[index], attr_name, value)
            return
        if not self._covers_all(indices):
            raise ValueError(
                "a batched environment shares its attributes: set_attr needs indices=None"
            )
        setattr(self.venv.unwrapped, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call a method of each requested sub-environment.

        Over real sub-environments each one is called. On a batched environment, a method the
        environment lists in ``per_env_methods`` (``{name: batched_name}``, e.g. the releq_gym
        environments' ``{"controller_state": "info_dicts"}``) is answered with one result per
        index, as over real sub-environments (``batched_name(indices, ...)`` returns the list);
        any other method is called once and its result returned for each requested index.
        """
        selected = self._indices(indices)
        if self._sub_envs is not None:
            return [
                self._sub_envs[index].get_wrapper_attr(method_name)(*method_args, **method_kwargs)
                for index in selected
            ]
        per_env = getattr(self.venv.unwrapped, "per_env_methods", {})
        if method_name in per_env:
            batched = self._vector_attr(per_env[method_name])
            return list(batched(selected, *method_args, **method_kwargs))
        result = self._vector_attr(method_name)(*method_args, **method_kwargs)
        return [result for _ in selected]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """``Monitor`` counts as present when episode statistics are on (they are Monitor's)."""
        selected = self._indices(indices)
        provided = self.monitor and issubclass(Monitor, wrapper_class)
        if self._sub_envs is not None:
            from stable_baselines3.common.env_util import is_wrapped

            return [
                provided or is_wrapped(self._sub_envs[index], wrapper_class) for index in selected
            ]
        return [provided for _ in selected]

    # ------------------------------------------------------------------ rendering
    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode != "rgb_array":
            warnings.warn(
                f"The render mode is {self.render_mode}, but this method assumes it is "
                "`rgb_array` to obtain images.",
                stacklevel=2,
            )
            return [None for _ in range(self.num_envs)]
        frames: Any = self.venv.render()
        if frames is None:
            return [None for _ in range(self.num_envs)]
        return list(frames)

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """As SB3: rgb_array frames of all sub-environments tiled into one image."""
        return super().render(mode=mode)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.venv!r}, num_envs={self.num_envs})"


_ADAPTER_KWARGS = ("monitor", "info_keys")


def make_vec_env(
    env_id: str,
    n_envs: int = 1,
    seed: int | None = None,
    start_index: int = 0,
    monitor_dir: str | None = None,
    wrapper_class: Callable[..., gym.Env] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    vec_env_cls: type[VecEnv] | None = None,
    vec_env_kwargs: dict[str, Any] | None = None,
    monitor_kwargs: dict[str, Any] | None = None,
    wrapper_kwargs: dict[str, Any] | None = None,
    *,
    monitor: bool = True,
    info_keys: Iterable[str] | None = None,
    vectorization_mode: str | None = None,
    **extra_env_kwargs: Any,
) -> VecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` environments ``env_id``, with SB3's ``make_vec_env`` signature.

    By default (``vec_env_cls=None``) the result is a :class:`VecEnvAdapter` over the id's native
    batched environment (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) when it
    has one, else over Gymnasium's ``SyncVectorEnv``; ``vectorization_mode`` overrides that choice.

    Arguments, SB3's first (the supported subset; anything else raises an error naming it):

    * ``env_id``: a registered id (a string; for a callable use SB3's ``make_vec_env``).
    * ``n_envs``: a positive integer. ``seed``: ``None`` or an integer >= 0; as in SB3 the action
      space is seeded with ``seed + start_index`` and ``seed(seed)`` is called, so the first
      ``reset()`` seeds sub-environment ``i`` with ``seed + i``.
    * ``start_index``: an integer >= 0 (SB3's rank offset; it offsets the action-space seed).
    * ``env_kwargs``: constructor keywords (also accepted as extra keywords, e.g.
      ``max_episode_steps=K``, ``duration=D``; the same key in both is an error).
    * ``wrapper_class`` (with ``wrapper_kwargs``): applied to every single environment, so the
      sub-environments are real ones (``SyncVectorEnv``), as in SB3.
    * ``vec_env_cls``: ``None`` or :class:`VecEnvAdapter` (then ``vec_env_kwargs`` may hold its
      keywords ``monitor``, ``info_keys``), or SB3's ``DummyVecEnv`` / ``SubprocVecEnv``, which
      delegates the whole call to SB3's own ``make_vec_env`` (``Monitor``-wrapped single
      environments; there ``monitor_dir``, ``monitor_kwargs`` and ``vec_env_kwargs`` mean what
      they mean in SB3).
    * ``monitor_dir`` / ``monitor_kwargs``: only with ``vec_env_cls=DummyVecEnv`` or
      ``SubprocVecEnv`` (the adapter keeps ``Monitor``'s episode statistics in the infos but writes
      no monitor files; wrap it in ``VecMonitor(venv, filename)`` for files).

    Unlike SB3's, ``render_mode`` defaults to ``None`` (pass ``render_mode="rgb_array"`` in
    ``env_kwargs`` for video recording; the batched environment does not render, so single
    environments are used then).
    """
    if not isinstance(env_id, str):
        raise TypeError(
            f"env_id must be a registered environment id (a string), got {env_id!r}; for a "
            "callable use stable_baselines3.common.env_util.make_vec_env"
        )
    n_envs = positive_int("n_envs", n_envs)
    if seed is not None:
        seed = integer("seed", seed, minimum=0)
    start_index = integer("start_index", start_index, minimum=0)
    for name, value in (
        ("env_kwargs", env_kwargs),
        ("vec_env_kwargs", vec_env_kwargs),
        ("monitor_kwargs", monitor_kwargs),
        ("wrapper_kwargs", wrapper_kwargs),
    ):
        if value is not None and not isinstance(value, dict):
            raise TypeError(f"{name} must be a dict or None, got {value!r}")
    kwargs = dict(env_kwargs or {})
    both = set(kwargs) & set(extra_env_kwargs)
    if both:
        raise ValueError(f"env_kwargs: {sorted(both)} given both in env_kwargs and as keywords")
    kwargs.update(extra_env_kwargs)
    if wrapper_class is None and wrapper_kwargs:
        raise ValueError("wrapper_kwargs needs a wrapper_class")
    if wrapper_class is not None and not callable(wrapper_class):
        raise TypeError(f"wrapper_class must be callable (env -> env), got {wrapper_class!r}")

    if isinstance(vec_env_cls, type) and issubclass(vec_env_cls, (DummyVecEnv, SubprocVecEnv)):
        from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

        return sb3_make_vec_env(
            env_id,
            n_envs=n_envs,
            seed=seed,
            start_index=start_index,
            monitor_dir=monitor_dir,
            wrapper_class=wrapper_class,
            env_kwargs=kwargs,
            vec_env_cls=vec_env_cls,
            vec_env_kwargs=vec_env_kwargs,
            monitor_kwargs=monitor_kwargs,
            wrapper_kwargs=wrapper_kwargs,
        )
    if vec_env_cls is not None and vec_env_cls is not VecEnvAdapter:
        raise TypeError(
            f"vec_env_cls must be None, VecEnvAdapter, DummyVecEnv or SubprocVecEnv, got "
            f"{vec_env_cls!r}"
        )
    if monitor_dir is not None:
        raise ValueError(
            "monitor_dir: the adapter writes no Monitor files; pass vec_env_cls=DummyVecEnv "
            "(SB3's path) or wrap the result in VecMonitor(venv, filename=...)"
        )
    if monitor_kwargs:
        raise ValueError(
            "monitor_kwargs: only with vec_env_cls=DummyVecEnv or SubprocVecEnv (Monitor wrappers)"
        )
    adapter_kwargs: dict[str, Any] = {"monitor": monitor, "info_keys": info_keys}
    for key, value in (vec_env_kwargs or {}).items():
        if key not in _ADAPTER_KWARGS:
            raise ValueError(
                f"vec_env_kwargs: unknown keyword {key!r} for VecEnvAdapter; known: "
                f"{', '.join(_ADAPTER_KWARGS)}"
            )
        adapter_kwargs[key] = value

    make_kwargs: dict[str, Any] = dict(kwargs)
    if wrapper_class is not None:
        if vectorization_mode not in (None, "sync"):
            raise ValueError(
                "wrapper_class needs real sub-environments (vectorization_mode='sync'), got "
                f"vectorization_mode={vectorization_mode!r}"
            )
        wrapper = (
            functools.partial(wrapper_class, **wrapper_kwargs) if wrapper_kwargs else wrapper_class
        )
        vectorization_mode = "sync"
        make_kwargs["wrappers"] = [wrapper]
    # vectorization_mode=None: make_vec picks the vector_entry_point when the id has one,
    # else "sync"; it also imports the module of a "module:Env-v0" id.
    try:
        venv = gym.make_vec(
            env_id, num_envs=n_envs, vectorization_mode=vectorization_mode, **make_kwargs
        )
    except ValueError:
        # a native batched environment that does not render: render single environments
        if vectorization_mode is not None or kwargs.get("render_mode") is None:
            raise
        venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="sync", **make_kwargs)
    vec_env = VecEnvAdapter(venv, **adapter_kwargs)
    if seed is not None:
        vec_env.action_space.seed(seed + start_index)
    vec_env.seed(seed)
    return vec_env
