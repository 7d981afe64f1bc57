"""`tetherplan bench sim`: the six paper benchmarks' O+C and O plans
replayed in PyBullet with the simulated cable (SPEC §10), whole, release
included. Per benchmark and planner: whether the replay ran to the plan's
end, the simulated cable's largest deviation from the planned one (while
the slider is held, and over everything), and the states in which the
simulated cable touches the robot (the first 0.04 m at T excepted, as the
replay does), over the whole plan and in its release. The plan's own
modelled cable–robot contacts are given beside them."""

from __future__ import annotations

import json
import time
from functools import lru_cache
from pathlib import Path

from ..analysis.sweep import run_trials
from ..model.robot import Robot
from ..planners.registry import plan_task
from ..sim import simulate
from . import task_path

PLANNERS = ("omms+cmms", "omms")
LABELS = {"omms+cmms": "O+C", "omms": "O"}
BENCHMARKS = range(1, 7)
QUICK_BENCHMARKS = (4,)
# --quick replays this many states of each plan: a check of the pipeline,
# not of the motion (benchmark 4's O+C plan is ~500 states).
QUICK_REPLAY_STATES = 120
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


def sim_row(number: int, planner: str, result: dict, replay_states: int | None = None) -> dict:
    """One row of the table: the plan replayed (its first `replay_states`
    states only, if given)."""
    s = result["summary"]
    row = {"bench": number, "planner": planner, "planned": s["success"], "failure_reason": s["failure_reason"],
           "states": len(result["states"]), "max_acc_deg": s["max_acc_deg"]}
    if not s["success"]:
        return {**row, "replayed_whole": False, "max_deviation_held_m": None, "max_deviation_m": None,
                "cable_contact_states": None}
    replayed = result if replay_states is None else dict(result, states=result["states"][:replay_states])
    started = time.perf_counter()
    report = simulate(replayed)
    t = report["totals"]
    simulated = t["states_simulated"]
    contacts = robot_contact_states(replayed, report)
    return {**row, "replayed_whole": bool(report["ok"] and simulated == len(result["states"])),
            "states_simulated": simulated, "fault": report["fault"],
            "max_deviation_held_m": t.get("max_deviation_while_held_m"),
            "held_within_bound": (None if t.get("max_deviation_while_held_m") is None
                                  else t["max_deviation_while_held_m"] <= HELD_BOUND_M),
            "max_deviation_m": report["max_deviation_m"], "max_deviation_state": report["max_deviation_state"],
            **contacts,
            "cable_contact_share": round(contacts["cable_contact_states"] / simulated, 4) if simulated else None,
            "model_cable_contact_states": model_contact_states(result),
            "contacts": t.get("contacts", {}), "sim_wall_seconds": round(time.perf_counter() - started, 1)}


def sim_trial(number: int, planner: str, replay_states: int | None = None) -> dict:
    """Plan benchmark `number` with `planner` and replay it."""
    return sim_row(number, planner, plan_task(task_path(number), planner, quiet=True), replay_states)


def _m(value) -> str:
    return "-" if value is None else f"{value:.3f}"


def sim_markdown(rows) -> str:
    lines = ["| bench | planner | replayed whole | max deviation held (m) | max deviation (m) | "
             "cable-robot contact states (sim) | in the release | share | model's | links (states) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["planned"]:
            lines.append(f"| {r['bench']} | {LABELS[r['planner']]} | no plan: {r['failure_reason']} "
                         "| - | - | - | - | - | - | - |")
            continue
        whole = "yes" if r["replayed_whole"] else f"no ({r['states_simulated']}/{r['states']}" + \
            (f": {r['fault']})" if r["fault"] else ")")
        links = ", ".join(f"{k} ({v})" for k, v in r["cable_contact_links"].items()) or "none"
        lines.append(f"| {r['bench']} | {LABELS[r['planner']]} | {whole} | {_m(r['max_deviation_held_m'])} | "
                     f"{_m(r['max_deviation_m'])} | {r['cable_contact_states']} of {r['states_simulated']} | "
                     f"{r['release_cable_contact_states']} | {100 * r['cable_contact_share']:.1f} % | "
                     f"{r['model_cable_contact_states']} | {links} |")
    return "\n".join(lines) + "\n"


def reproduce_sim(out, quick: bool = False, progress=None, ray: str | None = None) -> dict:
    """Every (benchmark, planner) planned and replayed; sim.json and sim.md
    in `out`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    replay = QUICK_REPLAY_STATES if quick else None
    cells = [(n, p, replay) for n in (QUICK_BENCHMARKS if quick else BENCHMARKS) for p in PLANNERS]
    rows = run_trials(sim_trial, cells, ray=ray, progress=progress)
    table = {"format": "tetherplan.bench_sim/1", "quick": quick, "replay_states": replay,
             "held_bound_m": HELD_BOUND_M, "rows": rows}
    (out / "sim.json").write_text(json.dumps(table, indent=1) + "\n")
    (out / "sim.md").write_text(sim_markdown(rows))
    return table
