"""The kinematics showcase run by ``tetherplan demo`` until the planners
exist: IK for a set of tool-handling poses in front of the robot, for both
arms, with a summary table and a JSON record."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from .robot import Robot


def _approach_frame(approach, opening_hint):
    """TCP rotation whose z axis is `approach` and whose y axis (the jaw
    opening direction) is as close to `opening_hint` as possible."""
    z = np.asarray(approach, float)
    z /= np.linalg.norm(z)
    y = np.asarray(opening_hint, float) - np.dot(opening_hint, z) * z
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


# Hand orientations a user needs around a hanging tool (TCP z = approach).
ORIENTATIONS = {
    "down": _approach_frame([0, 0, -1], [0, 1, 0]),
    "forward": _approach_frame([1, 0, 0], [0, 1, 0]),
    "forward-down": _approach_frame([1, 0, -1], [0, 1, 0]),
    "sideways": _approach_frame([0, 1, 0], [1, 0, 0]),
    "diagonal": _approach_frame([1, 1, -1], [1, -1, 0]),
}


def showcase_poses(arm: str):
    """Tool-like TCP targets around the balancer column (x 0.30-0.50,
    z 1.00-1.30); each arm works on its own side and the middle, and
    sideways means towards the middle."""
    side = -1.0 if arm == "right" else 1.0
    poses, labels = [], []
    for name, rot in ORIENTATIONS.items():
        if side > 0:
            # the mirror image of the right arm's hand frame, as the URDF mirrors it
            rot = np.diag([1.0, -1.0, 1.0]) @ rot @ np.diag([1.0, -1.0, 1.0])
        for x in (0.30, 0.40, 0.50):
            for y in (0.0, 0.1 * side, 0.2 * side):
                for z in (1.00, 1.15, 1.30):
                    pose = np.eye(4)
                    pose[:3, :3] = rot
                    pose[:3, 3] = [x, y, z]
                    poses.append(pose)
                    labels.append(name)
    return np.array(poses), labels


def run_showcase(robot: Robot, out_dir: Path, echo=print) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    report = {"robot": robot.name, "urdf": robot.urdf_path, "arms": {}}
    rows = []
    for arm in robot.arms:
        poses, labels = showcase_poses(arm)
        started = time.perf_counter()
        qs = robot.ik_batch(arm, poses, seeds=robot.home(arm), rng_seed=0)
        seconds = time.perf_counter() - started
        solved = ~np.isnan(qs).any(axis=1)
        manip = np.array([robot.manipulability(arm, q, penalized=True) if ok else np.nan
                          for q, ok in zip(qs, solved)])
        arm_rows = []
        for name in ORIENTATIONS:
            mask = np.array([l == name for l in labels])
            hit = mask & solved
            arm_rows.append(dict(orientation=name, targets=int(mask.sum()), solved=int(hit.sum()),
                                 mean_penalized_manipulability=float(np.mean(manip[hit])) if hit.any() else None))
        rows += [(arm, r) for r in arm_rows]
        report["arms"][arm] = dict(
            targets=len(poses), solved=int(solved.sum()), ik_seconds=seconds,
            by_orientation=arm_rows,
            solutions=[dict(position=p[:3, 3].tolist(), orientation=l,
                            q=None if not ok else q.tolist())
                       for p, l, q, ok in zip(poses, labels, qs, solved)])
    echo(f"IK showcase on {robot.name}: TCP targets around the balancer column "
         "(x 0.30-0.50, z 1.00-1.30)")
    echo(f"{'arm':<7}{'orientation':<14}{'solved':>10}{'mean m_pen':>12}")
    for arm, r in rows:
        m = r["mean_penalized_manipulability"]
        echo(f"{arm:<7}{r['orientation']:<14}{r['solved']:>4} / {r['targets']:<3}"
             f"{'-' if m is None else f'{m:.4f}':>12}")
    for arm, data in report["arms"].items():
        echo(f"{arm}: {data['solved']} of {data['targets']} poses solved in "
             f"{data['ik_seconds'] * 1e3:.1f} ms (one batch call)")
    path = out_dir / "kinematics_showcase.json"
    path.write_text(json.dumps(report, indent=2))
    echo(f"wrote {path}")
    return report
