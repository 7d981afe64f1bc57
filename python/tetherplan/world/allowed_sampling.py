"""Sampling the allowed-collision matrix (model/allowed_collisions.py says
which pairs are allowed and why): random configurations of all arms, each
link pair's contact count from one batched call of the collision scene."""

from __future__ import annotations

import numpy as np

from ..model.allowed_collisions import adjacent_pairs, geometry_links, moving_arms
from .scene import Scene


def sample_allowed_pairs(robot, samples: int = 20000, seed: int = 0) -> list[tuple[str, str, str]]:
    """(link_a, link_b, reason) for every allowed pair, reason being
    adjacent, always or never; one batched C++ call does the sampling."""
    scene = Scene(robot, table=False)
    rng = np.random.default_rng(seed)
    columns = []
    for arm in robot.arms:
        lo, hi = robot.limits(arm)
        columns.append(lo + (hi - lo) * rng.random((samples, len(lo))))
    contacts = scene.core.robot_contact_counts(np.hstack(columns))
    counts = dict(zip(contacts.pairs, contacts.counts.tolist()))
    links = sorted(geometry_links(robot))
    movers = moving_arms(robot)
    adjacent = set(adjacent_pairs(robot))
    allowed = []
    for i, a in enumerate(links):
        for b in links[i + 1:]:
            pair = (a, b)
            hits = counts.get(pair, 0)
            if pair in adjacent:
                allowed.append((a, b, "adjacent"))
            elif hits == samples:
                allowed.append((a, b, "always"))
            elif hits == 0 and len(movers[a] | movers[b]) <= 1:
                allowed.append((a, b, "never"))
    return allowed
