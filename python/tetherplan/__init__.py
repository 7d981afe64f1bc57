"""tetherplan: dual-arm manipulation planning for tethered tools."""

from importlib import import_module

from .errors import PlanningError, TaskError

# The public names, loaded on first use: importing the planners takes a
# second or more, and the command line wants to hold Ctrl-C back while it
# does (cli/main.py) instead of having it lost in a third-party import.
_EXPORTS = {
    "read_result": ".io.result", "write_result": ".io.result",
    "Task": ".io.task", "load_task": ".io.task",
    "Robot": ".model.robot",
    "plan_task": ".planners.registry",
    "check_result": ".verify.check",
    "Scene": ".world.scene",
}

__all__ = ["Robot", "Scene", "Task", "load_task", "plan_task", "check_result", "read_result", "write_result",
           "TaskError", "PlanningError"]
__version__ = "0.1.0"


def __getattr__(name):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'tetherplan' has no attribute {name!r}")
    value = getattr(import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
