"""numba as the package's compiled code uses it: 512-bit vectors on processors with AVX-512.

Every module of the package that compiles imports numba from here (``from .._numba import nb``),
so that the setting below is made before the first compilation.

**Vector width.** LLVM's x86 back end prefers 256-bit vectors even where the processor has
AVX-512 (its ``prefer-256-bit`` tuning), so that the lane loops of the block integrators
(:mod:`releq_gym.mechanics.kernels`) run four float64 lanes per instruction instead of eight.
Where the host has AVX-512 (``avx512f``), this module sets numba's ``CPU_FEATURES`` to the host's
features plus ``-prefer-256-bit``. On the 2-core Xeon (Emerald Rapids) of the project's
measurements (``python -m experiments.perf``, which names the width in its header; README,
"Performance") the satellite's and the vehicle's batched ratios to CartPoleVectorEnv were 15-26%
higher than in a separate run with ``RELEQ_VECTOR_BITS=256``; the planar body's difference stayed
within the runs' spread.

* **Numbers do not depend on it.** The kernels have no fast-math licence (no contraction of a
  multiply and an add the compiler may choose; the integrators' fused multiply-adds are explicit,
  :mod:`releq_gym._fma`): every lane runs the same operations at either width
  (``tests/test_numba_config.py`` compares episodes under both bit for bit).
* **It is process-wide**: it applies to all numba code the process compiles after the first
  import of a compiling releq_gym module, and only when numba's CPU target has not yet been used
  (a process that compiled numba code before keeps its width; :func:`vector_width` says which).
  Processes that import releq_gym configure themselves (nothing is passed through the
  environment, so a worker on another machine uses its own processor's features).
* **Opt out** with the environment variable :data:`ENV_VAR` = ``256`` (LLVM's default), or set
  ``NUMBA_CPU_FEATURES`` yourself: a value you set is never overridden.
"""

from __future__ import annotations

import os
from typing import Any

import numba
import numba as nb

__all__ = ["ENV_VAR", "nb", "numba", "vector_width"]

#: ``512`` (the default: 512-bit vectors where the processor has AVX-512) or ``256``.
ENV_VAR = "RELEQ_VECTOR_BITS"
_PREFER_512 = "-prefer-256-bit"
_STATUS: dict[str, str] = {}
_CONFIG: Any = numba.config


def _requested_bits() -> int:
    text = os.environ.get(ENV_VAR, "").strip()
    if not text:
        return 512
    if text not in ("256", "512"):
        raise ValueError(f"the environment variable {ENV_VAR} must be 256 or 512, got {text!r}")
    return int(text)


def _target_in_use() -> bool:
    """Whether numba's CPU target (whose code generator reads ``CPU_FEATURES`` once) exists."""
    try:
        from numba.core.registry import cpu_target
    except ImportError:  # pragma: no cover - numba's layout changed; then do not touch it
        return True
    return "_toplevel_target_context" in vars(cpu_target)


def _configure() -> None:
    bits = _requested_bits()
    if os.environ.get("NUMBA_CPU_FEATURES") or _CONFIG.CPU_FEATURES is not None:
        _STATUS["width"] = "as NUMBA_CPU_FEATURES sets it"
        return
    if bits == 256:
        _STATUS["width"] = f"256-bit preferred (LLVM's default; {ENV_VAR}=256)"
        return
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features()
    if not features.get("avx512f", False):
        _STATUS["width"] = "LLVM's default (no AVX-512)"
        return
    if _target_in_use():
        _STATUS["width"] = "256-bit preferred (numba was in use before releq_gym was imported)"
        return
    _CONFIG.CPU_FEATURES = features.flatten() + "," + _PREFER_512
    _STATUS["width"] = "512-bit (AVX-512)"


def vector_width() -> str:
    """The vector width the process's numba code is compiled for, in words (for provenance)."""
    return _STATUS["width"]


_configure()
