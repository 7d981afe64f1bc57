"""Collision checking and arm planning speed, each beside a peer measured in
the same run. Prints a table and writes JSON; numbers are reported, never
asserted.

- Full dual-arm state checks per second: both arms, a tool attached to the
  right hand, a box obstacle, the table, and a 3-point cable polyline, for
  random states, through one batched call (check_path, its states split
  over the scene's threads, and again on one thread) and through one
  Python call per state (is_valid). Peer: PyBullet on the same URDF and
  boxes and the same states (performCollisionDetection + getContactPoints).
- plan_arm on blocked start/goal pairs (straight segment in collision):
  time per query, validity checks, path lengths. Peer: OMPL's own Python
  bindings (pip `ompl`) running RRT-Connect on the same pairs with the same
  time limit, every state checked by our `Scene.is_valid` called from Python,
  then up to the same number of shortcut attempts (PathSimplifier's
  reduceVertices). OMPL's stock motion validator steps by the L2 distance,
  so its longest valid segment is set to our resolution (0.02 rad): the
  smallest stock setting that still keeps every joint's step within it, as
  ours does by stepping on the largest joint change.

The machine may be shared: every measurement is repeated (--repeats; state
checks ours and the peer's in turn, plans each planner's repeats of a pair
back to back) and the best of the repeats is the figure, the one least
disturbed by other work; for state checks the medians over the repeats are
reported beside it. For plans, each pair's best time of its repeats, then
the median over the pairs.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import tetherplan as tp

RESOLUTION = 0.02
TIME_LIMIT = 2.0
SHORTCUT_ROUNDS = 100
TABLE = ([0.49, 0, 0.882], [0.6, 0.9, 0.03])
BOX = ([0.45, -0.15, 1.0], [0.1, 0.1, 0.2])


def random_states(robot, count, seed):
    rng = np.random.default_rng(seed)
    out = []
    for arm in robot.arms:
        lo, hi = robot.limits(arm)
        out.append(np.clip(robot.home(arm) + rng.uniform(-1.0, 1.0, (count, len(lo))), lo, hi))
    return out


def build_scene(robot):
    scene = tp.Scene(robot)
    scene.add_box("box", *BOX)
    # The tool lies across the jaws: its axis along the TCP x axis.
    grasp = np.array([[0.0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]])
    tcp = robot.fk("right", robot.home("right"))
    scene.add_object("tool", [{"kind": "cylinder", "dims": [0.022, 0.22, 0]}], tcp @ grasp)
    scene.attach("tool", "right", grasp)
    return scene


class BulletChecker:
    """PyBullet on the same URDF and boxes: one pass over the given states."""

    def __init__(self, robot):
        import pybullet as p

        self.p, self.robot = p, robot
        self.client = client = p.connect(p.DIRECT)
        self.body = p.loadURDF(robot.urdf_path, useFixedBase=True, flags=p.URDF_USE_SELF_COLLISION,
                               physicsClientId=client)
        for center, size in (TABLE, BOX):
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=np.array(size) / 2, physicsClientId=client)
            p.createMultiBody(0, shape, basePosition=center, physicsClientId=client)
        index = {p.getJointInfo(self.body, i, physicsClientId=client)[1].decode(): i
                 for i in range(p.getNumJoints(self.body, physicsClientId=client))}
        self.joints = [index[name] for name in robot.core.movable_joint_names()]

    def rate(self, qr, ql):
        p, client, body = self.p, self.client, self.body
        started = time.perf_counter()
        for a, b in zip(qr, ql):
            for joint, v in zip(self.joints, self.robot.full_configuration({"right": a, "left": b})):
                p.resetJointState(body, joint, v, physicsClientId=client)
            p.performCollisionDetection(physicsClientId=client)
            p.getContactPoints(physicsClientId=client)
        return len(qr) / (time.perf_counter() - started)

    def close(self):
        self.p.disconnect(self.client)


def rates(samples):
    return dict(best=float(max(samples)), median=float(np.median(samples)))


def state_checks(robot, count, repeats):
    scene = build_scene(robot)
    qr, ql = random_states(robot, count, seed=1)
    cable = np.array([[0.40, -0.10, 1.10], [0.43, -0.05, 1.40], [0.45, 0.0, 1.80]])
    cables = np.repeat(cable[None], count, axis=0)
    n_single, n_bullet = min(count, 5000), min(count, 2000)
    bullet = BulletChecker(robot)
    threads = scene.threads
    batch, one_thread, single, peer = [], [], [], []
    for _ in range(repeats):
        started = time.perf_counter()
        ok, _ = scene.check_path(qr, ql, cables)
        batch.append(count / (time.perf_counter() - started))
        scene.threads = 1
        started = time.perf_counter()
        scene.check_path(qr, ql, cables)
        one_thread.append(count / (time.perf_counter() - started))
        scene.threads = threads
        started = time.perf_counter()
        for a, b in zip(qr[:n_single], ql[:n_single]):
            scene.is_valid(a, b, cable=cable)
        single.append(n_single / (time.perf_counter() - started))
        peer.append(bullet.rate(qr[:n_bullet], ql[:n_bullet]))
    bullet.close()
    batch, one_thread, single, peer = rates(batch), rates(one_thread), rates(single), rates(peer)
    return dict(valid_fraction=float(ok.mean()), repeats=repeats, threads=threads,
                checks_per_second_batch=batch["best"], checks_per_second_batch_one_thread=one_thread["best"],
                checks_per_second_python_loop=single["best"],
                pybullet_checks_per_second=peer["best"], batch_over_pybullet=batch["best"] / peer["best"],
                batch_one_thread_over_pybullet=one_thread["best"] / peer["best"],
                medians=dict(batch=batch["median"], batch_one_thread=one_thread["median"],
                             python_loop=single["median"], pybullet=peer["median"],
                             batch_over_pybullet=batch["median"] / peer["median"]))


def blocked_pairs(robot, scene, count):
    """Start/goal pairs of the right arm, both valid, whose straight segment collides."""
    rng = np.random.default_rng(5)
    lo, hi = robot.limits("right")
    pairs = []
    for _ in range(50 * count):
        if len(pairs) == count:
            break
        qa, qb = np.clip(robot.home("right") + rng.uniform(-1, 1, (2, len(lo))), lo, hi)
        line = np.linspace(qa, qb, 60)
        other = np.repeat(robot.home("left")[None], 60, axis=0)
        valid_line, _ = scene.check_path(line, other)
        if valid_line[0] and valid_line[-1] and not valid_line.all():
            pairs.append((qa, qb))
    return pairs


class OmplPeer:
    """RRT-Connect of OMPL's Python bindings on the right arm, the left arm
    at home, every state checked by Scene.is_valid from Python."""

    def __init__(self, robot, scene):
        from ompl import base as ob, geometric as og, util as ou

        ou.setLogLevel(ou.LOG_NONE)
        self.ob, self.og, self.ou = ob, og, ou
        lo, hi = robot.limits("right")
        self.n = n = len(lo)
        self.space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for j in range(n):
            bounds.setLow(j, float(lo[j]))
            bounds.setHigh(j, float(hi[j]))
        self.space.setBounds(bounds)
        left = robot.home("left")
        self.calls = 0

        def valid(state):
            self.calls += 1
            return scene.is_valid(np.array([state[j] for j in range(n)]), left)

        self.valid = valid

    def plan(self, qa, qb, seed):
        ob, og = self.ob, self.og
        self.ou.RNG.setSeed(seed + 1)  # OMPL refuses seed 0
        setup = og.SimpleSetup(self.space)
        setup.setStateValidityChecker(self.valid)
        si = setup.getSpaceInformation()
        si.setStateValidityCheckingResolution(RESOLUTION / self.space.getMaximumExtent())
        setup.setPlanner(og.RRTConnect(si))
        start, goal = self.space.allocState(), self.space.allocState()
        for j in range(self.n):
            start[j], goal[j] = float(qa[j]), float(qb[j])
        setup.setStartAndGoalStates(start, goal)
        self.calls = 0
        started = time.perf_counter()
        solved = setup.solve(TIME_LIMIT)
        exact = solved.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
        if exact:
            path = setup.getSolutionPath()
            og.PathSimplifier(si).reduceVertices(path, SHORTCUT_ROUNDS, SHORTCUT_ROUNDS)
        return exact, time.perf_counter() - started, self.calls


def summary(times, checks, failures):
    if not times:
        return dict(plans=0, plan_failures=failures)
    ms = 1e3 * np.asarray(times)
    return dict(plans=len(times), plan_failures=failures, plan_mean_ms=float(ms.mean()),
                plan_median_ms=float(np.median(ms)), plan_p95_ms=float(np.percentile(ms, 95)),
                validity_checks_mean=float(np.mean(checks)))


def planning(robot, count, peer, repeats):
    scene = tp.Scene(robot)
    pairs = blocked_pairs(robot, scene, count)
    ompl = OmplPeer(robot, scene) if peer else None
    ours_t, ours_checks, lengths, ours_fail = [], [], [], 0
    peer_t, peer_checks, peer_fail = [], [], 0
    for seed, (qa, qb) in enumerate(pairs):
        best, best_peer, failed, peer_failed = np.inf, np.inf, False, False
        # Each planner's repeats back to back (as one would time either alone).
        for _ in range(repeats):
            before = scene.check_count
            started = time.perf_counter()
            try:
                path = scene.plan_arm("right", qa, qb, robot.home("left"), seed=seed, time_limit=TIME_LIMIT,
                                      resolution=RESOLUTION, shortcut_rounds=SHORTCUT_ROUNDS)
                best = min(best, time.perf_counter() - started)
                checks = scene.check_count - before
            except tp.PlanningError:
                failed = True
        for _ in range(repeats if ompl is not None else 0):
            exact, seconds, calls = ompl.plan(qa, qb, seed)
            if exact and seconds < best_peer:
                best_peer, calls_peer = seconds, calls
            peer_failed = peer_failed or not exact
        if failed:
            ours_fail += 1
        else:
            ours_t.append(best)
            ours_checks.append(checks)
            lengths.append(len(path))
        if ompl is not None:
            if peer_failed:
                peer_fail += 1
            else:
                peer_t.append(best_peer)
                peer_checks.append(calls_peer)
    out = dict(pairs=len(pairs), repeats=repeats, ours=summary(ours_t, ours_checks, ours_fail),
               path_states_mean=float(np.mean(lengths)) if lengths else None)
    if ompl is not None:
        out["ompl_python"] = summary(peer_t, peer_checks, peer_fail)
        if ours_t and peer_t:
            out["ompl_median_over_ours"] = out["ompl_python"]["plan_median_ms"] / out["ours"]["plan_median_ms"]
    return out


def print_tables(report):
    print("Full dual-arm state checks per second (arms, tool, box, table, 3-point cable), "
          "best of the repeats (medians of the repeats in brackets)")
    print(f"{'robot':<12}{'valid %':>9}{'threads':>8}{'batch':>12}{'1 thread':>12}{'py loop':>12}{'pybullet':>12}"
          f"{'batch/pybullet':>16}{'(median)':>10}{'1 thread/pybullet':>19}")
    for name, r in report.items():
        c = r["checks"]
        print(f"{name:<12}{100 * c['valid_fraction']:>9.1f}{c['threads']:>8}{c['checks_per_second_batch']:>12,.0f}"
              f"{c['checks_per_second_batch_one_thread']:>12,.0f}"
              f"{c['checks_per_second_python_loop']:>12,.0f}{c['pybullet_checks_per_second']:>12,.0f}"
              f"{c['batch_over_pybullet']:>15.1f}x{c['medians']['batch_over_pybullet']:>9.1f}x"
              f"{c['batch_one_thread_over_pybullet']:>18.1f}x")
    print(f"\nRight-arm plans on blocked pairs (straight segment collides), {TIME_LIMIT:g} s limit, "
          f"{RESOLUTION} rad resolution; per pair the best of the repeats, then over the pairs")
    print(f"{'robot':<12}{'planner':<14}{'plans':>6}{'failed':>7}{'mean ms':>9}{'median ms':>10}"
          f"{'p95 ms':>8}{'checks':>8}{'OMPL-Py/ours':>14}")
    for name, r in report.items():
        p = r["planning"]
        for label, key in (("plan_arm", "ours"), ("OMPL-Python", "ompl_python")):
            s = p.get(key)
            if not s or not s["plans"]:
                continue
            ratio = f"{p['ompl_median_over_ours']:.1f}x" if key == "ours" and "ompl_median_over_ours" in p else ""
            print(f"{name:<12}{label:<14}{s['plans']:>6}{s['plan_failures']:>7}{s['plan_mean_ms']:>9.1f}"
                  f"{s['plan_median_ms']:>10.1f}{s['plan_p95_ms']:>8.1f}{s['validity_checks_mean']:>8.0f}"
                  f"{ratio:>14}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=20000)
    parser.add_argument("--plans", type=int, default=20)
    parser.add_argument("--robots", nargs="+", default=["nextage", "dual_panda"])
    parser.add_argument("--no-peer", action="store_true", help="skip OMPL's Python bindings")
    # Ten: on a shared machine five still left some runs' best disturbed.
    parser.add_argument("--repeats", type=int, default=10,
                        help="runs of every measurement, ours and the peer's in turn; the best is reported")
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args(argv)
    report = {}
    for name in args.robots:
        robot = tp.Robot.load(name)
        report[name] = dict(checks=state_checks(robot, args.states, args.repeats),
                            planning=planning(robot, args.plans, not args.no_peer, args.repeats))
    print_tables(report)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "collision.json").write_text(json.dumps(report, indent=2))
    print(f"\nwrote {out / 'collision.json'}")


if __name__ == "__main__":
    main()
