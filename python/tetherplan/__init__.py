"""tetherplan: dual-arm manipulation planning for tethered tools."""

from .errors import PlanningError, TaskError
from .robot import Robot
from .scene import Scene
from .task import Task, load_task

__all__ = ["Robot", "Scene", "Task", "load_task", "TaskError", "PlanningError"]
__version__ = "0.1.0"
