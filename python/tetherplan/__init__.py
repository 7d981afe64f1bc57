"""tetherplan: dual-arm manipulation planning for tethered tools."""

from .errors import PlanningError, TaskError
from .robot import Robot
from .scene import Scene

__all__ = ["Robot", "Scene", "TaskError", "PlanningError"]
__version__ = "0.1.0"
