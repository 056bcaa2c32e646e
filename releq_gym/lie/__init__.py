"""Matrix Lie groups with closed-form exponential and logarithm (no mechanics, no Gymnasium).

:data:`GROUPS` maps each group's short name to its class; tests and kernels iterate over it, so a
new group is one module plus one entry here. Each class carries ``kernel_code`` (the integer that
selects its closed forms in compiled kernels) and ``project`` (the nearest group element).
"""

from ._base import MatrixLieGroup
from .se2 import SE2
from .se3 import SE3
from .so3 import SO3

GROUPS: dict[str, type[MatrixLieGroup]] = {"SO3": SO3, "SE2": SE2, "SE3": SE3}

__all__ = ["GROUPS", "SE2", "SE3", "SO3", "MatrixLieGroup"]
