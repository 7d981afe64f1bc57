"""tetherplan: dual-arm manipulation planning for tethered tools."""

from .errors import PlanningError, TaskError
from .io.result import read_result, write_result
from .io.task import Task, load_task
from .model.robot import Robot
from .planners.registry import plan_task
from .verify.check import check_result
from .world.scene import Scene

__all__ = ["Robot", "Scene", "Task", "load_task", "plan_task", "check_result", "read_result", "write_result",
           "TaskError", "PlanningError"]
__version__ = "0.1.0"
