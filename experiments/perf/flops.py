"""Floating-point operations per env-step, counted by running the kernels' own source.

:func:`flops_per_step` executes the Python source of the compiled task step
(``task_step_serial.py_func`` and, through the module globals, the ``py_func`` of every compiled
function it calls) on operands that count their arithmetic: each ``+``, ``-``, ``*``, ``/`` on a
float is one operation (a fused multiply-add, an explicit ``fma`` call or one in the machine code,
is the multiply and the add: two), ``sqrt`` one; calls of ``sin``/``cos`` are counted apart
(``transcendental``). The count is of the formulas as written: the compiler's
common-subexpression elimination may execute somewhat fewer.

:func:`peak_gflops` is the machine's float64 peak: cores x clock x SIMD doubles x 2 (a fused
multiply-add) x FMA units per core (2 assumed, as on Intel Xeon Scalable and AMD Zen 4), from
``/proc/cpuinfo``'s ``cpu MHz`` and flags (``avx512f``: 8 doubles, ``avx2``: 4, else 2).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["flops_per_step", "peak_gflops"]

_COUNT = {"flops": 0, "transcendental": 0}


class _Counted:
    """A float that counts the arithmetic done with it."""

    __slots__ = ("v",)

    def __init__(self, v: float) -> None:
        self.v = float(v)

    @staticmethod
    def _value(x: Any) -> float:
        return x.v if isinstance(x, _Counted) else float(x)

    def _op(self, other: Any, f: Any) -> _Counted:
        _COUNT["flops"] += 1
        return _Counted(f(self.v, self._value(other)))

    def __add__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: a + b)

    def __radd__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: b + a)

    def __sub__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: a - b)

    def __rsub__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: b - a)

    def __mul__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: a * b)

    def __rmul__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: b * a)

    def __truediv__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: a / b if b else math.copysign(math.inf, a) * 0.0)

    def __rtruediv__(self, o: Any) -> _Counted:
        return self._op(o, lambda a, b: b / a)

    def __neg__(self) -> _Counted:
        return _Counted(-self.v)

    def __abs__(self) -> _Counted:
        return _Counted(abs(self.v))

    def __float__(self) -> float:
        return self.v

    def __int__(self) -> int:
        return int(self.v)

    def __index__(self) -> int:
        return int(self.v)

    def __lt__(self, o: Any) -> bool:
        return self.v < self._value(o)

    def __le__(self, o: Any) -> bool:
        return self.v <= self._value(o)

    def __gt__(self, o: Any) -> bool:
        return self.v > self._value(o)

    def __ge__(self, o: Any) -> bool:
        return self.v >= self._value(o)

    def __eq__(self, o: object) -> bool:
        return self.v == self._value(o)

    def __ne__(self, o: object) -> bool:
        return self.v != self._value(o)

    __hash__ = None  # type: ignore[assignment]


def _transcendental(f: Any) -> Any:
    def counted(x: Any) -> _Counted:
        _COUNT["transcendental"] += 1
        return _Counted(f(float(x)))

    return counted


def _sqrt(x: Any) -> _Counted:
    _COUNT["flops"] += 1
    return _Counted(math.sqrt(float(x)))


_MATH = types.SimpleNamespace(
    sqrt=_sqrt,
    sin=_transcendental(math.sin),
    cos=_transcendental(math.cos),
    isfinite=lambda x: math.isfinite(float(x)),
    copysign=lambda x, y: math.copysign(float(x), float(y)),
    pi=math.pi,
    nan=math.nan,
)


def _objects(array: np.ndarray) -> np.ndarray:
    out = np.empty(array.shape, dtype=object)
    for index in np.ndindex(array.shape):
        out[index] = _Counted(array[index])
    return out


_NP = types.SimpleNamespace(
    empty=lambda shape: _objects(np.zeros(shape)), zeros=lambda shape: _objects(np.zeros(shape))
)


@contextlib.contextmanager
def _python_kernels() -> Iterator[None]:
    """Every compiled function of the kernel modules replaced by its Python source, and their
    ``math``/``np`` by the counting shims, for the duration."""
    from numba.core.registry import CPUDispatcher

    from releq_gym._fma import fma, fma_python
    from releq_gym.envs import task_kernels, task_kernels_se3
    from releq_gym.mechanics import kernels

    saved: list[tuple[Any, str, Any]] = []
    try:
        for module in (kernels, task_kernels, task_kernels_se3):
            for name, value in list(vars(module).items()):
                if isinstance(value, CPUDispatcher):
                    saved.append((module, name, value))
                    setattr(module, name, value.py_func)
                elif value is fma:  # the intrinsic, compiled code only: its Python twin
                    saved.append((module, name, value))
                    setattr(module, name, fma_python)
            for name, shim in (("math", _MATH), ("np", _NP)):
                saved.append((module, name, getattr(module, name)))
                setattr(module, name, shim)
        yield
    finally:
        for module, name, value in reversed(saved):
            setattr(module, name, value)


def flops_per_step(env_id: str) -> dict[str, int]:
    """``{"flops": ..., "transcendental": ...}`` of one control step of one ``env_id``
    sub-environment (the default task, a random action, from a seeded reset)."""
    import gymnasium as gym

    import releq_gym  # noqa: F401 - registers the ids

    env = gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", info="none")
    env.reset(seed=0)
    native: Any = env.unwrapped
    m = native.system.m
    env.step(np.full((1, m), 0.3))
    config = native._config
    state, obs = _objects(native._state), _objects(native._obs.astype(float))
    arrays = [_objects(np.asarray(a, dtype=float)) for a in (config.I, config.Iinv, config.params)]
    action = _objects(np.full((1, m), 0.3))
    active = np.ones(1, dtype=bool)
    with _python_kernels():
        _COUNT.update(flops=0, transcendental=0)
        config.task_step_serial.py_func(
            config.code,
            *arrays,
            state,
            action,
            obs,
            active,
            config.no_model,
            np.zeros((3, 1)),
            True,
        )
        counts = dict(_COUNT)
    env.close()
    return counts


def peak_gflops(cpuinfo: str | None = None, cores: int | None = None) -> dict[str, Any]:
    """The float64 peak (see the module docstring) with what it was computed from."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
    mhz = re.search(r"^cpu MHz\s*:\s*([\d.]+)", cpuinfo, re.M)
    flags_match = re.search(r"^flags\s*:(.*)$", cpuinfo, re.M)
    flags = set(flags_match.group(1).split()) if flags_match else set()
    width = 8 if "avx512f" in flags else 4 if "avx2" in flags else 2
    if cores is None:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    ghz = float(mhz.group(1)) / 1000.0 if mhz else None
    per_core = None if ghz is None else ghz * width * 2 * 2
    return {
        "ghz": ghz,
        "simd_doubles": width,
        "fma_units_assumed": 2,
        "per_core_gflops": per_core,
        "cores": cores,
        "gflops": None if per_core is None else per_core * cores,
    }
