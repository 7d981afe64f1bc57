"""`tetherplan grasps`: build (or read from the cache) a grasp database and summarise it."""

from __future__ import annotations

from ..errors import TaskError
from ..grasps.database import grasp_database
from ..model.robot import Robot
from ..world.objects import load_object, load_tool


def run(args) -> int:
    robot = Robot.load(args.robot)
    try:
        obj = load_tool(args.tool)
    except TaskError:
        obj = load_object(args.tool)
    grasps = grasp_database(obj, robot, args.arm)
    summary = grasps.summary()
    print(f"{obj.name} with the {args.arm} gripper of {robot.name}: {summary['count']} grasps")
    for key, value in summary.items():
        if key != "count":
            print(f"  {key}: {value}")
    return 0


def add_parser(commands) -> None:
    grasps = commands.add_parser("grasps", help="build (or read from the cache) a grasp database",
                                 description="Report the count and spread of an object's grasps.")
    grasps.add_argument("tool", nargs="?", default="screwdriver", help="tool or object name or YAML path")
    grasps.add_argument("--robot", default="nextage")
    grasps.add_argument("--arm", default="right")
    grasps.set_defaults(run=run)
