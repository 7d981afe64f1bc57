"""The tool put down on the table in the replay: let go by its driver, it
stands on the table under gravity and the cable's pull (it touches the
table and the obstacles only while it rests), and how far it has moved
from the placement the plan gives is measured state by state."""

from __future__ import annotations

import numpy as np

PLACED_DRIFT = 0.005   # m: a placed tool further than this from its placement has not stayed put


class PlacedTool:
    def __init__(self, p, client, tool, driver, groups, points):
        self.p, self.client, self.tool, self.driver = p, client, tool, driver
        # (N, 3) points of the tool's shapes in its frame (their extreme points
        # among them): a rigid move takes none of its points further than it
        # takes the farthest of these.
        self.points = np.c_[np.asarray(points, float), np.ones(len(points))]
        self.group, self.held_mask, self.resting_mask = groups   # the tool's group, its mask held and resting
        self.placement = None   # the planned pose while it rests

    def put_down(self, pose) -> None:
        """The hand has let go at a table placement: the driver lets the tool
        be, and the table carries it."""
        self.placement = np.asarray(pose, float)
        self.driver.let_go()
        self.p.setCollisionFilterGroupMask(self.tool, -1, self.group, self.resting_mask, physicsClientId=self.client)

    def taken(self) -> None:
        """A hand holds it again (the driver follows the hand from the next step)."""
        if self.placement is None:
            return
        self.placement = None
        self.p.setCollisionFilterGroupMask(self.tool, -1, self.group, self.held_mask, physicsClientId=self.client)

    def drift(self, pose) -> float | None:
        """m: how far the point of the simulated tool furthest from where the
        plan has it resting is from there (a turn of the round tool about
        its own axis moves its surface by the turn times its radius, not its
        length); None while it does not rest."""
        if self.placement is None:
            return None
        return float(np.linalg.norm(self.points @ (np.asarray(pose) - self.placement)[:3].T, axis=1).max())
