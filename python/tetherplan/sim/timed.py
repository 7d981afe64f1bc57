"""A timed trajectory (`tetherplan.trajectory/1`) as the replay's clock:
when the arms pass each planned state, and every driven joint's target
position and velocity at any time in between (the trajectory's samples
interpolated linearly), so that the simulated arms move as a controller
executing the exported file would."""

from __future__ import annotations

import numpy as np


class TrajectoryClock:
    def __init__(self, result: dict, trajectory: dict, plan_targets: np.ndarray):
        robot = result["robot"]
        names = list(robot["joint_values"])
        missing = [n for n in trajectory["joint_names"] if n not in names]
        if missing:
            raise ValueError(f"the trajectory's joints {missing} are not the result's robot's")
        self.state_times = np.asarray(trajectory.get("state_times", []), dtype=float)
        if len(self.state_times) != len(result["states"]):
            raise ValueError(f"the trajectory times {len(self.state_times)} states, the result has "
                             f"{len(result['states'])}: it was exported from another result")
        self.columns = [names.index(n) for n in trajectory["joint_names"]]
        self.times = np.asarray(trajectory["times"], dtype=float)
        self.positions = np.asarray(trajectory["positions"], dtype=float)
        self.velocities = np.asarray(trajectory["velocities"], dtype=float)
        self.fixed = plan_targets[0].copy()      # joints the trajectory does not drive keep their values
        at_states = self.at(self.state_times)[0][:, self.columns]
        planned = plan_targets[:, self.columns]
        worst = float(np.max(np.abs(at_states - planned)))
        if worst > 0.05:
            raise ValueError(f"the trajectory passes a state {worst:.3f} rad away from the result's: it was "
                             "exported from another result")

    def seconds(self, i: int) -> float:
        """How long the motion from state i-1 to state i takes."""
        return float(self.state_times[i] - self.state_times[i - 1])

    def at(self, t):
        """(positions, velocities) of every driven joint at the times `t`."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        q = np.tile(self.fixed, (len(t), 1))
        v = np.zeros_like(q)
        for k, column in enumerate(self.columns):
            q[:, column] = np.interp(t, self.times, self.positions[:, k])
            v[:, column] = np.interp(t, self.times, self.velocities[:, k])
        return q, v
