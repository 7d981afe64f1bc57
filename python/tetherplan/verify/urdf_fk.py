"""A deliberately plain NumPy forward kinematics that reads the URDF XML
itself: an implementation independent of urdfdom, KDL and the C++ core, in
double precision. `tetherplan check` uses it to re-derive tool poses, and the
tests use it as the tight reference for the core's FK."""

import xml.etree.ElementTree as ET

import numpy as np


def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis, angle):
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _floats(text, default):
    return [float(v) for v in text.split()] if text else default


class UrdfReference:
    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.joints = {}
        children = set()
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, [0, 0, 0])
            rpy = _floats(origin.get("rpy") if origin is not None else None, [0, 0, 0])
            axis = j.find("axis")
            t = np.eye(4)
            t[:3, :3] = _rpy(*rpy)
            t[:3, 3] = xyz
            self.joints[j.get("name")] = dict(
                type=j.get("type"), parent=j.find("parent").get("link"),
                child=j.find("child").get("link"), origin=t,
                axis=_floats(axis.get("xyz") if axis is not None else None, [1, 0, 0]))
            children.add(j.find("child").get("link"))
        links = [l.get("name") for l in root.findall("link")]
        self.root = next(l for l in links if l not in children)
        self.parent_joint = {j["child"]: name for name, j in self.joints.items()}

    def link_pose(self, link, q):
        """World pose of `link` for joint values `q` (dict name -> value, default 0)."""
        if link == self.root:
            return np.eye(4)
        name = self.parent_joint[link]
        j = self.joints[name]
        motion = np.eye(4)
        value = q.get(name, 0.0)
        if j["type"] in ("revolute", "continuous"):
            motion[:3, :3] = _axis_angle(j["axis"], value)
        elif j["type"] == "prismatic":
            motion[:3, 3] = np.asarray(j["axis"]) / np.linalg.norm(j["axis"]) * value
        return self.link_pose(j["parent"], q) @ j["origin"] @ motion
