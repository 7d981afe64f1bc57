"""Replay of a result file in PyBullet with a simulated cable (SPEC §10).

The arms follow the synchronised states under joint position control, one
state every `state_duration` seconds, targets interpolated linearly in
between, or on the clock of a timed trajectory (`tetherplan export`). A held tool or slider moves rigidly with the simulated gripper:
driven at every step to where the grasp, taken when the hand closed, puts
it (a rigid constraint to the hand left PyBullet's iterative solver, with a
0.6 kg tool on one side and 2 g cable segments on the other, far from
converged). A tool no hand holds stays where it was put; a slider no hand
holds is clamped to the cable, a weight on the segment where it sits
(before a hand first takes it, it waits threaded in its holder). The cable
(cable.py) starts at T on the tool; with a balancer (balancer.py) it is
held at B by a pin capped at the balancer's tension, so it pays out and
winds in as T moves; without one its end is fixed at F. The cable slides
through the slider's bore (guide.py)."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ..cable.laid import CableTooShort, lying_height, resting_cable
from ..cable.rope import slack_model
from ..verify.bullet_world import DEFAULT_MASS, PARKED, TABLE_TOP, bullet_world, quat
from ..verify.placement_check import tool_points
from .balancer import Balancer
from .cable import SimCable
from .driver import Driver
from .placed import PLACED_DRIFT, PlacedTool
from .guide import Guide
from .measure import bending, deviation, length, point_to_polyline
from .timed import TrajectoryClock

# Collision groups: the cable touches robot, tool, obstacles and the bore's
# ring; nothing else collides (the checker has already judged the rigid bodies), so the
# arms follow their targets undisturbed.
CABLE, ROBOT, TOOL, OBSTACLE, SLIDER, GUIDE = 1, 2, 4, 8, 16, 32
MASKS = {CABLE: ROBOT | TOOL | OBSTACLE | GUIDE, ROBOT: CABLE, TOOL: CABLE, OBSTACLE: CABLE | TOOL, SLIDER: 0,
         GUIDE: CABLE}
RESTING_TOOL_MASK = CABLE | OBSTACLE   # a tool put down on the table stands on it
BORE_ESCAPE = 0.03         # m: a cable this far from the bore's centre has left it
STRAIN_RELIEF_MASS = 0.03  # kg, the cable's first segment at T (the tool weighs 0.6 kg, a segment 2 g)
BALANCER_RESERVE = 0.15    # m of cable simulated in the balancer beyond the plan's longest reach

CABLE_COLOUR = (0.1, 0.1, 0.1, 1.0)
JOINT_FORCE = 500.0        # N m: position control of every robot joint
POSITION_GAIN = 0.3
TOUCH_DISTANCE = 1e-3      # m: a contact point this close counts as touching
EXEMPT_AT_TAIL = 0.04      # m of cable from T that may touch the tool it leaves
JUMP_FACTOR = 1.5          # a joint step this many resolutions long is a fault, not a motion


@dataclass
class SimSettings:
    state_duration: float = 0.05    # s per state: 0.02 rad steps at 0.4 rad/s
    time_step: float = 1.0 / 480.0  # s: at 1/240 a cable bent 130 degrees at the slider blew up
    settle: float = 1.0             # s at the first state before the motion starts
    tension: float = 10.0           # N, the balancer's constant pull
    link_length: float = 0.02       # m
    bending_probe: float = 0.05     # m along the cable from T to measure its direction
    max_link_speed: float = 5.0     # m/s: beyond this the simulation has become unstable (a falling cable reaches 3)
    max_tracking_error: float = 0.05  # rad between an arm's target and its simulated joints
    solver_iterations: int = 50     # PyBullet's default

    def validate(self):
        for key, value in asdict(self).items():
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"simulation setting {key} = {value!r}: expected a positive number")
        if self.time_step > self.state_duration:
            raise ValueError(f"simulation: time_step {self.time_step} exceeds state_duration {self.state_duration}")


def _pose(p, client, body) -> np.ndarray:
    pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
    frame = np.eye(4)
    frame[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    frame[:3, 3] = pos
    return frame


class SimFault(Exception):
    """Something that stops the replay: the result cannot be simulated
    further, or the simulation no longer represents it."""


def _jump_fault(result, i):
    states, resolution = result["states"], float(result["robot"]["resolution"])
    for arm in ("right", "left"):
        key = f"q_{arm}"
        step = np.abs(np.asarray(states[i][key], float) - np.asarray(states[i - 1][key], float))
        if not np.all(np.isfinite(step)):
            return f"state {i}: {key} is not finite"
        if step.max() > JUMP_FACTOR * resolution + 1e-9:
            return (f"states {i - 1}-{i}: the {arm} arm jumps {step.max():.4f} rad, more than "
                    f"{JUMP_FACTOR} x the resolution {resolution}; not simulated through")
    return None


class Replay:
    def __init__(self, result: dict, settings: SimSettings | None = None, visuals: bool = False, gui: bool = False,
                 trajectory: dict | None = None):
        self.result, self.settings = result, settings or SimSettings()
        self.settings.validate()
        if not result["summary"]["success"] or not result["states"]:
            raise ValueError("the result is a planning failure: there is nothing to replay")
        world = bullet_world(result, self_collision=False, visuals=visuals or gui, movable=("tool",), gui=gui)
        (self.p, self.client, self.robot, self.tool, self.slider, self.joints, self.names,
         self.bodies) = world
        p, c = self.p, self.client
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(self.settings.time_step, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=int(self.settings.solver_iterations), physicsClientId=c)
        self.balancer = result["cable"]["mode"] == "balancer"
        self.anchor = np.asarray(result["cable"]["anchor"], float)
        self.tail = np.asarray(result["tool"]["tail"], float)
        self.tail_normal = np.asarray(result["tool"]["tail_normal"], float)
        self.tcp = {arm: self._link_index(name) for arm, name in result["robot"]["tcp_links"].items()}
        self.driven = [self.joints[n] for n in result["robot"]["joint_values"]]
        self.plan_targets = self._plan_targets()
        self.clock = TrajectoryClock(result, trajectory, self.plan_targets) if trajectory is not None else None
        self.uses_slider = self.slider is not None and any(s.get("slider_arm") for s in result["states"])
        self._last_points = None
        self._set_groups()
        self._set_robot(0)
        self.tool_driver = Driver(p, c, self.tool, np.asarray(result["states"][0]["tool_pose"], float))
        self.placed = PlacedTool(p, c, self.tool, self.tool_driver, (TOOL, MASKS[TOOL], RESTING_TOOL_MASK),
                                 tool_points(result["tool"]))
        self.holding, self.tool_in_hand = None, None
        self._build_cable(visuals)
        self.slider_arm, self.clamp, self.slider_in_hand = None, None, None
        self.slider_mass = float(result["slider"].get("mass", DEFAULT_MASS["slider"])) if result.get("slider") else 0.0
        if self.uses_slider:
            self._rest_slider()
        self.sim_time = 0.0

    # -- set-up ----------------------------------------------------------
    def _link_index(self, link_name):
        for index, name in self.names.items():
            if name == link_name:
                return index
        raise ValueError(f"robot: link {link_name!r} is not in the URDF {self.result['robot']['urdf_path']}")

    def _set_groups(self):
        p, c = self.p, self.client
        for link in range(-1, p.getNumJoints(self.robot, physicsClientId=c)):
            p.setCollisionFilterGroupMask(self.robot, link, ROBOT, MASKS[ROBOT], physicsClientId=c)
        for body, name in self.bodies.items():
            group = {"robot": None, "tool": TOOL, "slider": SLIDER}.get(name, OBSTACLE)
            if group is not None:
                p.setCollisionFilterGroupMask(body, -1, group, MASKS[group], physicsClientId=c)

    def _plan_targets(self) -> np.ndarray:
        """(states, driven joints): every driven joint's value in every state
        (the arms' from the states, the others at their fixed values)."""
        robot = self.result["robot"]
        column = {name: k for k, name in enumerate(robot["joint_values"])}
        targets = np.tile(np.array(list(robot["joint_values"].values()), float), (len(self.result["states"]), 1))
        for arm, names in robot["joint_names"].items():
            targets[:, [column[n] for n in names]] = [s[f"q_{arm}"] for s in self.result["states"]]
        return targets

    def _targets(self, i, fraction=1.0):
        """Joint targets for every driven joint, `fraction` of the way from state i-1 to i."""
        if i == 0 or fraction >= 1.0:
            return self.plan_targets[i].tolist()
        return ((1 - fraction) * self.plan_targets[i - 1] + fraction * self.plan_targets[i]).tolist()

    def _set_robot(self, i):
        for j, value in zip(self.driven, self._targets(i)):
            self.p.resetJointState(self.robot, j, value, physicsClientId=self.client)

    def _build_cable(self, visuals):
        p, c = self.p, self.client
        planned = self._starting_cable()
        total = float(self.result["cable"]["length"])
        if self.balancer:
            reach = max(length(s["cable"]) for s in self.result["states"])
            if reach > total:
                raise SimFault(f"the plan needs {reach:.3f} m of cable out of the balancer, more than the "
                               f"cable's {total} m")
            # Only the reserve the plan can use is simulated.
            simulated = min(total, reach + BALANCER_RESERVE)
            stored = simulated - length(planned)
            # Beyond the outlet the balancer's cable runs straight up into it.
            layout = np.vstack([planned, self.anchor + [0.0, 0.0, stored]])
        else:
            simulated = length(planned)
            layout = planned
        self.simulated_length = simulated
        self.link_length = self.settings.link_length
        self.cable = SimCable(p, c, layout, radius=float(self.result["cable"]["radius"]),
                              link_length=self.link_length, colour=CABLE_COLOUR if visuals else None,
                              first_mass=STRAIN_RELIEF_MASS)
        self.cable.set_collision_group(CABLE, MASKS[CABLE])
        self.cable_bodies = set(self.cable.pieces)
        self.cable.ignore_contacts_with(self.tool, [k for k, half in enumerate(self.cable.half)
                                                    if 2 * half * k < EXEMPT_AT_TAIL])
        self.cable.pin_start(self.tool, self.tail)
        radius = float(self.result["cable"]["radius"])
        self.outlet = None
        if self.balancer:
            self.outlet = Balancer(self.cable, self.anchor, self.settings.tension, self.settings.time_step,
                                   out=length(planned), outside_group=(CABLE, MASKS[CABLE]))
        else:
            self.cable.pin_end_to_world(self.anchor)
        self.bore = self._guide(np.eye(4), radius) if self.uses_slider else None
        self.guides = {self.bore.body} if self.bore is not None else set()

    def _starting_cable(self) -> np.ndarray:
        """The cable laid out at the start: with a balancer, the plan's first
        polyline. With a fixed end, the whole cable from T through the
        resting slider to F (`cable.laid.resting_cable`, the layout the
        planner's laid model starts from; a plan without the slider records
        the fixed-end cable as the straight T -> F)."""
        planned = np.asarray(self.result["states"][0]["cable"], float)
        if self.balancer:
            return planned
        pose = self._first_slider_pose() if self.uses_slider else None
        floor = lying_height(TABLE_TOP, self.result["cable"]["radius"])
        try:
            return resting_cable(planned, pose, float(self.result["cable"]["length"]), self.anchor, floor,
                                 over_lip_towards_anchor=slack_model(self.result) == "rope")
        except CableTooShort as exc:
            raise SimFault(f"state 0: {exc}") from None

    def _guide(self, pose, radius):
        guide = Guide(self.p, self.client, pose, radius)
        self.p.setCollisionFilterGroupMask(guide.body, -1, GUIDE, MASKS[GUIDE], physicsClientId=self.client)
        return guide

    def _first_slider_pose(self):
        for s in self.result["states"]:
            if s.get("slider_pose") is not None:
                return np.asarray(s["slider_pose"], float)
        raise ValueError("the result holds the slider but never gives its pose")

    def _rest_slider(self):
        """Until a hand first takes it, the slider waits in its holder where
        the plan first has it, the cable threaded through it."""
        pose = self._first_slider_pose()
        self.p.resetBasePositionAndOrientation(self.slider, pose[:3, 3].tolist(), quat(pose[:3, :3]),
                                               physicsClientId=self.client)
        self.bore.jump(pose)

    def _clamp_slider(self):
        """A slider let go is clamped on the cable where it is: a weight on
        the segment there, the body carried along with it. (A clamped body
        with its own inertia made the light cable oscillate until it blew
        up.)"""
        p, c = self.p, self.client
        k = self.cable.segment_at(_pose(p, c, self.slider)[:3, 3])
        self.clamp = (k, np.linalg.inv(self.cable.segment_frame(k)) @ _pose(p, c, self.slider))

    # -- holding and letting go ------------------------------------------
    def _hand_touches_cable(self, arm, touches: bool):
        """The hand holding the slider guides the cable through it: the
        cable may rub on its fingers without a contact to report."""
        for name in self.result["robot"]["touch_links"].get(arm, []):
            link = self._link_index(name)
            for k in range(self.cable.count):
                body, segment_link = self.cable.body_link(k)
                self.p.setCollisionFilterPair(body, self.robot, segment_link, link, int(touches),
                                              physicsClientId=self.client)

    def _update_holds_before(self, s):
        """Let go before the motion into a state that no longer holds."""
        if self.holding is not None and s["holding_arm"] is None:
            self.holding, self.tool_in_hand = None, None
        if s["holding_arm"] is None and s.get("placement") is not None and self.placed.placement is None:
            self.placed.put_down(self.result["placements"][s["placement"]]["pose"])
        if self.slider_arm is not None and not s.get("slider_arm"):
            self._hand_touches_cable(self.slider_arm, True)
            self.bore.park(PARKED)
            self.slider_arm, self.slider_in_hand = None, None
            self._clamp_slider()

    def _update_holds_after(self, s):
        """Take hold once the hand has arrived at the state that holds."""
        arm = s["holding_arm"]
        if arm is not None and arm != self.holding:
            self.placed.taken()
            self.tool_in_hand = np.linalg.inv(self._tcp_frame(arm)) @ _pose(self.p, self.client, self.tool)
            self.holding = arm
        arm = s.get("slider_arm") if self.uses_slider else None
        if arm and arm != self.slider_arm:
            if self.slider_arm is not None:
                # Taken out of the other hand: that hand no longer guides the cable.
                self._hand_touches_cable(self.slider_arm, True)
            self.clamp = None
            self.slider_in_hand = np.linalg.inv(self._tcp_frame(arm)) @ _pose(self.p, self.client, self.slider)
            self.bore.jump(_pose(self.p, self.client, self.slider))
            self.slider_arm = arm
            self._hand_touches_cable(arm, False)

    def _tcp_frame(self, arm) -> np.ndarray:
        state = self.p.getLinkState(self.robot, self.tcp[arm], computeForwardKinematics=True,
                                    physicsClientId=self.client)
        frame = np.eye(4)
        frame[:3, :3] = np.asarray(self.p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        frame[:3, 3] = state[4]
        return frame

    def _carry(self):
        """Held objects go where the simulated hands have taken them."""
        p, c = self.p, self.client
        if self.holding is not None:
            self.tool_driver.drive(self._tcp_frame(self.holding) @ self.tool_in_hand)
        if self.slider_arm is not None:
            pose = self._tcp_frame(self.slider_arm) @ self.slider_in_hand
            p.resetBasePositionAndOrientation(self.slider, pose[:3, 3].tolist(), quat(pose[:3, :3]),
                                              physicsClientId=c)
            self.bore.place(pose)
        elif self.clamp is not None:
            k, offset = self.clamp
            frame = self.cable.segment_frame(k)
            pose = frame @ offset
            p.resetBasePositionAndOrientation(self.slider, pose[:3, 3].tolist(), quat(pose[:3, :3]),
                                              physicsClientId=c)
            body, link = self.cable.body_link(k)
            p.applyExternalForce(body, link, [0.0, 0.0, -9.81 * self.slider_mass], frame[:3, 3].tolist(),
                                 p.WORLD_FRAME, physicsClientId=c)

    # -- stepping ----------------------------------------------------------
    def _step(self, targets, velocities, contacts):
        p, c = self.p, self.client
        p.setJointMotorControlArray(self.robot, self.driven, p.POSITION_CONTROL, targetPositions=targets,
                                    targetVelocities=velocities, forces=[JOINT_FORCE] * len(self.driven),
                                    positionGains=[POSITION_GAIN] * len(self.driven), physicsClientId=c)
        self._carry()
        if self.outlet is not None:
            self.outlet.before_step()
        p.stepSimulation(physicsClientId=c)
        self.sim_time += self.settings.time_step
        if self.outlet is not None:
            self.outlet.after_step()
        for point in p.getContactPoints(physicsClientId=c):
            a, b = point[1], point[2]
            if point[8] > TOUCH_DISTANCE or (a in self.cable_bodies) == (b in self.cable_bodies) \
                    or a in self.guides or b in self.guides:
                continue
            other, link = (b, point[4]) if a in self.cable_bodies else (a, point[3])
            contacts.add(self.names[link] if other == self.robot else self.bodies.get(other, str(other)))

    def state_seconds(self, i) -> float:
        """How long the motion from state i-1 to state i takes."""
        return self.clock.seconds(i) if self.clock is not None else self.settings.state_duration

    def _move(self, i, contacts):
        if self.clock is not None:
            start, seconds = self.clock.state_times[i - 1], self.clock.seconds(i)
            steps = int(round(seconds / self.settings.time_step))
            if steps:
                targets, velocities = self.clock.at(start + seconds * np.arange(1, steps + 1) / steps)
                for q, v in zip(targets, velocities):
                    self._step(q.tolist(), v.tolist(), contacts)
            return
        steps = max(1, int(round(self.settings.state_duration / self.settings.time_step)))
        velocities = ((self.plan_targets[i] - self.plan_targets[i - 1]) / self.settings.state_duration).tolist()
        for k in range(1, steps + 1):
            self._step(self._targets(i, k / steps), velocities, contacts)

    def settle(self):
        contacts = set()
        targets = self._targets(0)
        for _ in range(int(round(self.settings.settle / self.settings.time_step))):
            self._step(targets, [0.0] * len(self.driven), contacts)


    # -- measuring ---------------------------------------------------------
    def active_cable(self) -> np.ndarray:
        """The simulated cable from T to its anchor: with a balancer, up to
        the outlet (what lies beyond is inside the balancer)."""
        points = self.cable.points()
        if self.outlet is None:
            return points
        return self.outlet.active(points)

    def _speed(self, active, seconds) -> float:
        """The fastest point of the cable out of the balancer over the last
        state, `seconds` long (m/s); what is inside it floats, and does not count."""
        now = active[:-1] if self.outlet is not None else active
        before = now if self._last_points is None else self._last_points
        self._last_points = now
        common = min(len(before), len(now))
        return SimCable.speed(before[:common], now[:common], max(seconds, self.settings.time_step))

    def joint_error(self, i) -> float:
        states = self.p.getJointStates(self.robot, self.driven, physicsClientId=self.client)
        return float(np.abs(np.array([st[0] for st in states]) - np.array(self._targets(i))).max())

    def measure(self, i, contacts) -> dict:
        s = self.result["states"][i]
        tool = _pose(self.p, self.client, self.tool)
        tail = tool[:3, :3] @ self.tail + tool[:3, 3]
        active = self.active_cable()
        planned = np.asarray(s["cable"], float)
        on_table = sum(1 for name in contacts if name == "table")
        named = sorted(contacts - ({"table"} if not self.balancer else set()))
        row = {
            "index": i,
            "contacts": named,
            "sim_bending": bending(tail, tool[:3, :3] @ self.tail_normal, active, self.settings.bending_probe),
            "planned_bending": float(s["bending"]),
            "deviation_m": deviation(active, planned),
            "tail_gap_m": float(np.linalg.norm(active[0] - tail)),
            "cable_out_m": length(active),
            "slider": ("held" if self.slider_arm else "clamped" if self.clamp is not None else
                       "resting" if self.uses_slider else None),
            "max_link_speed": self._speed(active, self.state_seconds(i) if i else self.settings.state_duration),
            "tracking_error_rad": self.joint_error(i),
        }
        if self.result.get("placements"):
            row["placed_drift_m"] = self.placed.drift(tool)
        if self.balancer:
            row["balancer_pull_n"] = self.outlet.pull
            row["outlet_gap_m"] = self.outlet.gap()
        else:
            row["touches_table"] = bool(on_table)
        if self.slider_arm is not None or (self.uses_slider and self.clamp is None):
            row["bore_gap_m"] = float(point_to_polyline(self.bore.centre[None], active)[0])
            row["bore_angle"] = self._bore_angle(active)
        return {k: (round(v, 9) if isinstance(v, float) else v) for k, v in row.items()}

    def _bore_angle(self, active) -> float:
        """Angle between the slider's bore and the simulated cable passing
        through it (the cable's direction at its point nearest the bore)."""
        mid = (active[:-1] + active[1:]) / 2
        k = int(np.argmin(np.linalg.norm(mid - self.bore.centre, axis=1)))
        direction = active[k + 1] - active[k]
        axis = self.bore.pose[:3, 2]
        cosine = abs(direction @ axis) / max(np.linalg.norm(direction), 1e-12)
        return float(np.arccos(np.clip(cosine, 0.0, 1.0)))

    def check(self, row):
        i = row["index"]
        if not np.isfinite(row["max_link_speed"]) or row["max_link_speed"] > self.settings.max_link_speed:
            raise SimFault(f"state {i}: a cable link moves at {row['max_link_speed']:.2f} m/s (bound "
                           f"{self.settings.max_link_speed}): the simulation has become unstable")
        if row["tracking_error_rad"] > self.settings.max_tracking_error:
            raise SimFault(f"state {i}: the simulated arms are {row['tracking_error_rad']:.3f} rad from their "
                           f"targets (bound {self.settings.max_tracking_error})")
        if self.outlet is not None and self.outlet.ran_out:
            raise SimFault(f"state {i}: the balancer has paid out all of the {self.result['cable']['length']} m cable")
        if (row.get("placed_drift_m") or 0.0) > PLACED_DRIFT:
            raise SimFault(f"state {i}: the tool put down on the table is {row['placed_drift_m']:.4f} m from its "
                           f"placement (bound {PLACED_DRIFT})")
        if row.get("bore_gap_m", 0.0) > BORE_ESCAPE:
            raise SimFault(f"state {i}: the cable has left the slider's bore ({row['bore_gap_m']:.3f} m away)")

    # -- the whole replay ---------------------------------------------------
    def run(self, progress=None, on_state=None) -> dict:
        """Replay every state; returns the report (SPEC §10). `on_state(i)`
        is called after each simulated state (e.g. to render a frame)."""
        started = time.perf_counter()
        states = self.result["states"]
        rows, fault = [], None
        try:
            self.settle()
            for i in range(len(states)):
                contacts = set()
                if i > 0:
                    fault = _jump_fault(self.result, i)
                    if fault:
                        break
                    self._update_holds_before(states[i])
                    self._move(i, contacts)
                self._update_holds_after(states[i])
                row = self.measure(i, contacts)
                rows.append(row)
                self.check(row)
                if on_state is not None:
                    on_state(i)
                if progress is not None:
                    progress(i + 1, len(states))
        except SimFault as exc:
            fault = str(exc)
        wall = time.perf_counter() - started
        return self._report(rows, fault, wall)

    def _report(self, rows, fault, wall) -> dict:
        contacts = {}
        for row in rows:
            for name in row["contacts"]:
                contacts[name] = contacts.get(name, 0) + 1
        worst = max(rows, key=lambda r: r["deviation_m"]) if rows else None
        held = [r for r in rows if r["slider"] == "held"]
        totals = {
            "states": len(self.result["states"]),
            "states_simulated": len(rows),
            "simulated_seconds": round(self.sim_time, 6),
            "states_with_contacts": sum(1 for r in rows if r["contacts"]),
            "contacts": dict(sorted(contacts.items())),
            "max_sim_bending": max((r["sim_bending"] for r in rows), default=None),
            "max_planned_bending": max((r["planned_bending"] for r in rows), default=None),
            "max_tail_gap_m": max((r["tail_gap_m"] for r in rows), default=None),
            "max_bore_gap_m": max((r["bore_gap_m"] for r in held), default=None),
            "max_bore_angle": max((r["bore_angle"] for r in held), default=None),
            "max_deviation_while_held_m": max((r["deviation_m"] for r in held), default=None),
            "max_link_speed": max((r["max_link_speed"] for r in rows), default=None),
            "max_tracking_error_rad": max((r["tracking_error_rad"] for r in rows), default=None),
        }
        if self.result.get("placements"):
            totals["max_placed_drift_m"] = max((r["placed_drift_m"] for r in rows
                                                if r.get("placed_drift_m") is not None), default=None)
        if self.balancer:
            totals["max_outlet_gap_m"] = max((r["outlet_gap_m"] for r in rows), default=None)
        else:
            totals["states_touching_table"] = sum(1 for r in rows if r["touches_table"])
        return {
            "format": REPORT_FORMAT,
            "planner": self.result.get("planner"),
            "cable_mode": self.result["cable"]["mode"],
            "settings": asdict(self.settings),
            "clock": "trajectory" if self.clock is not None else "state_duration",
            "ok": fault is None,
            "fault": fault,
            "max_deviation_m": worst["deviation_m"] if worst else None,
            "max_deviation_state": worst["index"] if worst else None,
            "totals": totals,
            "states": rows,
            "timing": {"wall_seconds": round(wall, 3),
                       "realtime_factor": round(self.sim_time / wall, 3) if wall > 0 else None},
        }

    def close(self):
        self.p.disconnect(self.client)


REPORT_FORMAT = "tetherplan.sim/1"
TIMING_KEYS = ("timing",)


def simulate(result: dict, settings: SimSettings | None = None, *, progress=None, record=None, gui: bool = False,
             replay_hook=None, trajectory: dict | None = None) -> dict:
    """Replay a result and return its report. `record(replay)` is called
    before the motion and returns a callback `on_state(i)` (e.g. rendering
    frames). A result that cannot be set up (a cable too short for its
    balancer) is a report with a fault."""
    settings = settings or SimSettings()
    try:
        replay = Replay(result, settings, visuals=record is not None, gui=gui, trajectory=trajectory)
    except SimFault as exc:
        return {"format": REPORT_FORMAT, "planner": result.get("planner"), "cable_mode": result["cable"]["mode"],
                "settings": asdict(settings), "ok": False, "fault": str(exc),
                "max_deviation_m": None, "max_deviation_state": None, "totals": {"states_simulated": 0},
                "states": [], "timing": {}}
    try:
        if replay_hook is not None:
            replay_hook(replay)
        on_state = record(replay) if record is not None else None
        return replay.run(progress=progress, on_state=on_state)
    finally:
        replay.close()
