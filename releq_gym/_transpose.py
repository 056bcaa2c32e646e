"""``transpose8``: an 8x8 float64 transpose between row-major arrays, as packed loads, shuffles
and stores, for compiled code (moving environments' rows into and out of the kernels' blocks).

The task kernels move each environment's state between its row of the state array (one row per
environment, columns side by side) and the block's structure of arrays (one row of lanes per
component, :mod:`releq_gym.mechanics.kernels`). Element by element that is one scalar load and one
scalar store per value at a stride, which the vectorizer cannot pack. Eight environments by eight
components at a time it is sixteen half-vector loads that put the two halves of each vector in
place (a transpose's last stage done by the loads, as inserts the processor can issue on more than
its one shuffle port), the remaining two stages of shuffles (16 ``shufflevector`` of two
8-vectors) and eight packed stores.

:func:`transpose8` builds the operation as a numba intrinsic (LLVM's ``<8 x double>`` vectors, which
the back end lowers to the processor's width): with ``a`` the 8x8 matrix whose row ``r`` is
``src[s_off + r * s_stride : ... + 8]``, it writes column ``k`` of ``a`` to
``dst[d_off + k * d_stride : ... + 8]``:

* ``rows`` (a bit mask fixed when the intrinsic is built): only the columns ``k`` with bit ``k``
  set are written, the other rows of ``dst`` untouched;
* ``keep`` (a bit mask): in each written row only the elements ``e`` with bit ``e`` set take the
  new value; the others are not touched (a masked store);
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
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["transpose8"]

_LANES = 8
# the two in-register stages of the transpose: pairs of rows, then pairs of pairs
_LO1, _HI1 = [0, 8, 2, 10, 4, 12, 6, 14], [1, 9, 3, 11, 5, 13, 7, 15]
_LO2, _HI2 = [0, 1, 8, 9, 4, 5, 12, 13], [2, 3, 10, 11, 6, 7, 14, 15]
_CONCAT = list(range(8))  # two 4-vectors side by side


def _columns(builder: Any, p: list[Any]) -> list[Any]:
    """The columns of the 8x8 matrix ``a`` from the vectors ``p``: ``p[r]`` (``r < 4``) holds
    ``a[r, 0:4]`` and ``a[r + 4, 0:4]``, ``p[r + 4]`` holds ``a[r, 4:8]`` and ``a[r + 4, 4:8]``
    (the halves exchanged as they are loaded). What is left is a 4x4 transpose within each half
    of each vector: two stages of shuffles, 16 in all."""
    mask = ir.VectorType(ir.IntType(32), _LANES)

    def sh(a: Any, b: Any, m: list[int]) -> Any:
        return builder.shuffle_vector(a, b, ir.Constant(mask, m))

    columns: list[Any] = [None] * _LANES
    for h in (0, 4):  # columns h .. h + 3, from p[h .. h + 3]
        t = []
        for r in (h, h + 2):  # pairs of rows interleaved: even elements, then odd
            t += [sh(p[r], p[r + 1], _LO1), sh(p[r], p[r + 1], _HI1)]
        columns[h], columns[h + 2] = sh(t[0], t[2], _LO2), sh(t[0], t[2], _HI2)
        columns[h + 1], columns[h + 3] = sh(t[1], t[3], _LO2), sh(t[1], t[3], _HI2)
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

            ht = ir.VectorType(ir.DoubleType(), 4)
            half = ir.Constant(so.type, 4)
            concat = ir.Constant(ir.VectorType(ir.IntType(32), _LANES), _CONCAT)

            def halves(r: int, offset: Any) -> Any:  # a[r, c:c+4] beside a[r + 4, c:c+4]
                lo = builder.load(at(src_data, offset, ss, r, ht), align=8)
                hi = builder.load(at(src_data, offset, ss, r + 4, ht), align=8)
                return builder.shuffle_vector(lo, hi, concat)

            p = [halves(r, so) for r in range(4)] + [
                halves(r, builder.add(so, half)) for r in range(4)
            ]
            i32 = ir.IntType(32)
            blend_type = ir.VectorType(ir.IntType(1), _LANES)
            align = ir.Constant(i32, 4 if float32 else 8)
            masked_store = cgutils.get_or_insert_function(
                builder.module,
                ir.FunctionType(ir.VoidType(), [ot, ot.as_pointer(), i32, blend_type]),
                f"llvm.masked.store.v8{'f32' if float32 else 'f64'}.p0",
            )
            blend = ir.Constant(blend_type, [bool(keep >> e & 1) for e in range(_LANES)])
            for k, column in enumerate(_columns(builder, p)):
                if not rows >> k & 1:
                    continue
                value = builder.fptrunc(column, ot) if float32 else column
                pointer = at(dst_data, do, ds, k, ot)
                if keep != 0xFF:  # a masked store: the other elements are not touched
                    builder.call(masked_store, [value, pointer, align, blend])
                else:
                    builder.store(value, pointer, align=4 if float32 else 8)
            return context.get_dummy_value()

        return sig, codegen

    typing.__name__ = f"transpose8_{rows:02x}_{keep:02x}_{'f32' if float32 else 'f64'}"
    return intrinsic(typing)
