"""Matrix Lie groups with closed-form exponential and logarithm (no mechanics, no Gymnasium)."""

from ._base import MatrixLieGroup
from .se2 import SE2
from .so3 import SO3

GROUPS: dict[str, type[MatrixLieGroup]] = {"SO3": SO3, "SE2": SE2}

__all__ = ["GROUPS", "SE2", "SO3", "MatrixLieGroup"]
