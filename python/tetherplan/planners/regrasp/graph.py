"""The regrasp graph (after Wan et al.'s single-arm regrasp planner) and
its least-cost search.

Nodes are (placement or pose, grasp) pairs, a grasp k being (arm, index
into that arm's grasps): one arm's, or either arm's where a placement may
pass the tool from one hand to the other. `("hold", j, -1, k)`: the tool at
task pose j (0 the start, then the goals) in grasp k;
`("place", j, p, k)`: the tool lying at table placement p on the way to
pose j, the hand on it in grasp k. Edges are motions:

- pick: home -> the start pose's grasp k (the first node);
- stay: ("hold", j-1, k) -> ("hold", j, k), a transfer;
- put: ("hold", j-1, k) or ("place", j, p', k) -> ("place", j, p, k), a
  transfer that lays the tool down at p;
- regrasp: ("place", j, p, k) -> ("place", j, p, k2), the hand lets go,
  goes round (transit) and takes the tool in grasp k2; where k2 is the
  other arm's, the hand goes home and the other comes from home;
- leave: ("place", j, p, k) -> ("hold", j, k), the tool lifted and carried
  to pose j.

Costs are straight-line joint distances (L1, rad), a regrasp also paying
REGRASP_COST so that fewer regrasps win between otherwise similar
sequences. Dijkstra from every pick to any node at the last pose gives the
cheapest sequence that reaches every goal in order; a step whose motion
then cannot be planned is banned and the search repeated, and so is a node
(`("node", node)`) no sequence can pass."""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

REGRASP_COST = 3.0   # rad of joint motion a regrasp is worth avoiding


@dataclass
class RegraspGraph:
    home: dict                      # arm -> its home joints
    poses: list                     # per task pose j: PoseHolders (q, pre)
    placements: list                # per placement p: PoseHolders (q, pre)

    def q_of(self, node):
        kind, j, p, k = node
        return self.poses[j].q[k] if kind == "hold" else self.placements[p].q[k]

    def edges(self, node):
        """(step key, next node, cost) out of `node`; the step key names the
        motion, for banning."""
        kind, j, p, k = node
        q = self.q_of(node)
        n = len(self.poses)
        out = []
        nxt = j + 1 if kind == "hold" else j   # the task pose the tool heads for
        if kind == "hold" and nxt < n and k in self.poses[nxt].q:
            out.append((("stay", nxt, k), ("hold", nxt, -1, k), _dist(q, self.poses[nxt].q[k])))
        if kind == "place":
            if k in self.poses[j].q:
                out.append((("leave", j, p, k), ("hold", j, -1, k), _dist(q, self.poses[j].q[k])))
            pre = self.placements[p].pre[k]
            for k2, q2 in self.placements[p].q.items():
                if k2 != k:
                    pre2 = self.placements[p].pre[k2]
                    between = _dist(pre, pre2) if k2[0] == k[0] else \
                        _dist(pre, self.home[k[0]]) + _dist(self.home[k2[0]], pre2)
                    cost = _dist(q, pre) + between + _dist(pre2, q2) + REGRASP_COST
                    out.append((("regrasp", j, p, k, k2), ("place", j, p, k2), cost))
        if nxt < n:
            for p2, holders in enumerate(self.placements):
                if k in holders.q and not (kind == "place" and p2 == p):
                    out.append((("put", nxt, kind, p, p2, k), ("place", nxt, p2, k), _dist(q, holders.q[k])))
        return out

    def search(self, banned: set):
        """The cheapest node sequence from a pick to the last pose, with the
        step keys between them, or None."""
        last = len(self.poses) - 1
        best, back, heap = {}, {}, []
        for k, q in sorted(self.poses[0].q.items()):
            if ("pick", k) in banned:
                continue
            node = ("hold", 0, -1, k)
            cost = _dist(self.home[k[0]], q)
            if cost < best.get(node, np.inf):
                best[node], back[node] = cost, (None, ("pick", k))
                heapq.heappush(heap, (cost, node))
        while heap:
            cost, node = heapq.heappop(heap)
            if cost > best[node]:
                continue
            if node[0] == "hold" and node[1] == last:
                return _unwind(back, node)
            for key, nxt, step in self.edges(node):
                if key in banned or ("node", nxt) in banned:
                    continue
                c = cost + step
                if c < best.get(nxt, np.inf):
                    best[nxt], back[nxt] = c, (node, key)
                    heapq.heappush(heap, (c, nxt))
        return None


def _dist(a, b) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).sum())


def _unwind(back, node):
    nodes, keys = [node], []
    while True:
        previous, key = back[node]
        keys.append(key)
        if previous is None:
            break
        nodes.append(previous)
        node = previous
    return nodes[::-1], keys[::-1]
