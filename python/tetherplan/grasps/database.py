"""Parallel-jaw grasp databases for a manipulated object.

Antipodal sampling on the object's surface mesh: a surface point p with
inward normal -n, the ray from p along -n to the opposite surface point q,
kept when both contact normals lie inside a friction cone around the jaw
line and the width |q - p| plus clearance fits the stroke. Each contact pair
gives grasps at several approach directions around the jaw line and both
jaw orientations; every grasp is checked collision-free between the gripper
(fingers opened to the width plus clearance, body) and the object, in one
batched core call. Grasps are stored in the object frame (the TCP pose in
the object frame) and cached on disk, keyed by a hash of the object
geometry, the gripper geometry and the sampling parameters.

TCP convention: z = approach, y = jaw opening direction, origin between the
fingertips.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .. import _core
from ..geometry.mesh import convex_hull, load_mesh, resolve_mesh_path
from ..model.robot import Robot
from ..world.objects import RigidObject
from ..interrupts import import_trimesh

GENERATOR_VERSION = 1


@dataclass(frozen=True)
class GraspParameters:
    samples: int = 600          # surface points tried as a first contact
    approach_angles: int = 12   # approach directions around each jaw line
    friction_deg: float = 10.0  # half-angle of the friction cone
    clearance: float = 0.004    # per finger, beyond the contact width
    seed: int = 0


@dataclass
class GraspSet:
    object_name: str
    arm: str
    tcp_in_object: np.ndarray   # (N, 4, 4)
    widths: np.ndarray          # (N,) jaw width at contact

    def __len__(self):
        return len(self.widths)

    @cached_property
    def object_in_tcp(self) -> np.ndarray:
        """(N, 4, 4) the object frame in the TCP frame (a result file's
        `tool_in_tcp`); inverted once, read-only (the planners read it per
        grasp and pose: 2,400 inversions a read)."""
        inverse = np.linalg.inv(self.tcp_in_object)
        inverse.flags.writeable = False
        return inverse

    def summary(self) -> dict:
        if len(self) == 0:
            return {"count": 0}
        centers = self.tcp_in_object[:, :3, 3]
        approaches = self.tcp_in_object[:, :3, 2]
        return {
            "count": len(self),
            "center_min": centers.min(axis=0).tolist(),
            "center_max": centers.max(axis=0).tolist(),
            "width_min": float(self.widths.min()),
            "width_max": float(self.widths.max()),
            "distinct_approach_directions": int(len(np.unique(np.round(approaches, 1), axis=0))),
        }


def gripper_geometry(robot: Robot, arm: str, opening: float | None = None):
    """(shapes, offsets) of the arm's gripper (fingers + body) in its TCP
    frame, fingers opened to `opening` each (default: fully open)."""
    g = robot.gripper(arm)
    if g is None:
        raise ValueError(f"arm: {arm!r} has no gripper in the robot description")
    values = {}
    for joint in g.joints:
        upper = robot.core.joint_info(joint).upper
        values[joint] = upper if opening is None else min(max(opening, 0.0), upper)
    poses = robot.link_poses({arm: robot.home(arm)}, joint_values=values)
    tcp_inv = np.linalg.inv(poses[robot.tcp_link(arm)])
    shapes, offsets = [], []
    links = set(g.finger_links + g.body_links)
    for e in robot.core.collision_elements():
        if e.link not in links:
            continue
        if e.kind == "mesh":

            v, f = convex_hull(*load_mesh(resolve_mesh_path(e.mesh_filename, robot.urdf_path), e.mesh_scale))
            shapes.append({"kind": "convex", "vertices": v, "triangles": f})
        else:
            shapes.append({"kind": e.kind, "dims": e.dims})
        offsets.append(tcp_inv @ poses[e.link] @ np.asarray(e.origin))
    return shapes, offsets


def _antipodal_pairs(mesh, params: GraspParameters, stroke: float):
    trimesh = import_trimesh()

    points, faces = trimesh.sample.sample_surface(mesh, params.samples, seed=params.seed)
    normals = mesh.face_normals[faces]
    origins = points - normals * 1e-6
    hits, rays, tris = mesh.ray.intersects_location(origins, -normals, multiple_hits=False)
    order = np.argsort(rays, kind="stable")
    hits, rays, tris = hits[order], rays[order], tris[order]
    p, q = points[rays], hits
    d = q - p
    width = np.linalg.norm(d, axis=1)
    ok = width > 1e-4
    d[ok] /= width[ok, None]
    cos_mu = np.cos(np.radians(params.friction_deg))
    ok &= np.einsum("ij,ij->i", -normals[rays], d) >= cos_mu     # contact at p pushes along +d
    ok &= np.einsum("ij,ij->i", mesh.face_normals[tris], d) >= cos_mu  # contact at q pushes along -d
    ok &= width + 2 * params.clearance <= stroke
    return (p[ok] + q[ok]) / 2, d[ok], width[ok]


BORE_JAW_ANGLE = np.radians(45.0)   # jaws closing nearer a bore's axis than this would cover its ends


def generate_grasps(obj: RigidObject, robot: Robot, arm: str, params: GraspParameters = GraspParameters()) -> GraspSet:
    g = robot.gripper(arm)
    centers, jaw_axes, widths = _antipodal_pairs(obj.mesh(), params, g.stroke)
    if obj.bore_axis is not None and len(jaw_axes):
        across = np.abs(jaw_axes @ obj.bore_axis) < np.cos(BORE_JAW_ANGLE)
        centers, jaw_axes, widths = centers[across], jaw_axes[across], widths[across]
    frames, frame_widths = [], []
    angles = 2 * np.pi * np.arange(params.approach_angles) / params.approach_angles
    for c, y0, w in zip(centers, jaw_axes, widths):
        helper = np.array([0.0, 0, 1]) if abs(y0[2]) < 0.9 else np.array([1.0, 0, 0])
        e1 = np.cross(y0, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(y0, e1)
        for theta in angles:
            z = np.cos(theta) * e1 + np.sin(theta) * e2
            for y in (y0, -y0):  # both jaw orientations
                frame = np.eye(4)
                frame[:3, :3] = np.column_stack([np.cross(y, z), y, z])
                frame[:3, 3] = c
                frames.append(frame)
                frame_widths.append(w)
    if not frames:
        return GraspSet(obj.name, arm, np.zeros((0, 4, 4)), np.zeros(0))
    frames = np.array(frames)
    frame_widths = np.array(frame_widths)
    # Fingers are checked opened past the contact width by the clearance;
    # the check is batched per distinct opening (widths repeat per pair).
    free = np.zeros(len(frames), dtype=bool)
    openings = np.round(frame_widths / 2 + params.clearance, 4)
    for opening in np.unique(openings):
        mask = openings == opening
        shapes, offsets = gripper_geometry(robot, arm, float(opening))
        free[mask] = ~_core.groups_collide(shapes, offsets, obj.shapes, obj.offsets, frames[mask])
    frames, frame_widths = frames[free], frame_widths[free]
    # Near-duplicates (same centre to 5 mm and same axes to ~0.1) add nothing.
    keys = np.hstack([np.round(frames[:, :3, 3] / 0.005), np.round(frames[:, :3, 1] * 8), np.round(frames[:, :3, 2] * 8)])
    _, first = np.unique(keys, axis=0, return_index=True)
    keep = np.sort(first)
    return GraspSet(obj.name, arm, frames[keep], frame_widths[keep])


def _cache_dir() -> Path:
    return Path(os.environ.get("TETHERPLAN_CACHE") or Path.home() / ".cache" / "tetherplan") / "grasps"


def _gripper_key(robot: Robot, arm: str) -> str:
    h = hashlib.sha256()
    shapes, offsets = gripper_geometry(robot, arm)
    for shape, offset in zip(shapes, offsets):
        h.update(shape["kind"].encode())
        for key in ("dims", "vertices"):
            if key in shape:
                h.update(np.ascontiguousarray(shape[key], dtype=float).tobytes())
        h.update(np.ascontiguousarray(np.round(offset, 9)).tobytes())
    h.update(repr(robot.gripper(arm).stroke).encode())
    return h.hexdigest()[:16]


def grasp_database(obj: RigidObject, robot: Robot, arm: str, params: GraspParameters = GraspParameters(),
                   use_cache: bool = True) -> GraspSet:
    """The object's grasps for `arm`'s gripper, from the disk cache when the
    object geometry, the gripper and the parameters are unchanged."""
    key = hashlib.sha256(
        f"v{GENERATOR_VERSION}|{obj.geometry_key()}|{_gripper_key(robot, arm)}|{params}|{BORE_JAW_ANGLE}"
        .encode()).hexdigest()[:20]
    path = _cache_dir() / f"{obj.name}-{key}.npz"
    if use_cache and path.is_file():
        data = np.load(path)
        return GraspSet(obj.name, arm, data["tcp_in_object"], data["widths"])
    grasps = generate_grasps(obj, robot, arm, params)
    if use_cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, tcp_in_object=grasps.tcp_in_object, widths=grasps.widths)
        os.replace(tmp, path)
    return grasps
