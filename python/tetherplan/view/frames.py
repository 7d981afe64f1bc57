"""What the 3-D viewer shows of a result file, per state, as plain arrays:
the robot's links (its URDF geometry, posed by the description's
kinematics), the tool and the slider, the table and the obstacles, the
goals as frames, and the cable polyline coloured by A_cc."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import TaskError
from ..geometry.transforms import quaternion_to_matrix
from ..io.result import arm_fields
from ..model.robot import Robot
from ..verify.bullet_world import TABLE
from ..interrupts import import_trimesh

ROBOT_COLOUR = (190, 195, 205)
TOOL_COLOUR = (50, 115, 215)
SLIDER_COLOUR = (240, 190, 25)
TABLE_COLOUR = (160, 120, 80)
OBSTACLE_COLOUR = (205, 115, 65)
LOW_ACC, HIGH_ACC = np.array([40, 170, 70]), np.array([220, 40, 40])   # cable colour at A_cc 0 and at the threshold


@dataclass
class Part:
    """One primitive or mesh, placed in its body's frame: kind (box,
    cylinder, sphere, mesh), dims (box sizes; cylinder radius, length;
    sphere radius), offset (4x4), vertices/faces for meshes."""
    kind: str
    dims: np.ndarray
    offset: np.ndarray
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass
class ViewData:
    name: str
    links: dict[str, list[Part]]          # link -> its parts
    link_poses: dict[str, np.ndarray]     # link -> (states, 4, 4)
    tool: list[Part]
    tool_poses: np.ndarray                # (states, 4, 4)
    slider: list[Part]
    slider_poses: list                    # per state a 4x4 or None
    boxes: list[dict]                     # table and obstacles: name, kind, center, size/radius/length, yaw, colour
    goals: list[tuple[str, np.ndarray]]   # name, 4x4
    cables: list[np.ndarray]              # per state (points, 3)
    acc_deg: np.ndarray                   # per state
    threshold_deg: float

    @property
    def states(self) -> int:
        return len(self.tool_poses)

    def cable_colour(self, i: int) -> tuple[int, int, int]:
        """Green at A_cc 0 to red at the task's threshold (and beyond)."""
        f = float(np.clip(self.acc_deg[i] / max(self.threshold_deg, 1e-9), 0.0, 1.0))
        return tuple(int(round(c)) for c in (1 - f) * LOW_ACC + f * HIGH_ACC)


def _parts(obj: dict) -> list[Part]:
    parts = []
    for shape, offset in zip(obj["shapes"], obj["offsets"]):
        parts.append(Part(shape["kind"], np.asarray(shape.get("dims", []), float), np.asarray(offset, float),
                          np.asarray(shape["vertices"], float) if "vertices" in shape else None,
                          np.asarray(shape["triangles"], int) if "triangles" in shape else None))
    return parts


def _link_parts(robot: Robot) -> dict[str, list[Part]]:
    trimesh = import_trimesh()

    links: dict[str, list[Part]] = {}
    for e in robot.core.collision_elements():
        vertices = faces = None
        if e.kind == "mesh":
            mesh = trimesh.load(e.mesh_filename, force="mesh")
            vertices, faces = np.asarray(mesh.vertices) * np.asarray(e.mesh_scale), np.asarray(mesh.faces)
        links.setdefault(e.link, []).append(Part(e.kind, np.asarray(e.dims, float), np.asarray(e.origin, float),
                                                 vertices, faces))
    return links


def _goal_pose(goal: dict) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = goal["position"]
    pose[:3, :3] = (quaternion_to_matrix(np.asarray(goal["quaternion"], float) / np.linalg.norm(goal["quaternion"]))
                    if "quaternion" in goal
                    else np.asarray(goal["rotation"], float))
    return pose


def view_data(result: dict, source: str = "result") -> ViewData:
    """The viewer's arrays for a result file; a TaskError for a result
    without states."""
    states = result.get("states") or []
    if not states:
        raise TaskError(f"{source}: no states to show")
    robot = Robot.load(Path(result["robot"]["description"]))
    fields = arm_fields(result)
    joint_values = {k: v for k, v in result["robot"].get("joint_values", {}).items()
                    if not any(k in names for names in result["robot"]["joint_names"].values())}
    per_state = [robot.link_poses({arm: s[field] for arm, field in fields.items()}, joint_values=joint_values)
                 for s in states]
    links = _link_parts(robot)
    link_poses = {link: np.array([p[link] for p in per_state]) for link in links}
    task = result["task"]
    boxes = [dict(TABLE, colour=TABLE_COLOUR)] + [dict(o, colour=OBSTACLE_COLOUR) for o in task.get("obstacles", [])]
    threshold = float(task.get("planner", {}).get("threshold_deg", 30.0))
    return ViewData(
        name=f"{task.get('name', source)} [{result.get('planner')}]",
        links=links, link_poses=link_poses,
        tool=_parts(result["tool"]), tool_poses=np.array([s["tool_pose"] for s in states], float),
        slider=_parts(result["slider"]) if result.get("slider") else [],
        slider_poses=[np.asarray(s["slider_pose"], float) if s.get("slider_pose") is not None else None
                      for s in states],
        boxes=boxes,
        goals=[(g.get("name", f"goal {k}"), _goal_pose(g)) for k, g in enumerate(task.get("goals", []))],
        cables=[np.asarray(s["cable"], float).reshape(-1, 3) for s in states],
        acc_deg=np.degrees([float(s.get("acc") or 0.0) for s in states]),
        threshold_deg=threshold,
    )
