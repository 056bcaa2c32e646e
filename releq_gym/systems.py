"""The two example systems of the paper (Examples 12 and 13) as :class:`MechanicalSystem` factories."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .lie import SE2, SO3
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
        raise ValueError(f"inertia must be a sequence (J1, J2, J3) of three numbers, got {inertia!r}")
    J = [positive(f"inertia J{i + 1}", v) for i, v in enumerate(values)]
    if abs(J[0] - J[1]) <= 1e-9 * max(J[0], J[1]):
        raise ValueError(
            f"inertia J1 = J2 = {J[0]} breaks Assumption 2 (nonlinear controllability): "
            "<b1 : b2> = (J2 - J1)/(J1 J2 J3) e3 vanishes"
        )
    I = np.diag(J)
    return MechanicalSystem(SO3, I, np.eye(3)[:, :2], np.array([0.0, 0.0, 1.0]), name="satellite")
