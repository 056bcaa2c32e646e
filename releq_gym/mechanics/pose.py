"""The transverse pose error: the class of ``g_ref^{-1} g`` modulo ``exp(s xi_re)`` (reference).

With ``h = g_ref^{-1} g`` the reference set is ``{exp(s xi_re)}``; writing
``g = g_ref exp(s xi_re) g_e``, the pose error is the class of ``h`` modulo *left* multiplication by
``exp(s xi_re)``. Left translations commute with the left-invariant dynamics ``h_dot = h xi``, so
this class evolves as a function of itself and ``xi`` only: together with ``xi`` it is a Markov
observation. (The class modulo *right* multiplication would change with the unobserved along-track
coordinate ``s``.) It has ``n - 1`` components.

Implemented for ``xi_re = e3`` (the two systems of the paper):

* SE(2) (``xi = (omega, v1, v2)``, ``xi_re = e3`` a translation along the body's second axis):
  ``(heading, offset)`` with ``heading = atan2(h_10, h_00)`` in ``(-pi, pi]`` and ``offset = h_02``,
  the signed distance of the body's origin from the line ``{g_ref exp(s e3)}`` measured along
  ``g_ref``'s first axis. Both are invariant under ``h -> exp(s e3) h``.
* SO(3), ``xi_re = e3``: with ``a = h^T e3`` (the reference spin axis in body coordinates) and the
  tilt angle ``theta = atan2(|(a_1, a_2)|, a_3)`` in ``[0, pi]``, the tilt vector
  ``theta (a_2, -a_1) / sin(theta)``: the rotation vector (third component 0) taking ``a`` to the
  body's ``e3``. Its norm is the tilt angle; to first order it equals the first two components of
  ``log(h)``. At ``theta = pi`` (axis reversed) the direction is undefined and ``(pi, 0)`` is
  returned.

:func:`pose_error` is the NumPy reference; the environments' compiled task kernel
(:mod:`releq_gym.envs.task_kernels`) evaluates the same formulas per step (tested to agree).
:func:`pose_cost` is a smooth surrogate of ``|pose_error|^2`` with the same second-order term,
written with indexing and arithmetic only, so that it accepts NumPy arrays and symbolic matrices
(CasADi ``SX``/``MX``) alike: the MPC baseline minimises it.

Extending: the formulas are chosen by ``group.kernel_code`` (:data:`POSE_ERRORS`,
:data:`POSE_COSTS`). A general ``xi_re`` reduces to ``e3`` by a fixed change of body frame ``A``
with ``A xi_re = e3`` (``h -> A h A^{-1}`` for a group automorphism); SE(3) adds a function of
the same signature with ``n - 1 = 5`` components. Until then other cases raise
``NotImplementedError``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..lie import SE2, SO3, MatrixLieGroup

__all__ = ["POSE_COSTS", "POSE_ERRORS", "pose_cost", "pose_error", "relative_pose"]

Array = np.ndarray
_E3 = (0.0, 0.0, 1.0)


def relative_pose(group: type[MatrixLieGroup], g_ref: Any, g: Any) -> Array:
    """``h = g_ref^{-1} g``."""
    return np.asarray(group.inverse(np.asarray(g_ref, dtype=float)) @ np.asarray(g, dtype=float))


def _so3_tilt(h: Array) -> Array:
    q0, q1, q2 = float(h[2, 0]), float(h[2, 1]), float(h[2, 2])  # a = h^T e3
    s = math.sqrt(q0 * q0 + q1 * q1)
    theta = math.atan2(s, q2)
    if s > 0.0:
        f = theta / s
        return np.array([f * q1, -f * q0])
    if q2 >= 0.0:
        return np.zeros(2)
    if q2 < 0.0:
        return np.array([math.pi, 0.0])
    return np.full(2, math.nan)


def _se2_heading_offset(h: Array) -> Array:
    heading = math.atan2(float(h[1, 0]), float(h[0, 0]))
    if heading == -math.pi:
        heading = math.pi
    return np.array([heading, float(h[0, 2])])


def _so3_cost(h: Any) -> Any:
    # |h^T e3 - e3|^2 = 2 (1 - cos tilt)
    return h[2, 0] ** 2 + h[2, 1] ** 2 + (h[2, 2] - 1.0) ** 2


def _se2_cost(h: Any) -> Any:
    # 2 (1 - cos heading) + offset^2
    return 2.0 * (1.0 - h[0, 0]) + h[0, 2] ** 2


#: kernel_code -> pose error of ``h`` (for ``xi_re = e3``).
POSE_ERRORS: dict[int, Callable[[Array], Array]] = {
    SO3.kernel_code: _so3_tilt,
    SE2.kernel_code: _se2_heading_offset,
}
#: kernel_code -> smooth surrogate of ``|pose error|^2`` (for ``xi_re = e3``).
POSE_COSTS: dict[int, Callable[[Any], Any]] = {
    SO3.kernel_code: _so3_cost,
    SE2.kernel_code: _se2_cost,
}


def _check(group: type[MatrixLieGroup], xi_re: Any, table: dict[int, Any]) -> Any:
    code = getattr(group, "kernel_code", None)
    if code not in table:
        raise NotImplementedError(f"no transverse pose error for the group {group.name}")
    if not np.array_equal(np.asarray(xi_re, dtype=float), _E3):
        raise NotImplementedError(
            f"the transverse pose error is implemented for xi_re = e3, got {np.asarray(xi_re)}"
        )
    return table[code]


def pose_error(group: type[MatrixLieGroup], xi_re: Any, h: Any) -> Array:
    """The transverse pose error (``n - 1`` numbers) of ``h = g_ref^{-1} g`` (module docstring).

    Raises:
        NotImplementedError: for a group or an ``xi_re`` not covered yet.
    """
    return _check(group, xi_re, POSE_ERRORS)(np.asarray(h, dtype=float))


def pose_cost(group: type[MatrixLieGroup], xi_re: Any, h: Any) -> Any:
    """Smooth surrogate of ``|pose_error(h)|^2`` with the same second-order term.

    SO(3): ``|h^T e3 - e3|^2 = 2 (1 - cos tilt)``; SE(2): ``2 (1 - cos heading) + offset^2``.
    ``h`` may be a NumPy array or a symbolic matrix (anything indexable as ``h[i, j]``).
    """
    return _check(group, xi_re, POSE_COSTS)(h)
