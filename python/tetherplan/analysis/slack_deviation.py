"""How well a fixed-end plan's modelled slack cable (S -> F) predicts the
simulated one (SPEC §6.4, §10): per state, the cable beyond the slider is
split into the part lifted off the table and the part lying on it, in the
simulation and in the plan alike, and each part is compared with the other
cable both ways (the largest distance from a point of one to the other).
The lifted part is held to 0.03 m, the lying part to 0.05 m."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..cable.laid import lay, lying_height
from ..cable.rope import carry, slider_modes
from ..sim import simulate
from ..sim.measure import densify, point_to_polyline
from ..verify.bullet_world import TABLE_TOP

LIFTED_BOUND_M = 0.03
LYING_BOUND_M = 0.05
# m above the cable's resting height (table top plus its radius) within
# which a point of the cable lies on the table: the simulated cable rests
# a millimetre or two into or above it.
LYING_BAND = 0.004


def beyond_slider(cable, slider) -> np.ndarray:
    """The cable from its point nearest the slider's centre S on, S put
    first: the part S -> F."""
    cable = np.asarray(cable, float)
    slider = np.asarray(slider, float)
    dense = densify(cable)
    k = int(np.argmin(np.linalg.norm(dense - slider, axis=1)))
    return np.vstack([slider[None], dense[k + 1:]])


def lying_mask(points, cable_radius: float) -> np.ndarray:
    """Which points of a cable lie on the table."""
    return np.asarray(points, float)[:, 2] <= TABLE_TOP + cable_radius + LYING_BAND


def _part_distance(points, mask, other) -> float:
    """Largest distance from the masked points to the polyline `other`, 0
    for no points."""
    chosen = np.asarray(points, float)[mask]
    return float(point_to_polyline(chosen, other).max()) if len(chosen) and len(other) > 1 else 0.0


def state_deviation(simulated, planned, slider, cable_radius: float) -> dict:
    """The lifted and lying parts' deviations at one state (m), each the
    larger of simulated -> planned and planned -> simulated, and how much of
    each cable lies on the table."""
    sim = densify(beyond_slider(simulated, slider))
    plan = densify(beyond_slider(planned, slider))
    sim_lying, plan_lying = lying_mask(sim, cable_radius), lying_mask(plan, cable_radius)
    return {"lifted_m": max(_part_distance(sim, ~sim_lying, plan), _part_distance(plan, ~plan_lying, sim)),
            "lying_m": max(_part_distance(sim, sim_lying, plan), _part_distance(plan, plan_lying, sim)),
            "sim_lying_share": float(sim_lying.mean()), "plan_lying_share": float(plan_lying.mean())}


MODELS = ("plan", "straight", "catenary", "laid", "rope")


def on_cable(result: dict) -> list[int]:
    """The states with the slider on the cable (held, resting or clamped)."""
    return [i for i, s in enumerate(result["states"]) if s.get("slider_pose") is not None]


def model_cables(result: dict, model: str) -> np.ndarray:
    """The cable T -> S -> F at each state of `on_cable(result)` as `model`
    has it: "plan", the result's own polylines; "straight" and "catenary",
    state by state (the core's cable through the slider); "laid", laid
    along the whole motion (cable.laid); "rope", carried through the whole
    motion as a rope (cable.rope)."""
    if result["cable"]["mode"] != "fixed":
        raise ValueError("slack deviation: the result's cable has a balancer; the slack cable is the fixed end's")
    states = [result["states"][i] for i in on_cable(result)]
    cable = result["cable"]
    anchor, floor = np.asarray(cable["anchor"], float), lying_height(TABLE_TOP, cable["radius"])
    tails = np.array([s["cable"][0] for s in states], float)
    poses = np.array([s["slider_pose"] for s in states], float)
    if model == "plan":
        return np.array([np.asarray(s["cable"], float) for s in states], dtype=object)
    if model in ("straight", "catenary"):
        options = _core.CableShapeOptions(fixed_end=True, catenary=model == "catenary", length=float(cable["length"]),
                                          floor_z=floor)
        return np.asarray(_core.cables_through_slider(tails, poses[:, :3, 3], anchor, options))
    if model == "laid":
        return lay(result["states"][0]["cable"], tails, poses, float(cable["length"]), anchor, floor)
    if model == "rope":
        poses_all, modes = slider_modes(result["states"])
        carried, _ = carry(result["states"][0]["cable"], [s["cable"][0] for s in result["states"]], poses_all, modes,
                           float(cable["length"]), anchor, float(cable["radius"]), float(result["slider"]["mass"]),
                           result["task"].get("obstacles") or [])
        return carried[on_cable(result)]
    raise ValueError(f"model: expected one of {', '.join(MODELS)}, got {model!r}")


def deviations(result: dict, frames, model: str = "plan") -> list[dict]:
    """Per state with the slider on the cable, `model`'s cable against the
    simulated cable T -> F of each state (`frames`, in order; the states
    past the last frame are left out)."""
    cables = model_cables(result, model)
    radius = float(result["cable"]["radius"])
    rows = []
    for i, cable in zip(on_cable(result), cables):
        if i >= len(frames):
            break
        state = result["states"][i]
        rows.append({"index": i, "phase": state["phase"],
                     **state_deviation(frames[i], cable, np.asarray(state["slider_pose"], float)[:3, 3], radius)})
    return rows


def summarise(rows: list[dict]) -> dict:
    """Largest, median and 90th percentile of each part's deviation, and the
    states over each bound."""
    out = {"states_measured": len(rows)}
    for part, bound in (("lifted", LIFTED_BOUND_M), ("lying", LYING_BOUND_M)):
        values = np.array([r[f"{part}_m"] for r in rows]) if rows else np.zeros(0)
        out.update({f"max_{part}_m": round(float(values.max()), 4) if len(values) else None,
                    f"median_{part}_m": round(float(np.median(values)), 4) if len(values) else None,
                    f"p90_{part}_m": round(float(np.percentile(values, 90)), 4) if len(values) else None,
                    f"{part}_over_bound_states": int((values > bound).sum())})
    return out


def replay_frames(result: dict, replay_states: int | None = None) -> tuple[dict, list[np.ndarray]]:
    """Replay the plan (its first `replay_states` states, if given): the
    report and the simulated cable T -> F after each state."""
    replayed = result if replay_states is None else dict(result, states=result["states"][:replay_states])
    frames = []

    def record(replay):
        return lambda i: frames.append(replay.active_cable().copy())

    return simulate(replayed, record=record), frames
