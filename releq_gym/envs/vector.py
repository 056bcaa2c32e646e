"""The native batched environment: ``N`` copies of the task advanced by one compiled kernel call.

Gymnasium 1.x vector API, as :class:`gymnasium.envs.classic_control.cartpole.CartPoleVectorEnv`:

* ``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``: a sub-environment that ended at step
  ``k`` is reset by the call ``k + 1``, whose action for it is ignored; that call returns its
  reset observation, reward 0 and both flags ``False``.
* Its own time-limit truncation, the same as the single environment's: the ``max_episode_steps``
  keyword (``gym.make_vec`` passes it to the constructor) or else ``round(duration / dt)``.
* Seeding as :class:`gymnasium.vector.SyncVectorEnv`: one generator per sub-environment,
  ``reset(seed=s)`` seeds sub-environment ``i`` with ``s + i`` (a list gives one seed each);
  ``seed=None`` keeps the generators (creating fresh ones the first time).
* ``reset(options={"reset_mask": mask})`` resets only the sub-environments where ``mask`` is
  True (other options are passed to each of them, as the single environment's ``reset``).
* ``info`` holds batched arrays (leading axis ``N``) under the single environment's keys, plus
  the ``"_key"`` boolean masks of ``SyncVectorEnv``, built only when asked (the ``info`` keyword):
  ``"lazy"`` (default) returns a :class:`~releq_gym.envs.info.LazyInfo` that builds them on its
  first read, readable until the next ``step``/``reset``; ``"full"`` builds a plain dict every
  step; ``"none"`` returns ``{}`` (as ``CartPoleVectorEnv``). :meth:`ReleqVectorEnv.controller_state`
  gives the same arrays for the latest step on demand, and :meth:`ReleqVectorEnv.info_dicts` the
  same content as one single-environment dict per sub-environment (what SB3's adapter reads).
* The compiled step runs on ``num_threads`` threads (default: ``RELEQ_NUM_THREADS``, else the
  cores; one thread below 256 sub-environments per thread), with the same numbers bit for bit
  for any thread count (:mod:`releq_gym.envs.threads`).
* ``step`` before the first ``reset`` raises ``RuntimeError``; a ``reset`` with rejected
  ``options`` raises before seeding or drawing.

* ``randomize={keyword: relative half-width}`` draws each sub-environment's physical parameters
  at each of its resets from its own generator, as the single environment does
  (:mod:`releq_gym.envs.randomize`); ``info["parameters"]`` holds one array per keyword.
  :meth:`ReleqVectorEnv.set_external_force` holds an external body force per sub-environment.

For the same seeds and actions every sub-environment reproduces the single environment exactly
(same kernel, same random draws).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..mechanics import MechanicalSystem
from ..validation import finite_array, positive_int
from .attributes import TaskAttributes
from .config import TaskConfig
from .info import LazyInfo, batched_info, row_infos
from .layout import INFO_KEYS
from .randomize import ParameterRandomizer, batched_parameters
from .threads import AdaptiveThreads, resolve_threads
from .uniforms import NEXT_DOUBLE, state_address

#: The values of the ``info`` keyword.
INFO_MODES = ("lazy", "full", "none")

#: The largest batch (the state alone takes 304 bytes per sub-environment).
MAX_NUM_ENVS = 10**7


class ReleqVectorEnv(TaskAttributes, VectorEnv):
    """Base class of the native vector environments (see the single environments for the task)."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    #: Methods whose per-sub-environment results an SB3 ``env_method`` call wants one by one:
    #: ``controller_state`` (one batched dict here) is answered by ``info_dicts(indices)``
    #: (:class:`releq_gym.sb3.VecEnvAdapter` reads this).
    per_env_methods: dict[str, str] = {"controller_state": "info_dicts"}

    def __init__(
        self,
        system: MechanicalSystem,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        info: str = "lazy",
        num_threads: int | None = None,
        parameters: str = "the system's parameters",
        physical: Mapping[str, Any] | None = None,
        builder: Callable[..., MechanicalSystem] | None = None,
        randomize: Mapping[str, float] | None = None,
        **task_kwargs: Any,
    ) -> None:
        # the task keywords (steps_per_period, duration, max_force, ...) are TaskConfig's,
        # validated and documented there and in the subclasses' signatures
        num_envs = positive_int("num_envs", num_envs, MAX_NUM_ENVS)
        if render_mode is not None:
            raise ValueError(
                "the native vector environment does not render; render a single environment "
                "(gym.make(id, render_mode=...)) instead"
            )
        if not isinstance(info, str) or info not in INFO_MODES:
            raise ValueError(f"info must be one of {list(INFO_MODES)}, got {info!r}")
        self.info_mode = info
        #: Threads of a compiled step (see :mod:`releq_gym.envs.threads`).
        self.num_threads = resolve_threads(num_threads)
        #: Picks one thread or ``num_threads`` per step from measured times (same numbers).
        self.thread_policy = AdaptiveThreads()
        #: Counts steps and resets; a :class:`LazyInfo` of an earlier count can no longer be read.
        self.info_generation = 0
        self.render_mode = None
        self._config = TaskConfig(
            system, max_episode_steps=max_episode_steps, parameters=parameters, **task_kwargs
        )
        self.num_envs = int(num_envs)
        n = self.num_envs
        low, high = self._config.observation_bounds()
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (system.m,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        lay = self._layout = self._config.layout
        self._state = np.zeros((n, lay.state_width))
        self._state[:, lay.col_g : lay.col_step] = self._config.identity_state
        self._obs = np.zeros((n, lay.obs_dim), dtype=np.float32)
        #: The last step's actions (what the output columns are computed from) and the buffer
        #: the next step's are copied into (the two swap when a step succeeds).
        self._actions = np.zeros((n, system.m))
        self._next_actions = np.zeros((n, system.m))
        #: The output columns of the state (the ``info`` values) are left to the first read after
        #: a step (``_outputs_stale``) unless ``info="full"`` or the last step's were read.
        self._outputs_stale = False
        self._outputs_read = False
        self._autoreset = np.zeros(n, dtype=np.bool_)
        #: The last step's rewards, terminations and truncations (1.0 / 0.0), written by the kernel.
        self._out = np.zeros((3, n))
        self._all = np.ones(n, dtype=np.bool_)
        self._randomizer = ParameterRandomizer(
            self._config, dict(physical or {}), builder, randomize, type(self).__name__
        )
        #: Every sub-environment's model row (none unless randomized) and drawn keywords.
        self._model = self._randomizer.empty(n)
        self._drawn: list[dict[str, Any]] = (
            [{} for _ in range(n)] if self._randomizer.active else []
        )
        keys = (*INFO_KEYS, "parameters") if self._randomizer.active else INFO_KEYS
        self._mask_keys = tuple("_" + key for key in keys)
        self._info_keys = (*keys, *self._mask_keys)
        self._rngs: list[np.random.Generator | None] = [None] * n
        #: Their PCG64 state addresses for the compiled autoreset draws (0: not PCG64;
        #: ``releq_gym.envs.uniforms``), read when a generator is made.
        self._rng_addresses = np.zeros(n, dtype=np.uint64)
        #: ``NEXT_DOUBLE`` when the compiled step draws the autoresets itself (every generator
        #: PCG64, no parameters or perturbation drawn), else 0 (drawn in Python).
        self._function = np.uint64(0)
        self._was_reset = False

    # ------------------------------------------------------------------ attributes
    @property
    def sub_np_random(self) -> list[np.random.Generator | None]:
        """The per-sub-environment generators (as ``SyncVectorEnv``'s ``envs[i].np_random``)."""
        return list(self._rngs)

    @property
    def randomize(self) -> dict[str, float]:
        """The ``randomize`` widths (empty: the nominal parameters every episode)."""
        return dict(self._randomizer.widths)

    @property
    def external_force(self) -> np.ndarray:
        """The external body force held on each sub-environment, ``(num_envs, n)`` (a copy)."""
        lay = self._layout
        return self._state[:, lay.col_ext : lay.col_ext + lay.n].copy()

    def set_external_force(self, force: Any) -> None:
        """Hold external body forces from the next step on, until set again (resets and
        autoresets keep them): ``(n,)`` for every sub-environment or ``(num_envs, n)`` one each, in
        the units and basis of :meth:`releq_gym.envs.ReleqEnv.set_external_force`.

        Raises:
            ValueError: Unless ``force`` is finite with one of the two shapes.
        """
        lay = self._layout
        try:
            one = np.ndim(force) == 1
        except ValueError:  # a ragged nesting: reported by finite_array with the batched shape
            one = False
        shape = (lay.n,) if one else (self.num_envs, lay.n)
        self._state[:, lay.col_ext : lay.col_ext + lay.n] = finite_array("force", force, shape)

    def controller_state(self) -> dict[str, Any]:
        """The latest full state of every sub-environment as batched ``info`` arrays (copies)."""
        if not self._was_reset:
            raise RuntimeError("call reset() before controller_state()")
        info: dict[str, Any] = batched_info(
            self._current_state(), self._config.dt, self._layout, self.thread_policy.last_threads
        )
        if self._randomizer.active:
            info["parameters"] = batched_parameters(self._drawn)
        return info

    def _current_state(self) -> np.ndarray:
        """The state with its output columns computed (by ``TaskConfig.refresh_outputs`` if the
        last step left them; the same numbers it would have stored)."""
        if self._outputs_stale:
            self._config.refresh_outputs(self._state, self._actions, self._model)
            self._outputs_stale = False
        self._outputs_read = True
        return self._state

    def info_dicts(
        self, indices: list[int] | None = None, keys: Any = None
    ) -> list[dict[str, Any]]:
        """The latest ``info`` of each sub-environment in ``indices`` (default: all) as one
        single-environment dict each (``keys`` restricts the keys), built from the state directly."""
        if not self._was_reset:
            raise RuntimeError("call reset() before info_dicts()")
        wanted = None if keys is None else list(keys)
        with_parameters = self._randomizer.active and (wanted is None or "parameters" in wanted)
        if wanted is not None and self._randomizer.active:
            wanted = [key for key in wanted if key != "parameters"]
        dicts = row_infos(self._current_state(), self._config.dt, indices, wanted, self._layout)
        if with_parameters:
            rows = range(self.num_envs) if indices is None else indices
            for d, i in zip(dicts, rows, strict=True):
                d["parameters"] = dict(self._drawn[i])
        return dicts

    # ------------------------------------------------------------------ API
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)):
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(
                    f"seed as a list must have num_envs = {n} entries, got {len(seeds)}"
                )
            for s in seeds:
                if s is not None and (
                    isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0
                ):
                    raise TypeError(
                        f"seed: each entry must be a non-negative int or None, got {s!r}"
                    )
        else:
            raise TypeError(f"seed must be None, an int or a list of num_envs ints, got {seed!r}")
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"options must be a dict or None, got {options!r}")
        options = dict(options) if options else {}
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = self._all
        else:
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
                raise TypeError("options['reset_mask'] must be a numpy array of dtype bool")
            if mask.shape != (n,):
                raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
            if not mask.any():
                raise ValueError("options['reset_mask'] must contain at least one True value")
            if not self._was_reset and not mask.all():
                raise ValueError("the first reset must reset every sub-environment")
        c = self._config
        parsed = c.reset_options(options or None)  # raises before seeding or drawing
        if isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
        randomizer = self._randomizer
        for i in np.flatnonzero(mask).tolist():
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
                self._rng_addresses[i] = state_address(self._rngs[i])
            rng = self._rngs[i]
            assert rng is not None
            if randomizer.active:
                self._drawn[i] = randomizer.draw(rng)
                self._model[i] = randomizer.model_row(self._drawn[i])
            c.sample_reset(rng, parsed, self._state[i])
        self.info_generation += 1
        # the last observation returned may be held by the caller: the reset writes a copy
        self._obs = self._obs.copy()
        c.reset_rows(self._state, self._obs, mask, self._model)
        if mask is self._all or mask.all():
            self._outputs_stale = False  # every row's outputs were just computed
        self._autoreset[mask] = False
        self._update_function()
        self._was_reset = True
        return self._obs, self._info(mask.copy())

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._was_reset:
            raise RuntimeError("call reset() before step()")
        buffer = self._next_actions
        if type(actions) is not np.ndarray or actions.shape != buffer.shape:
            actions = self._coerce_actions(actions)
        buffer[...] = actions
        c = self._config
        n = self.num_envs
        # rows due for an autoreset that Python draws for (see the fallback below)
        rows = None if self._function else self._autoreset.nonzero()[0]
        self.info_generation += 1
        # the output columns: stored by the step if they are likely to be read, else computed
        # from the state and these actions on their first read (the same numbers)
        outputs = self._outputs_read or self.info_mode == "full"
        rewards = np.empty(n)
        flags = np.empty((2, n), dtype=np.bool_)
        # a fresh observation array, returned as it is: every row is written (stepped, or reset
        # by the autoreset), and the caller's arrays are never written again
        obs = np.empty_like(self._obs)
        bad = self.thread_policy.run(
            c.vector_step_serial,
            c.vector_step_parallel,
            (
                *c.step_args(self._state, buffer, obs, self._autoreset, self._model,
                             self._out, outputs),
                self._function, self._rng_addresses, c.reset_ranges, rewards, flags,
            ),
            n,
            self.num_threads,
        )  # fmt: skip
        if bad >= 0:
            raise ValueError(
                f"actions must be finite, got {buffer[bad].tolist()} for sub-environment {bad}"
            )
        self._actions, self._next_actions = buffer, self._actions
        self._obs = obs
        self._outputs_stale = not outputs
        self._outputs_read = False
        if rows is not None and rows.size:
            self._python_autoreset(rows)
        return obs, rewards, flags[0], flags[1], self._info(self._all)

    def _python_autoreset(self, rows: np.ndarray) -> None:
        """The autoreset of ``rows`` drawn in Python: randomized parameters, a perturbed initial
        velocity or a generator other than PCG64 (the compiled step resets the others)."""
        c = self._config
        indices = rows.tolist()
        rngs = [self._rngs[i] for i in indices]
        if self._randomizer.active:
            # the same order of draws as a reset: the parameters, then the initial state
            for i, rng in zip(indices, rngs, strict=True):
                self._drawn[i] = self._randomizer.draw(rng)
                self._model[i] = self._randomizer.model_row(self._drawn[i])
        c.autoreset(rngs, rows, self._state, self._obs, self._model, self._out, self._rng_addresses)

    def _coerce_actions(self, actions: Any) -> np.ndarray:
        try:
            a = np.asarray(actions, dtype=float)
        except (TypeError, ValueError) as error:
            raise ValueError(f"actions must be numeric, got {actions!r}") from error
        if a.shape != self._actions.shape:
            raise ValueError(f"actions must have shape {self._actions.shape}, got {a.shape}")
        return a

    def _info(self, mask: np.ndarray) -> Any:
        """The ``info`` of the latest step or reset (``mask``: the sub-environments it covers)."""
        mode = self.info_mode
        if mode == "none":
            return {}
        if mode == "lazy":
            return LazyInfo(
                self, self.info_generation, self._info_keys, lambda: self._full_info(mask)
            )
        return self._full_info(mask)

    def _full_info(self, mask: np.ndarray) -> dict[str, Any]:
        info: dict[str, Any] = batched_info(
            self._current_state(), self._config.dt, self._layout, self.thread_policy.last_threads
        )
        if self._randomizer.active:
            info["parameters"] = batched_parameters(self._drawn)
        info.update(dict.fromkeys(self._mask_keys, mask.copy()))  # in the order of _info_keys
        return info

    def __getstate__(self) -> dict[str, Any]:
        # the generators' state addresses and numpy's next_double are this process's and this
        # object's: a copy reads its own generators' (in __setstate__), never these
        state = self.__dict__.copy()
        state["_rng_addresses"] = None
        state["_function"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._rng_addresses = np.array(
            [0 if rng is None else state_address(rng) for rng in self._rngs], dtype=np.uint64
        )
        self._update_function()

    def _update_function(self) -> None:
        """``NEXT_DOUBLE`` for the compiled step's autoresets when every generator is PCG64 and
        a reset draws nothing else (no parameters, no perturbation); else 0 (Python draws)."""
        compiled = (
            not self._randomizer.active
            and self._config.perturbation == 0.0
            and bool(self._rng_addresses.all())
        )
        self._function = NEXT_DOUBLE if compiled else np.uint64(0)

    def close_extras(self, **kwargs: Any) -> None:
        pass
