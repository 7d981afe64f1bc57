"""The work cell of a result file in PyBullet, built from the file alone
(the project's URDF, the table, the task's obstacles, the tool and the
slider): used by the independent checker and by the simulation."""

from __future__ import annotations

import numpy as np

# The work cell's table (SPEC §1), restated here so that a PyBullet world
# does not take it from the planner's scene.
TABLE = {"name": "table", "type": "box", "center": [0.49, 0.0, 0.882], "size": [0.60, 0.90, 0.03]}
TABLE_TOP = TABLE["center"][2] + TABLE["size"][2] / 2
PARKED = [0.0, 0.0, -10.0]     # where the slider waits while a state has none


def import_pybullet():
    """pybullet prints its build time when first imported; a checker's
    output should be its findings only."""
    import os
    import sys

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(os.devnull, "w") as devnull:
            for fd in saved:
                os.dup2(devnull.fileno(), fd)
            import pybullet
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
    return pybullet


OBSTACLE_COLOUR = [0.80, 0.45, 0.25, 1.0]
TABLE_COLOUR = [0.75, 0.70, 0.60, 1.0]
TOOL_COLOUR = [0.20, 0.45, 0.85, 1.0]
SLIDER_COLOUR = [0.95, 0.75, 0.10, 1.0]


def bullet_world(result, *, self_collision: bool = True, visuals: bool = False, movable=(), gui: bool = False):
    """A PyBullet DIRECT world of a result file: (pybullet, client, robot,
    tool, slider or None, joint index by name, link name by index, body
    name by id). By default everything is static and shapes have no visual
    (the checker places bodies per state); `movable` names the objects
    ("tool", "slider") that get their masses (the simulation's clamped slider),
    `visuals` colours every body for rendering, `gui` opens PyBullet's window."""
    p = import_pybullet()

    client = p.connect(p.GUI if gui else p.DIRECT)
    if client < 0:
        raise RuntimeError("PyBullet could not open its GUI window (no display?); run without --gui")
    flags = p.URDF_USE_IMPLICIT_CYLINDER | (p.URDF_USE_SELF_COLLISION if self_collision else 0)
    robot = p.loadURDF(result["robot"]["urdf_path"], useFixedBase=True, flags=flags, physicsClientId=client)
    names = {-1: p.getBodyInfo(robot, physicsClientId=client)[0].decode()}
    joints = {}
    for j in range(p.getNumJoints(robot, physicsClientId=client)):
        info = p.getJointInfo(robot, j, physicsClientId=client)
        joints[info[1].decode()] = j
        names[j] = info[12].decode()
    bodies = {robot: "robot"}
    task = result["task"]
    obstacles = [TABLE]
    obstacles += list(task.get("obstacles", []))
    for o in obstacles:
        kind = o.get("type", "box")
        if kind == "box":
            geometry = {"shapeType": p.GEOM_BOX, "halfExtents": (np.asarray(o["size"]) / 2).tolist()}
        elif kind == "cylinder":
            geometry = {"shapeType": p.GEOM_CYLINDER, "radius": o["radius"], "height": o["length"]}
        else:
            geometry = {"shapeType": p.GEOM_SPHERE, "radius": o["radius"]}
        shape = p.createCollisionShape(**geometry, physicsClientId=client)
        look = -1
        if visuals:
            if "height" in geometry:      # visual cylinders take a length, collision ones a height
                geometry["length"] = geometry.pop("height")
            colour = TABLE_COLOUR if o is TABLE else OBSTACLE_COLOUR
            look = p.createVisualShape(**geometry, rgbaColor=colour, physicsClientId=client)
        body = p.createMultiBody(0, shape, look, basePosition=o["center"],
                                 baseOrientation=p.getQuaternionFromEuler([0, 0, o.get("yaw", 0.0)]),
                                 physicsClientId=client)
        bodies[body] = o["name"]
    tool = _object_body(p, client, result["tool"], "tool" in movable and DEFAULT_MASS["tool"], visuals and TOOL_COLOUR)
    bodies[tool] = "tool"
    slider = None
    if result.get("slider"):
        slider = _object_body(p, client, result["slider"], "slider" in movable and DEFAULT_MASS["slider"],
                              visuals and SLIDER_COLOUR, PARKED)
        bodies[slider] = "slider"
    return p, client, robot, tool, slider, joints, names, bodies


# Masses for result files that do not state them (written before they did).
DEFAULT_MASS = {"tool": 0.5, "slider": 0.05}


def _object_body(p, client, obj, default_mass, colour, position=(0.0, 0.0, 0.0)):
    """A static body (default_mass falsy) or one of the object's mass."""
    mass = float(obj.get("mass", default_mass)) if default_mass else 0.0
    look = tool_shape(p, client, obj, visual=True) if colour else -1
    body = p.createMultiBody(mass, tool_shape(p, client, obj), look, basePosition=list(position),
                             physicsClientId=client)
    if colour:
        p.changeVisualShape(body, -1, rgbaColor=colour, physicsClientId=client)
    return body


def tool_shape(p, client, tool, visual: bool = False):
    """One PyBullet collision (or visual) shape, an array for several
    primitives, of the tool's shapes at their offsets in the tool frame."""
    shapes = tool["shapes"]
    offsets = [np.asarray(o) for o in tool["offsets"]]
    if any(s["kind"] in ("mesh", "convex") for s in shapes):
        if len(shapes) != 1:
            raise ValueError("the checker handles a mesh tool of one mesh only")
        s, o = shapes[0], offsets[0]
        create = p.createVisualShape if visual else p.createCollisionShape
        frame = "visualFrame" if visual else "collisionFrame"
        return create(p.GEOM_MESH, vertices=s["vertices"], indices=np.ravel(s["triangles"]).tolist(),
                      **{frame + "Position": o[:3, 3].tolist(), frame + "Orientation": quat(o[:3, :3])},
                      physicsClientId=client)
    types = {"box": p.GEOM_BOX, "cylinder": p.GEOM_CYLINDER, "sphere": p.GEOM_SPHERE}
    create = p.createVisualShapeArray if visual else p.createCollisionShapeArray
    frame = "visualFrame" if visual else "collisionFrame"
    return create(
        shapeTypes=[types[s["kind"]] for s in shapes],
        radii=[s["dims"][0] for s in shapes],
        halfExtents=[(np.asarray(s["dims"]) / 2).tolist() for s in shapes],
        lengths=[s["dims"][1] for s in shapes],
        **{frame + "Positions": [o[:3, 3].tolist() for o in offsets],
           frame + "Orientations": [quat(o[:3, :3]) for o in offsets]},
        physicsClientId=client)


def quat(r):
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r).as_quat().tolist()
