"""Simple mechanical control systems on Lie groups: dynamics, relative equilibria, assumptions."""

from .assumptions import AssumptionReport, AssumptionResult, check_assumptions
from .integrator import rkmk4_step
from .system import MechanicalSystem

__all__ = [
    "AssumptionReport",
    "AssumptionResult",
    "MechanicalSystem",
    "check_assumptions",
    "rkmk4_step",
]
