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


def bullet_world(result):
    """A PyBullet DIRECT world of a result file: (pybullet, client, robot,
    tool, slider or None, joint index by name, link name by index, body
    name by id). Everything static: callers place bodies per state."""
    p = import_pybullet()

    client = p.connect(p.DIRECT)
    robot = p.loadURDF(result["robot"]["urdf_path"], useFixedBase=True,
                       flags=p.URDF_USE_SELF_COLLISION | p.URDF_USE_IMPLICIT_CYLINDER, physicsClientId=client)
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
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=np.asarray(o["size"]) / 2, physicsClientId=client)
        elif kind == "cylinder":
            shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=o["radius"], height=o["length"],
                                           physicsClientId=client)
        else:
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=o["radius"], physicsClientId=client)
        body = p.createMultiBody(0, shape, basePosition=o["center"],
                                 baseOrientation=p.getQuaternionFromEuler([0, 0, o.get("yaw", 0.0)]),
                                 physicsClientId=client)
        bodies[body] = o["name"]
    tool = p.createMultiBody(0, tool_shape(p, client, result["tool"]), physicsClientId=client)
    bodies[tool] = "tool"
    slider = None
    if result.get("slider"):
        slider = p.createMultiBody(0, tool_shape(p, client, result["slider"]), basePosition=PARKED,
                                   physicsClientId=client)
        bodies[slider] = "slider"
    return p, client, robot, tool, slider, joints, names, bodies


def tool_shape(p, client, tool):
    """One PyBullet collision shape (an array for several primitives) of the
    tool's shapes at their offsets in the tool frame."""
    shapes = tool["shapes"]
    offsets = [np.asarray(o) for o in tool["offsets"]]
    if any(s["kind"] in ("mesh", "convex") for s in shapes):
        if len(shapes) != 1:
            raise ValueError("the checker handles a mesh tool of one mesh only")
        s, o = shapes[0], offsets[0]
        return p.createCollisionShape(p.GEOM_MESH, vertices=s["vertices"], indices=np.ravel(s["triangles"]).tolist(),
                                      collisionFramePosition=o[:3, 3].tolist(),
                                      collisionFrameOrientation=quat(o[:3, :3]), physicsClientId=client)
    types = {"box": p.GEOM_BOX, "cylinder": p.GEOM_CYLINDER, "sphere": p.GEOM_SPHERE}
    return p.createCollisionShapeArray(
        shapeTypes=[types[s["kind"]] for s in shapes],
        radii=[s["dims"][0] for s in shapes],
        halfExtents=[(np.asarray(s["dims"]) / 2).tolist() for s in shapes],
        lengths=[s["dims"][1] for s in shapes],
        collisionFramePositions=[o[:3, 3].tolist() for o in offsets],
        collisionFrameOrientations=[quat(o[:3, :3]) for o in offsets],
        physicsClientId=client)


def quat(r):
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r).as_quat().tolist()
