"""Property: any task file within the schema's shapes, valid or not, ends
in a clear error (exit status 1), a reported planning failure (2) or a plan
that the independent checker accepts (0); never a traceback. The tasks
plan fast: the O planner, short RRT time limits, a few examples."""

import contextlib
import io
import json
import math
from datetime import timedelta

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tetherplan as tp
from tetherplan.cli.main import main
from tetherplan.paper import task_path

GOALS = str(task_path(4).parent.parent / "goals.yaml")

# Numbers as a hostile user writes them: plausible ones, and edges.
edge = st.sampled_from([0.0, -0.0, 1e-12, -1.0, 1e308, -1e308, 1e20, 150.0, math.inf, math.nan])
coordinate = st.one_of(st.floats(-1.5, 1.5, allow_nan=False), edge)
size = st.one_of(st.floats(0.01, 0.3), edge)
position = st.lists(coordinate, min_size=3, max_size=3)
quaternion = st.one_of(st.lists(st.floats(-1, 1), min_size=4, max_size=4),
                       st.just([0.0, 0.7071068, 0.0, 0.7071068]), st.just([0.0, 0.0, 0.0, 0.0]))
goal = st.one_of(st.integers(1, 7), st.integers(8, 12), st.sampled_from(["g1", "g4", "nope"]),
                 st.fixed_dictionaries({"position": position, "quaternion": quaternion}))
obstacle = st.one_of(
    st.fixed_dictionaries({"type": st.just("box"), "center": position, "size": st.lists(size, min_size=3, max_size=3)},
                          optional={"yaw": st.floats(-4, 4)}),
    st.fixed_dictionaries({"type": st.just("cylinder"), "center": position, "radius": size, "length": size}),
    st.fixed_dictionaries({"type": st.just("sphere"), "center": position, "radius": size}),
)
planner = st.fixed_dictionaries({"time_limit": st.sampled_from([0.2, 0.5])},
                                 optional={"resolution": st.sampled_from([0.02, 0.05, 1e-9])})
hostile = st.fixed_dictionaries(
    {"format": st.just("tetherplan.task/1"), "goal_set": st.just(GOALS),
     "goals": st.one_of(st.just([4, 1, 5]), st.lists(goal, min_size=0, max_size=3)), "planner": planner},
    optional={
        "obstacles": st.lists(obstacle, max_size=3),
        "cable": st.fixed_dictionaries({}, optional={"anchor": position, "radius": size}),
        "seed": st.one_of(st.integers(0, 3), st.just(2**70), st.just(-1)),
        "rest_height": st.one_of(st.just(1.25), coordinate),
    })
# Benchmark 4's goals with small obstacles somewhere in the cell: mostly
# valid tasks, some of which plan.
plausible = st.fixed_dictionaries(
    {"format": st.just("tetherplan.task/1"), "goal_set": st.just(GOALS), "goals": st.just([4, 1, 5]),
     "planner": st.just({"time_limit": 0.5}), "seed": st.integers(0, 3),
     "obstacles": st.lists(st.fixed_dictionaries({
         "center": st.tuples(st.floats(0.1, 0.8), st.floats(-0.5, 0.5), st.floats(0.9, 1.6)).map(list),
         "size": st.lists(st.floats(0.02, 0.15), min_size=3, max_size=3)}), max_size=2)})
task = st.one_of(plausible, hostile)


@settings(max_examples=12, deadline=timedelta(seconds=120), derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=task)
def test_any_task_ends_cleanly_and_successes_pass_the_checker(tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("prop")
    path, out = folder / "task.yaml", folder / "result.json"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main(["plan", str(path), "--planner", "omms", "-o", str(out), "--quiet"])
    message = err.getvalue()
    assert status in (0, 1, 2), message
    assert "Traceback" not in message
    if status == 1:
        assert message.startswith("tetherplan: error: ") and message.strip(), message
        return
    result = json.loads(out.read_text())
    report = tp.check_result(result)
    assert report.ok, (yaml.safe_dump(data), report.problems[:5])
    assert result["summary"]["success"] == (status == 0)
