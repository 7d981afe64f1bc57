"""The planners' common output: synchronised robot states, the grasps they
use, timings and counters. Result files (result.py) are written from it."""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..errors import TimeBudgetSpent

PHASES = ("approach", "grasp", "transfer", "handover", "release", "place", "regrasp")


@dataclass
class GraspUse:
    arm: str
    tool_in_tcp: np.ndarray   # 4x4: the tool frame in the TCP frame
    beta: float
    u: np.ndarray             # side axis in the tool frame


@dataclass
class PlanState:
    q: dict[str, np.ndarray]  # joints by arm name
    tool_pose: np.ndarray     # 4x4 in the world frame
    holding_arm: str | None
    grasp: int | None         # index into Plan.grasps
    slider: np.ndarray | None         # slider centre S while a hand holds it
    cable: np.ndarray         # (K, 3) from T to the far anchor
    phase: str
    both_hands: bool = False  # during a handover both grippers touch the tool
    slider_pose: np.ndarray | None = None   # 4x4 while a hand holds the slider
    slider_arm: str | None = None
    placement: int | None = None      # index into Plan.placements while the tool rests on the table
    bending: float = 0.0
    phi_unwrapped: float = 0.0
    acc: float = 0.0
    acc_ee: float = 0.0
    acc_tool: float = 0.0
    collisions: list = field(default_factory=list)
    cable_contacts: list = field(default_factory=list)


@dataclass
class Plan:
    planner: str
    success: bool
    failure_reason: str | None
    states: list[PlanState]
    grasps: list[GraspUse]
    stage_seconds: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    placements: list = field(default_factory=list)   # grasps.placements.Placement the tool is put down at

    @property
    def acc(self) -> np.ndarray:
        return np.array([s.acc for s in self.states])


QUERY_RESERVE = 1.5  # s at the end of a time budget in which no query starts (StageClock)


class StageClock:
    """Accumulates wall time per named stage and simple counters; `on_stage`
    (if given) is told each time a stage starts, for a progress display.
    With a `budget` (seconds for the whole plan), `require` refuses to start
    more work once it is spent and `limit` caps a query's own time limit by
    what is left; without one both leave everything as it is. The budget's
    last QUERY_RESERVE seconds (at most 5 % of it) start nothing: a query
    already under way (a candidate run over a long path, about a second)
    and the result's assembly finish in them, so that the plan ends within
    its budget."""

    def __init__(self, on_stage=None, budget: float | None = None):
        self.seconds: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.on_stage = on_stage
        self.budget = budget
        self.reserve = 0.0 if budget is None else min(QUERY_RESERVE, 0.05 * budget)
        self.started = time.perf_counter()

    def remaining(self) -> float:
        """Seconds in which work may still start."""
        if self.budget is None:
            return float("inf")
        return self.budget - self.reserve - (time.perf_counter() - self.started)

    def require(self, what: str) -> None:
        """Raise TimeBudgetSpent if the budget is spent before `what`."""
        if self.remaining() <= 0:
            raise TimeBudgetSpent(f"the time budget of {self.budget:g} s was spent before {what}")

    def explain(self, reason: str) -> str:
        """A failure's reason, led by the spent budget when that ended it."""
        if self.remaining() <= 0:
            return f"the time budget of {self.budget:g} s is spent; what was tried: {reason}"
        return reason

    def limit(self, seconds: float) -> float:
        """`seconds`, or what is left of the budget if that is less."""
        return min(float(seconds), max(self.remaining(), 1e-3))

    @contextmanager
    def stage(self, name: str):
        if self.on_stage is not None:
            self.on_stage(name)
        started = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - started

    def count(self, name: str, n: int = 1):
        self.counts[name] = self.counts.get(name, 0) + int(n)
