"""Planning time against the number of obstacles: the paper's benchmark 4
with N small boxes (5 cm cubes, seeded) scattered away from the robot
(x 2.5 to 10 m, |y| up to 5 m, z 0 to 3 m: beyond either arm's reach, so the
plan must not change), for N = 0, 2,000 and 20,000. Each task is written to
a file and loaded (--allow-large above the limit), then planned; the ratios
against the empty scene are measured in the same run. Prints a table and
writes JSON; numbers are reported, never asserted (the issue's targets: 2,000
boxes within 2x the empty scene, 20,000 within 10x)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import yaml

from tetherplan.io.result import without_timing
from tetherplan.io.task import load_task
from tetherplan.paper import task_path
from tetherplan.planners.registry import plan_task


def write_task(path: Path, base: dict, count: int, seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    centers = np.column_stack([rng.uniform(2.5, 10.0, count), rng.uniform(-5.0, 5.0, count),
                               rng.uniform(0.0, 3.0, count)])
    lines = [yaml.safe_dump({k: v for k, v in base.items() if k != "obstacles"}, sort_keys=False).rstrip()]
    lines.append("obstacles:" + ("" if count else " []"))
    lines += [f"  - {{name: b{i}, center: [{c[0]:.4f}, {c[1]:.4f}, {c[2]:.4f}], size: [0.05, 0.05, 0.05]}}"
              for i, c in enumerate(centers)]
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[0, 2000, 20000])
    parser.add_argument("--planner", default="omms")
    parser.add_argument("--bench", type=int, default=4)
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = load_task(task_path(args.bench)).to_dict()
    base.pop("source", None)
    plan_task(load_task(task_path(args.bench)), args.planner)   # warm-up: grasp databases, caches
    rows, reference = [], None
    for count in args.counts:
        path = write_task(out / f"scale-{count}.yaml", base, count)
        started = time.perf_counter()
        task = load_task(path, allow_large=True)
        loaded = time.perf_counter()
        result = plan_task(task, args.planner)
        planned = time.perf_counter()
        plan = without_timing(result)
        for key in ("task",):
            plan.pop(key)
        if reference is None:
            reference = plan
        rows.append({"boxes": count, "file_bytes": path.stat().st_size, "load_s": loaded - started,
                     "plan_s": planned - loaded, "total_s": planned - started,
                     "success": result["summary"]["success"], "states": result["summary"]["states"],
                     "same_plan_as_empty": plan == reference})
        path.unlink()
    empty = rows[0]
    for r in rows:
        r["plan_ratio"] = r["plan_s"] / empty["plan_s"]
        r["total_ratio"] = r["total_s"] / empty["total_s"]
    print(f"benchmark {args.bench}, planner {args.planner}")
    print(f"{'boxes':>7} {'file MB':>8} {'load s':>8} {'plan s':>8} {'total s':>8} {'plan x':>7} {'total x':>8}"
          f"  same plan")
    for r in rows:
        print(f"{r['boxes']:>7} {r['file_bytes'] / 1e6:>8.2f} {r['load_s']:>8.2f} {r['plan_s']:>8.2f} "
              f"{r['total_s']:>8.2f} {r['plan_ratio']:>7.2f} {r['total_ratio']:>8.2f}  "
              f"{'yes' if r['same_plan_as_empty'] else 'NO'}")
    (out / "scale.json").write_text(json.dumps({"bench": args.bench, "planner": args.planner, "rows": rows},
                                               indent=2) + "\n")
    print(f"\nwrote {out / 'scale.json'}")


if __name__ == "__main__":
    main()
