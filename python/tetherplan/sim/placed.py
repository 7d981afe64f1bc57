"""The tool put down on the table in the replay: let go by its driver, it
stands on the table under gravity and the cable's pull (it touches the
table and the obstacles only while it rests), and how far it has moved
from the placement the plan gives is measured state by state."""

from __future__ import annotations

import numpy as np

PLACED_DRIFT = 0.005   # m: a placed tool further than this from its placement has not stayed put


class PlacedTool:
    def __init__(self, p, client, tool, driver, groups, reach):
        self.p, self.client, self.tool, self.driver = p, client, tool, driver
        self.reach = float(reach)   # m, the tool's farthest point from its origin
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
        """m: how far any point of the simulated tool is from where the plan
        has it resting (bounded by the origin's move plus the turn times the
        tool's reach about its origin); None while it does not rest."""
        if self.placement is None:
            return None
        moved = np.linalg.norm(pose[:3, 3] - self.placement[:3, 3])
        turned = np.linalg.norm(pose[:3, :3] - self.placement[:3, :3], ord=2)
        return float(moved + turned * self.reach)
