"""Collision checking and arm planning speed. Prints a table and writes JSON;
numbers are reported, never asserted.

- Full dual-arm state checks per second: both arms, a tool attached to the
  right hand, a box obstacle, the table, and a 3-point cable polyline, for
  random states, through one batched call (check_path) and through one
  Python call per state (is_valid); PyBullet on the same URDF and boxes
  (performCollisionDetection + getContactPoints) as the reference point.
- plan_arm on blocked start/goal pairs (straight segment in collision):
  time per query, RRT-Connect share, path lengths.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import tetherplan as tp


def random_states(robot, count, seed):
    rng = np.random.default_rng(seed)
    out = []
    for arm in robot.arms:
        lo, hi = robot.limits(arm)
        out.append(np.clip(robot.home(arm) + rng.uniform(-1.0, 1.0, (count, len(lo))), lo, hi))
    return out


def build_scene(robot):
    scene = tp.Scene(robot)
    scene.add_box("box", [0.45, -0.15, 1.0], [0.1, 0.1, 0.2])
    # The tool lies across the jaws: its axis along the TCP x axis.
    grasp = np.array([[0.0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]])
    tcp = robot.fk("right", robot.home("right"))
    scene.add_object("tool", [{"kind": "cylinder", "dims": [0.022, 0.22, 0]}], tcp @ grasp)
    scene.attach("tool", "right", grasp)
    return scene


def bullet_rate(robot, qr, ql):
    import pybullet as p

    client = p.connect(p.DIRECT)
    body = p.loadURDF(robot.urdf_path, useFixedBase=True, flags=p.URDF_USE_SELF_COLLISION,
                      physicsClientId=client)
    for center, size in (([0.49, 0, 0.882], [0.6, 0.9, 0.03]), ([0.45, -0.15, 1.0], [0.1, 0.1, 0.2])):
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=np.array(size) / 2, physicsClientId=client)
        p.createMultiBody(0, shape, basePosition=center, physicsClientId=client)
    index = {p.getJointInfo(body, i, physicsClientId=client)[1].decode(): i
             for i in range(p.getNumJoints(body, physicsClientId=client))}
    names = robot.core.movable_joint_names()
    started = time.perf_counter()
    for a, b in zip(qr, ql):
        for name, v in zip(names, robot.full_configuration({"right": a, "left": b})):
            p.resetJointState(body, index[name], v, physicsClientId=client)
        p.performCollisionDetection(physicsClientId=client)
        p.getContactPoints(physicsClientId=client)
    rate = len(qr) / (time.perf_counter() - started)
    p.disconnect(client)
    return rate


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=20000)
    parser.add_argument("--plans", type=int, default=20)
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args(argv)
    report = {}
    for name in ("nextage", "dual_panda"):
        robot = tp.Robot.load(name)
        scene = build_scene(robot)
        qr, ql = random_states(robot, args.states, seed=1)
        cable = np.array([[0.40, -0.10, 1.10], [0.43, -0.05, 1.40], [0.45, 0.0, 1.80]])
        cables = np.repeat(cable[None], args.states, axis=0)
        started = time.perf_counter()
        ok, _ = scene.check_path(qr, ql, cables)
        batch = args.states / (time.perf_counter() - started)
        n_single = min(args.states, 5000)
        started = time.perf_counter()
        for a, b in zip(qr[:n_single], ql[:n_single]):
            scene.is_valid(a, b, cable=cable)
        single = n_single / (time.perf_counter() - started)
        bullet = bullet_rate(robot, qr[:2000], ql[:2000]) if name == "nextage" else None

        plan_scene = tp.Scene(robot)
        rng = np.random.default_rng(5)
        times, lengths, failures = [], [], 0
        lo, hi = robot.limits("right")
        attempts = 0
        while len(times) + failures < args.plans and attempts < 50 * args.plans:
            attempts += 1
            qa, qb = (np.clip(robot.home("right") + rng.uniform(-1, 1, (2, len(lo))), lo, hi))
            line = np.linspace(qa, qb, 60)
            other = np.repeat(robot.home("left")[None], 60, axis=0)
            valid_line, _ = plan_scene.check_path(line, other)
            if not (valid_line[0] and valid_line[-1]) or valid_line.all():
                continue
            started = time.perf_counter()
            try:
                path = plan_scene.plan_arm("right", qa, qb, robot.home("left"), seed=len(times), time_limit=2.0)
                times.append(time.perf_counter() - started)
                lengths.append(len(path))
            except tp.PlanningError:
                failures += 1
        report[name] = dict(
            valid_fraction=float(ok.mean()), checks_per_second_batch=batch,
            checks_per_second_python_loop=single, pybullet_checks_per_second=bullet,
            plans=len(times), plan_failures=failures,
            plan_mean_ms=1e3 * float(np.mean(times)) if times else None,
            plan_median_ms=1e3 * float(np.median(times)) if times else None,
            plan_p95_ms=1e3 * float(np.percentile(times, 95)) if times else None,
            path_states_mean=float(np.mean(lengths)) if lengths else None)

    print("Full dual-arm state checks per second (arms, tool, box, table, 3-point cable)")
    print(f"{'robot':<12}{'valid %':>9}{'batch':>12}{'py loop':>12}{'pybullet':>12}{'batch/pybullet':>16}")
    for name, r in report.items():
        pb = r["pybullet_checks_per_second"]
        batch = r["checks_per_second_batch"]
        pb_text = f"{pb:,.0f}" if pb else "-"
        ratio = f"{batch / pb:.1f}x" if pb else "-"
        print(f"{name:<12}{100 * r['valid_fraction']:>9.1f}{batch:>12,.0f}"
              f"{r['checks_per_second_python_loop']:>12,.0f}{pb_text:>12}{ratio:>16}")
    print("\nplan_arm on blocked pairs (straight segment collides), right arm, 2 s limit")
    print(f"{'robot':<12}{'plans':>7}{'failed':>8}{'mean ms':>10}{'median ms':>11}{'p95 ms':>9}{'states':>8}")
    for name, r in report.items():
        if r["plans"]:
            print(f"{name:<12}{r['plans']:>7}{r['plan_failures']:>8}{r['plan_mean_ms']:>10.1f}"
                  f"{r['plan_median_ms']:>11.1f}{r['plan_p95_ms']:>9.1f}{r['path_states_mean']:>8.0f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "collision.json").write_text(json.dumps(report, indent=2))
    print(f"\nwrote {out / 'collision.json'}")


if __name__ == "__main__":
    main()
