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
from pathlib import Path

from ..analysis.replay_summary import HELD_BOUND_M, replay_summary
from ..analysis.sweep import run_trials
from ..planners.registry import plan_task
from . import task_path

PLANNERS = ("omms+cmms", "omms")
LABELS = {"omms+cmms": "O+C", "omms": "O"}
BENCHMARKS = range(1, 7)
QUICK_BENCHMARKS = (4,)
# --quick replays this many states of each plan: a check of the pipeline,
# not of the motion (benchmark 4's O+C plan is ~500 states).
QUICK_REPLAY_STATES = 120


def sim_row(number: int, planner: str, result: dict, replay_states: int | None = None) -> dict:
    """One row of the table: the plan replayed (its first `replay_states`
    states only, if given)."""
    s = result["summary"]
    row = {"bench": number, "planner": planner, "planned": s["success"], "failure_reason": s["failure_reason"],
           "states": len(result["states"]), "max_acc_deg": s["max_acc_deg"]}
    if not s["success"]:
        return {**row, "replayed_whole": False, "max_deviation_held_m": None, "max_deviation_m": None,
                "cable_contact_states": None}
    return {**row, **replay_summary(result, replay_states)}


def sim_trial(number: int, planner: str, replay_states: int | None = None) -> dict:
    """Plan benchmark `number` with `planner` and replay it."""
    return sim_row(number, planner, plan_task(task_path(number), planner, quiet=True), replay_states)


def _m(value) -> str:
    return "-" if value is None else f"{value:.3f}"


def sim_markdown(rows) -> str:
    lines = ["| bench | planner | replayed whole | max deviation held (m) | "
             "there: fold at S, hole off the cable, bend at T (deg) | "
             "max deviation (m) | cable-robot contact states (sim) | in the release | share | model's | "
             "links (states) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["planned"]:
            lines.append(f"| {r['bench']} | {LABELS[r['planner']]} | no plan: {r['failure_reason']} "
                         "| - | - | - | - | - | - | - | - |")
            continue
        whole = "yes" if r["replayed_whole"] else f"no ({r['states_simulated']}/{r['states']}" + \
            (f": {r['fault']})" if r["fault"] else ")")
        links = ", ".join(f"{k} ({v})" for k, v in r["cable_contact_links"].items()) or "none"
        turns = "-" if r.get("fold_at_worst_held_deg") is None else \
            f"{r['fold_at_worst_held_deg']:.0f}, {r['tilt_at_worst_held_deg']:.0f}, {r['bend_at_worst_held_deg']:.0f}"
        lines.append(f"| {r['bench']} | {LABELS[r['planner']]} | {whole} | {_m(r['max_deviation_held_m'])} | {turns} | "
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
