"""A plan replayed in PyBullet with the simulated cable (SPEC §10), reduced
to the numbers the benchmarks report: whether the replay ran to the plan's
end, the simulated cable's largest deviation from the planned one (while
the slider is held, and over everything), and the states in which the
simulated cable touches the robot (the first 0.04 m at T excepted, as the
replay does), over the whole plan and in its release, beside the plan's
own modelled cable-robot contacts, and how sharply the plan turns the held
cable (at the slider and at T) and how far it holds the slider's hole off
the cable, where it strays most."""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np

from ..cable.at_slider import slider_folds, slider_tilts
from ..model.robot import Robot
from ..sim import simulate

HELD_BOUND_M = 0.03    # the bound on the simulated cable's deviation while the slider is held


@lru_cache(maxsize=None)
def _robot_links(name: str) -> frozenset:
    return frozenset(Robot.load(name).link_names)


def robot_contact_states(result: dict, report: dict) -> dict:
    """States whose simulated cable touches a robot link, over the replay
    and in the release phase, with the links and their state counts."""
    links = _robot_links(result["robot"]["name"])
    phases = [s["phase"] for s in result["states"]]
    touching = [(r["index"], sorted(n for n in r["contacts"] if n in links)) for r in report["states"]]
    touching = [(i, names) for i, names in touching if names]
    by_link: dict[str, int] = {}
    for _, names in touching:
        for n in names:
            by_link[n] = by_link.get(n, 0) + 1
    return {"cable_contact_states": len(touching),
            "release_cable_contact_states": sum(1 for i, _ in touching if phases[i] == "release"),
            "first_cable_contact_state": touching[0][0] if touching else None,
            "cable_contact_links": dict(sorted(by_link.items()))}


def model_contact_states(result: dict) -> int:
    """States whose modelled cable (the plan's own) touches a robot link."""
    links = _robot_links(result["robot"]["name"])
    return sum(1 for s in result["states"] if any(n in links for pair in s["cable_contacts"] for n in pair))


def held_turns(result: dict, report: dict) -> dict:
    """While the slider is held: the sharpest planned turns of the cable,
    at the slider and at T, and how far the slider's hole is held off the
    cable leaving it (degrees), and all three at the state the simulated
    cable strays most. A cable turned sharply anywhere strays from the
    straight segments planned: the simulated one rounds every bend, and a
    bore held across it kinks it."""
    states = result["states"]
    held = [r["index"] for r in report["states"]
            if r["slider"] == "held" and states[r["index"]].get("slider") is not None]
    if not held:
        return {key: None for key in ("max_fold_held_deg", "max_bend_held_deg", "max_tilt_held_deg",
                                      "worst_held_state", "fold_at_worst_held_deg", "bend_at_worst_held_deg",
                                      "tilt_at_worst_held_deg")}
    cables = np.array([np.asarray(states[i]["cable"], float)[:3] for i in held])
    folds = np.degrees(slider_folds(cables))
    tilts = np.degrees(slider_tilts([states[i]["slider_pose"] for i in held], cables))
    bends = np.degrees([float(states[i]["bending"]) for i in held])
    deviation = {r["index"]: r["deviation_m"] for r in report["states"]}
    worst = int(np.argmax([deviation[i] for i in held]))
    return {"max_fold_held_deg": round(float(folds.max()), 1), "max_bend_held_deg": round(float(bends.max()), 1),
            "max_tilt_held_deg": round(float(tilts.max()), 1), "worst_held_state": held[worst],
            "fold_at_worst_held_deg": round(float(folds[worst]), 1),
            "bend_at_worst_held_deg": round(float(bends[worst]), 1),
            "tilt_at_worst_held_deg": round(float(tilts[worst]), 1)}


def replay_summary(result: dict, replay_states: int | None = None) -> dict:
    """A successful plan replayed in PyBullet (its first `replay_states`
    states only, if given), summarised: whether it ran whole, the simulated
    cable's deviation from the plan, its contacts with the robot, and the
    plan's own modelled contacts beside them."""
    replayed = result if replay_states is None else dict(result, states=result["states"][:replay_states])
    started = time.perf_counter()
    report = simulate(replayed)
    t = report["totals"]
    simulated = t["states_simulated"]
    contacts = robot_contact_states(replayed, report)
    return {"replayed_whole": bool(report["ok"] and simulated == len(result["states"])),
            "states_simulated": simulated, "fault": report["fault"],
            "max_deviation_held_m": t.get("max_deviation_while_held_m"),
            "held_within_bound": (None if t.get("max_deviation_while_held_m") is None
                                  else t["max_deviation_while_held_m"] <= HELD_BOUND_M),
            "max_deviation_m": report["max_deviation_m"], "max_deviation_state": report["max_deviation_state"],
            **contacts,
            "cable_contact_share": round(contacts["cable_contact_states"] / simulated, 4) if simulated else None,
            "model_cable_contact_states": model_contact_states(result),
            **held_turns(replayed, report),
            "contacts": t.get("contacts", {}), "sim_wall_seconds": round(time.perf_counter() - started, 1)}
