"""Regrasping through table placements with a fixed cable end: the stable
placements (against a hand-computed box), the planner on a task no single
grasp can do, the checker on corrupted placements, the replay of a put-down."""

import copy

import numpy as np
import pytest

import tetherplan as tp
from tetherplan.errors import TaskError
from tetherplan.grasps.placements import PLACE_GAP, resting_faces, support_margin, table_placements
from tetherplan.verify.check import check_result
from tetherplan.verify.placement_check import check_placements, placement_problems
from tetherplan.world.objects import Tool, load_tool
from tetherplan.world.scene import TABLE_TOP

REGRASP_TASK = """format: tetherplan.task/1
name: regrasp_small
description: three goals no single grasp of the right hand reaches (random fixed-end task 3 of seed 0)
cable: {mode: fixed, anchor: [0.79, -0.45, 0.907], length: 1.5}
goals:
  - {name: r1, position: [0.3335, -0.0590, 1.0801], quaternion: [-0.72205, -0.19622, 0.66342, 0.00245]}
  - {name: r2, position: [0.4130, -0.1085, 1.0563], quaternion: [-0.27137, -0.43940, 0.74752, 0.41773]}
  - {name: r3, position: [0.5367, -0.0486, 1.0622], quaternion: [-0.28979, 0.19224, -0.15110, 0.92533]}
seed: 0
"""


def _box_tool(com):
    # 0.2 x 0.1 x 0.04 m, the cable leaving the -x end along -x.
    return Tool("box", [{"kind": "box", "dims": [0.2, 0.1, 0.04]}], [np.eye(4)], 1.0, "test",
                tail=np.array([-0.1, 0.0, 0.0]), tail_normal=np.array([-1.0, 0.0, 0.0]),
                center_of_mass=np.asarray(com, float))


def test_stable_faces_of_a_box_match_the_hand_computed_margins():
    # Centre of mass 0.06 towards +x. Resting on a big face (+-z): it projects
    # 0.04 from the +x edge, 0.05 from the sides. On a long side (+-y): 0.04
    # from the end, 0.02 from the 0.04 m edge. On the +x end: 0.02 (half the
    # 0.04 m side). On the -x end the tail faces the table: refused.
    faces = resting_faces(_box_tool([0.06, 0.0, 0.0]), min_margin=0.01)
    got = sorted((round(f.margin, 6), round(f.height, 6)) for f in faces)
    assert got == [(0.02, 0.05), (0.02, 0.05), (0.02, 0.1), (0.04, 0.02), (0.04, 0.02)]
    for f in faces:
        assert np.allclose(f.rotation @ f.rotation.T, np.eye(3))
        # The tail points sideways or up, never into the table.
        assert (f.rotation @ np.array([-1.0, 0, 0]))[2] > -0.5
    assert sorted(round(f.margin, 6) for f in resting_faces(_box_tool([0.06, 0, 0]), min_margin=0.03)) == [0.04, 0.04]


def test_support_margin_signs():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert support_margin(square, [0.5, 0.5]) == pytest.approx(0.5)
    assert support_margin(square, [0.9, 0.5]) == pytest.approx(0.1)
    assert support_margin(square, [1.2, 0.5]) == pytest.approx(-0.2)
    assert support_margin(square[:2], [0.5, 0.0]) == -np.inf   # a line holds nothing up


def test_screwdriver_stands_on_its_tip_and_its_placements_touch_the_table():
    tool = load_tool("screwdriver")
    assert np.allclose(tool.center_of_mass, [0, 0, 0])   # from its YAML
    faces = resting_faces(tool)
    # Its sides are a 64-facet cylinder (each 2 mm wide: it would roll), and on
    # its tail the cable would go into the table: only the tip end is left.
    assert len(faces) == 1
    assert faces[0].margin == pytest.approx(0.022, abs=1e-4)
    assert np.allclose(faces[0].rotation @ [1.0, 0, 0], [0, 0, -1])
    for p in table_placements(tool):
        assert placement_problems({"shapes": [{"kind": "cylinder", "dims": [0.022, 0.22, 0.0]}],
                                   "offsets": [tool.offsets[0]], "center_of_mass": [0, 0, 0]}, p.pose) == []
        low = (tool.mesh().vertices @ p.pose[:3, :3].T + p.pose[:3, 3])[:, 2].min()
        assert low == pytest.approx(TABLE_TOP + PLACE_GAP, abs=1e-9)


def test_centre_of_mass_outside_the_tool_is_refused(tmp_path):
    path = tmp_path / "tool.yaml"
    path.write_text("tail: [-0.11, 0, 0]\ntail_normal: [-1, 0, 0]\ncenter_of_mass: [0.3, 0, 0]\n"
                    "shapes:\n  - {kind: cylinder, radius: 0.022, length: 0.22, axis: x}\n")
    with pytest.raises(TaskError, match="center_of_mass"):
        load_tool(path)


def test_the_centre_of_mass_check_agrees_with_trimesh_on_random_points():
    """The tool's own inside-the-hull test (no rtree callback, so a Ctrl-C
    is not swallowed in it) against trimesh's ray-cast `contains`."""
    from tetherplan.world.objects import _inside_convex

    hull = load_tool("screwdriver").mesh().convex_hull
    lo, hi = hull.bounds
    points = np.random.default_rng(3).uniform(lo - 0.01, hi + 0.01, size=(1500, 3))
    ours = np.array([_inside_convex(hull, p) for p in points])
    assert 100 < ours.sum() < len(points) - 100
    assert (ours == hull.contains(points)).all()


def test_regrasp_true_needs_a_fixed_end(tmp_path):
    path = tmp_path / "task.yaml"
    path.write_text(REGRASP_TASK.replace("cable: {mode: fixed, anchor: [0.79, -0.45, 0.907], length: 1.5}\n", "")
                    + "planner: {regrasp: true}\n")
    with pytest.raises(TaskError, match="planner.regrasp"):
        tp.load_task(path)


@pytest.fixture(scope="module")
def regrasp_task(tmp_path_factory):
    path = tmp_path_factory.mktemp("regrasp") / "regrasp_small.yaml"
    path.write_text(REGRASP_TASK)
    return tp.load_task(path)


@pytest.fixture(scope="module")
def regrasped(regrasp_task, planned):
    return planned(regrasp_task, "omms")


def test_one_grasp_cannot_but_a_regrasp_can(regrasped):
    s = regrasped["summary"]
    assert s["success"], s["failure_reason"]
    # Planner "omms" tried one common grasp first (planner.regrasp: auto).
    assert s["counts"]["single_grasp_failed"] == 1
    assert s["counts"]["regrasps"] >= 1
    assert len(regrasped["placements"]) >= 1
    phases = {st["phase"] for st in regrasped["states"]}
    assert {"place", "regrasp"} <= phases
    # One grasp per stretch: the checker recomputes A_cc afresh on each and
    # finds the recorded values.
    assert len(regrasped["grasps"]) == s["counts"]["regrasps"] + 1
    report = check_result(regrasped)
    assert report.ok, report.problems[:5]
    assert report.checked["acc_segments"] == len(regrasped["grasps"])
    assert report.checked["placements"] == len(regrasped["placements"])


def test_checker_finds_corrupted_placements(regrasped):
    def problems(result):
        from tetherplan.verify.check import CheckReport

        report = CheckReport()
        check_placements(result, report)
        return report.problems

    assert problems(regrasped) == []
    lifted = copy.deepcopy(regrasped)
    lifted["placements"][0]["pose"][2][3] += 0.02
    assert any("does not rest on it" in p for p in problems(lifted))
    assert any("away from placement 0" in p for p in problems(lifted))   # the states still put it lower
    tipped = copy.deepcopy(regrasped)
    pose = np.asarray(tipped["placements"][0]["pose"])
    turn = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)   # onto its side: a line contact
    pose[:3, :3] = turn @ pose[:3, :3]
    tipped["placements"][0]["pose"] = pose.tolist()
    assert any("not stable" in p for p in problems(tipped))
    moving = copy.deepcopy(regrasped)
    i = next(k for k, st in enumerate(moving["states"]) if st["placement"] is not None)
    moving["states"][i + 1]["tool_pose"][0][3] += 0.002
    report = check_result(moving, collisions=False)
    assert any("moves while no hand holds it" in p for p in report.problems)
    assert any(f"state {i + 1}: the tool is" in p and "placement" in p for p in report.problems)


def test_replay_keeps_the_placed_tool_in_place(regrasped):
    pytest.importorskip("pybullet")
    from tetherplan.sim import simulate

    # The put-down and a while at rest, not the whole plan (a replay runs ~10 states a second).
    states = regrasped["states"]
    placed = [k for k, st in enumerate(states) if st["placement"] is not None]
    window = copy.deepcopy(regrasped)
    window["states"] = states[placed[0] - 5: placed[0] + 25]
    report = simulate(window)
    assert report["ok"], report["fault"]
    assert report["totals"]["max_placed_drift_m"] is not None
    assert report["totals"]["max_placed_drift_m"] < 0.005


# Random fixed-end task 11 of seed 0 (benchmarks/regrasp_tasks.py): the right
# hand reaches the last goal only in grasps that it cannot take from any
# placement; the left hand can, from one the right hand puts the tool on.
HAND_TO_HAND_TASK = """format: tetherplan.task/1
name: hand_to_hand
cable: {mode: fixed, anchor: [0.79, -0.45, 0.907], length: 1.1, slack_model: straight}
goals:
  - {name: r1, position: [0.40333, -0.02972, 1.23656], quaternion: [-0.62032, 0.48570, -0.11875, 0.60432]}
  - {name: r2, position: [0.51593, -0.12998, 1.30151], quaternion: [-0.78461, -0.25479, -0.00433, 0.56520]}
  - {name: r3, position: [0.54533, 0.17063, 1.22147], quaternion: [0.26199, -0.87260, -0.32970, 0.24743]}
seed: 0
"""


@pytest.fixture(scope="module")
def handed_over_at_a_placement(tmp_path_factory, planned):
    path = tmp_path_factory.mktemp("hand_to_hand") / "hand_to_hand.yaml"
    path.write_text(HAND_TO_HAND_TASK)
    return planned(tp.load_task(path), "omms")


def test_a_placement_passes_the_tool_to_the_other_hand(handed_over_at_a_placement):
    """Where no sequence of one hand's grasps and placements reaches every
    goal, the right hand puts the tool down and the left takes it up: the
    plan passes the checker, the right hand holds it first, and from the
    put-down on the left, with the tool resting at a placement, unheld and
    unmoved, in between; each hand waits at home while the other moves."""
    result = handed_over_at_a_placement
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    report = check_result(result)
    assert report.ok, report.problems[:5]
    states = result["states"]
    holders = [st["holding_arm"] for st in states]
    first_right = holders.index("right")
    first_left = holders.index("left")
    assert first_right < first_left and "right" not in holders[first_left:]
    last_right = max(i for i, h in enumerate(holders[:first_left]) if h == "right")
    resting = states[last_right + 1:first_left]
    unheld = [st for st in resting if st["holding_arm"] is None]
    assert unheld and all(st["placement"] is not None for st in unheld)
    assert {st["phase"] for st in unheld} <= {"place", "regrasp"}
    np.testing.assert_allclose([st["tool_pose"] for st in unheld], [unheld[0]["tool_pose"]] * len(unheld),
                               atol=1e-9)
    robot = tp.Robot.load("nextage")
    for arm, held_by in (("left", "right"), ("right", "left")):
        waiting = [st[f"q_{arm}"] for st in states if st["holding_arm"] == held_by]
        np.testing.assert_allclose(waiting, [robot.home(arm)] * len(waiting), atol=1e-9)
    assert s["counts"]["regrasps"] >= 1 and len(result["placements"]) >= 1


def test_placement_grasps_hold_the_tool_above_the_placement_too(regrasp_task):
    # Every grasp the regrasp graph keeps at a placement can also hold the
    # tool approach_distance away from it, on a line 45 degrees from the
    # vertical over the side F is on (where it is lowered from and lifted
    # to): FK of that solution, times the grasp, is the placement moved
    # there, and the lifted state is collision-free; for either hand, where
    # the graph lets a placement pass the tool between them.
    from tetherplan.planners.cell import build_cell
    from tetherplan.planners.regrasp.planner import RegraspSearch, lowered_from
    from tetherplan.planners.sequence import Holder, arms_at, tool_held
    from tetherplan.planners.types import StageClock

    cell = build_cell(regrasp_task)
    search = RegraspSearch(cell, regrasp_task, StageClock(), "right", both_arms=True)
    lift = regrasp_task.planner["approach_distance"]
    kept = {"right": 0, "left": 0}
    for placement, holders in zip(search.placements, search.graph.placements):
        assert set(holders.up) == set(holders.q)
        offset = lowered_from(cell, placement, lift)
        towards_f = np.asarray(regrasp_task.cable.anchor)[:2] - placement.pose[:2, 3]
        assert np.linalg.norm(offset) == pytest.approx(lift)
        assert offset[2] == pytest.approx(lift * np.cos(np.radians(45)))
        assert offset[:2] @ towards_f / np.linalg.norm(towards_f) == pytest.approx(lift * np.sin(np.radians(45)))
        for (arm, k), q_up in holders.up.items():
            tool = cell.robot.fk(arm, q_up) @ cell.grasps[arm].object_in_tcp[k]
            want = placement.pose.copy()
            want[:3, 3] += offset
            assert np.allclose(tool, want, atol=1e-4)
            home = cell.robot.home("left" if arm == "right" else "right")
            with tool_held(cell, Holder(arm, k), False, regrasp_task.initial_tool_pose):
                assert cell.scene.state_valid(arms_at(cell.robot, arm, q_up, home))
            kept[arm] += 1
    assert kept["right"] > 0 and kept["left"] > 0, kept
    # The arm asked to hold the tool is the one that picks it.
    assert {arm for arm, _ in search.graph.poses[0].q} == {"right"}


def test_the_placed_drift_is_the_furthest_point_of_the_tool():
    # The screwdriver (radius 0.022, length 0.22, origin at its middle):
    # turned 10 degrees about its own axis its surface moves by the chord
    # 2 r sin(5 deg); tilted 10 degrees about its middle, its ends' rims move
    # by 2 sin(5 deg) |(0.11, 0.022)|; moved, by the move.
    from tetherplan.sim.placed import PlacedTool
    from tetherplan.verify.placement_check import tool_points

    shapes = {"shapes": [{"kind": "cylinder", "dims": [0.022, 0.22]}], "offsets": [np.eye(4).tolist()]}
    placed = PlacedTool(None, None, None, None, (0, 0, 0), tool_points(shapes))
    assert placed.drift(np.eye(4)) is None
    placed.placement = np.eye(4)

    def turned(axis, angle):
        from scipy.spatial.transform import Rotation
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_rotvec(np.radians(angle) * np.asarray(axis, float)).as_matrix()
        return pose

    chord = 2 * np.sin(np.radians(5))
    # The cylinder's axis is its z in the shape's frame (sampled rims: the
    # chord is met at a sample point, up to the sampling).
    assert placed.drift(turned([0, 0, 1], 10)) == pytest.approx(chord * 0.022, rel=1e-6)
    assert placed.drift(turned([1, 0, 0], 10)) == pytest.approx(chord * np.hypot(0.11, 0.022), rel=2e-3)
    moved = np.eye(4)
    moved[:3, 3] = [0.003, -0.004, 0.0]
    assert placed.drift(moved) == pytest.approx(0.005)


def test_a_state_is_blamed_on_the_step_whose_motion_it_is_on():
    # segments_to_states keeps the first segment whole and drops each later
    # one's first state (the previous one's last): with paths of 3, 4 and 2
    # states, states 0-2 are the first step's, 3-5 the second's, 6 the third's.
    from types import SimpleNamespace

    from tetherplan.planners.regrasp.planner import RegraspSearch

    search = RegraspSearch.__new__(RegraspSearch)
    search.segment_steps = [("pick", 1), ("stay", 1, 1), ("stay", 2, 1)]
    segments = [SimpleNamespace(path=np.zeros((n, 6))) for n in (3, 4, 2)]
    steps = [search.step_of_state(segments, i) for i in range(7)]
    assert steps == [("pick", 1)] * 3 + [("stay", 1, 1)] * 3 + [("stay", 2, 1)]


def test_a_banned_node_is_never_passed_through():
    # Two grasps reach both goals; grasp 0 is the cheaper way. Banning the
    # node where grasp 0 holds the tool at the first goal sends the search
    # through grasp 1 (at no cost of banning each step into that node).
    from tetherplan.planners.regrasp.graph import RegraspGraph
    from tetherplan.planners.regrasp.holders import PoseHolders

    a, b = ("right", 0), ("right", 1)
    poses = [PoseHolders({a: np.zeros(2), b: np.ones(2)}, {}),
             PoseHolders({a: np.zeros(2), b: np.ones(2)}, {}),
             PoseHolders({a: np.zeros(2), b: np.ones(2)}, {})]
    graph = RegraspGraph({"right": np.zeros(2)}, poses, [])
    nodes, _ = graph.search(set())
    assert [n[3] for n in nodes] == [a, a, a]
    nodes, _ = graph.search({("node", ("hold", 1, -1, a))})
    assert [n[3] for n in nodes] == [b, b, b]
    assert graph.search({("node", ("hold", 1, -1, a)), ("node", ("hold", 1, -1, b))}) is None


# Random fixed-end task 1 of seed 0 (regrasp_tasks.py), with its cable (1.1
# m, straight beyond the slider). REGRASP_TASK's goals no longer plan with
# O+C since grasps over the cable's exit are left out: its stretches are
# ones no timed bridge crosses.
REGRASP_OC_TASK = """format: tetherplan.task/1
name: regrasp_oc
description: three goals no single grasp of the right hand reaches (random fixed-end task 1 of seed 0)
cable: {mode: fixed, anchor: [0.79, -0.45, 0.907], length: 1.1, slack_model: straight}
goals:
  - {name: r1, position: [0.50705, 0.14859, 1.26265], quaternion: [0.18652, -0.19597, 0.95005, 0.15562]}
  - {name: r2, position: [0.38893, -0.02783, 1.03133], quaternion: [0.79039, 0.46454, 0.34527, 0.20066]}
  - {name: r3, position: [0.40825, 0.17900, 1.41233], quaternion: [0.75803, -0.36901, 0.19500, 0.50119]}
seed: 0
planner: {time_budget: 600}
"""


@pytest.fixture(scope="module")
def regrasped_with_the_slider(tmp_path_factory, planned):
    # The plan's work is bounded by node budgets; the 60 s default budget
    # would make the test a wall-clock limit (it ran out on a slow machine).
    path = tmp_path_factory.mktemp("regrasp_oc") / "regrasp_oc.yaml"
    path.write_text(REGRASP_OC_TASK)
    return planned(tp.load_task(path), "omms+cmms")


def test_o_plus_c_regrasps_with_the_slider_held(regrasped_with_the_slider):
    result = regrasped_with_the_slider
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    assert s["counts"]["regrasps"] >= 1 and len(result["placements"]) >= 1
    report = check_result(result)
    assert report.ok, report.problems[:5]
    # A_cc afresh on every stretch of one grasp, each within the threshold.
    assert report.checked["acc_segments"] == len(result["grasps"]) == s["counts"]["regrasps"] + 1
    assert s["max_acc_deg"] <= 30.0
    # The cable arm holds the slider (or it rests on the cable where it was
    # let go) while the tool lies on the table.
    resting = [st for st in result["states"] if st["placement"] is not None]
    assert resting and all(st["slider_pose"] is not None for st in resting)



# Random fixed-end task 3 of seed 0 (regrasp_tasks.py): one regrasp, the
# cable arm holding the slider over the tool on the way to the placement.
PUT_DOWN_TASK = """format: tetherplan.task/1
name: put_down_clear_of_the_foot
description: random fixed-end task 3 of seed 0, one regrasp
cable: {mode: fixed, anchor: [0.79, -0.45, 0.907], length: 1.1, slack_model: straight}
goals:
  - {name: r1, position: [0.33347, -0.05900, 1.08011], quaternion: [-0.72205, -0.19622, 0.66342, 0.00245]}
  - {name: r2, position: [0.41305, -0.10854, 1.05630], quaternion: [-0.27137, -0.43940, 0.74752, 0.41773]}
  - {name: r3, position: [0.53669, -0.04856, 1.06220], quaternion: [-0.28979, 0.19224, -0.15110, 0.92533]}
seed: 0
planner: {time_budget: 600}
"""


def test_o_plus_c_holds_the_cable_clear_of_the_foot_where_it_puts_the_tool_down(tmp_path, planned):
    """While the tool is lowered onto the table, the slider holds the cable
    with S's plumb line at least FOOT_CLEARANCE from the tool's foot (the
    cable beyond it hangs straight down from S: held over the tool, it is
    laid where the foot comes down, and the replayed tool stood on it)."""
    from tetherplan.planners.regrasp.slider_holds import FOOT_CLEARANCE

    path = tmp_path / "put_down.yaml"
    path.write_text(PUT_DOWN_TASK)
    result = planned(tp.load_task(path), "omms+cmms")
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    assert s["counts"].get("put_downs_held_clear_of_the_foot", 0) >= 1
    assert check_result(result).ok
    states = result["states"]
    # The state where the hand has lowered the tool onto each placement.
    put_downs = [next(i for i, st in enumerate(states)
                      if np.allclose(st["tool_pose"], placement["pose"], atol=1e-4))
                 for placement in result["placements"]]
    assert put_downs
    # The screwdriver stands on its tip, the disc opposite its tail.
    tip = -np.asarray(result["tool"]["tail"], float)
    radius = result["tool"]["shapes"][0]["dims"][0]
    for i in put_downs:
        held = states[i]
        assert held["holding_arm"] is not None and held["slider_arm"] is not None
        pose = np.asarray(held["tool_pose"], float)
        foot = pose[:3, :3] @ tip + pose[:3, 3]
        s_xy = np.asarray(held["slider_pose"], float)[:2, 3]
        assert np.linalg.norm(s_xy - foot[:2]) - radius >= FOOT_CLEARANCE - 1e-3, i


# Random fixed-end task 9 of seed 1 (regrasp_tasks.py): the last goal turns
# the tail towards the robot, where no hold of the right hand's tool leaves
# the cable off the robot; the left hand takes the tool at a placement.
PASS_TASK = """format: tetherplan.task/1
name: pass_between_the_hands
description: random fixed-end task 9 of seed 1, the tool and the slider changing hands at a placement
cable: {mode: fixed, anchor: [0.79, -0.45, 0.907], length: 1.1, slack_model: straight}
goals:
  - {name: r1, position: [0.50208, 0.03785, 1.36451], quaternion: [0.02118, -0.82141, 0.56352, 0.08537]}
  - {name: r2, position: [0.37779, -0.15292, 1.40515], quaternion: [-0.83830, 0.44186, -0.15471, 0.27941]}
  - {name: r3, position: [0.32780, -0.11275, 1.28988], quaternion: [0.74381, 0.22723, -0.38487, 0.49698]}
seed: 0
planner: {time_budget: 600}
"""


def test_o_plus_c_passes_the_tool_and_the_slider_between_the_hands(tmp_path, planned):
    """The right hand puts the tool down and goes home while the left still
    holds the slider; the right takes the slider out of the left hand, and
    the left takes the tool. Every state passes the checker, each stretch
    keeps A_cc within 30 deg, and the slider is held throughout the pass
    (let go in the air, the slack cable would fall onto the standing tool),
    changing hands where it is."""
    path = tmp_path / "pass.yaml"
    path.write_text(PASS_TASK)
    result = planned(tp.load_task(path), "omms+cmms")
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    assert s["counts"].get("hand_passes", 0) >= 1
    report = check_result(result)
    assert report.ok, report.problems[:5]
    assert s["max_acc_deg"] <= 30.0
    states = result["states"]
    holders = [st["holding_arm"] for st in states]
    sliders = [st["slider_arm"] for st in states]
    first_left = holders.index("left")
    last_right = max(i for i, h in enumerate(holders[:first_left]) if h == "right")
    assert "right" not in holders[first_left:]
    # The left hand holds the slider while the right holds the tool, and the
    # right holds it once the left has the tool (up to the release).
    assert {sliders[i] for i in range(len(states)) if holders[i] == "right" and sliders[i]} == {"left"}
    assert {sliders[i] for i in range(first_left, len(states)) if sliders[i]} == {"right"}
    between = range(last_right + 1, first_left)
    assert all(states[i]["placement"] is not None for i in between)
    assert all(sliders[i] in ("left", "right") for i in between)
    swaps = [i for i in between if sliders[i] == "right" and sliders[i - 1] == "left"]
    assert len(swaps) == 1
    i = swaps[0]
    np.testing.assert_allclose(states[i]["slider_pose"], states[i - 1]["slider_pose"], atol=1e-6)
