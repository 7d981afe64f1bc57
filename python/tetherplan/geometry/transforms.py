"""Rigid transforms: frames along a direction, capsule poses, rotations
and quaternions (x, y, z, w)."""

from __future__ import annotations

import numpy as np

from . import checks


def quaternion_to_matrix(q) -> np.ndarray:
    """Unit quaternion (x, y, z, w) -> 3x3 rotation."""
    x, y, z, w = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quaternion(r) -> list[float]:
    """3x3 rotation -> unit quaternion [x, y, z, w] with w >= 0 (canonical sign)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(np.asarray(r, float)).as_quat()
    if q[3] < 0 or (q[3] == 0 and next(v for v in q if v != 0) < 0):
        q = -q
    return [float(v) for v in q]


def pose_to_dict(pose) -> dict:
    pose = np.asarray(pose, float)
    return {"position": [float(v) for v in pose[:3, 3]], "quaternion": matrix_to_quaternion(pose[:3, :3])}


def nearest_rotation(r: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(r)
    return u @ vt


def rotation_between(a, b) -> np.ndarray:
    """The smallest rotation taking unit vector a onto unit vector b."""
    a = np.asarray(a, float) / np.linalg.norm(a)
    b = np.asarray(b, float) / np.linalg.norm(b)
    v = np.cross(a, b)
    c = float(a @ b)
    if np.linalg.norm(v) < 1e-12:
        if c > 0:
            return np.eye(3)
        axis = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def frame_along(origin, direction) -> np.ndarray:
    """A pose at `origin` whose z axis is `direction` (x, y chosen
    deterministically); identity rotation for a zero direction."""
    pose = np.eye(4)
    pose[:3, 3] = origin
    d = np.asarray(direction, float)
    n = np.linalg.norm(d)
    if n > 1e-12:
        z = d / n
        helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return pose


def segment_pose(a, b) -> np.ndarray:
    """Pose of a capsule (axis along local z) spanning the segment a-b."""
    a, b = checks.joint_vector(a, 3, "a"), checks.joint_vector(b, 3, "b")
    return frame_along((a + b) / 2, b - a)
