"""tetherplan: dual-arm manipulation planning for tethered tools."""

from .errors import PlanningError, TaskError
from .robot import Robot

__all__ = ["Robot", "TaskError", "PlanningError"]
__version__ = "0.1.0"
