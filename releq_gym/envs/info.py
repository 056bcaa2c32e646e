"""The ``info`` dicts, built from the state rows in one place (:data:`~.layout.INFO_FIELDS`).

Three shapes of the same content:

* :func:`row_info` -- the single environment's ``info`` (Python floats and bools, small arrays);
* :func:`batched_info` -- the vector environment's ``info`` (arrays with a leading batch axis);
* :func:`row_infos` -- one single-environment ``info`` per requested row of a batch (what SB3
  consumes; the native vector environment offers it as ``info_dicts``, so the SB3 adapter does not
  have to split the batched arrays).

Every array is a view of one private copy of the state taken at the call, so later steps never
change a returned ``info``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from operator import itemgetter
from typing import Any

import numpy as np

from .layout import INFO_FIELDS, INFO_KEYS

__all__ = ["INFO_KEYS", "batched_info", "row_info", "row_infos"]

# the table split by kind once, so that building an info costs a few C-level calls
_SCALARS = tuple((key, col) for key, col, _, kind in INFO_FIELDS if kind == "float")
_SCALAR_KEYS = tuple(key for key, _ in _SCALARS)
_scalar_values = itemgetter(*(col for _, col in _SCALARS))
_ARRAYS = tuple(
    (key, slice(col, col + math.prod(shape)), shape)
    for key, col, shape, kind in INFO_FIELDS
    if kind == "array"
)
_BOOLS = tuple((key, col) for key, col, _, kind in INFO_FIELDS if kind == "bool")
_TIMES = tuple((key, col) for key, col, _, kind in INFO_FIELDS if kind == "time")


def row_info(row: np.ndarray, dt: float) -> tuple[dict[str, Any], list[float]]:
    """The single environment's ``info`` of a state row, and the row as a list of floats."""
    r = row.copy()
    v = r.tolist()
    info: dict[str, Any] = dict(zip(_SCALAR_KEYS, _scalar_values(v), strict=True))
    for key, part, shape in _ARRAYS:
        info[key] = r[part].reshape(shape)
    for key, col in _BOOLS:
        info[key] = v[col] != 0.0
    for key, col in _TIMES:
        info[key] = v[col] * dt
    return info, v


def batched_info(state: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The vector environment's ``info``: the same keys, arrays with a leading batch axis."""
    n = state.shape[0]
    s = state.copy()
    info: dict[str, np.ndarray] = {}
    for key, col in _SCALARS:
        info[key] = s[:, col]
    for key, part, shape in _ARRAYS:
        info[key] = s[:, part].reshape(n, *shape)
    for key, col in _BOOLS:
        info[key] = s[:, col] != 0.0
    for key, col in _TIMES:
        info[key] = s[:, col] * dt
    return info


def row_infos(
    state: np.ndarray,
    dt: float,
    rows: Sequence[int] | None = None,
    keys: Iterable[str] | None = None,
) -> list[dict[str, Any]]:
    """One :func:`row_info` dict per row in ``rows`` (default: all), restricted to ``keys``.

    The same values as :func:`row_info` row by row, built column-wise (a few array operations for
    the whole batch, then one dict per row).
    """
    if keys is None and (
        rows is None and state.shape[0] <= 4 or rows is not None and len(rows) <= 4
    ):
        # a few rows: row by row is faster
        indices = range(state.shape[0]) if rows is None else rows
        return [row_info(state[i], dt)[0] for i in indices]
    s = state.copy() if rows is None else state[list(rows)]
    n = s.shape[0]
    wanted = None if keys is None else set(keys)
    if wanted is not None:
        unknown = wanted - set(INFO_KEYS)
        if unknown:
            raise ValueError(f"keys: unknown info keys {sorted(unknown)}; known: {list(INFO_KEYS)}")
        if not wanted:
            return [{} for _ in range(n)]
    names: list[str] = []
    columns: list[Any] = []
    for key, col in _SCALARS:
        if wanted is None or key in wanted:
            names.append(key)
            columns.append(s[:, col].tolist())
    for key, part, shape in _ARRAYS:
        if wanted is None or key in wanted:
            names.append(key)
            columns.append(list(s[:, part].reshape(n, *shape)))
    for key, col in _BOOLS:
        if wanted is None or key in wanted:
            names.append(key)
            columns.append((s[:, col] != 0.0).tolist())
    for key, col in _TIMES:
        if wanted is None or key in wanted:
            names.append(key)
            columns.append((s[:, col] * dt).tolist())
    return [dict(zip(names, values, strict=True)) for values in zip(*columns, strict=True)]
