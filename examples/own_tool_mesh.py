"""Plan with your own tool: a mesh file (here a hexagonal bar written with
trimesh, standing in for a scanned drill), a tool YAML that names it with
its tail point and tail normal, and a task that uses that YAML. The grasp
database is computed for the new shape (and cached); the plan is checked.

    python examples/own_tool_mesh.py [--planner omms] [--out out/examples]
"""

import argparse
from pathlib import Path

import trimesh

import tetherplan as tp

TOOL_YAML = """name: hexbar
mass: 0.5
mesh: hexbar.stl          # relative to this file; STL or OBJ, metres
# The cable leaves the tail (the -x end) straight backwards.
tail: [-0.12, 0.0, 0.0]
tail_normal: [-1.0, 0.0, 0.0]
"""

TASK_YAML = """format: tetherplan.task/1
name: hexbar-task
tool: hexbar.yaml         # a tool YAML path instead of a built-in name
goals:
  - {name: lowered, position: [0.40, -0.10, 1.12], rotation: [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]}
  - {name: forward, position: [0.48, -0.08, 1.22], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
seed: 1
"""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planner", default="omms", choices=["omms", "omms+cmms", "handover"])
    parser.add_argument("--out", type=Path, default=Path("out/examples"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    # A 0.24 m hexagonal bar along x, 0.05 m across: the tool frame is the mesh's frame.
    bar = trimesh.creation.cylinder(radius=0.025, height=0.24, sections=6)
    bar.apply_transform(trimesh.transformations.rotation_matrix(1.5707963, [0, 1, 0]))
    bar.export(args.out / "hexbar.stl")
    (args.out / "hexbar.yaml").write_text(TOOL_YAML)
    (args.out / "hexbar-task.yaml").write_text(TASK_YAML)

    task = tp.load_task(args.out / "hexbar-task.yaml")
    result = tp.plan_task(task, args.planner)
    summary = result["summary"]
    if not summary["success"]:
        raise SystemExit(f"no plan: {summary['failure_reason']}")
    report = tp.check_result(result)
    if not report.ok:
        raise SystemExit(f"the checker found problems: {report.problems[:3]}")
    path = tp.write_result(result, args.out / f"hexbar-{args.planner}.json")
    print(f"tool {result['tool']['name']}: "
          f"{len(result['states'])} states, max A_cc {summary['max_acc_deg']:.2f} deg, check ok; wrote {path}")


if __name__ == "__main__":
    main()
