#!/usr/bin/env python3
"""Generate the NEXTAGE OPEN URDF used by tetherplan.

The kinematics follow the published NEXTAGE OPEN joint layout; the bodies are
our own primitive approximations (box / cylinder only) so that the same shapes
serve as visual and collision geometry without meshes.

Usage: python tools/make_nextage_urdf.py [output.urdf]
"""
import math
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "python/tetherplan/models/nextage/nextage.urdf"

HALF_PI = math.pi / 2
EFFORT, VELOCITY = 100.0, 3.0
FINGER_STROKE = 0.0425          # per finger; 0.085 total like a Robotiq 2F-85
TCP_FROM_FLANGE = 0.145
FINGER_SIZE = (0.045, 0.01, 0.02)  # along approach, opening, width

MATERIALS = {
    "white": "0.92 0.92 0.90 1",
    "grey": "0.62 0.64 0.66 1",
    "dark": "0.15 0.15 0.17 1",
    "pedestal": "0.36 0.42 0.52 1",
}

# Cylinders are along z in URDF; these orientations lay them along x or y.
ALONG_X = (0.0, HALF_PI, 0.0)
ALONG_Y = (HALF_PI, 0.0, 0.0)


def fmt(v):
    # Short decimals for hand-written dimensions, full precision where the
    # value genuinely needs it (pi/2), so the file diffs cleanly.
    r = round(v, 9)
    if abs(v - r) > 1e-12:
        return repr(v)
    s = repr(r + 0.0)
    return s[:-2] if s.endswith(".0") else s


def vec(vals):
    return " ".join(fmt(v) for v in vals)


def origin(xyz=(0, 0, 0), rpy=(0, 0, 0)):
    return f'<origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>'


def box(size, xyz, rpy=(0, 0, 0)):
    return (f'<box size="{vec(size)}"/>', xyz, rpy)


def cyl(radius, length, xyz, rpy=(0, 0, 0)):
    return (f'<cylinder radius="{fmt(radius)}" length="{fmt(length)}"/>', xyz, rpy)


def span_box(lo, hi):
    """Axis-aligned box given by two opposite corners (easier to audit than centre+size)."""
    size = [h - l for l, h in zip(lo, hi)]
    centre = [(l + h) / 2 for l, h in zip(lo, hi)]
    return box(size, centre)


def link(name, shapes=(), material="white", mass=1.0):
    # Identity inertial origin keeps PyBullet's link frames equal to URDF frames.
    inertia = 0.0 if mass == 0 else 0.01
    out = [f'  <link name="{name}">',
           f'    <inertial>{origin()}<mass value="{fmt(mass)}"/>'
           f'<inertia ixx="{fmt(inertia)}" ixy="0" ixz="0" iyy="{fmt(inertia)}" iyz="0" izz="{fmt(inertia)}"/></inertial>']
    for geom, xyz, rpy, *tint in shapes:
        for tag in ("visual", "collision"):
            mat = f'<material name="{tint[0] if tint else material}"/>' if tag == "visual" else ""
            out.append(f"    <{tag}>{origin(xyz, rpy)}<geometry>{geom}</geometry>{mat}</{tag}>")
    out.append("  </link>")
    return out


def joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None, limits=None,
          effort=EFFORT, velocity=VELOCITY):
    out = [f'  <joint name="{name}" type="{kind}">',
           f'    <parent link="{parent}"/><child link="{child}"/>',
           f"    {origin(xyz, rpy)}"]
    if axis is not None:
        out.append(f'    <axis xyz="{vec(axis)}"/>')
    if limits is not None:
        out.append(f'    <limit lower="{fmt(limits[0])}" upper="{fmt(limits[1])}" '
                   f'effort="{fmt(effort)}" velocity="{fmt(velocity)}"/>')
    out.append("  </joint>")
    return out


def torso():
    # The pedestal stands in for the cart/stand; its front stays behind
    # x = 0.17 because the work table starts at x = 0.19.
    out = link("BASE", [span_box((-0.19, -0.22, 0.0), (0.11, 0.22, 0.89))], "pedestal", mass=0.0)
    out += joint("BASE_WAIST", "fixed", "BASE", "WAIST", xyz=(0, 0, 0.973))
    out += link("WAIST", [cyl(0.11, 0.083, (0, 0, -0.0415))], "grey")
    out += joint("CHEST_JOINT0", "revolute", "WAIST", "CHEST_JOINT0_Link",
                 axis=(0, 0, 1), limits=(-2.84489, 2.84489))
    # Three tiers, each shaped by what moves past it. The JOINT0 axes lean in
    # 15 deg, so with the upper arms hanging the elbows orbit JOINT0 only ~0.08
    # off the midline: a slim round waist column (not a box) is what lets the
    # arms yaw about +-50 deg there. The full-width chest stops below the
    # shoulder-pitch housings, which sweep around the JOINT0 axes; above it
    # only a narrow neck base remains, so the shoulders turn freely.
    out += link("CHEST_JOINT0_Link", [
        cyl(0.09, 0.22, (0, 0, 0.11)),
        span_box((-0.15, -0.15, 0.23), (0.075, 0.15, 0.31)),
        span_box((-0.12, -0.075, 0.31), (0.06, 0.075, 0.45)),
    ])
    return out


def head():
    out = joint("HEAD_JOINT0", "revolute", "CHEST_JOINT0_Link", "HEAD_JOINT0_Link",
                xyz=(0, 0, 0.5695), axis=(0, 0, 1), limits=(-1.22173, 1.22173))
    out += link("HEAD_JOINT0_Link", [cyl(0.04, 0.14, (0, 0, -0.06))], "grey")
    out += joint("HEAD_JOINT1", "revolute", "HEAD_JOINT0_Link", "HEAD_JOINT1_Link",
                 axis=(0, 1, 0), limits=(-0.349066, 1.22173))
    # The dark stereo-camera "eyes" are what make the head recognisable.
    eyes = [cyl(0.022, 0.03, (0.085, y, 0.075), ALONG_X) + ("dark",) for y in (0.04, -0.04)]
    out += link("HEAD_JOINT1_Link", [span_box((-0.07, -0.075, 0.01), (0.07, 0.075, 0.13))] + eyes)
    return out


def arm(side):
    """One arm; `s` mirrors every y offset so the right arm is the left's reflection."""
    p, s = side, (1.0 if side == "LARM" else -1.0)
    j3_limits = (-1.8326, 2.87979) if side == "LARM" else (-2.87979, 1.8326)
    out = joint(f"{p}_JOINT0", "revolute", "CHEST_JOINT0_Link", f"{p}_JOINT0_Link",
                xyz=(0, s * 0.145, 0.370296), rpy=(-s * 0.261799, 0, 0),
                axis=(0, 0, 1), limits=(-1.53589, 1.53589))
    # Shoulder yaw housing, sitting on the chest's shoulder.
    out += link(f"{p}_JOINT0_Link", [cyl(0.05, 0.1, (0, 0, 0))], "grey")
    out += joint(f"{p}_JOINT1", "revolute", f"{p}_JOINT0_Link", f"{p}_JOINT1_Link",
                 axis=(0, 1, 0), limits=(-2.44346, 1.0472))
    # The upper arm hangs outboard (y = 0.195) of the forearm axis (y = 0.095),
    # so the forearm can fold up beside it instead of into it; the 0.095 elbow
    # offset is what makes room for two ~0.09 thick links side by side.
    out += link(f"{p}_JOINT1_Link", [
        cyl(0.05, 0.19, (0, s * 0.145, 0), ALONG_Y),
        cyl(0.045, 0.25, (0, s * 0.195, -0.125)),
    ])
    out += joint(f"{p}_JOINT2", "revolute", f"{p}_JOINT1_Link", f"{p}_JOINT2_Link",
                 xyz=(0, s * 0.095, -0.25), axis=(0, 1, 0), limits=(-2.75762, 0.0))
    # Elbow housing bridges the upper arm and the inboard forearm.
    out += link(f"{p}_JOINT2_Link", [cyl(0.05, 0.19, (0, s * 0.05, 0), ALONG_Y)], "grey")
    out += joint(f"{p}_JOINT3", "revolute", f"{p}_JOINT2_Link", f"{p}_JOINT3_Link",
                 xyz=(-0.03, 0, 0), axis=(0, 0, 1), limits=j3_limits)
    out += link(f"{p}_JOINT3_Link", [cyl(0.045, 0.235, (0, 0, -0.1175))])
    out += joint(f"{p}_JOINT4", "revolute", f"{p}_JOINT3_Link", f"{p}_JOINT4_Link",
                 xyz=(0, 0, -0.235), axis=(0, 1, 0), limits=(-1.74533, 1.74533))
    # Wrist pitch housing plus the bracket down to the roll axis; the bracket
    # stays at x >= -0.06 so the gripper (x <= -0.10 here) can never touch it.
    out += link(f"{p}_JOINT4_Link", [
        cyl(0.045, 0.09, (0, 0, 0), ALONG_Y),
        span_box((-0.06, -0.04, -0.09), (0.02, 0.04, 0.0)),
    ], "grey")
    out += joint(f"{p}_JOINT5", "revolute", f"{p}_JOINT4_Link", f"{p}_JOINT5_Link",
                 xyz=(-0.047, 0, -0.09), axis=(1, 0, 0), limits=(-2.84489, 2.84489))
    # Stops 8 mm short of the flange: the gripper is not adjacent to this link
    # (the flange link sits between), so they must keep a margin.
    out += link(f"{p}_JOINT5_Link", [cyl(0.04, 0.065, (-0.0125, 0, 0), ALONG_X)])
    return out + gripper(p)


def gripper(p):
    """Robotiq 2F-85-like gripper on the J5 flange; approach is -x of the J5 frame."""
    out = joint(f"{p}_FLANGE_JOINT", "fixed", f"{p}_JOINT5_Link", f"{p}_FLANGE", xyz=(-0.053, 0, 0))
    out += link(f"{p}_FLANGE")
    out += joint(f"{p}_GRIPPER_JOINT", "fixed", f"{p}_FLANGE", f"{p}_GRIPPER")
    out += link(f"{p}_GRIPPER", [
        cyl(0.0375, 0.03, (-0.015, 0, 0), ALONG_X),              # coupling / base
        span_box((-0.10, -0.0425, -0.03), (-0.03, 0.0425, 0.03)),  # finger mechanism
    ], "dark")
    length, thick, width = FINGER_SIZE
    for name, sign in (("L", 1.0), ("R", -1.0)):
        # Joint origin lies on the inner face so value 0 = faces meet at y = 0
        # and the value is each finger's opening distance.
        out += joint(f"{p}_FINGER_{name}_JOINT", "prismatic", f"{p}_GRIPPER", f"{p}_FINGER_{name}",
                     xyz=(-TCP_FROM_FLANGE, 0, 0), axis=(0, sign, 0), limits=(0.0, FINGER_STROKE),
                     effort=100.0, velocity=0.1)
        out += link(f"{p}_FINGER_{name}", [box((length, thick, width), (0, sign * thick / 2, 0))], "dark")
    # TCP: z = approach (-x of J5), y = opening direction, x = z of J5.
    out += joint(f"{p}_TCP_JOINT", "fixed", f"{p}_FLANGE", f"{p}_TCP",
                 xyz=(-TCP_FROM_FLANGE, 0, 0), rpy=(0, -HALF_PI, 0))
    out += link(f"{p}_TCP")
    return out


def build():
    lines = ['<?xml version="1.0"?>',
             "<!-- Generated by tools/make_nextage_urdf.py; edit the generator, not this file. -->",
             '<robot name="nextage">']
    lines += [f'  <material name="{n}"><color rgba="{c}"/></material>' for n, c in MATERIALS.items()]
    for part in (torso(), head(), arm("RARM"), arm("LARM")):
        lines += part
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else OUT
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(build())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
