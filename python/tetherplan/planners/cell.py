"""The work cell of a task: the robot, its collision scene with the task's
obstacles, the tool hanging at its start pose, the slider, the cable and the
tool's grasp database. Planners build one per task."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..cable.laid import lying_height
from ..geometry.transforms import frame_along
from ..grasps.cable_exit import clear_of_cable_exit
from ..grasps.database import GraspSet, grasp_database
from ..model.robot import Robot
from ..world.objects import RigidObject, Tool, load_object, load_tool
from ..world.scene import TABLE_TOP, Scene

TOOL_OBJECT = "tool"
SLIDER_OBJECT = "slider"
TAIL_STUB_OBJECT = "tail_stub"
TAIL_STUB_START = 0.03   # m from T: the stub starts where the cable checks do (the tail trim)
TAIL_STUB_RADIUS = 0.03   # m, the slider and the fingers around it
PARKED = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, -10.0], [0, 0, 0, 1.0]])  # far below the floor
SLACK_POINTS = 12      # points of the modelled slack cable S -> F (fixed end)
REACH_SAMPLES = 20000  # arm configurations sampled for WorkCell.slider_reach
REACH_MARGIN = 0.03    # of the farthest sample: the samples miss the true farthest reach a little
# Where a balancer pulls the cable taut through the held slider, the
# simulated cable (stiff, through a bore) strays from the planned one where
# the plan turns it sharply at the slider or holds the slider's hole across
# it. Unbounded, over the paper's benchmarks, its worst deviation while
# held grew with the turn (T -> S against S -> B): 0.014 m below 60 deg,
# 0.025 m at 60-110, 0.031 m at 110-130 and 0.038 m at 150-170; and with
# the hole off the cable: 0.025 m below 30 deg, 0.033 m at 30-60 and 0.068 m
# near 90 (the bound is 0.03 m). The CMMS keeps the slider's placements and
# motions within the first (turn, hole) pair of these it can plan within,
# tightest first, else within none. Chosen on those benchmarks: (90, 20)
# then (110, 30) left benchmark 1 at 0.031 m, and so did (110, 20) alone;
# these two in turn keep all six within 0.026 m. A slack cable beyond a fixed
# end's slider hangs as it likes, so nothing is bounded there.
BALANCER_SLIDER_BOUNDS = ((np.radians(90.0), np.radians(20.0)), (np.radians(110.0), np.radians(20.0)))


@dataclass
class WorkCell:
    robot: Robot
    scene: Scene
    tool: Tool
    slider: RigidObject
    grasps: dict[str, GraspSet]   # per arm
    anchor: np.ndarray            # B (balancer) or F (fixed end)
    cable_mode: str
    cable_radius: float
    cable_length: float
    # Fixed end, S -> F: catenary | straight | laid | rope. "laid" plans
    # each state with the straight line, "rope" with the catenary (a rope's
    # hanging part is one), and both carry the cable through the whole
    # plan after (cable.carried), where the plan is checked again.
    slack_model: str = "catenary"
    # m the held cable keeps from robot links beyond its radius while the
    # CMMS places and moves the slider (planner.cable_robot_clearance).
    held_cable_robot_margin: float = 0.0
    # While set, a capsule this long along υ behind the tail travels with the
    # held tool (tool_held): the room the cable and the slider need there.
    tail_stub: float | None = None
    # The stub's direction in the tool frame, υ unless set: a cable tilted
    # off υ (a relaxed slider placement) needs its room along the tilt.
    tail_stub_direction: np.ndarray | None = None
    # While set with the stub: (lowest height, reach centre, reach radius)
    # the stub's slider end must keep (Scene.plan_arm's tool_cable bounds).
    tail_stub_bounds: tuple | None = None
    # While set, (turn at the slider, hole off the cable) rad that the CMMS's
    # slider placements and motions keep to (held_slider_bounds, one at a time).
    slider_bounds: tuple | None = None
    _reach: dict = field(default_factory=dict, repr=False)

    def slider_reach(self, arm: str) -> tuple[np.ndarray, float]:
        """A ball (centre, radius) holding every place `arm` can hold the
        slider: centred on its shoulder (the second joint's link at home),
        through the farthest of REACH_SAMPLES seeded configurations' TCPs
        (REACH_MARGIN more), plus the farthest the slider's centre sits
        from the TCP in any of its grasps. Only a bound: a slider beyond
        it cannot be held, one inside may still have no IK."""
        if arm not in self._reach:
            robot = self.robot
            shoulder = robot.core.joint_info(robot.joint_names(arm)[1]).child_link
            centre = robot.link_poses()[shoulder][:3, 3]
            lo, hi = robot.limits(arm)
            samples = np.random.default_rng(0).uniform(lo, hi, (REACH_SAMPLES, len(lo)))
            tcp = robot.fk_batch(arm, samples)[:, :3, 3]
            database = grasp_database(self.slider, robot, arm)
            offset = float(np.linalg.norm(np.linalg.inv(database.tcp_in_object)[:, :3, 3], axis=1).max())
            self._reach[arm] = (centre, (1.0 + REACH_MARGIN) * float(np.linalg.norm(tcp - centre, axis=1).max()) + offset)
        return self._reach[arm]

    def stub_direction(self) -> np.ndarray:
        d = self.tool.tail_normal if self.tail_stub_direction is None else self.tail_stub_direction
        return np.asarray(d, float) / np.linalg.norm(d)

    def tail_stub_in_tool(self) -> np.ndarray:
        """Pose of the tail stub capsule (z along its direction) in the tool frame."""
        v = self.stub_direction()
        return frame_along(self.tool.tail + (TAIL_STUB_START + 0.5 * self.tail_stub) * v, v)

    def ensure_tail_stub(self) -> None:
        """The stub object, sized for `tail_stub`, parked out of the way."""
        if TAIL_STUB_OBJECT in self.scene.objects:
            self.scene.remove(TAIL_STUB_OBJECT)
        shape = {"kind": "capsule", "dims": [TAIL_STUB_RADIUS, float(self.tail_stub), 0.0]}
        self.scene.add_object(TAIL_STUB_OBJECT, [shape], PARKED)

    @property
    def held_slider_bounds(self) -> tuple:
        """(turn at the slider, hole off the cable) rad pairs the CMMS tries
        to keep to, tightest first, before it keeps to none; empty: none."""
        return () if self.cable_mode == "fixed" else tuple((float(f), float(t)) for f, t in BALANCER_SLIDER_BOUNDS)

    @property
    def held_fold_bound(self) -> float:
        """rad the slider's placements keep the held cable's turn at it within (pi: unbounded)."""
        return float(np.pi) if self.slider_bounds is None else self.slider_bounds[0]

    @property
    def cable_shape(self):
        """The core's options for the cable through a held slider."""
        return _core.CableShapeOptions(fixed_end=self.cable_mode == "fixed", catenary=self.slack_model in ("catenary", "rope"),
                                       length=self.cable_length,
                                       floor_z=lying_height(TABLE_TOP, self.cable_radius),
                                       slack_points=SLACK_POINTS)

    def hanging_cable(self, start: np.ndarray, length: float) -> np.ndarray:
        """(SLACK_POINTS, 3) a cable of `length` hanging from `start` to the
        fixed end, lying on the table where it touches (SPEC §6.4)."""
        return np.asarray(_core.catenary(np.asarray(start, float), self.anchor, float(length), SLACK_POINTS,
                                         lying_height(TABLE_TOP, self.cable_radius)))

    def cables_through(self, tails: np.ndarray, sliders: np.ndarray) -> np.ndarray:
        """(N, K, 3) cables T -> S -> anchor, the part beyond S as the mode
        models it (straight to a balancer; a catenary, or straight, to a
        fixed end)."""
        return np.asarray(_core.cables_through_slider(np.asarray(tails, float).reshape(-1, 3),
                                                      np.asarray(sliders, float).reshape(-1, 3), self.anchor,
                                                      self.cable_shape))

    def cables_reach(self, tails: np.ndarray, sliders: np.ndarray) -> np.ndarray:
        """(N,) whether the cable is long enough for T -> S -> anchor (always
        with a balancer), the rule the candidates and timed bridges apply."""
        return np.asarray(_core.cables_reach(np.asarray(tails, float).reshape(-1, 3),
                                             np.asarray(sliders, float).reshape(-1, 3), self.anchor,
                                             self.cable_shape))

    def tail_world(self, tool_pose: np.ndarray) -> np.ndarray:
        return tool_pose[:3, :3] @ self.tool.tail + tool_pose[:3, 3]

    def straight_cable(self, tool_poses: np.ndarray) -> np.ndarray:
        """(N, 2, 3) cables T -> anchor for (N, 4, 4) tool poses."""
        tails = np.einsum("nij,j->ni", tool_poses[:, :3, :3], self.tool.tail) + tool_poses[:, :3, 3]
        return np.stack([tails, np.repeat(self.anchor[None], len(tails), axis=0)], axis=1)


def build_cell(task, robot: Robot | None = None) -> WorkCell:
    robot = robot or Robot.load(task.robot)
    tool = load_tool(task.tool)
    slider = load_object(task.slider)
    scene = Scene(robot)
    task.add_obstacles(scene)
    scene.add_object(TOOL_OBJECT, tool.shapes, task.initial_tool_pose, offsets=tool.offsets)
    scene.set_cable(radius=task.cable.radius)
    grasps = {arm: clear_of_cable_exit(grasp_database(tool, robot, arm), tool, robot, arm, task.cable.radius)
              for arm in robot.arms}
    return WorkCell(robot, scene, tool, slider, grasps, np.asarray(task.cable.anchor, float),
                    task.cable.mode, task.cable.radius, task.cable.length, task.cable.slack_model,
                    float(task.planner.get("cable_robot_clearance", 0.0)))
