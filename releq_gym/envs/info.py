"""The ``info`` dicts, built from the state rows in one place (:data:`~.layout.INFO_FIELDS`).

Three shapes of the same content:

* :func:`row_info` -- the single environment's ``info`` (Python floats and bools, small arrays);
* :func:`batched_info` -- the vector environment's ``info`` (arrays with a leading batch axis);
* :func:`row_infos` -- one single-environment ``info`` per requested row of a batch (what SB3
  consumes; the native vector environment offers it as ``info_dicts``, so the SB3 adapter does not
  have to split the batched arrays);
* :class:`LazyInfo` -- the vector environment's default step ``info``: :func:`batched_info` built on
  its first read.

Every array is a view of one private copy of the state taken at the call, so later steps never
change a returned ``info``. The default layout is that of ``n = 3`` (:data:`~.layout.LAYOUT_3`);
``layout=`` (a :class:`~.layout.TaskLayout`) gives the same keys for any ``n``, ``m`` (shapes
``g``/``g_ref`` ``(k, k)``, ``xi`` ``(n,)``, ``force`` ``(m,)``, ``pose_error`` ``(n - 1,)``), and
:func:`make_row_info` the single environment's builder for a layout.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, MutableMapping, Sequence
from typing import Any

import numpy as np

from .._numba import nb
from ..mechanics.kernels import BLOCK
from .layout import (
    COL_COST_FORCE,
    COL_COST_POSE,
    COL_COST_SPEED,
    COL_COST_TRANSVERSE,
    COL_DIVERGED,
    COL_FORCE,
    COL_G,
    COL_G_REF,
    COL_PENALTY,
    COL_POSE,
    COL_SPEED,
    COL_STEP,
    COL_TARGET,
    COL_TRANSVERSE,
    COL_XI,
    INFO_FIELDS,
    INFO_KEYS,
    LAYOUT_3,
    TaskLayout,
)
from .threads import chunk_blocks, run_step

__all__ = ["INFO_KEYS", "LazyInfo", "batched_info", "make_row_info", "row_info", "row_infos"]

Field = tuple[str, Any, tuple[int, ...], str]


def _fields(table: Iterable[tuple[str, int, tuple[int, ...], str]]) -> tuple[Field, ...]:
    """The table with the array slices precomputed, in the table's order."""
    return tuple(
        (key, slice(col, col + math.prod(shape)) if kind == "array" else col, shape, kind)
        for key, col, shape, kind in table
    )


class _Batched:
    """How :func:`batched_info` builds each field of a layout's table: the columns of the
    ``"bool"`` and ``"time"`` fields (computed in one compiled pass with the copy) and, per field,
    where its array comes from."""

    def __init__(self, fields: tuple[Field, ...]) -> None:
        self.bool_cols = np.array([f[1] for f in fields if f[3] == "bool"], dtype=np.int64)
        self.time_cols = np.array([f[1] for f in fields if f[3] == "time"], dtype=np.int64)
        plan: list[tuple[str, str, Any, tuple[int, ...] | None]] = []
        bools = times = 0
        for key, where, shape, kind in fields:
            if kind == "bool":
                plan.append((key, "bool", bools, None))
                bools += 1
            elif kind == "time":
                plan.append((key, "time", times, None))
                times += 1
            else:  # a view of the copy (reshaped only for matrices)
                plan.append((key, "view", where, shape if len(shape) > 1 else None))
        self.plan = tuple(plan)


_FIELDS = _fields(INFO_FIELDS)
_LAYOUT_FIELDS: dict[TaskLayout, tuple[Field, ...]] = {LAYOUT_3: _FIELDS}
_LAYOUT_BATCHED: dict[TaskLayout, _Batched] = {}


def _fields_of(layout: TaskLayout) -> tuple[Field, ...]:
    fields = _LAYOUT_FIELDS.get(layout)
    if fields is None:
        fields = _LAYOUT_FIELDS[layout] = _fields(layout.info_fields())
    return fields


def _batched_of(layout: TaskLayout) -> _Batched:
    batched = _LAYOUT_BATCHED.get(layout)
    if batched is None:
        batched = _LAYOUT_BATCHED[layout] = _Batched(_fields_of(layout))
    return batched


@nb.njit(cache=True, nogil=True)
def _snapshot(state, bool_cols, time_cols, dt):  # noqa: ANN001, ANN202
    """A copy of ``state``, the nonzero tests of its columns ``bool_cols`` and its columns
    ``time_cols`` times ``dt`` (one row per column), in one compiled call."""
    copy, bools, times = _snapshot_arrays(state, bool_cols, time_cols)
    _snapshot_rows(state, bool_cols, time_cols, dt, copy, bools, times, 0, state.shape[0])
    return copy, bools, times


@nb.njit(cache=True, nogil=True, parallel=True)
def _snapshot_parallel(state, bool_cols, time_cols, dt, threads):  # noqa: ANN001, ANN202
    """:func:`_snapshot` with the rows split into the same ``threads`` chunks of blocks as the
    parallel task step (``threads.chunk_blocks``): each thread copies the rows its
    step has just written, from its own cache, instead of the calling thread fetching them."""
    rows = state.shape[0]
    copy, bools, times = _snapshot_arrays(state, bool_cols, time_cols)
    blocks = (rows + BLOCK - 1) // BLOCK
    for chunk in nb.prange(threads):
        b0, b1 = chunk_blocks(chunk, blocks, threads)
        lo, hi = min(rows, b0 * BLOCK), min(rows, b1 * BLOCK)
        _snapshot_rows(state, bool_cols, time_cols, dt, copy, bools, times, lo, hi)
    return copy, bools, times


@nb.njit(cache=True, nogil=True, inline="always")
def _snapshot_arrays(state, bool_cols, time_cols):  # noqa: ANN001, ANN202
    rows = state.shape[0]
    bools = np.empty((bool_cols.shape[0], rows), dtype=np.bool_)
    return np.empty_like(state), bools, np.empty((time_cols.shape[0], rows))


@nb.njit(cache=True, nogil=True, inline="always")
def _snapshot_rows(state, bool_cols, time_cols, dt, copy, bools, times, lo, hi):  # noqa: ANN001, ANN202
    """Rows ``lo .. hi - 1`` of :func:`_snapshot`'s arrays."""
    copy[lo:hi] = state[lo:hi]
    for k in range(bool_cols.shape[0]):
        c = bool_cols[k]
        for i in range(lo, hi):
            bools[k, i] = state[i, c] != 0.0
    for k in range(time_cols.shape[0]):
        c = time_cols[k]
        for i in range(lo, hi):
            times[k, i] = state[i, c] * dt


class LayoutRowInfo:
    """:func:`row_info` for any layout (a picklable callable): the same dict literal with the
    layout's slices and columns (``tests/test_envs_api.py`` checks it against the table)."""

    def __init__(self, layout: TaskLayout) -> None:
        self.layout = lay = layout
        k, n, m = lay.k, lay.n, lay.m
        self.shape_g = (k, k)
        self.g = slice(lay.col_g, lay.col_g + k * k)
        self.xi = slice(lay.col_xi, lay.col_xi + n)
        self.g_ref = slice(lay.col_g_ref, lay.col_g_ref + k * k)
        self.force = slice(lay.col_force, lay.col_force + m)
        self.pose = slice(lay.col_pose, lay.col_pose + n - 1)

    def __call__(self, row: np.ndarray, dt: float) -> tuple[dict[str, Any], list[float]]:
        lay = self.layout
        r = row.copy()
        v = r.tolist()
        info = {
            "g": r[self.g].reshape(self.shape_g),
            "xi": r[self.xi],
            "g_ref": r[self.g_ref].reshape(self.shape_g),
            "t": v[lay.col_step] * dt,
            "speed": v[lay.col_speed],
            "target_speed": v[lay.col_target],
            "force": r[self.force],
            "transverse_velocity": v[lay.col_transverse],
            "pose_error": r[self.pose],
            "cost_speed": v[lay.col_cost_speed],
            "cost_transverse": v[lay.col_cost_transverse],
            "cost_pose": v[lay.col_cost_pose],
            "cost_force": v[lay.col_cost_force],
            "diverged": v[lay.col_diverged] != 0.0,
            "termination_penalty": v[lay.col_penalty],
        }
        return info, v


def make_row_info(layout: TaskLayout) -> Any:
    """The single environment's ``info`` builder for ``layout``: :func:`row_info` for ``n = 3``,
    else a :class:`LayoutRowInfo` (same keys, order and kinds)."""
    if layout == LAYOUT_3:
        return row_info
    return LayoutRowInfo(layout)


def _column(s: np.ndarray, dt: float, field: tuple[str, Any, tuple[int, ...], str]) -> np.ndarray:
    """The values of one ``info`` field for every row of ``s`` (leading batch axis)."""
    _, where, shape, kind = field
    if kind == "array":
        return s[:, where].reshape(s.shape[0], *shape)
    if kind == "bool":
        return s[:, where] != 0.0
    if kind == "time":
        return s[:, where] * dt
    return s[:, where]


def row_info(row: np.ndarray, dt: float) -> tuple[dict[str, Any], list[float]]:
    """The single environment's ``info`` of a state row, and the row as a list of floats.

    The hot path of every single-environment step spells :data:`~.layout.INFO_FIELDS` out as one
    dict literal (about 1.5 us per step faster than a loop over the table);
    ``tests/test_envs_api.py::test_info_builders_follow_the_table`` checks the two agree.
    """
    r = row.copy()
    v = r.tolist()
    info = {
        "g": r[COL_G : COL_G + 9].reshape(3, 3),
        "xi": r[COL_XI : COL_XI + 3],
        "g_ref": r[COL_G_REF : COL_G_REF + 9].reshape(3, 3),
        "t": v[COL_STEP] * dt,
        "speed": v[COL_SPEED],
        "target_speed": v[COL_TARGET],
        "force": r[COL_FORCE : COL_FORCE + 2],
        "transverse_velocity": v[COL_TRANSVERSE],
        "pose_error": r[COL_POSE : COL_POSE + 2],
        "cost_speed": v[COL_COST_SPEED],
        "cost_transverse": v[COL_COST_TRANSVERSE],
        "cost_pose": v[COL_COST_POSE],
        "cost_force": v[COL_COST_FORCE],
        "diverged": v[COL_DIVERGED] != 0.0,
        "termination_penalty": v[COL_PENALTY],
    }
    return info, v


def batched_info(
    state: np.ndarray, dt: float, layout: TaskLayout = LAYOUT_3, threads: int = 1
) -> dict[str, np.ndarray]:
    """The vector environment's ``info``: the same keys, arrays with a leading batch axis (the
    values of :func:`_column` on a copy of the state, built with one compiled pass; on
    ``threads`` threads, as the last step ran, where threads are allowed: ``threads.run_step``)."""
    how = _batched_of(layout)
    args = (state, how.bool_cols, how.time_cols, float(dt))
    s, bools, times = run_step(_snapshot, _snapshot_parallel, args, state.shape[0], threads)
    rows = s.shape[0]
    info: dict[str, np.ndarray] = {}
    for key, kind, where, shape in how.plan:
        if kind == "view":
            info[key] = s[:, where] if shape is None else s[:, where].reshape(rows, *shape)
        elif kind == "bool":
            info[key] = bools[where]
        else:
            info[key] = times[where]
    return info


def row_infos(
    state: np.ndarray,
    dt: float,
    rows: Sequence[int] | None = None,
    keys: Iterable[str] | None = None,
    layout: TaskLayout = LAYOUT_3,
) -> list[dict[str, Any]]:
    """One :func:`row_info` dict per row in ``rows`` (default: all), restricted to ``keys``.

    The same values as :func:`row_info` row by row, built column-wise (a few array operations for
    the whole batch, then one dict per row).
    """
    count = state.shape[0] if rows is None else len(rows)
    if keys is None and count <= 4:  # a few rows: row by row is faster
        indices = range(count) if rows is None else rows
        one = make_row_info(layout)
        return [one(state[i], dt)[0] for i in indices]
    s = state.copy() if rows is None else state[list(rows)]
    wanted = None if keys is None else set(keys)
    if wanted is not None:
        unknown = wanted - set(INFO_KEYS)
        if unknown:
            raise ValueError(f"keys: unknown info keys {sorted(unknown)}; known: {list(INFO_KEYS)}")
        if not wanted:
            return [{} for _ in range(count)]
    names: list[str] = []
    columns: list[Any] = []
    for field in _fields_of(layout):
        if wanted is None or field[0] in wanted:
            names.append(field[0])
            column = _column(s, dt, field)
            columns.append(list(column) if field[3] == "array" else column.tolist())
    return [dict(zip(names, values, strict=True)) for values in zip(*columns, strict=True)]


class LazyInfo(MutableMapping[str, Any]):
    """A vector environment's ``info`` of one step, built on its first read.

    The keys are those of :func:`batched_info` plus their ``"_key"`` masks (and whatever a
    wrapper sets); reading a value builds all of them, from the state as it was at that step. It
    can be read until the environment steps or resets again: reading it later raises
    ``RuntimeError`` (a copy taken by ``dict(info)`` before the next step stays valid), so it never
    shows a later step's values. Setting and deleting keys work as on a dict.
    """

    __slots__ = ("_build", "_data", "_extra", "_generation", "_keys", "_owner")

    def __init__(
        self, owner: Any, generation: int, keys: Sequence[str], build: Callable[[], dict[str, Any]]
    ) -> None:
        self._owner = owner
        self._generation = generation
        self._keys = keys
        self._build = build
        self._data: dict[str, Any] | None = None
        self._extra: dict[str, Any] = {}

    @property
    def built(self) -> bool:
        """Whether the values have been built (by a read)."""
        return self._data is not None

    def _values(self) -> dict[str, Any]:
        if self._data is None:
            if self._owner.info_generation != self._generation:
                raise RuntimeError(
                    "this info belongs to an earlier step of the vector environment, which has "
                    "stepped or reset since: read it before the next step (or copy it with "
                    "dict(info)), or make the environment with info='full'"
                )
            data = self._build()
            data.update(self._extra)
            self._data = data
            self._extra = {}
        return self._data

    def __getitem__(self, key: str) -> Any:
        if self._data is None and key in self._extra:
            return self._extra[key]
        return self._values()[key]

    def __setitem__(self, key: str, value: Any) -> None:
        if self._data is None:
            self._extra[key] = value
        else:
            self._data[key] = value

    def __delitem__(self, key: str) -> None:
        del self._values()[key]

    def __iter__(self) -> Iterator[str]:
        if self._data is not None:
            return iter(self._data)
        return iter([*self._keys, *(k for k in self._extra if k not in self._keys)])

    def __len__(self) -> int:
        if self._data is not None:
            return len(self._data)
        return len(self._keys) + sum(k not in self._keys for k in self._extra)

    def __contains__(self, key: object) -> bool:
        if self._data is not None:
            return key in self._data
        return key in self._keys or key in self._extra

    def __repr__(self) -> str:
        if self._data is None and self._owner.info_generation != self._generation:
            return f"LazyInfo(<expired: step {self._generation}>)"
        return f"LazyInfo({self._values()!r})"
