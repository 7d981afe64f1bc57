"""O+C with regrasps (planner "omms+cmms" with a fixed cable end where no
single grasp plans, or always with planner.regrasp: true): the regrasp
OMMS (planner.py) for the tool arm, the CMMS for the cable arm on every
stretch the tool is held in one grasp.

The cable arm takes the slider at rest and holds it throughout: while the
tool arm puts the tool down, lets go, goes round and takes it again, the
slider stays where the last stretch's CMMS left it, and the tool arm's
motions there are planned around that arm and the slider, the modelled
cable T -> S -> F checked against the robot, the obstacles and the placed
tool. The next stretch's CMMS starts from there. Where the holding hand's
own cheapest sequence does not plan, the tool may also pass to the other
hand at a placement, the slider changing hands the other way
(hand_pass.py). Its A_cc restarts at each regrasp; each stretch keeps
within the threshold (connect.py). At the end the slider is released
(release.py) as in the single-grasp O+C."""

from __future__ import annotations

import numpy as np

from ...cable.carried import CARRIED_MODELS, carry_states
from ...errors import PlanningError
from ...grasps.database import grasp_database
from ..cell import PARKED, SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..cmms.assemble import CmmsMotion, pick_states, release_states, synced_states
from ..cmms.candidates import hanging_clear_of, rank_slider_grasps, slider_candidates, turned_grasp
from ..cmms.connect import UnbridgedStretch, connect
from ..cmms.release import RETREAT_ANGLES, plan_release, retreat
from ..cmms.planner import (
    CLEAR_OF_TAIL,
    FIXED_END_LIFTS,
    SLIDER_GRASPS_TRIED,
    plan_cmms,
    rest_cable_blocked,
    slider_pick,
    slider_rest_pose,
)
from ..invariants import cable_obstacle_contacts, checked
from ..measure import measure_acc, record_collisions
from ..omms import plan_motion, plan_pick
from ..seeds import derive_seed
from ..sequence import arms_at, holding_arm, other_arm, segments_to_states, tool_held
from ..types import Plan, PlanState, StageClock
from ..replan import MAX_REPLANS, first_feasible
from .planner import RegraspSearch, with_regrasp_fallback
from .hand_pass import pass_between_hands
from .resting_cable import cable_obstacle, prune_for_the_cable
from .slider_holds import RANKED, clear_of_the_foot_at_the_put_down, first_unholdable, retake_grasps

PLANNER = "omms+cmms"
# m the slider may be slid along the cable's stretch from T to clear a
# regrasp: towards T only. Slid away from T, it draws the cable taut from
# the tail, and the standing tool, let go, is pulled over (a replayed one
# tipped 58 deg after the slider was slid 0.16 m out).
SLIDE_BACK = (0.0, -0.04)
CLEARING_TRIED = 3                # of those holds, nearest first


class _Stretches:
    """An OMMS with regrasps cut where the grasp changes: the held states of
    each grasp, and the regrasp step between consecutive ones."""

    def __init__(self, states, uses, keys):
        self.held = [[s for s in states if s.grasp == g] for g in range(len(uses))]
        self.uses = uses
        self.regrasps = [key for key in keys if key[0] == "regrasp"]
        if len(self.regrasps) != len(uses) - 1:
            raise PlanningError("the regrasp OMMS changes grasps other than at its regrasps")


class RegraspCmms:
    def __init__(self, cell: WorkCell, task, clock: StageClock, search: RegraspSearch):
        self.cell, self.task, self.clock, self.search = cell, task, clock, search
        self.arm = search.arm
        self.slider_arm = other_arm(cell.robot, self.arm)
        self.rest = slider_rest_pose(cell, task)
        self.threshold = np.radians(task.planner["threshold_deg"])
        self.holdable: dict = {}   # graph node -> can the cable arm hold the slider there
        self.options = dict(alpha_s=task.planner["alpha_s"], threshold=self.threshold,
                            clearance=task.planner.get("slider_clearance", 0.05), relaxed=True,
                            lifts=FIXED_END_LIFTS)

    def _roles(self, tool_arm: str) -> None:
        """Which arm holds the tool and which the slider (swapped by a pass
        between the hands)."""
        self.arm, self.slider_arm = tool_arm, other_arm(self.cell.robot, tool_arm)

    def _touch(self, slider_arm: str | None = None):
        g = self.cell.robot.gripper(slider_arm or self.slider_arm)
        return list(g.finger_links + g.body_links)

    def _free_states(self, moving, path, q_still, pose, placement, slider_in_tcp, resting=None) -> list[PlanState]:
        """States of one arm moving (path, start excluded) while the tool
        rests at `pose` and the cable arm holds the slider (or it rests on
        the cable at `resting`), each with its cable T -> S -> F, checked
        against the robot, the obstacles and the placed tool; PlanningError
        naming what the first bad one touches."""
        cell, scene, robot = self.cell, self.cell.scene, self.cell.robot
        path = np.asarray(path)[1:]
        qs = arms_at(robot, moving, path, np.repeat(np.asarray(q_still)[None], len(path), 0))
        if resting is None:
            slider_poses = robot.fk_batch(self.slider_arm, qs[self.slider_arm]) @ slider_in_tcp
            touch = self._touch()
            scene.attach(SLIDER_OBJECT, self.slider_arm, slider_in_tcp, touch)
        else:
            slider_poses = np.repeat(np.asarray(resting)[None], len(path), 0)
            touch = []
            scene.move_object(SLIDER_OBJECT, resting)
        cables = cell.cables_through(np.repeat(cell.tail_world(pose)[None], len(path), 0), slider_poses[:, :3, 3])
        scene.move_object(TOOL_OBJECT, pose)
        scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch)
        try:
            ok, pairs = scene.check_states(qs, cables)
        finally:
            scene.set_cable(radius=cell.cable_radius)
            if resting is None:
                scene.detach(SLIDER_OBJECT, {a: qs[a][-1] for a in robot.arms})
            scene.move_object(TOOL_OBJECT, self.task.initial_tool_pose)
        self.clock.count("collision_checks", len(path))
        ok = np.asarray(ok) & cell.cables_reach(cables[:, 0], cables[:, 1])
        if not ok.all():
            bad = int(np.argmax(~ok))
            raise PlanningError(f"the regrasp at placement {placement}: "
                                f"{', '.join('-'.join(x) for x in pairs[bad]) or 'the cable does not reach F'}")
        held = resting is None
        return [PlanState({a: qs[a][i].copy() for a in robot.arms}, pose, None, None,
                          slider_poses[i][:3, 3] if held else None, cables[i], "regrasp", slider_pose=slider_poses[i],
                          slider_arm=self.slider_arm if held else None, placement=placement)
                for i in range(len(path))]

    def _cable_arm_motion(self, q_from, q_to, q_tool, pose, slider, slider_in_tcp, seed):
        """The cable arm from q_from to q_to, the tool resting at `pose` and
        the tool arm at q_tool; holding the slider (slider None) or round it
        resting at `slider`."""
        cell, scene, robot = self.cell, self.cell.scene, self.cell.robot
        if slider is None:
            scene.attach(SLIDER_OBJECT, self.slider_arm, slider_in_tcp, self._touch())
        else:
            scene.move_object(SLIDER_OBJECT, slider)
        try:
            with tool_held(cell, None, False, pose):
                return plan_motion(cell, self.slider_arm, q_from, q_to, q_tool, seed, self.task, self.clock,
                                   stage="the cable arm's motion at a regrasp")
        finally:
            if slider is None:
                scene.detach(SLIDER_OBJECT, arms_at(robot, self.slider_arm, q_to, q_tool))

    def _tool_arm_regrasp(self, key, q_slider, slider_in_tcp, resting, seed):
        """The tool arm's regrasp motions (let go, round, in: the close is
        the next stretch's first state) around the cable arm at q_slider."""
        cell, scene, robot, search = self.cell, self.cell.scene, self.cell.robot, self.search
        _, _, p, k, k2 = key
        if resting is None:
            scene.attach(SLIDER_OBJECT, self.slider_arm, slider_in_tcp, self._touch())
        else:
            scene.move_object(SLIDER_OBJECT, resting)
        # The search plans its own arm's motions around q_other; after a pass
        # between the hands the tool arm is the other one.
        search_arm = search.arm
        search.arm, search.q_other = self.arm, q_slider
        pose, index = search.placements[p].pose, search.used[p]
        slider = (robot.fk(self.slider_arm, q_slider) @ slider_in_tcp if resting is None else resting)[:3, 3]
        cable = cell.cables_through(cell.tail_world(pose), slider)[0]
        try:
            with cable_obstacle(cell, cable, self._touch() if resting is None else ()):
                segments = search.regrasp_motions(p, k, k2, seed)
        finally:
            search.arm, search.q_other = search_arm, robot.home(other_arm(robot, search_arm))
            if resting is None:
                scene.detach(SLIDER_OBJECT, arms_at(robot, self.slider_arm, q_slider, robot.home(self.arm)))
        states = []
        for seg in segments[:-1]:
            states += self._free_states(self.arm, seg.path, q_slider, pose, index, slider_in_tcp, resting)
        return states

    def moved_holds(self, q_slider, slider_in_tcp, tail, distances):
        """(TCP targets, cable-arm joints, NaN where no IK) holding the slider
        turned about the cable and slid `distances` along its straight
        stretch from `tail`, from where the cable arm holds it at q_slider;
        its direction at T kept (the placed tool feels no turn). One IK batch."""
        robot = self.cell.robot
        held = robot.fk(self.slider_arm, q_slider) @ slider_in_tcp
        along = (held[:3, 3] - tail) / np.linalg.norm(held[:3, 3] - tail)
        targets = []
        for distance in distances:
            for turn in turned_grasp(np.eye(4)):
                slider = held @ turn
                slider[:3, 3] = held[:3, 3] + distance * along
                targets.append(slider @ np.linalg.inv(slider_in_tcp))
        targets = np.array(targets)
        q = robot.ik_batch(self.slider_arm, targets, seeds=q_slider)
        self.clock.count("ik_calls", len(targets))
        return targets, q

    def _clearing_holds(self, key, pose, q_slider, slider_in_tcp):
        """Cable-arm joints that hold the slider out of the tool arm's way
        for this regrasp: the slider turned about the cable and slid along
        its straight stretch towards T (SLIDE_BACK), its direction at T kept
        (the placed tool feels no turn); each checked, in one batch, with
        the tool arm at the four ends of its regrasp motions and the cable
        T -> S -> F. Nearest to q_slider first."""
        cell, robot, scene = self.cell, self.cell.robot, self.cell.scene
        _, _, p, k, k2 = key
        h = self.search.graph.placements[p]
        ends = np.array([h.q[k], h.pre[k], h.pre[k2], h.q[k2]])
        tail = cell.tail_world(pose)
        _, q = self.moved_holds(q_slider, slider_in_tcp, tail, SLIDE_BACK)
        q = q[~np.isnan(q).any(axis=1)]
        if not len(q):
            return q
        rows = np.repeat(q, len(ends), axis=0)
        tools = np.tile(ends, (len(q), 1))
        sliders = (robot.fk_batch(self.slider_arm, rows) @ slider_in_tcp)[:, :3, 3]
        cables = cell.cables_through(np.repeat(tail[None], len(rows), 0), sliders)
        touch = self._touch()
        scene.attach(SLIDER_OBJECT, self.slider_arm, slider_in_tcp, touch)
        scene.move_object(TOOL_OBJECT, pose)
        scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch)
        try:
            ok, _ = scene.check_states(arms_at(robot, self.slider_arm, rows, tools), cables)
        finally:
            scene.set_cable(radius=cell.cable_radius)
            scene.detach(SLIDER_OBJECT, arms_at(robot, self.slider_arm, q_slider, robot.home(self.arm)))
            scene.move_object(TOOL_OBJECT, self.task.initial_tool_pose)
        self.clock.count("collision_checks", len(rows))
        ok = (np.asarray(ok) & cell.cables_reach(cables[:, 0], cables[:, 1])).reshape(len(q), len(ends)).all(axis=1)
        q = q[ok]
        return q[np.argsort(np.abs(q - q_slider).sum(axis=1), kind="stable")]

    def _interval(self, key, q_slider, g, slider_in_tcp, seed, ahead=None):
        """The regrasp with the cable arm holding the slider where it is;
        else first moved to hold it out of the way (_clearing_holds); else
        with the slider let go on the cable, the cable arm out of the way
        (home) and back to take it again. Returns (states, the cable arm's
        joints, the slider grasp and the slider in the TCP after)."""
        search = self.search
        _, _, p, k, k2 = key
        pose = search.placements[p].pose
        search.used.setdefault(p, len(search.used))
        q_placed, q_taken = search.graph.placements[p].q[k], search.graph.placements[p].q[k2]
        if k2[0] != k[0]:
            try:
                return pass_between_hands(self, key, q_slider, slider_in_tcp, seed, ahead)
            except PlanningError as exc:
                raise PlanningError(f"passing the tool between the hands at placement {p}: {exc}") from None
        failures = []
        try:
            return self._tool_arm_regrasp(key, q_slider, slider_in_tcp, None, derive_seed(seed, 0)), q_slider, g, \
                slider_in_tcp
        except PlanningError as exc:
            failures.append(str(exc))
        for n, q_s in enumerate(self._clearing_holds(key, pose, q_slider, slider_in_tcp)[:CLEARING_TRIED]):
            try:
                move = self._cable_arm_motion(q_slider, q_s, q_placed, pose, None, slider_in_tcp,
                                              derive_seed(seed, 1 + n))
                held = self.cell.robot.fk(k[0], q_placed) @ self.cell.grasps[k[0]].object_in_tcp[k[1]]
                states = self._free_states(self.slider_arm, move, q_placed, held, search.used[p], slider_in_tcp)
                # The tool hand holds the put-down tool until the slider is
                # out of the way: nothing the slider's move does to the cable
                # moves the tool before it stands alone.
                for state in states:
                    state.holding_arm, state.placement, state.phase = k[0], None, "place"
                states += self._tool_arm_regrasp(key, q_s, slider_in_tcp, None, derive_seed(seed, 10 + n))
                return states, q_s, g, slider_in_tcp
            except PlanningError as exc:
                failures.append(f"with the slider held out of the way: {exc}")
        try:
            return self._let_go_and_retake(key, q_slider, slider_in_tcp, q_placed, q_taken, seed, ahead)
        except PlanningError as exc:
            failures.append(f"with the slider let go: {exc}")
        raise PlanningError(f"regrasp at placement {p}: " + "; ".join(failures))

    def _let_go_and_retake(self, key, q_slider, slider_in_tcp, q_placed, q_taken, seed, ahead=None):
        """The cable arm lets the slider go where it is (it stays on the
        cable: nothing pulls a fixed-end cable), backs off and goes home;
        the tool arm regrasps; the cable arm takes the slider again, in
        whichever of its grasps is clear of the tool arm now. Returns
        (states, cable-arm joints, slider grasp, slider in its TCP)."""
        robot = self.cell.robot
        pose = self.search.placements[key[2]].pose
        index = self.search.used[key[2]]
        states, q_back, resting = self.let_go_of_the_slider(q_slider, slider_in_tcp, q_placed, pose, index, seed)
        home = robot.home(self.slider_arm)
        away = self._cable_arm_motion(q_back, home, q_placed, pose, resting, slider_in_tcp, derive_seed(seed, 31))
        states += self._free_states(self.slider_arm, away, q_placed, pose, index, slider_in_tcp, resting)
        states += self._tool_arm_regrasp(key, home, slider_in_tcp, resting, derive_seed(seed, 32))
        retaken, q_hold, g, held_in_tcp = self.retake(resting, q_taken, pose, index, home, seed, ahead)
        return states + retaken, q_hold, g, held_in_tcp

    def let_go_of_the_slider(self, q_slider, slider_in_tcp, q_tool, pose, index, seed):
        """The cable hand opens and backs off the slider, which stays where
        it was held, the tool arm at q_tool: (states, joints backed off, the
        slider's resting pose). Back along the approach first; where the arm
        cannot go that way, turned sideways (RETREAT_ANGLES, the open jaws
        slide off in that plane)."""
        robot, task = self.cell.robot, self.task
        resting = robot.fk(self.slider_arm, q_slider) @ slider_in_tcp
        tcp = robot.fk(self.slider_arm, q_slider)
        failures = []
        for n, sideways in enumerate(RETREAT_ANGLES):
            q_back = robot.ik(self.slider_arm, retreat(tcp, task.planner["approach_distance"], sideways),
                              seed=q_slider)
            self.clock.count("ik_calls")
            if q_back is None:
                continue
            try:
                off = self._cable_arm_motion(q_slider, q_back, q_tool, pose, resting, slider_in_tcp,
                                             derive_seed(seed, 30 + 100 * n))
                states = self._free_states(self.slider_arm, off, q_tool, pose, index, slider_in_tcp, resting)
            except PlanningError as exc:
                failures.append(str(exc))
                continue
            return states, q_back, resting
        raise PlanningError("no way to back off from the slider" + (f" ({failures[0]})" if failures else
                                                                     ": no IK solution"))

    def retake(self, resting, q_tool, pose, index, q_from, seed, ahead=None):
        """The cable arm from q_from takes the slider resting on the cable
        (its pre-grasp, then the grasp), the tool arm still at q_tool and the
        tool resting at `pose`: (states, joints holding it, slider grasp, the
        slider in the TCP). `ahead`: as slider_holds.retake_grasps."""
        robot, task = self.cell.robot, self.task
        failures = []
        for g, q_hold in retake_grasps(self, resting, q_tool, pose, ahead):
            tcp = robot.fk(self.slider_arm, q_hold)
            q_pre = robot.ik(self.slider_arm, retreat(tcp, task.planner["approach_distance"], 0.0), seed=q_hold)
            self.clock.count("ik_calls")
            if q_pre is None:
                continue
            held_in_tcp = np.linalg.inv(tcp) @ resting
            try:
                to = self._cable_arm_motion(q_from, q_pre, q_tool, pose, resting, held_in_tcp, derive_seed(seed, 33))
                into = self._cable_arm_motion(q_pre, q_hold, q_tool, pose, resting, held_in_tcp,
                                              derive_seed(seed, 34))
                retake = self._free_states(self.slider_arm, to, q_tool, pose, index, held_in_tcp, resting)
                retake += self._free_states(self.slider_arm, into, q_tool, pose, index, held_in_tcp, resting)
            except PlanningError as exc:
                failures.append(f"slider grasp {g}: {exc}")
                continue
            # The hand closes on the slider: the next stretch starts holding it there.
            return retake, q_hold, g, held_in_tcp
        raise PlanningError("the cable arm cannot take the resting slider again"
                            + (f" ({'; '.join(failures[:2])})" if failures else ": no grasp of it is clear"))

    def _with_slider_grasp(self, parts: _Stretches, g: int, k0: tuple, q_grasp0, seed) -> list[PlanState]:
        cell, task, robot, clock, scene = self.cell, self.task, self.cell.robot, self.clock, self.cell.scene
        self._roles(self.search.arm)
        database = grasp_database(cell.slider, robot, self.slider_arm)
        to_pre, in_, q_rest, _ = slider_pick(cell, task, self.slider_arm, database.tcp_in_object[g], self.rest,
                                             clock, derive_seed(seed, 1))
        slider_in_tcp = np.linalg.inv(robot.fk(self.slider_arm, q_rest)) @ self.rest
        q_s, synced, intervals, holds, roles = q_rest, [], [], [], []
        first_hold = slider_in_tcp
        for i, (held, use) in enumerate(zip(parts.held, parts.uses)):
            holds.append(slider_in_tcp)
            roles.append((self.arm, self.slider_arm))
            path = self._stretch_motion(i, parts, held, use, g, slider_in_tcp, q_s, seed)
            synced.append(path)
            q_s = path.q[self.slider_arm][-1]
            if i < len(parts.regrasps):
                try:
                    states, q_s, g, slider_in_tcp = self._interval(parts.regrasps[i], q_s, g, slider_in_tcp,
                                                                   derive_seed(seed, 20 + i),
                                                                   (parts.held[i + 1], parts.uses[i + 1]))
                except PlanningError as exc:
                    exc.step = parts.regrasps[i]
                    raise
                for state in states:
                    if state.holding_arm is not None and state.grasp is None:
                        state.grasp = i   # held still by this stretch's grasp before it is let go
                intervals.append(states)
                clock.count("slider_retakes", int(not np.allclose(slider_in_tcp, holds[-1])))
        tool_arm, slider_arm = roles[0]
        scene.attach(SLIDER_OBJECT, slider_arm, first_hold, self._touch(slider_arm))
        try:
            pick = plan_pick(cell, task, tool_arm, k0[1], q_grasp0, q_rest, derive_seed(seed, 2), clock)
        finally:
            scene.detach(SLIDER_OBJECT, arms_at(robot, slider_arm, q_rest, robot.home(tool_arm)))
            scene.move_object(SLIDER_OBJECT, self.rest)
        release = plan_release(cell, task, self.arm, self.slider_arm, parts.uses[-1], synced[-1], slider_in_tcp,
                               clock)
        return self._assemble(parts, synced, intervals, [to_pre, in_], q_rest, pick, release, holds, roles)

    def _stretch_motion(self, i, parts, held, use, g, slider_in_tcp, q_s, seed):
        """Stretch i's slider motion (its held states, tool grasp `use`)
        with slider grasp g, from the cable arm at q_s: the candidates, the
        slack beyond S hanging clear of the tool arm, connected."""
        cell, task, clock, scene = self.cell, self.task, self.clock, self.cell.scene
        clock.require(f"the slider candidates of stretch {i}")
        with clock.stage("cmms_candidates"):
            candidates = slider_candidates(cell, held, use, self.slider_arm, slider_grasp=g, seed=q_s,
                                           slider_in_tcp=slider_in_tcp, **hanging_clear_of(cell, self.arm),
                                           **self.options)
            if i < len(parts.regrasps):
                candidates = clear_of_the_foot_at_the_put_down(self, candidates, held, use, g, slider_in_tcp, q_s)
        scene.move_object(SLIDER_OBJECT, self.rest)
        clock.count("ik_calls", candidates.ik_calls)
        clock.count("collision_checks", candidates.collision_checks)
        with clock.stage("cmms_connect"):
            try:
                path = connect(cell, task, held, use, candidates, self.slider_arm, slider_in_tcp, q_s, clock,
                               seed=derive_seed(seed, 10 + i), threshold=self.threshold)
            except UnbridgedStretch as exc:
                exc.held_state = held[exc.first]   # for attempt() to blame the motion it is on
                raise
            except PlanningError as exc:
                if len(parts.held) == 1:
                    raise
                raise PlanningError(f"stretch {i + 1} of {len(parts.held)} (the {self.arm} hand holding the "
                                    f"tool): {exc}") from None
        return path

    def _assemble(self, parts, synced, intervals, approach, q_rest, pick, release, holds, roles):
        def motion(i):
            return CmmsMotion(*roles[i], parts.uses[i], self.rest, holds[i], approach, q_rest, pick, synced[i],
                              release)

        states = pick_states(self.cell, self.task, motion(0))
        for i in range(len(synced)):
            part = synced_states(self.cell, motion(i))
            for s in part:
                s.grasp = i
            states += part + (intervals[i] if i < len(intervals) else [])
        last = motion(len(synced) - 1)
        ending = release_states(self.cell, last, states[-1].tool_pose)
        for s in ending:
            s.grasp = len(synced) - 1
        return states + ending

    def attempt(self, nodes, keys, seed) -> tuple[list[PlanState], list]:
        """An O+C plan along one searched sequence; PlanningError (with the
        failing step as `step` where one is to blame) if none."""
        cell, clock = self.cell, self.clock
        self._roles(self.search.arm)
        doomed = first_unholdable(self, nodes)
        if doomed is not None:
            kind, j, p, k = doomed
            where = f"goal {self.task.goals[j - 1][0]}" if kind == "hold" else f"placement {p}"
            error = PlanningError(f"the {other_arm(cell.robot, k[0])} arm cannot hold the slider at {where} "
                                  f"with the tool in the {k[0]} hand's grasp {k[1]}")
            error.step = ("node", doomed)
            raise error
        # The slider rests on the cable only until the cable arm takes it,
        # before the tool arm picks the tool (a pick planned again below
        # with the slider held there): the tool arm's own motions after
        # that meet the slider in the cable hand, which the CMMS keeps clear.
        cell.scene.move_object(SLIDER_OBJECT, PARKED)
        try:
            segments = self.search.motions(nodes, keys, derive_seed(seed, 0))
        finally:
            cell.scene.move_object(SLIDER_OBJECT, self.rest)
        states, uses = segments_to_states(cell, segments, self.task.initial_tool_pose)
        parts = _Stretches(states, uses, keys)
        with clock.stage("slider_grasp_ranking"):
            ranked = rank_slider_grasps(cell, parts.held[0], parts.uses[0], self.slider_arm, clock=clock, grasps=RANKED,
                                        wanted=SLIDER_GRASPS_TRIED, **self.options)
        cell.scene.move_object(SLIDER_OBJECT, self.rest)
        failures, blamed_steps = [], []
        k0, q0 = nodes[0][3], self.search.graph.q_of(nodes[0])
        for kept, g in ranked[:SLIDER_GRASPS_TRIED]:
            if kept == 0:
                break
            try:
                return self._with_slider_grasp(parts, g, k0, q0, derive_seed(seed, 100 + g)), uses
            except PlanningError as exc:
                failures.append(f"slider grasp {g}: {exc}")
                cell.scene.move_object(SLIDER_OBJECT, self.rest)
                if isinstance(exc, UnbridgedStretch):
                    exc.step = self.search.step_of_state(segments, next(i for i, s in enumerate(states)
                                                                        if s is exc.held_state))
                blamed = getattr(exc, "step", None)
                # A motion of the tool (a stretch no slider motion crosses,
                # a regrasp the cable arm cannot make room for) that defeats
                # two slider grasps is the sequence's: the next goes another way.
                if blamed is not None and blamed in blamed_steps:
                    break
                if blamed is not None:
                    blamed_steps.append(blamed)
        error = PlanningError("; ".join(failures) or "no slider grasp ranked holds the slider at the end of the "
                              "first stretch and along it")
        if blamed_steps:
            error.step = max(blamed_steps, key=blamed_steps.count)
        raise error


def plan_cmms_regrasp(cell: WorkCell, task, clock: StageClock | None = None) -> Plan:
    clock = clock or StageClock()
    robot, scene = cell.robot, cell.scene
    if cell.cable_mode != "fixed":
        return Plan(PLANNER, False, "regrasps through table placements need a fixed cable end (cable.mode: fixed)",
                    [], [], clock.seconds, clock.counts)
    if SLIDER_OBJECT not in scene.objects:
        scene.add_object(SLIDER_OBJECT, cell.slider.shapes, slider_rest_pose(cell, task), offsets=cell.slider.offsets)
    blocked = rest_cable_blocked(cell, task)
    if blocked:
        return Plan(PLANNER, False, f"the cable through the resting slider already touches {', '.join(blocked)} "
                    "at the start", [], [], clock.seconds, clock.counts)
    def ban(exc, found):
        # A motion the OMMS could not plan bans its step, and so does a
        # stretch no slider motion crosses or a regrasp the cable arm cannot
        # make room for (attempt); any other CMMS failure bans the
        # sequence's first regrasp (or its pick when it has none).
        keys = found[1]
        return getattr(exc, "step", None) or next((k for k in keys if k[0] == "regrasp"), keys[0])

    # The holding hand's own cheapest sequence first (most tasks plan on
    # it); where that does not plan, both hands' grasps: the same sequences
    # less what failed (the bans carry over), and those that pass the tool
    # between the hands at a placement (hand_pass.py). The other hand's
    # sequences can do what the first cannot (a goal the cable arm can only
    # hold the slider at with the hands swapped) where a search of the
    # first hand's alone spends the budget on its failures.
    failures, banned = [], set()
    for both_arms, attempts in ((False, 1), (True, MAX_REPLANS)):
        with clock.stage("regrasp_graph"):
            search = RegraspSearch(cell, task, clock, holding_arm(robot, task), clear_of_tail=CLEAR_OF_TAIL,
                                   slider_rest=slider_rest_pose(cell, task), both_arms=both_arms)
            prune_for_the_cable(cell, task, search, clock)
        scene.move_object(SLIDER_OBJECT, slider_rest_pose(cell, task))
        planner = RegraspCmms(cell, task, clock, search)
        planned, tried = first_feasible(
            clock, search.graph.search,
            lambda found, k: (found[1], planner.attempt(*found, derive_seed(task.seed, 700 + k + 50 * both_arms))),
            ban, banned, attempts)
        failures += tried
        if planned is not None or clock.remaining() <= 0:
            break
    if planned is None:
        reason = (f"no O+C plan with regrasps (A_cc within {task.planner['threshold_deg']} deg, the cable clear): "
                  + (" | ".join(failures[:4]) or "no sequence of grasps and table placements reaches every goal"))
        return Plan(PLANNER, False, clock.explain(reason), [], [], clock.seconds, clock.counts)
    keys, (states, uses) = planned
    carried = cell.slack_model in CARRIED_MODELS
    if carried:
        carry_states(cell, task, states)
    measure_acc(cell, states, uses, clock)
    record_collisions(cell, states, uses, task.initial_tool_pose, clock)
    scene.move_object(SLIDER_OBJECT, slider_rest_pose(cell, task))
    lies_on = cable_obstacle_contacts(cell, states) if carried else ""
    if carried and not lies_on:
        # Carried through the plan, the cable (and a slider let go on it)
        # may wind round the tool where the planned one did not.
        threshold = np.radians(task.planner["threshold_deg"])
        over = next((i for i, s in enumerate(states) if s.acc > threshold + 1e-9), None)
        if over is not None:
            lies_on = (f"A_cc passes {task.planner['threshold_deg']:.0f} deg at state {over} "
                       f"(phase {states[over].phase})")
    if lies_on:
        return Plan(PLANNER, False, clock.explain(f"no O+C plan with regrasps: carried through the plan "
                                                  f"({cell.slack_model}), {lies_on}"),
                    [], [], clock.seconds, clock.counts)
    clock.count("regrasps", sum(1 for key in keys if key[0] == "regrasp"))
    return checked(cell, task, Plan(PLANNER, True, None, states, uses, clock.seconds, clock.counts,
                                    placements=search.placements_used()))


def plan_cmms_or_regrasp(cell: WorkCell, task, clock: StageClock | None = None) -> Plan:
    """Planner "omms+cmms": one common tool grasp, or regrasps (with_regrasp_fallback)."""
    return with_regrasp_fallback(cell, task, clock, plan_cmms, plan_cmms_regrasp)
