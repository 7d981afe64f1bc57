"""A result's joint path timed for both arms on one clock (`tetherplan
export`): TOPP-RA (the `toppra` package, extra `[export]`) over a cubic
spline through the planned states, within the URDF's velocity limits and
the description's acceleration limits, at rest at both ends.

The planned path is a polyline in joint space (steps of the planning
resolution), with corners where one arm stops and the other starts. A
spline through its states alone swings up to a few 1e-3 rad off it at such
corners; through four points per step it stays within 1e-3 rad, and the
corners cost only the slowing down that any robot needs to turn one. TOPP-RA
enforces the limits at its grid points; in between, its constant path
acceleration per interval can exceed them slightly, so the trajectory is
sampled every millisecond and stretched in time until it is within them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import TaskError
from ..io.result import arm_fields
from ..io.trajectory import FORMAT
from ..model.description import load_description
from ..model.joint_limits import MotionLimits, motion_limits

POINTS_PER_STEP = 4      # spline points per planned step (the deviation falls as 1 / this)
GRID_PER_POINT = 3       # TOPP-RA grid points per spline interval (a finer grid, less stretching)
CHECK_PERIOD = 1e-3      # s between the samples the limits are checked on
STRETCH_MARGIN = 1.001   # a stretched trajectory keeps this factor below its limits
SAME_STATE = 1e-9        # rad: consecutive states closer than this are one waypoint


@dataclass
class Timed:
    """The timed path: q(t), q'(t), q''(t) for t in [0, duration]."""
    path: object          # toppra's trajectory, in its own time
    stretch: float        # our time = stretch x its time
    duration: float
    state_times: np.ndarray

    def at(self, t):
        tau = np.clip(np.asarray(t, dtype=float) / self.stretch, 0.0, self.path.duration)
        return (self.path(tau), self.path(tau, 1) / self.stretch, self.path(tau, 2) / self.stretch ** 2)


def result_path(result: dict, *, force: bool = False, source: str = "result") -> tuple[list[str], np.ndarray]:
    """The result's arms and its (states, joints) path, both arms side by
    side; a clear TaskError for a result without states or a failed plan
    (unless `force`)."""
    states = result.get("states") or []
    if not states:
        raise TaskError(f"{source}: no states: nothing to time")
    summary = result.get("summary", {})
    if not summary.get("success") and not force:
        raise TaskError(f"{source}: a failed plan ({summary.get('failure_reason')}); --force times its states anyway")
    fields = arm_fields(result)
    q = np.array([np.concatenate([s[field] for field in fields.values()]) for s in states], dtype=float)
    if not np.all(np.isfinite(q)):
        raise TaskError(f"{source}: states hold NaN or infinite joint values")
    return list(fields), q


def result_limits(result: dict, arms) -> MotionLimits:
    robot = result["robot"]
    description = load_description(Path(robot["description"]))
    limits = motion_limits(description, arms, robot["urdf_path"])
    expected = [n for arm in arms for n in robot["joint_names"][arm]]
    if list(limits.joint_names) != expected:
        raise TaskError(f"{robot['description']}: the arms' joints {list(limits.joint_names)} are not the "
                        f"result's {expected}")
    return limits


def _spline_points(q: np.ndarray):
    """Distinct waypoints, POINTS_PER_STEP per step; their path parameter
    (joint-space arc length); for each state the index of its point."""
    step = np.linalg.norm(np.diff(q, axis=0), axis=1)
    distinct = np.r_[True, step > SAME_STATE]
    of_state = np.cumsum(distinct) - 1          # each state's distinct waypoint
    w = q[distinct]
    k = POINTS_PER_STEP
    fractions = np.arange(k) / k
    points = (w[:-1, None, :] + (w[1:] - w[:-1])[:, None, :] * fractions[None, :, None]).reshape(-1, q.shape[1])
    points = np.vstack([points, w[-1]])
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    return points, s, of_state * k


def time_path(q: np.ndarray, limits: MotionLimits, velocity_scale: float = 1.0,
              acceleration_scale: float = 1.0) -> Timed:
    """TOPP-RA over the states `q` (states, joints), at rest at both ends."""
    import toppra
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    vmax = limits.velocity * velocity_scale
    amax = limits.acceleration * acceleration_scale
    points, s, state_point = _spline_points(q)
    if len(points) < 2:
        return Timed(None, 1.0, 0.0, np.zeros(len(q)))
    spline = toppra.SplineInterpolator(s, points, bc_type="natural")
    fractions = np.arange(GRID_PER_POINT) / GRID_PER_POINT
    grid = np.r_[(s[:-1, None] + np.diff(s)[:, None] * fractions[None]).ravel(), s[-1]]
    instance = algorithm.TOPPRA(
        [constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
         constraint.JointAccelerationConstraint(np.column_stack([-amax, amax]))],
        spline, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    path = instance.compute_trajectory(0.0, 0.0)
    if path is None:
        raise TaskError("time parameterisation failed (TOPP-RA found no feasible velocity profile)")
    grid, sd = instance.problem_data.gridpoints, instance.problem_data.sd_vec
    # Constant path acceleration between grid points: dt = 2 ds / (sd_i + sd_i+1).
    grid_times = np.r_[0.0, np.cumsum(2.0 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-12))]
    state_times = np.interp(s[state_point], grid, grid_times)
    state_times *= path.duration / grid_times[-1]
    stretch = 1.0
    tau = np.linspace(0.0, path.duration, max(2, int(np.ceil(path.duration / CHECK_PERIOD)) + 1))
    ratio_v = np.max(np.abs(path(tau, 1)) / vmax)
    ratio_a = np.max(np.abs(path(tau, 2)) / amax)
    if max(ratio_v, ratio_a) > 1.0:
        stretch = max(ratio_v, np.sqrt(ratio_a)) * STRETCH_MARGIN
    return Timed(path, stretch, path.duration * stretch, state_times * stretch)


def path_deviation(points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Each point's distance to the polyline through the states `q`
    (nearest segment, in chunks)."""
    a, ab = q[:-1], np.diff(q, axis=0)
    if len(ab) == 0:
        return np.linalg.norm(points - q[0], axis=1)
    lengths = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    out = np.empty(len(points))
    for start in range(0, len(points), 256):
        p = points[start:start + 256]
        t = np.clip(np.einsum("pij,ij->pi", p[:, None, :] - a[None], ab) / lengths, 0.0, 1.0)
        nearest = a[None] + t[..., None] * ab[None]
        out[start:start + 256] = np.min(np.linalg.norm(p[:, None, :] - nearest, axis=2), axis=1)
    return out


def time_parameterise(result: dict, *, sample_period: float = 0.01, velocity_scale: float = 1.0,
                      acceleration_scale: float = 1.0, force: bool = False, source: str = "result") -> dict:
    """The `tetherplan.trajectory/1` dict of a result: samples every
    `sample_period` seconds (and at the end)."""
    if not (0.0 < velocity_scale <= 1.0 and 0.0 < acceleration_scale <= 1.0):
        raise TaskError("velocity and acceleration scales must be in (0, 1]")
    if not sample_period > 0.0:
        raise TaskError(f"sample period {sample_period}: expected > 0 s")
    arms, q = result_path(result, force=force, source=source)
    limits = result_limits(result, arms)
    timed = time_path(q, limits, velocity_scale, acceleration_scale)
    if timed.path is None:
        times = np.array([0.0])
        positions, velocities, accelerations = q[:1], np.zeros_like(q[:1]), np.zeros_like(q[:1])
        checked = positions
        ratio_v = ratio_a = 0.0
    else:
        times = np.r_[np.arange(0.0, timed.duration, sample_period), timed.duration]
        times = times[np.r_[np.diff(times) > 1e-9, True]]
        positions, velocities, accelerations = timed.at(times)
        dense = np.linspace(0.0, timed.duration, int(np.ceil(timed.duration / CHECK_PERIOD)) + 1)
        checked, v, a = timed.at(dense)
        ratio_v = float(np.max(np.abs(v) / (limits.velocity * velocity_scale)))
        ratio_a = float(np.max(np.abs(a) / (limits.acceleration * acceleration_scale)))
    robot = result["robot"]
    return {
        "format": FORMAT,
        "joint_names": list(limits.joint_names),
        "arms": {arm: list(robot["joint_names"][arm]) for arm in arms},
        "duration": float(times[-1]),
        "times": times.tolist(),
        "positions": positions.tolist(),
        "velocities": velocities.tolist(),
        "accelerations": accelerations.tolist(),
        "state_times": timed.state_times.tolist(),
        "limits": {"velocity": limits.velocity.tolist(), "acceleration": limits.acceleration.tolist(),
                   "velocity_scale": velocity_scale, "acceleration_scale": acceleration_scale},
        "measured": {"max_velocity_ratio": ratio_v, "max_acceleration_ratio": ratio_a,
                     "max_path_deviation_rad": float(np.max(path_deviation(checked, q))),
                     "check_period_s": CHECK_PERIOD},
        "robot": {"name": robot["name"], "description": robot.get("description"), "urdf_path": robot["urdf_path"]},
        "source": {"result": source, "planner": result.get("planner"), "states": len(q)},
        "summary": result.get("summary", {}),
    }
