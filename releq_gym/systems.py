"""Example systems as :class:`MechanicalSystem` factories: the paper's planar body (Example 12) and
satellite (Example 13), and a rigid body in an ideal fluid on SE(3) (the underwater vehicle)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .lie import SE2, SE3, SO3
from .mechanics import MechanicalSystem
from .validation import positive


def planar_body(mass: float = 1.0, inertia: float = 1.0, arm: float = 1.0) -> MechanicalSystem:
    """The planar rigid body of Example 12 (Fig. 1) on SE(2), ``xi = (omega, v1, v2)``.

    ``I = diag(J, m, m)``; two forces applied at distance ``h`` (``arm``) from the centre of mass,
    giving ``b1 = e2 / m`` and ``b2 = -h/J e1 + e3/m``. The relative equilibrium is ``xi_re = e3``
    (translation along the body's second axis).

    Args:
        mass: ``m > 0``.
        inertia: the moment of inertia ``J > 0``.
        arm: ``h > 0``, the distance from the centre of mass to where the forces act
            (``h = 0`` would break Assumption 2: ``<b_i : b_j> = 0``).

    Raises:
        ValueError: naming the parameter that is non-positive or non-finite.
    """
    m = positive("mass", mass)
    J = positive("inertia", inertia)
    h = positive("arm (h > 0 is needed for Assumption 2)", arm)
    I = np.diag([J, m, m])
    # b = I^{-1} f  =>  f = I b
    B = np.array([[0.0, -h / J], [1.0 / m, 0.0], [0.0, 1.0 / m]])
    return MechanicalSystem(SE2, I, I @ B, np.array([0.0, 0.0, 1.0]), name="planar_body")


def satellite(inertia: Sequence[float] = (1.0, 2.0, 3.0)) -> MechanicalSystem:
    """The satellite with two thrusters of Example 13 on SO(3).

    ``I = diag(J1, J2, J3)``; thrusters about the first two principal axes (``f_i = e_i``, so
    ``b_i = e_i / J_i``); relative equilibrium ``xi_re = e3`` (spin about the unactuated axis).

    Args:
        inertia: ``(J1, J2, J3)``, all positive, with ``J1 != J2`` (Assumption 2 needs
            ``<b1 : b2> = (J2 - J1)/(J1 J2 J3) e3 != 0``).

    Raises:
        ValueError: naming the parameter and, for ``J1 == J2``, Assumption 2.
    """
    values = tuple(inertia) if isinstance(inertia, (list, tuple, np.ndarray)) else None
    if values is None or len(values) != 3:
        raise ValueError(
            f"inertia must be a sequence (J1, J2, J3) of three numbers, got {inertia!r}"
        )
    J = [positive(f"inertia J{i + 1}", v) for i, v in enumerate(values)]
    if abs(J[0] - J[1]) <= 1e-9 * max(J[0], J[1]):
        raise ValueError(
            f"inertia J1 = J2 = {J[0]} breaks Assumption 2 (nonlinear controllability): "
            "<b1 : b2> = (J2 - J1)/(J1 J2 J3) e3 vanishes"
        )
    I = np.diag(J)
    return MechanicalSystem(SO3, I, np.eye(3)[:, :2], np.array([0.0, 0.0, 1.0]), name="satellite")


def _triple(name: str, value: Sequence[float]) -> list[float]:
    values = tuple(value) if isinstance(value, (list, tuple, np.ndarray)) else None
    if values is None or len(values) != 3:
        raise ValueError(f"{name} must be a sequence of three numbers, got {value!r}")
    return [positive(f"{name}[{i}]", v) for i, v in enumerate(values)]


#: Default principal moments of inertia ``(J1, J2, J3)`` of :func:`underwater_vehicle` (rigid
#: body plus added inertia), a prolate body: small about its long (first) axis.
UNDERWATER_INERTIA = (0.5, 1.5, 1.8)
#: Default masses ``(m1, m2, m3)`` (rigid mass plus added mass along each body axis), prolate:
#: the smallest along the long (first) axis.
UNDERWATER_MASSES = (1.0, 2.0, 2.4)


def underwater_vehicle(
    inertia: Sequence[float] = UNDERWATER_INERTIA,
    masses: Sequence[float] = UNDERWATER_MASSES,
) -> MechanicalSystem:
    """A rigid body submerged in an ideal fluid on SE(3) (Kirchhoff's equations), five thrusters.

    Coordinates ``xi = (omega, v)`` (angular first, :class:`~releq_gym.lie.SE3`), inertia
    ``I = diag(J1, J2, J3, m1, m2, m3)``: the ``J_i`` and ``m_i`` include the fluid's added inertia
    and added mass (for a body with three planes of symmetry and its centre of buoyancy at the
    centre of mass, gravity and buoyancy cancelled). With momenta ``Pi = J omega`` and
    ``P = m v`` equation (2) is Kirchhoff's

        ``Pi_dot = Pi x omega + P x v + tau``,   ``P_dot = P x omega + F``.

    Inputs (body-fixed, ``f_i`` in the dual basis): torques about the three body axes
    (``f_1, f_2, f_3 = e_1, e_2, e_3``) and forces along the second and third body axes
    (``f_4 = e_5``, ``f_5 = e_6``); there is no surge thruster. The relative equilibrium is the
    steady glide along the first body axis, ``xi_re = e_4 = (0, 0, 0, 1, 0, 0)``.

    Physics: for a prolate body (``m1 < m2, m3``) the steady glide along the long axis is
    unstable, as the satellite's spin about its intermediate axis is: the Munk moment
    ``P x v`` turns the body broadside. Linearising at ``sigma xi_re`` gives the two pairs of
    real eigenvalues ``+-sigma sqrt(m1 (m3 - m1) / (J2 m3))`` (pitch with heave) and
    ``+-sigma sqrt(m1 (m2 - m1) / (J3 m2))`` (yaw with sway); the other two are zero.
    Assumptions 1-5 hold for every positive parameter set: span{b_i} is everything but surge,
    which ``A_re`` and ``ad_{xi_re}`` keep, and the surge component of ``<b_3 : b_4>`` is
    ``-1/(J3 m1)`` (nonzero), so Assumption 2's rank condition holds.

    Args:
        inertia: ``(J1, J2, J3)``, positive.
        masses: ``(m1, m2, m3)``, positive.

    Raises:
        ValueError: naming the parameter that is not a positive finite number.
    """
    J = _triple("inertia", inertia)
    m = _triple("masses", masses)
    I = np.diag(J + m)
    F = np.zeros((6, 5))
    F[0, 0] = F[1, 1] = F[2, 2] = 1.0
    F[4, 3] = F[5, 4] = 1.0
    xi_re = np.zeros(6)
    xi_re[3] = 1.0
    return MechanicalSystem(SE3, I, F, xi_re, name="underwater_vehicle")


#: Every example system by name (factories with default parameters); tests iterate over it.
SYSTEMS: dict[str, Callable[..., MechanicalSystem]] = {
    "planar_body": planar_body,
    "satellite": satellite,
    "underwater_vehicle": underwater_vehicle,
}
