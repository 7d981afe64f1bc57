"""tetherplan: dual-arm manipulation planning for tethered tools."""

from .check import check_result
from .errors import PlanningError, TaskError
from .planning import plan_task
from .result import read_result, write_result
from .robot import Robot
from .scene import Scene
from .task import Task, load_task

__all__ = ["Robot", "Scene", "Task", "load_task", "plan_task", "check_result", "read_result", "write_result",
           "TaskError", "PlanningError"]
__version__ = "0.1.0"
