"""``fma(a, b, c)``: the fused multiply-add ``a * b + c`` with one rounding, for compiled code.

The block integrators (:mod:`releq_gym.mechanics.kernels`) write their multiply-adds as explicit
``fma`` calls at fixed places. ``fma`` is a numba intrinsic that emits LLVM's ``llvm.fma.f64`` at
the call site: the IEEE 754 operation (the exact ``a * b + c``, rounded once to nearest), which the
vectorizer turns into packed ``vfmadd...pd`` instructions. Because the operation is named in the
source, and not a licence the compiler may use or not (fast-math's ``contract``), the vector loop,
its scalar remainder and every machine compute the same bits:

* single and batched environments stay equal bit for bit (tested), whatever a system's lane;
* a processor without fused multiply-add hardware (x86-64 before Haswell / Piledriver) computes the
  same numbers through libm's ``fma``, only more slowly.

``fma`` cannot be called from Python; :func:`fma_python` is its Python twin (the same correctly
rounded value: ``math.fma`` where Python has it, from 3.13, exact rational arithmetic otherwise;
``a * b + c`` on operands that are not floats), which ``experiments.perf``'s flop count substitutes
when it runs the kernels' Python source.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any, cast

from numba import types
from numba.extending import intrinsic

__all__ = ["fma", "fma_python"]

_MATH_FMA = getattr(math, "fma", None)


def _fma_typing(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    if not all(isinstance(t, types.Float) for t in (a, b, c)):
        return None
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        x, y, z = (context.cast(builder, v, t, types.float64) for v, t in zip(args, signature.args))
        return builder.fma(x, y, z)

    return sig, codegen


#: ``a * b + c`` rounded once, for float operands (compiled code only; typed for its callers).
fma: Callable[[float, float, float], float] = cast(Any, intrinsic(_fma_typing))


def fma_python(a: Any, b: Any, c: Any) -> Any:
    """``a * b + c`` rounded once (IEEE 754 fusedMultiplyAdd) for floats; ``a * b + c`` otherwise."""
    if not (isinstance(a, float) and isinstance(b, float) and isinstance(c, float)):
        return a * b + c
    if _MATH_FMA is not None:
        return _MATH_FMA(a, b, c)
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c  # inf and NaN propagate as in the fused operation
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:
        # an exact zero: the sign of a zero product plus c, else +0 (round to nearest)
        return a * b + c if a == 0.0 or b == 0.0 else 0.0
    try:
        return float(exact)  # correctly rounded
    except OverflowError:
        return math.inf if exact > 0 else -math.inf
