#!/usr/bin/env python3
"""Scratch check of the generated NEXTAGE URDF in PyBullet.

Reports the closest non-adjacent link pairs and the arm-to-table clearance at
the YAML home pose, the outward sign of JOINT0, and renders a picture.
"""
import itertools
import math
import sys
from pathlib import Path

import numpy as np
import pybullet as p
import yaml

MODEL = Path(__file__).resolve().parents[1] / "python/tetherplan/models/nextage"
MIN_CLEARANCE = 0.005
TABLE_LO, TABLE_HI = np.array([0.19, -0.45, 0.867]), np.array([0.79, 0.45, 0.897])


def load(cid):
    desc = yaml.safe_load((MODEL / "nextage.yaml").read_text())
    robot = p.loadURDF(str(MODEL / desc["urdf"]), useFixedBase=True, flags=load_flags(),
                       physicsClientId=cid)
    joints = {p.getJointInfo(robot, j, physicsClientId=cid)[1].decode(): j
              for j in range(p.getNumJoints(robot, physicsClientId=cid))}
    return desc, robot, joints


def set_home(cid, desc, robot, joints):
    for side, arm in desc["arms"].items():
        for name, q in zip(arm["joints"], desc["home"][side]):
            p.resetJointState(robot, joints[name], q, physicsClientId=cid)
        for name in desc["gripper"][side]["joints"]:
            p.resetJointState(robot, joints[name], desc["gripper"][side]["stroke"] / 2,
                              physicsClientId=cid)


def link_names(cid, robot):
    names = {-1: "BASE"}
    for j in range(p.getNumJoints(robot, physicsClientId=cid)):
        names[j] = p.getJointInfo(robot, j, physicsClientId=cid)[12].decode()
    return names


def parent_of(cid, robot, j):
    return -2 if j == -1 else p.getJointInfo(robot, j, physicsClientId=cid)[16]


def min_distance(cid, a, la, b, lb, reach=0.3):
    pts = p.getClosestPoints(a, b, reach, linkIndexA=la, linkIndexB=lb, physicsClientId=cid)
    return min((c[8] for c in pts), default=math.inf)


def outward_sign(cid, desc, robot, joints):
    """Which sign of JOINT0 moves each TCP away from the midline (|y| grows)."""
    names = {v: k for k, v in link_names(cid, robot).items()}
    result = {}
    for side, arm in desc["arms"].items():
        tcp = names[arm["tcp_link"]]
        ys = []
        for q0 in (-0.2617993878, 0.2617993878):
            set_home(cid, desc, robot, joints)
            p.resetJointState(robot, joints[arm["joints"][0]], q0, physicsClientId=cid)
            ys.append(abs(p.getLinkState(robot, tcp, physicsClientId=cid)[4][1]))
        result[side] = (+1 if ys[1] > ys[0] else -1, ys)
    set_home(cid, desc, robot, joints)
    return result


def load_flags():
    # Without this flag PyBullet meshes cylinders into convex hulls; with it the
    # distances match true primitives (what a primitive-based checker sees).
    return p.URDF_USE_IMPLICIT_CYLINDER if "--implicit" in sys.argv else 0


def sweep_chest(cid, desc, robot, joints, names):
    """Chest clearance of each arm while one joint at a time sweeps its range."""
    index = {v: k for k, v in names.items()}
    chest = index["CHEST_JOINT0_Link"]
    for side, arm in desc["arms"].items():
        for jname in arm["joints"][:3]:
            j = joints[jname]
            lo, hi = p.getJointInfo(robot, j, physicsClientId=cid)[8:10]
            worst = (math.inf, None, None)
            for q in np.linspace(lo, hi, 61):
                set_home(cid, desc, robot, joints)
                p.resetJointState(robot, j, q, physicsClientId=cid)
                for l, n in names.items():
                    if n.startswith(side[0].upper() + "ARM") and n != f"{side[0].upper()}ARM_JOINT0_Link":
                        d = min_distance(cid, robot, chest, robot, l)
                        worst = min(worst, (d, round(q, 3), n))
            print(f"  sweep {jname}: min chest distance {worst[0]:.4f} at q={worst[1]} ({worst[2]})")
    set_home(cid, desc, robot, joints)


def main():
    cid = p.connect(p.DIRECT)
    desc, robot, joints = load(cid)
    names = link_names(cid, robot)
    print("links:", " ".join(names[i] for i in sorted(names)))
    print("outward JOINT0 sign (sign, |y_tcp| at -15deg/+15deg):", outward_sign(cid, desc, robot, joints))
    set_home(cid, desc, robot, joints)
    for side in desc["arms"]:
        tcp = {v: k for k, v in names.items()}[desc["arms"][side]["tcp_link"]]
        st = p.getLinkState(robot, tcp, physicsClientId=cid)
        print(side, "TCP pos", np.round(st[4], 4), "z axis",
              np.round(np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)[:, 2], 4))

    pairs = []
    for a, b in itertools.combinations(sorted(names), 2):
        if parent_of(cid, robot, a) == b or parent_of(cid, robot, b) == a:
            continue
        d = min_distance(cid, robot, a, robot, b)
        if d < math.inf:
            pairs.append((d, names[a], names[b]))
    pairs.sort()
    print("closest non-adjacent pairs at home:")
    for d, a, b in pairs[:8]:
        print(f"  {d:.4f}  {a} - {b}")

    half = (TABLE_HI - TABLE_LO) / 2
    table = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid),
                              p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.7, 0.55, 0.4, 1],
                                                  physicsClientId=cid),
                              basePosition=(TABLE_LO + TABLE_HI) / 2, physicsClientId=cid)
    table_d = sorted((min_distance(cid, robot, l, table, -1, reach=2.0), names[l]) for l in names)
    print("closest links to table at home:", [(round(d, 4), n) for d, n in table_d[:4]])

    if "--sweep" in sys.argv:
        sweep_chest(cid, desc, robot, joints, names)
    ok = pairs[0][0] >= MIN_CLEARANCE and table_d[0][0] >= MIN_CLEARANCE
    view = p.computeViewMatrix([1.9, -1.5, 1.7], [0.2, 0.0, 1.0], [0, 0, 1])
    proj = p.computeProjectionMatrixFOV(45, 4 / 3, 0.1, 10)
    w, h, rgb, _, _ = p.getCameraImage(800, 600, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=cid)
    out = next((a for a in sys.argv[1:] if not a.startswith("--")), "/tmp/nextage_home.png")
    try:
        from PIL import Image
        Image.fromarray(np.reshape(rgb, (h, w, 4))[:, :, :3].astype(np.uint8)).save(out)
    except ImportError:
        write_png(out, np.reshape(rgb, (h, w, 4))[:, :, :3].astype(np.uint8))
    print("image:", out, "| OK" if ok else "| CLEARANCE VIOLATION")
    return 0 if ok else 1


def write_png(path, img):
    import struct
    import zlib
    raw = b"".join(b"\x00" + row.tobytes() for row in img)

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
    h, w = img.shape[:2]
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    Path(path).write_bytes(png + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


if __name__ == "__main__":
    sys.exit(main())
