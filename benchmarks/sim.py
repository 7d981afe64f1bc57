"""Simulation speed: simulated seconds per wall second of `tetherplan sim`
replays, and the render time per frame. Prints a table and writes JSON;
numbers are reported, never asserted.

- The small task (two goals) planned with O and O+C, each replayed whole
  without rendering: simulated seconds, wall seconds, their ratio.
- The same world stepped without a cable (the arms under position control
  only), for the cost the cable adds, as a ratio in the same run.
- TinyRenderer frames of the O+C replay at the default camera (320 x 240).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from tetherplan.planners.registry import plan_task
from tetherplan.sim import simulate, simulate_result
from tetherplan.sim.replay import Replay

SMALL_TASK = """format: tetherplan.task/1
name: small
goals:
  - {name: down, position: [0.40, -0.10, 1.15], rotation: [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]}
  - {name: forward, position: [0.45, -0.05, 1.20], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
seed: 3
"""


def bare_world_rate(result, steps=2000) -> float:
    """Simulated seconds per wall second of the same world stepped bare: the
    cable's bodies are there, but not the replay's per-step work (carrying
    held objects, the balancer, contacts)."""
    replay = Replay(result)
    try:
        targets = replay._targets(0)
        started = time.perf_counter()
        for _ in range(steps):
            replay.p.setJointMotorControlArray(replay.robot, replay.driven, replay.p.POSITION_CONTROL,
                                               targetPositions=targets, physicsClientId=replay.client)
            replay.p.stepSimulation(physicsClientId=replay.client)
        wall = time.perf_counter() - started
        return steps * replay.settings.time_step / wall
    finally:
        replay.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        task = Path(folder) / "small.yaml"
        task.write_text(SMALL_TASK)
        for planner in ("omms", "omms+cmms"):
            result = plan_task(task, planner, quiet=True)
            if not result["summary"]["success"]:
                rows.append({"planner": planner, "error": result["summary"]["failure_reason"]})
                continue
            report = simulate(result)
            rate = report["timing"]["realtime_factor"]
            bare = bare_world_rate(result)
            row = {"planner": planner, "states": len(result["states"]), "ok": report["ok"],
                   "simulated_s": report["totals"]["simulated_seconds"], "wall_s": report["timing"]["wall_seconds"],
                   "sim_s_per_wall_s": rate, "bare_world_sim_s_per_wall_s": round(bare, 2),
                   "replay_vs_bare": round(rate / bare, 3)}
            if planner == "omms+cmms":
                cut = json.loads(json.dumps(result))
                cut["states"] = cut["states"][:60]
                rendered = simulate_result(cut, gif=Path(folder) / "b.gif")
                row["render_s_per_frame"] = rendered["timing"]["render_seconds_per_frame"]
            rows.append(row)
    print(f"{'planner':10} {'states':>6} {'sim s':>7} {'wall s':>7} {'sim/wall':>8} {'bare':>7} {'ratio':>6} "
          f"{'render s/frame':>14}")
    for r in rows:
        if "error" in r:
            print(f"{r['planner']:10} planning failed: {r['error']}")
            continue
        print(f"{r['planner']:10} {r['states']:6d} {r['simulated_s']:7.1f} {r['wall_s']:7.1f} "
              f"{r['sim_s_per_wall_s']:8.2f} {r['bare_world_sim_s_per_wall_s']:7.1f} {r['replay_vs_bare']:6.3f} "
              f"{r.get('render_s_per_frame') or '':>14}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sim.json").write_text(json.dumps(rows, indent=1) + "\n")
    print(f"-> {out / 'sim.json'}")


if __name__ == "__main__":
    main()
