"""``transpose8``: an 8x8 float64 transpose between row-major arrays, as packed loads, shuffles
and stores, for compiled code (moving environments' rows into and out of the kernels' blocks).

The task kernels move each environment's state between its row of the state array (one row per
environment, columns side by side) and the block's structure of arrays (one row of lanes per
component, :mod:`releq_gym.mechanics.kernels`). Element by element that is one scalar load and one
scalar store per value at a stride, which the vectorizer cannot pack. Eight environments by eight
components at a time it is eight packed loads, the three stages of a shuffle transpose (24
``shufflevector`` of two 8-vectors) and eight packed stores.

:func:`transpose8` builds the operation as a numba intrinsic (LLVM's ``<8 x double>`` vectors, which
the back end lowers to the processor's width): with ``a`` the 8x8 matrix whose row ``r`` is
``src[s_off + r * s_stride : ... + 8]``, it writes column ``k`` of ``a`` to
``dst[d_off + k * d_stride : ... + 8]``:

* ``rows`` (a bit mask fixed when the intrinsic is built): only the columns ``k`` with bit ``k``
  set are written, the other rows of ``dst`` untouched;
* ``keep`` (a bit mask): in each written row only the elements ``e`` with bit ``e`` set take the
  new value; the others keep ``dst``'s (a read, a select and a write of the 8 elements);
* ``float32``: ``dst`` is a float32 array, the values rounded to it as numpy's ``astype`` does.

Data movement only (and the one rounding to float32): every value arrives unchanged, so the
kernels' numbers do not depend on which path moved them (tested against the element-wise loops).
The caller guarantees the 8 rows of 8 elements it names lie inside both arrays: the intrinsic
checks nothing. Offsets and strides count elements of the flat (C-contiguous) arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = ["transpose8"]

_LANES = 8
# the three stages of the transpose: pairs of rows, then of pairs, then of quadruples
_LO1, _HI1 = [0, 8, 2, 10, 4, 12, 6, 14], [1, 9, 3, 11, 5, 13, 7, 15]
_LO2, _HI2 = [0, 1, 8, 9, 4, 5, 12, 13], [2, 3, 10, 11, 6, 7, 14, 15]
_LO4, _HI4 = [0, 1, 2, 3, 8, 9, 10, 11], [4, 5, 6, 7, 12, 13, 14, 15]


def _transpose(builder: Any, v: list[Any]) -> list[Any]:
    """The columns of the 8x8 matrix whose rows are the vectors ``v``."""
    mask = ir.VectorType(ir.IntType(32), _LANES)

    def sh(a: Any, b: Any, m: list[int]) -> Any:
        return builder.shuffle_vector(a, b, ir.Constant(mask, m))

    t = []
    for r in range(0, 8, 2):  # t[r]: elements 0, 2, 4, 6 of rows r, r+1 interleaved; t[r+1]: odd
        t += [sh(v[r], v[r + 1], _LO1), sh(v[r], v[r + 1], _HI1)]
    u = []
    for r in (0, 1, 4, 5):
        u += [sh(t[r], t[r + 2], _LO2), sh(t[r], t[r + 2], _HI2)]
    # u[0], u[1]: columns 0|4 and 2|6 of rows 0-3; u[2], u[3]: 1|5 and 3|7; u[4..7]: rows 4-7
    columns: list[Any] = [None] * _LANES
    for a, k in ((0, 0), (1, 2), (2, 1), (3, 3)):
        columns[k] = sh(u[a], u[a + 4], _LO4)
        columns[k + 4] = sh(u[a], u[a + 4], _HI4)
    return columns


@cache
def transpose8(rows: int = 0xFF, keep: int = 0xFF, float32: bool = False) -> Callable[..., None]:
    """The intrinsic ``f(src, s_off, s_stride, dst, d_off, d_stride)`` (see the module
    docstring); ``src`` a C-contiguous float64 array, ``dst`` one of float64 (or of float32 with
    ``float32``). One intrinsic per ``(rows, keep, float32)``, built once."""
    if not (0 < rows <= 0xFF and 0 < keep <= 0xFF):
        raise ValueError(f"rows and keep must be nonzero 8-bit masks, got {rows:#x}, {keep:#x}")
    out_dtype = types.float32 if float32 else types.float64

    def typing(typingctx: Any, src: Any, s_off: Any, s_stride: Any, dst: Any, d_off: Any,
               d_stride: Any) -> Any:  # fmt: skip
        arrays_ok = (
            isinstance(src, types.Array) and src.dtype == types.float64 and src.layout == "C"
            and isinstance(dst, types.Array) and dst.dtype == out_dtype and dst.layout == "C"
            and dst.mutable
        )  # fmt: skip
        ints_ok = all(isinstance(t, types.Integer) for t in (s_off, s_stride, d_off, d_stride))
        if not (arrays_ok and ints_ok):
            return None
        sig = types.void(src, types.intp, types.intp, dst, types.intp, types.intp)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            a_src, so, ss, a_dst, do, ds = (
                context.cast(builder, v, t, u)
                for v, t, u in zip(args, signature.args, sig.args, strict=True)
            )
            src_data = context.make_array(signature.args[0])(context, builder, a_src).data
            dst_data = context.make_array(signature.args[3])(context, builder, a_dst).data
            vt = ir.VectorType(ir.DoubleType(), _LANES)
            ot = ir.VectorType(ir.FloatType(), _LANES) if float32 else vt

            def at(data: Any, off: Any, stride: Any, k: int, ty: Any) -> Any:
                index = builder.add(off, builder.mul(stride, ir.Constant(stride.type, k)))
                return builder.bitcast(builder.gep(data, [index]), ty.as_pointer())

            v = [builder.load(at(src_data, so, ss, r, vt), align=8) for r in range(_LANES)]
            blend = ir.Constant(
                ir.VectorType(ir.IntType(1), _LANES), [bool(keep >> e & 1) for e in range(_LANES)]
            )
            for k, column in enumerate(_transpose(builder, v)):
                if not rows >> k & 1:
                    continue
                value = builder.fptrunc(column, ot) if float32 else column
                pointer = at(dst_data, do, ds, k, ot)
                if keep != 0xFF:
                    old = builder.load(pointer, align=4 if float32 else 8)
                    value = builder.select(blend, value, old)
                builder.store(value, pointer, align=4 if float32 else 8)
            return context.get_dummy_value()

        return sig, codegen

    typing.__name__ = f"transpose8_{rows:02x}_{keep:02x}_{'f32' if float32 else 'f64'}"
    return intrinsic(typing)
