"""IK and FK speed and success, ours against KDL and PyBullet on identical
targets. Prints a table and writes JSON. Not a test: numbers are reported,
never asserted.

IK is reported the way TRAC-IK reports it: success rate over targets that
are known to be reachable (FK of random in-limit configurations), and the
mean time per solve *including failures*. Ours and KDL's NR_JL get the same
restart budget; PyBullet (a smaller budget, it is slow) gets chained calls
from home and then from random starts, each answer checked against the same
tolerances and limits with our FK. PyBullet's null-space mode (limits passed
to the solver) converged on none of our targets, so the plain mode is used.

The machine may be shared: ours and KDL's solves are deterministic (the same
restarts from the same seed), so each target is solved --repeats times and
its best time kept, the one least disturbed by other work; the means still
include the failures' whole budgets. PyBullet (random restarts, slow) runs
once.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

import tetherplan as tp
from tetherplan.analysis.baselines import ik_batch_timed

POSITION_TOLERANCE = 1e-5
ROTATION_TOLERANCE = 1e-4


def rotation_angle(a, b):
    return np.arccos(np.clip((np.trace(a.T @ b) - 1.0) / 2.0, -1.0, 1.0))


def within_tolerance(robot, arm, q, target):
    if np.isnan(q).any():
        return False
    lo, hi = robot.limits(arm)
    if np.any(q < lo) or np.any(q > hi):
        return False
    pose = robot.fk(arm, q)
    return (np.linalg.norm(pose[:3, 3] - target[:3, 3]) <= POSITION_TOLERANCE
            and rotation_angle(pose[:3, :3], target[:3, :3]) <= ROTATION_TOLERANCE)


def summarize(name, arm, ok, seconds):
    us = np.asarray(seconds) * 1e6
    return dict(solver=name, arm=arm, targets=len(ok), success_rate=float(np.mean(ok)),
                mean_us=float(us.mean()), median_us=float(np.median(us)),
                p95_us=float(np.percentile(us, 95)))


class BulletArm:
    """PyBullet's calculateInverseKinematics on the same URDF, restarted from
    random configurations; every answer is checked with our tolerances."""

    def __init__(self, robot):
        import pybullet

        self.p = pybullet
        self.client = pybullet.connect(pybullet.DIRECT)
        self.body = pybullet.loadURDF(robot.urdf_path, useFixedBase=True, physicsClientId=self.client)
        self.index, self.links, self.movable = {}, {}, []
        for i in range(pybullet.getNumJoints(self.body, physicsClientId=self.client)):
            info = pybullet.getJointInfo(self.body, i, physicsClientId=self.client)
            self.index[info[1].decode()] = i
            self.links[info[12].decode()] = i
            if info[2] != pybullet.JOINT_FIXED:
                self.movable.append(info[1].decode())
        self.robot = robot

    def solve(self, arm, target, attempts, rng, calls_per_attempt=20):
        """One attempt chains up to ``calls_per_attempt`` calls, each starting
        from the previous answer (a single call rarely converges: PyBullet's
        solver is damped and single precision)."""
        p, robot = self.p, self.robot
        lo, hi = robot.limits(arm)
        names = robot.joint_names(arm)
        damping = [1e-3] * len(self.movable)
        quat = _matrix_to_xyzw(target[:3, :3])
        link = self.links[robot.tcp_link(arm)]
        started = time.perf_counter()
        for attempt in range(attempts):
            q = robot.home(arm) if attempt == 0 else lo + (hi - lo) * rng.random(len(lo))
            for _ in range(calls_per_attempt):
                for name, v in zip(names, q):
                    p.resetJointState(self.body, self.index[name], v, physicsClientId=self.client)
                sol = p.calculateInverseKinematics(
                    self.body, link, target[:3, 3].tolist(), quat, jointDamping=damping,
                    maxNumIterations=100, residualThreshold=1e-12, physicsClientId=self.client)
                by_name = dict(zip(self.movable, sol))
                q = np.array([by_name[n] for n in names])
                if within_tolerance(robot, arm, q, target):
                    return True, time.perf_counter() - started
        return False, time.perf_counter() - started


def _matrix_to_xyzw(r):
    w = np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    x = np.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0
    y = np.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0
    z = np.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0
    x = np.copysign(x, r[2, 1] - r[1, 2])
    y = np.copysign(y, r[0, 2] - r[2, 0])
    z = np.copysign(z, r[1, 0] - r[0, 1])
    return [float(x), float(y), float(z), float(w)]


def fk_rates(robot, bullet, arm, qs):
    rates = {}
    t = time.perf_counter()
    robot.fk_batch(arm, qs)
    rates["tetherplan fk_batch (one C++ call)"] = len(qs) / (time.perf_counter() - t)
    t = time.perf_counter()
    for q in qs:
        robot.fk(arm, q)
    rates["tetherplan fk (one Python call each)"] = len(qs) / (time.perf_counter() - t)
    if bullet is not None:
        p, names = bullet.p, robot.joint_names(arm)
        link = bullet.links[robot.tcp_link(arm)]
        t = time.perf_counter()
        for q in qs:
            for name, v in zip(names, q):
                p.resetJointState(bullet.body, bullet.index[name], v, physicsClientId=bullet.client)
            p.getLinkState(bullet.body, link, computeForwardKinematics=True, physicsClientId=bullet.client)
        rates["pybullet resetJointState + getLinkState"] = len(qs) / (time.perf_counter() - t)
    return rates


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000, help="IK targets per arm")
    parser.add_argument("--attempts", type=int, default=100, help="restart budget for ours and KDL")
    parser.add_argument("--bullet-attempts", type=int, default=5, help="restart budget for PyBullet")
    parser.add_argument("--bullet-targets", type=int, default=200, help="PyBullet is slow: fewer targets")
    parser.add_argument("--repeats", type=int, default=3,
                        help="solves of every target by ours and KDL; the best time of each is kept")
    parser.add_argument("--robot", default="nextage")
    parser.add_argument("--out", default="out/bench", help="folder for kinematics.json")
    args = parser.parse_args(argv)

    robot = tp.Robot.load(args.robot)
    try:
        bullet = BulletArm(robot)
    except ImportError:
        bullet = None
    rows, fk = [], {}
    for arm in robot.arms:
        lo, hi = robot.limits(arm)
        rng = np.random.default_rng(2025)
        qs = lo + (hi - lo) * rng.random((args.targets, len(lo)))
        targets = robot.fk_batch(arm, qs)
        for solver in ("tetherplan", "kdl_nr_jl"):
            seconds = None
            for _ in range(args.repeats):
                timed = ik_batch_timed(robot, arm, targets, solver=solver, rng_seed=1,
                                       max_attempts=args.attempts)
                seconds = timed.seconds if seconds is None else np.minimum(seconds, timed.seconds)
            ok = [s and within_tolerance(robot, arm, q, t)
                  for s, q, t in zip(timed.success, timed.q, targets)]
            rows.append(summarize(solver, arm, ok, seconds))
        if bullet is not None:
            brng = np.random.default_rng(7)
            results = [bullet.solve(arm, t, args.bullet_attempts, brng)
                       for t in targets[: args.bullet_targets]]
            rows.append(summarize("pybullet", arm, [r[0] for r in results], [r[1] for r in results]))
        fk[arm] = fk_rates(robot, bullet, arm, qs)

    print(f"IK on {robot.name}: reachable targets, tolerance {POSITION_TOLERANCE} m / "
          f"{ROTATION_TOLERANCE} rad, time per solve including failures")
    print(f"{'solver':<12}{'arm':<7}{'targets':>8}{'success %':>11}{'mean us':>10}{'median us':>11}{'p95 us':>10}")
    for r in rows:
        print(f"{r['solver']:<12}{r['arm']:<7}{r['targets']:>8}{100 * r['success_rate']:>11.2f}"
              f"{r['mean_us']:>10.1f}{r['median_us']:>11.1f}{r['p95_us']:>10.1f}")
    ours = {r["arm"]: r for r in rows if r["solver"] == "tetherplan"}
    for r in rows:
        if r["solver"] != "tetherplan":
            print(f"  {r['solver']} / tetherplan mean time ({r['arm']}): "
                  f"{r['mean_us'] / ours[r['arm']]['mean_us']:.1f}x")
    print("\nFK calls per second")
    for arm, rates in fk.items():
        for name, rate in rates.items():
            print(f"  {arm:<6} {name:<42} {rate:>12,.0f}")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = dict(robot=robot.name, machine=platform.processor() or platform.machine(),
                  attempts=args.attempts, bullet_attempts=args.bullet_attempts, repeats=args.repeats,
                  ik=rows, fk_per_second=fk)
    (out / "kinematics.json").write_text(json.dumps(report, indent=2))
    print(f"\nwrote {out / 'kinematics.json'}")


if __name__ == "__main__":
    main()
