"""The transverse pose error: the class of ``g_ref^{-1} g`` modulo ``exp(s xi_re)`` (reference).

With ``h = g_ref^{-1} g`` the reference set is ``{exp(s xi_re)}``; writing
``g = g_ref exp(s xi_re) g_e``, the pose error is the class of ``h`` modulo *left* multiplication by
``exp(s xi_re)``. Left translations commute with the left-invariant dynamics ``h_dot = h xi``, so
this class evolves as a function of itself and ``xi`` only: together with ``xi`` it is a Markov
observation. (The class modulo *right* multiplication would change with the unobserved along-track
coordinate ``s``.) It has ``n - 1`` components.

The formulas are written for ``xi_re`` along a coordinate axis (a positive multiple of ``e3`` on
SO(3) and SE(2), of ``e4`` on SE(3); the class modulo ``exp(s c xi_re)`` is the same for any
``c != 0``):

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

* SE(3) (``xi = (omega, v)``, ``xi_re = e4`` a translation along the body's first axis): with
  ``h = (R_h, p_h)``, left multiplication by ``exp(s e4)`` adds ``s e1`` to ``p_h``, so the class
  is ``(R_h, p_h[1], p_h[2])``: the five components are the rotation vector ``log(R_h)`` (norm in
  ``[0, pi]``) and the two transverse offsets ``(h_13, h_23)``.

A general ``xi_re`` (any direction on SO(3); a pure translation ``(0, v)`` on SE(2) and SE(3)) is
brought to the axis by a change of body frame: :func:`axis_frame` gives a rotation ``c`` with
``Ad_c xi_re = |xi_re| e_axis``; since ``exp(s Ad_c xi_re) = c exp(s xi_re) c^-1``, the class of
``h`` modulo ``exp(s xi_re)`` is the axis formula applied to ``c h c^-1`` (exactly, not to first
order). That is the frame of ``system.in_body_frame(c)``, in which the environments simulate such a
system. An ``xi_re`` with a rotational part on SE(2)/SE(3) (a circular or helical glide) raises
``NotImplementedError``.

:func:`pose_error` is the NumPy reference; the environments' compiled task kernel
(:mod:`releq_gym.envs.task_kernels`) evaluates the same formulas per step (tested to agree).
:func:`pose_cost` is a smooth surrogate of ``|pose_error|^2`` with the same second-order term,
written with indexing and arithmetic only, so that it accepts NumPy arrays and symbolic matrices
(CasADi ``SX``/``MX``) alike: the MPC baseline minimises it.

Extending: the formulas are chosen by ``group.kernel_code`` (:data:`POSE_ERRORS`,
:data:`POSE_COSTS`, :data:`POSE_AXES`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..lie import SE2, SE3, SO3, MatrixLieGroup

__all__ = [
    "POSE_AXES",
    "POSE_COSTS",
    "POSE_ERRORS",
    "axis_frame",
    "pose_cost",
    "pose_error",
    "relative_pose",
]

Array = np.ndarray
#: Relative size of the off-axis components of ``xi_re`` below which it counts as on the axis.
AXIS_TOL = 1e-12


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


def _so3_log(R: Array) -> Array:
    return np.asarray(SO3.log(R), dtype=float)


def _se3_rotation_offsets(h: Array) -> Array:
    return np.concatenate([_so3_log(h[:3, :3]), [float(h[1, 3]), float(h[2, 3])]])


def _se3_cost(h: Any) -> Any:
    # (3 - tr R_h) + offsets^2 = 2 (1 - cos angle) + offsets^2
    return 3.0 - h[0, 0] - h[1, 1] - h[2, 2] + h[1, 3] ** 2 + h[2, 3] ** 2


def _so3_cost(h: Any) -> Any:
    # |h^T e3 - e3|^2 = 2 (1 - cos tilt)
    return h[2, 0] ** 2 + h[2, 1] ** 2 + (h[2, 2] - 1.0) ** 2


def _se2_cost(h: Any) -> Any:
    # 2 (1 - cos heading) + offset^2
    return 2.0 * (1.0 - h[0, 0]) + h[0, 2] ** 2


#: kernel_code -> pose error of ``h`` (for ``xi_re`` along the group's axis, :data:`POSE_AXES`).
POSE_ERRORS: dict[int, Callable[[Array], Array]] = {
    SO3.kernel_code: _so3_tilt,
    SE2.kernel_code: _se2_heading_offset,
    SE3.kernel_code: _se3_rotation_offsets,
}
#: kernel_code -> smooth surrogate of ``|pose error|^2`` (for ``xi_re`` along the axis).
POSE_COSTS: dict[int, Callable[[Any], Any]] = {
    SO3.kernel_code: _so3_cost,
    SE2.kernel_code: _se2_cost,
    SE3.kernel_code: _se3_cost,
}
#: kernel_code -> index of the coordinate axis the formulas expect ``xi_re`` along.
POSE_AXES: dict[int, int] = {SO3.kernel_code: 2, SE2.kernel_code: 2, SE3.kernel_code: 3}


def _rotation_to(u: Array, axis: Array) -> Array:
    """A rotation ``R`` (3x3) with ``R u = axis`` for unit vectors (Rodrigues about ``u x axis``)."""
    k = np.cross(u, axis)
    s, c = float(np.linalg.norm(k)), float(u @ axis)
    if s < 1e-15:
        if c > 0.0:
            return np.eye(3)
        # opposite: a half turn about any axis orthogonal to u
        o = np.eye(3)[int(np.argmin(np.abs(u)))]
        k = np.cross(u, o)
        k /= np.linalg.norm(k)
        return 2.0 * np.outer(k, k) - np.eye(3)
    return np.asarray(SO3.exp(k / s * math.atan2(s, c)), dtype=float)


def axis_frame(group: type[MatrixLieGroup], xi_re: Any) -> Array | None:
    """A rotation ``c`` of ``group`` with ``Ad_c xi_re = |xi_re| e_axis`` (:data:`POSE_AXES`),
    or ``None`` when ``xi_re`` already lies along the positive axis.

    Raises:
        NotImplementedError: for a group without pose error, or an ``xi_re`` with a rotational
            part on SE(2)/SE(3) (a circular or helical glide: no axis frame of this kind).
        ValueError: ``xi_re`` is zero.
    """
    code = getattr(group, "kernel_code", None)
    if code not in POSE_AXES:
        raise NotImplementedError(f"no transverse pose error for the group {group.name}")
    z = np.asarray(xi_re, dtype=float)
    axis = POSE_AXES[code]
    norm = float(np.linalg.norm(z))
    if not norm > 0.0:
        raise ValueError("xi_re must be nonzero")
    off = np.delete(z, axis)
    if z[axis] > 0.0 and float(np.abs(off).max()) <= AXIS_TOL * norm:
        return None
    if code == SO3.kernel_code:
        return _rotation_to(z / norm, np.eye(3)[2])
    r = group.rotation_dim if code == SE3.kernel_code else 1
    if float(np.abs(z[:r]).max()) > AXIS_TOL * norm:
        raise NotImplementedError(
            f"xi_re = {z.tolist()} has a rotational part: the transverse pose error on "
            f"{group.name} is implemented for a translational xi_re (0, v)"
        )
    v = z[r:] / norm
    if code == SE2.kernel_code:
        angle = math.atan2(v[0], v[1])  # rotate v onto the second axis
        ca, sa = math.cos(angle), math.sin(angle)
        return np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    c = np.eye(4)
    c[:3, :3] = _rotation_to(v, np.eye(3)[0])
    return c


def _moved(group: type[MatrixLieGroup], xi_re: Any, h: Any) -> Any:
    c = axis_frame(group, xi_re)
    if c is None:
        return h
    return c @ np.asarray(h, dtype=float) @ group.inverse(c)


def pose_error(group: type[MatrixLieGroup], xi_re: Any, h: Any) -> Array:
    """The transverse pose error (``n - 1`` numbers) of ``h = g_ref^{-1} g`` (module docstring).

    Raises:
        NotImplementedError: for a group or an ``xi_re`` not covered (see :func:`axis_frame`).
    """
    code = group.kernel_code
    return POSE_ERRORS[code](np.asarray(_moved(group, xi_re, h), dtype=float))


def pose_cost(group: type[MatrixLieGroup], xi_re: Any, h: Any) -> Any:
    """Smooth surrogate of ``|pose_error(h)|^2`` with the same second-order term.

    SO(3): ``|h^T e3 - e3|^2 = 2 (1 - cos tilt)``; SE(2): ``2 (1 - cos heading) + offset^2``;
    SE(3): ``3 - tr R_h + h_13^2 + h_23^2 = 2 (1 - cos angle) + offsets^2``. ``h`` may be a NumPy
    array or, for ``xi_re`` along the axis, a symbolic matrix (anything indexable as ``h[i, j]``).
    """
    code = getattr(group, "kernel_code", None)
    if code not in POSE_COSTS:
        raise NotImplementedError(f"no transverse pose error for the group {group.name}")
    if axis_frame(group, xi_re) is None:
        return POSE_COSTS[code](h)
    return POSE_COSTS[code](_moved(group, xi_re, h))
