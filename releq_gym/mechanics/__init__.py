"""Simple mechanical control systems on Lie groups: dynamics, relative equilibria, assumptions."""

from .assumptions import (
    AssumptionReport,
    AssumptionResult,
    SystemScale,
    check_assumptions,
    system_scale,
)
from .integrator import rkmk4_step
from .recombination import recombine_inputs
from .system import MechanicalSystem

__all__ = [
    "AssumptionReport",
    "AssumptionResult",
    "MechanicalSystem",
    "SystemScale",
    "check_assumptions",
    "recombine_inputs",
    "rkmk4_step",
    "system_scale",
]
