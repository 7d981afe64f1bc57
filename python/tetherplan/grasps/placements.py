"""Stable placements of the tool on the table, where a single arm can put
it down and take it up with another grasp (the regrasp planner's
intermediate poses).

A placement rests the tool on a face of its convex hull: trimesh's
`compute_stable_poses` gives the faces whose centre of mass (the tool's
own, from its YAML) projects inside them; we keep those where it projects
at least MIN_MARGIN inside the support polygon (a tool balanced on an edge,
or a cylinder rolling on one facet of its tessellation, is not stable) and
whose tail does not point into the table (the cable leaves the tail along
υ). Each kept face is turned about the vertical a few times and put at a
few spots on the table in front of the robot, where both arms reach."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..world.scene import TABLE_TOP
from ..interrupts import import_trimesh

PLACE_GAP = 0.001        # m between the tool's lowest point and the table top (touching counts as a collision)
MIN_MARGIN = 0.005       # m the centre of mass projects inside the support polygon
SUPPORT_TOLERANCE = 1e-6  # m: hull vertices this close to the lowest one carry the tool
TAIL_DOWN = -0.5         # υ's z above this: the cable does not leave the tail into the table
YAW_TURNS = 6            # turns about the vertical per face (60 degrees apart)
# Where the centre of mass is put, (x, y) on the table: in front of the
# chest, the region both of NEXTAGE's arms reach at table height.
SPOTS = tuple((x, y) for x in (0.36, 0.44) for y in (-0.16, -0.06, 0.04, 0.14))


@dataclass(frozen=True)
class RestingFace:
    rotation: np.ndarray   # 3x3: the tool frame in a frame whose z is up, the face down
    height: float          # m: the tool origin above the plane it rests on
    com_xy: np.ndarray     # (2,) the centre of mass's offset from the tool origin, horizontally
    margin: float          # m: the centre of mass's distance inside the support polygon


@dataclass(frozen=True)
class Placement:
    pose: np.ndarray   # 4x4 tool pose on the table (PLACE_GAP above it)
    face: int          # index into the resting faces
    yaw: float         # rad about the vertical
    margin: float      # m, as the face's


def support_margin(support_xy: np.ndarray, point_xy: np.ndarray) -> float:
    """Signed distance (m) of `point_xy` inside the convex hull of the
    support points: positive inside, negative outside, -inf for a support
    with no area (a point or a line holds nothing up)."""
    try:
        hull = ConvexHull(np.asarray(support_xy, float))
    except (QhullError, ValueError):
        return -np.inf
    # Each facet: n . x + d <= 0 inside, n of unit length.
    return float(-(hull.equations[:, :2] @ np.asarray(point_xy, float) + hull.equations[:, 2]).max())


def resting_faces(tool, min_margin: float = MIN_MARGIN) -> list[RestingFace]:
    """The stable faces of `tool` (its mesh and centre of mass), most
    probable first (trimesh's order)."""
    trimesh = import_trimesh()

    mesh = tool.mesh()
    com = np.asarray(tool.center_of_mass, float)
    transforms, _ = trimesh.poses.compute_stable_poses(mesh, center_mass=com, seed=0)
    vertices = mesh.convex_hull.vertices
    faces = []
    for t in transforms:
        r = np.asarray(t[:3, :3], float)
        v = vertices @ r.T
        low = v[:, 2].min()
        support = v[v[:, 2] < low + SUPPORT_TOLERANCE]
        c = r @ com
        margin = support_margin(support[:, :2], c[:2])
        if margin < min_margin or (r @ tool.tail_normal)[2] <= TAIL_DOWN:
            continue
        faces.append(RestingFace(r, float(-low), c[:2].copy(), margin))
    return faces


def _yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def table_placements(tool, spots=SPOTS, turns: int = YAW_TURNS, min_margin: float = MIN_MARGIN) -> list[Placement]:
    """Every stable face, turned `turns` times about the vertical, its
    centre of mass over each spot, PLACE_GAP above the table."""
    out = []
    for index, face in enumerate(resting_faces(tool, min_margin)):
        for yaw in np.arange(turns) * (2 * np.pi / turns):
            turn = _yaw(yaw)
            com_xy = turn[:2, :2] @ face.com_xy
            for x, y in spots:
                pose = np.eye(4)
                pose[:3, :3] = turn @ face.rotation
                pose[:3, 3] = [x - com_xy[0], y - com_xy[1], TABLE_TOP + PLACE_GAP + face.height]
                out.append(Placement(pose, index, float(yaw), face.margin))
    return out
