"""CMMS stages (SPEC §6.1-6.3): Eq. 5 slider positions, each discard rule
triggered on purpose, and the connect stage (synchronisation, bridging,
failures)."""

import contextlib

import numpy as np
import pytest

import tetherplan as tp
from tetherplan import _core
from tetherplan.planners.cell import build_cell
from tetherplan.planners.cmms.candidates import (
    AZIMUTHS,
    STEEP_TILTS_DEG,
    TILTS_DEG,
    rank_slider_grasps,
    slider_candidates,
    slider_placements,
)
from tetherplan.planners.omms import plan_omms
from tetherplan.planners.types import GraspUse

Verdict = _core.Verdict

from conftest import SMALL_TASK

TASK = SMALL_TASK


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    path = tmp_path_factory.mktemp("cmms") / "task.yaml"
    path.write_text(TASK)
    task = tp.load_task(path)
    cell = build_cell(task)
    plan = plan_omms(cell, task)
    assert plan.success
    held = [s for s in plan.states if s.grasp is not None]
    ranked = rank_slider_grasps(cell, held, plan.grasps[0], "left", samples=4, grasps=24)
    assert ranked[0][0] == 4, ranked[:3]
    return task, cell, plan, held, ranked[0][1]


def test_candidates_follow_eq5_and_are_kept(planned):
    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    assert c.kept.all(), c.reasons()
    for s, p, pose in zip(held, c.positions, c.slider_poses):
        tail = s.tool_pose[:3, :3] @ cell.tool.tail + s.tool_pose[:3, 3]
        expected = tail + s.tool_pose[:3, :3] @ (0.12 * cell.tool.tail_normal)
        expected[2] = max(expected[2], 0.897 + 0.05)
        np.testing.assert_allclose(p, expected, atol=1e-12)
        towards = (cell.anchor - p) / np.linalg.norm(cell.anchor - p)
        np.testing.assert_allclose(pose[:3, 2], towards, atol=1e-9)
    lo, hi = cell.robot.limits("left")
    assert np.all(c.q >= lo) and np.all(c.q <= hi)
    # The slider's hole is where the left hand holds it.
    for q, turn, pose in zip(c.q[::10], c.grasp[::10], c.slider_poses[::10]):
        np.testing.assert_allclose(cell.robot.fk("left", q), pose @ c.tcp_in_slider[turn], atol=1e-4)
    # One grasp throughout: every variant is that grasp turned about the hole axis.
    np.testing.assert_allclose(c.tcp_in_slider[:, 2, 3], c.tcp_in_slider[0, 2, 3], atol=1e-12)
    assert c.acc.max() <= np.radians(30)
    # The variants are chosen for the shortest motion, so the arm mostly
    # moves a little from state to state.
    steps = np.abs(np.diff(c.q, axis=0)).max(axis=1)
    assert np.median(steps) < 0.05


def test_threads_give_the_serial_candidates(planned):
    """The slider's turns are followed on threads, each on its own copy of
    the scene: any number of threads gives the same candidates, including
    where a box in the way makes some states fail."""
    task, cell, plan, held, sg = planned
    scene = cell.scene
    before = scene.threads
    scene.add_box("threads_box", held[len(held) // 2].tool_pose[:3, 3] + [0.0, 0.12, 0.1], [0.08, 0.08, 0.08])
    try:
        answers = []
        for threads in (1, 2, 3):
            scene.threads = threads
            checks = scene.check_count
            c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg, relaxed=True)
            answers.append((c, scene.check_count - checks))
    finally:
        scene.threads = before
        scene.remove("threads_box")
    (first, first_checks) = answers[0]
    assert 0 < first.kept.sum() < len(held), "the box should cost some states and leave others"
    for c, checks in answers[1:]:
        for field in ("positions", "slider_poses", "grasp", "q", "verdict", "acc", "placement"):
            np.testing.assert_array_equal(getattr(c, field), getattr(first, field), err_msg=field)
        assert (c.ik_calls, c.collision_checks) == (first.ik_calls, first.collision_checks)
        assert checks == first_checks


def test_variants_chosen_make_the_motion_no_longer_than_any_one_variant(planned):
    """Each variant is followed on its own; the one-variant runs (the slider
    held in one turn throughout) are candidate motions too, so the chosen
    motion is never longer than the shortest of them that keeps every state."""
    task, cell, plan, held, sg = planned
    seed = cell.robot.home("left")

    def travel(c):
        return np.abs(np.diff(np.vstack([seed, c.q]), axis=0)).max(axis=1).sum()

    chosen = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    singles = [slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg, turns=[k])
               for k in range(0, 16, 4)]
    complete = [travel(c) for c in singles if c.kept.all()]
    assert complete, "no single turn keeps every state of the small task"
    assert travel(chosen) <= min(complete) + 1e-9


def test_skipping_runs_of_failures_keeps_what_it_finds_valid_and_costs_fewer_ik_calls(planned):
    """A turn that cannot hold the slider over a stretch of states is looked
    ahead over in strides instead of being tried at every state there: the
    states it does keep are real solutions (FK and the scene agree), a turn
    that never fails gives the same track, and the blocked stretch is still
    reported discarded."""
    task, cell, plan, held, sg = planned
    grasp = plan.grasps[0]
    chosen = slider_candidates(cell, held, grasp, "left", slider_grasp=sg)
    turn = [int(np.bincount(chosen.grasp[chosen.kept]).argmax())]
    whole = slider_candidates(cell, held, grasp, "left", slider_grasp=sg, turns=turn, max_skip=1)
    skipped = slider_candidates(cell, held, grasp, "left", slider_grasp=sg, turns=turn, max_skip=16)
    assert whole.kept.all(), whole.reasons()
    np.testing.assert_array_equal(whole.q, skipped.q)
    k = len(held) // 2
    cell.scene.add_box("block", whole.positions[k], [0.10, 0.10, 0.10])
    try:
        whole = slider_candidates(cell, held, grasp, "left", slider_grasp=sg, turns=turn, max_skip=1)
        skipped = slider_candidates(cell, held, grasp, "left", slider_grasp=sg, turns=turn, max_skip=16)
        assert not whole.kept[k] and not skipped.kept[k]
        assert skipped.ik_calls < whole.ik_calls
        kept = np.flatnonzero(skipped.kept)
        assert len(kept) > 0, (whole.reasons(), skipped.reasons(), len(held), k)
        for i in kept[:: max(1, len(kept) // 15)]:
            np.testing.assert_allclose(cell.robot.fk("left", skipped.q[i]),
                                       skipped.slider_poses[i] @ skipped.tcp_in_slider[skipped.grasp[i]], atol=1e-4)
    finally:
        cell.scene.remove("block")
    with pytest.raises(ValueError, match="max_skip"):
        slider_candidates(cell, held[:3], grasp, "left", slider_grasp=sg, max_skip=0)


def test_out_of_reach_is_discarded_for_no_ik(planned):
    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held[:10], plan.grasps[0], "left", slider_grasp=sg, alpha_s=1.5)
    assert (c.verdict == int(Verdict.no_ik)).all(), c.reasons()


def test_steep_tilts_come_only_when_asked_and_after_the_gentle_ones():
    """The steep tilts are a last resort: absent unless asked for, and
    then after every gentle placement, each alpha_s from T at its angle."""
    v = np.array([0.0, 0.0, 1.0])
    gentle, _ = slider_placements(v, 0.12, relaxed=True)
    steep, lifts = slider_placements(v, 0.12, relaxed=True, steep=True)
    assert len(steep) == len(gentle) + len(STEEP_TILTS_DEG) * AZIMUTHS and not lifts.any()
    np.testing.assert_allclose(steep[:len(gentle)], gentle)
    angles = np.degrees(np.arccos(steep @ v / np.linalg.norm(steep, axis=1)))
    assert angles[:len(gentle)].max() <= TILTS_DEG[-1] + 1e-9
    added = steep[len(gentle):]
    np.testing.assert_allclose(np.linalg.norm(added, axis=1), 0.12)
    assert sorted(set(np.round(angles[len(gentle):], 6))) == list(STEEP_TILTS_DEG)


def test_a_slider_grasp_that_cannot_hold_the_last_state_ranks_nothing(planned):
    """The motion must end with the slider held, so a grasp that keeps
    every probe but the last counts 0, and the ranking says none is usable."""
    import copy
    task, cell, plan, held, sg = planned
    ranked = rank_slider_grasps(cell, held, plan.grasps[0], "left", samples=4, grasps=6)
    assert ranked[0][0] == 4
    away = copy.copy(held[-1])
    away.tool_pose = held[-1].tool_pose.copy()
    away.tool_pose[:3, 3] += [0.0, -1.5, 0.0]   # the tail out of the left arm's reach
    ranked = rank_slider_grasps(cell, held[:-1] + [away], plan.grasps[0], "left", samples=4, grasps=6)
    assert all(kept == 0 for kept, _ in ranked), ranked


def test_obstacle_at_the_slider_is_an_arm_collision(planned):
    task, cell, plan, held, sg = planned
    k = len(held) // 2
    free = slider_candidates(cell, held[k:k + 1], plan.grasps[0], "left", slider_grasp=sg)
    cell.scene.add_box("block", free.positions[0], [0.08, 0.08, 0.08])
    try:
        c = slider_candidates(cell, held[k:k + 1], plan.grasps[0], "left", slider_grasp=sg)
    finally:
        cell.scene.remove("block")
    assert c.verdict.tolist() == [int(Verdict.arm_collides)], c.reasons()


def test_obstacle_on_the_cable_is_a_cable_collision(planned):
    task, cell, plan, held, sg = planned
    k = len(held) // 2
    free = slider_candidates(cell, held[k:k + 1], plan.grasps[0], "left", slider_grasp=sg)
    s = free.positions[0]
    cell.scene.add_box("beam", s + 0.7 * (cell.anchor - s), [0.03, 0.03, 0.03])
    try:
        c = slider_candidates(cell, held[k:k + 1], plan.grasps[0], "left", slider_grasp=sg)
    finally:
        cell.scene.remove("beam")
    assert c.verdict.tolist() == [int(Verdict.cable_collides)], c.reasons()


def test_bending_over_the_threshold_is_discarded(planned, monkeypatch):
    task, cell, plan, held, sg = planned
    # A clearance that lifts the sliders far above their Eq. 5 place bends
    # the cable at T (towards the tool's side for this grasp, under 90°, so
    # A_cc stays 0); judged for a hand on the other side with a small grasp
    # angle, the same bending is accumulation, and those states go. The
    # lifted cable passes within the held cable's robot margin of the arm
    # in some of them; this is about A_cc alone, so no margin.
    monkeypatch.setattr(cell, "held_cable_robot_margin", 0.0)
    g = plan.grasps[0]
    lifted_grasp = GraspUse(g.arm, g.tool_in_tcp, beta=np.radians(5.0), u=-g.u)
    c = slider_candidates(cell, held, lifted_grasp, "left", slider_grasp=sg, clearance=0.65)
    over = c.acc > np.radians(30)
    assert over.any() and (~over).any()
    assert (c.verdict[over] == int(Verdict.acc_over_threshold)).all()
    assert (c.verdict[~over] == int(Verdict.kept)).all()
    plain = slider_candidates(cell, held, g, "left", slider_grasp=sg, clearance=0.65)
    assert plain.kept.all() and plain.acc.max() == 0.0


def test_within_a_fold_bound_a_folding_placement_is_turned_towards_b_or_the_state_dropped(planned, monkeypatch):
    """While the cell bounds the cable's turn at the slider, each state
    keeps a placement within the bound: Eq. 5 where it is within it, else
    a placement turned about T towards B just enough; a state none of
    those can hold is discarded, never kept folded."""
    from tetherplan.cable.at_slider import slider_folds

    task, cell, plan, held, sg = planned
    unbounded = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg, relaxed=True)
    bound = np.radians(40.0)
    monkeypatch.setattr(cell, "slider_bounds", (bound, np.pi / 2))
    bounded = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg, relaxed=True)
    before, after = slider_folds(unbounded.cables), slider_folds(bounded.cables)
    assert unbounded.kept.all() and (unbounded.placement == 0).mean() > 0.95  # Eq. 5 nearly everywhere
    assert (before > bound).sum() >= 20, np.degrees(before.max())
    assert (after[bounded.kept] <= bound + 1e-6).all()
    assert bounded.kept.sum() >= (before <= bound).sum() + 15
    # Where Eq. 5 folds too far, the placement kept is turned just enough:
    # on the bound, not far inside it.
    turned = bounded.kept & (before > bound)
    assert turned.sum() >= 10
    assert (after[turned] > bound - np.radians(1.0)).mean() > 0.9
    assert (bounded.placement[(before <= bound) & bounded.kept] == 0).mean() > 0.9


# -- connect (SPEC §6.3) ------------------------------------------------------

def _connect(planned, candidates, **kw):
    from tetherplan.planners.cmms.connect import connect
    from tetherplan.grasps.database import grasp_database
    from tetherplan.planners.types import StageClock

    task, cell, plan, held, sg = planned
    slider_in_tcp = np.linalg.inv(grasp_database(cell.slider, cell.robot, "left").tcp_in_object[sg])
    return connect(cell, task, held, plan.grasps[0], candidates, "left", slider_in_tcp, candidates.q[0],
                   StageClock(), **kw), slider_in_tcp


@contextlib.contextmanager
def _held_in_scene(cell, task, plan, slider_in_tcp):
    """The scene with the tool in the right hand, the slider in the left and
    the cable on, as the synchronised states hold them; restored after."""
    scene = cell.scene
    gripper = cell.robot.gripper("left")
    touch = list(gripper.finger_links + gripper.body_links)
    scene.attach("tool", "right", plan.grasps[0].tool_in_tcp)
    scene.attach("slider", "left", slider_in_tcp, touch)
    scene.set_cable(ignore=["slider"] + touch)
    try:
        yield scene
    finally:
        scene.set_cable()
        scene.detach("slider")
        scene.detach("tool")
        scene.move_object("tool", task.initial_tool_pose)


def _assert_synchronised_and_valid(planned, path, slider_in_tcp, detours=False):
    """`detours`: the tool arm may leave the OMMS states where a repair
    planned both arms (source -1 there), and must do so somewhere."""
    task, cell, plan, held, sg = planned
    assert path.q["right"].shape == path.q["left"].shape and len(path.source) == len(path.q["left"])
    on_path = path.source >= 0
    assert on_path.all() != detours
    assert np.all(np.diff(path.source[on_path]) >= 0) and path.source[-1] == len(held) - 1
    # Waiting repeats a held state; otherwise the tool arm follows the OMMS states exactly.
    np.testing.assert_array_equal(path.q["right"][on_path], np.array([held[i].q["right"] for i in path.source[on_path]]))
    for q in (path.q["right"], path.q["left"]):
        assert np.abs(np.diff(q, axis=0)).max() <= task.planner["resolution"] + 1e-12
    # Independent re-check of every synchronised state with tool, slider and cable.
    with _held_in_scene(cell, task, plan, slider_in_tcp) as scene:
        ok, pairs = scene.check_path(path.q["right"], path.q["left"], path.cables)
    assert ok.all(), [p for p in pairs if p][:3]
    assert path.acc.max() <= np.radians(30)


def test_connect_synchronises_both_arms(planned):
    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    path, slider_in_tcp = _connect(planned, c)
    _assert_synchronised_and_valid(planned, path, slider_in_tcp)
    again, _ = _connect(planned, c)
    np.testing.assert_array_equal(path.q["left"], again.q["left"])


def test_connect_bridges_a_gap_of_discarded_states(planned):
    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    gap = slice(len(held) // 3, len(held) // 3 + 25)
    c.verdict[gap] = int(Verdict.cable_collides)
    c.q[gap] = np.nan
    path, slider_in_tcp = _connect(planned, c)
    _assert_synchronised_and_valid(planned, path, slider_in_tcp)
    assert set(range(gap.start, gap.stop)) <= set(path.source.tolist())


def test_connect_bridges_within_the_tight_bend_first_then_the_grasp_bound(planned, monkeypatch):
    """A gap's timed bridge is asked first to keep the cable within
    BRIDGE_BEND at T, and only when that cannot be planned within the
    grasp's beta + threshold (the core holds each bound: see the timed
    bridge test)."""
    import tetherplan.planners.cmms.connect as cc
    from tetherplan.errors import PlanningError

    task, cell, plan, held, sg = planned
    asked, real, real_valid = [], cc.timed_bridge, cc._Connector.valid

    def spy(*args, refuse_tight=False):
        asked.append(args[7])
        if refuse_tight and args[7] == cc.BRIDGE_BEND:
            raise PlanningError("refused for the test")
        return real(*args)

    loosest = min(plan.grasps[0].beta, np.pi / 2) + np.radians(30)
    assert loosest > cc.BRIDGE_BEND
    for refuse_tight, expected in ((False, [cc.BRIDGE_BEND]), (True, [cc.BRIDGE_BEND, loosest])):
        c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
        gap = slice(len(held) // 3, len(held) // 3 + 25)
        c.verdict[gap] = int(Verdict.cable_collides)
        c.q[gap] = np.nan
        asked.clear()
        monkeypatch.setattr(cc, "timed_bridge", lambda *a, r=refuse_tight: spy(*a, refuse_tight=r))
        # The straight motion over the gap is refused, so that it is bridged.
        def valid(self, right, left, start=held[gap.start].q["right"]):
            ok, pairs = real_valid(self, right, left)
            at_gap = (np.abs(right - start).max(axis=1) == 0).any()
            return (ok & False, pairs) if at_gap and not asked else (ok, pairs)

        monkeypatch.setattr(cc._Connector, "valid", valid)
        path, slider_in_tcp = _connect(planned, c)
        _assert_synchronised_and_valid(planned, path, slider_in_tcp)
        np.testing.assert_allclose(asked, expected)


def test_connect_within_bounds_at_the_slider_keeps_every_state_within_them(planned, monkeypatch):
    """While the cell bounds the cable at the slider, the connected motion
    (straight stretches and bridges) keeps the cable's turn at the slider
    within the bound where the unbounded motion goes beyond it, and holds
    the slider's hole within the tilt bound of the cable."""
    from tetherplan.cable.at_slider import slider_folds, slider_tilts

    task, cell, plan, held, sg = planned

    def connected():
        c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg, relaxed=True)
        path, slider_in_tcp = _connect(planned, c)
        _assert_synchronised_and_valid(planned, path, slider_in_tcp)
        sliders = cell.robot.fk_batch("left", path.q["left"]) @ slider_in_tcp
        return slider_folds(path.cables), slider_tilts(sliders, path.cables)

    free_folds, _ = connected()
    bounds = (np.radians(100.0), np.radians(5.0))
    assert free_folds.max() > bounds[0] + np.radians(5.0)
    monkeypatch.setattr(cell, "slider_bounds", bounds)
    folds, tilts = connected()
    # (The hand reaches its IK goals within a fraction of a millimetre.)
    assert folds.max() <= bounds[0] + 1e-4
    assert tilts.max() <= bounds[1] + 1e-4


def test_connect_fails_with_a_reason(planned):
    from tetherplan.errors import PlanningError

    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    c.verdict[-3:] = int(Verdict.no_ik)
    with pytest.raises(PlanningError, match=r"cannot be placed at the end of the path"):
        _connect(planned, c)
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    with pytest.raises(PlanningError, match=r"A_cc reaches 0.0 deg \(threshold -57\)"):
        _connect(planned, c, threshold=-1.0)


def test_timed_bridge_states_are_timed_valid_and_reproducible(planned):
    """Over the stretch of 40 states where the slider arm moves most: the
    timed bridge ends at the goal at the last state, the tool arm advances
    one state or waits per step, no joint steps more than the resolution,
    every state is valid against the tool arm at that state (re-checked
    here with the cable), the cable's bend at T stays under the bound, and
    the same seed gives the same bridge; an occupied goal is refused."""
    from tetherplan.planners.cmms.connect import timed_bridge
    from tetherplan.errors import PlanningError
    from tetherplan.grasps.database import grasp_database

    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    first = int(np.argmax([np.abs(c.q[i] - c.q[i + 40]).max() for i in range(len(held) - 40)]))
    last = first + 40
    rights = np.array([s.q["right"] for s in held[first:last + 1]])
    tools = np.array([s.tool_pose for s in held[first:last + 1]])
    q_from, q_to = c.q[first], c.q[last]
    slider_in_tcp = np.linalg.inv(grasp_database(cell.slider, cell.robot, "left").tcp_in_object[sg])
    with _held_in_scene(cell, task, plan, slider_in_tcp) as scene:
        index, q, _ = timed_bridge(cell, "left", q_from, q_to, rights, tools, slider_in_tcp, np.radians(30),
                                   0.02, 2.0, 7)
        again = timed_bridge(cell, "left", q_from, q_to, rights, tools, slider_in_tcp, np.radians(30), 0.02, 2.0, 7)
        np.testing.assert_array_equal(q, again[1])
        # The bridge's budget is tree nodes: with none to grow it ends at once, however long it may take.
        with pytest.raises(PlanningError, match=r"no timed bridge within 2 nodes / 60"):
            timed_bridge(cell, "left", q_from, q_to, rights, tools, slider_in_tcp, np.radians(30), 0.02, 60.0, 7,
                         max_nodes=2)
        assert index[-1] == 40 and np.allclose(q[-1], q_to)
        assert set(np.diff(np.concatenate([[0], index]))) <= {0, 1}
        assert np.abs(np.diff(np.vstack([q_from, q]), axis=0)).max() <= 0.02 + 1e-12
        tails = np.einsum("nij,j->ni", tools[index, :3, :3], cell.tool.tail) + tools[index, :3, 3]
        sliders = (cell.robot.fk_batch("left", q) @ slider_in_tcp)[:, :3, 3]
        ok, pairs = scene.check_path(rights[index], q, cell.cables_through(tails, sliders))
        assert ok.all(), [p for p in pairs if p][:3]
        normals = np.einsum("nij,j->ni", tools[index, :3, :3], cell.tool.tail_normal)
        out = (sliders - tails) / np.linalg.norm(sliders - tails, axis=1)[:, None]
        assert np.degrees(np.arccos(np.clip((out * normals).sum(axis=1), -1, 1))).max() <= 30 + 1e-9
        try:
            with pytest.raises(PlanningError, match="goal is invalid") as failed:
                scene.add_sphere("on_goal", (cell.robot.fk("left", q_to) @ slider_in_tcp)[:3, 3], 0.03)
                timed_bridge(cell, "left", q_from, q_to, rights, tools, slider_in_tcp, np.radians(30), 0.02, 2.0, 7)
            assert failed.value.status == _core.PlanStatus.invalid_goal
        finally:
            if "on_goal" in scene.objects:
                scene.remove("on_goal")


def _bend_deg(cell, tools, sliders):
    tails = np.einsum("nij,j->ni", tools[:, :3, :3], cell.tool.tail) + tools[:, :3, 3]
    normals = np.einsum("nij,j->ni", tools[:, :3, :3], cell.tool.tail_normal)
    out = (sliders - tails) / np.linalg.norm(sliders - tails, axis=1)[:, None]
    return np.degrees(np.arccos(np.clip((out * normals).sum(axis=1), -1, 1)))


def test_dual_bridge_moves_both_arms_validly_round_an_obstacle_and_reproducibly(planned):
    """Both arms from one held state to one 40 states on, a sphere where the
    straight motion of both takes the tool: the motion ends at the goal, no
    joint of either arm steps more than the resolution, every state is
    valid (re-checked here with the tool, the slider and the cable), the
    cable's bend at T stays within the bound, and the same seed gives the
    same motion; a goal the sphere occupies is refused with the reason."""
    from tetherplan.errors import PlanningError
    from tetherplan.grasps.database import grasp_database
    from tetherplan.planners.cmms.repair import dual_bridge

    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    first, last = 5, len(held) - 5
    start = np.concatenate([held[first].q["right"], c.q[first]])
    goal = np.concatenate([held[last].q["right"], c.q[last]])
    slider_in_tcp = np.linalg.inv(grasp_database(cell.slider, cell.robot, "left").tcp_in_object[sg])
    tool_in_tcp = plan.grasps[0].tool_in_tcp

    def cables_of(q):
        tools = cell.robot.fk_batch("right", q[:, :6]) @ tool_in_tcp
        sliders = (cell.robot.fk_batch("left", q[:, 6:]) @ slider_in_tcp)[:, :3, 3]
        tails = np.einsum("nij,j->ni", tools[:, :3, :3], cell.tool.tail) + tools[:, :3, 3]
        return tools, sliders, cell.cables_through(tails, sliders)

    # On the cable above the slider where the straight motion of both arms
    # has it halfway, clear of where it runs at the start and the goal.
    _, _, ends = cables_of(np.array([start, goal]))
    middle_cable = cables_of(0.5 * (start + goal)[None])[2][0]
    middle = middle_cable[1] + 0.3 * (middle_cable[2] - middle_cable[1])
    for cable in ends:
        t = np.clip((middle - cable[1]) @ (cable[2] - cable[1]) / np.sum((cable[2] - cable[1]) ** 2), 0, 1)
        assert np.linalg.norm(cable[1] + t * (cable[2] - cable[1]) - middle) > 0.03
    args = (cell, "right", "left", start, goal, tool_in_tcp, slider_in_tcp, np.radians(60), 0.02, 20.0, 5)
    with _held_in_scene(cell, task, plan, slider_in_tcp) as scene:
        try:
            scene.add_sphere("in_the_way", middle, 0.015)
            q, _ = dual_bridge(*args)
            again, _ = dual_bridge(*args)
            np.testing.assert_array_equal(q, again)
            assert np.allclose(q[-1], goal)
            assert np.abs(np.diff(np.vstack([start, q]), axis=0)).max() <= 0.02 + 1e-12
            tools, sliders, cables = cables_of(q)
            ok, pairs = scene.check_path(q[:, :6], q[:, 6:], cables)
            assert ok.all(), [p for p in pairs if p][:3]
            assert _bend_deg(cell, tools, sliders).max() <= 60 + 1e-9
            # The straight motion of both arms was not valid: the bridge went round.
            straight = np.linspace(start, goal, 200)
            assert not scene.check_path(straight[:, :6], straight[:, 6:], cables_of(straight)[2])[0].all()
            scene.remove("in_the_way")
            on_goal = ends[1][1] + 0.3 * (ends[1][2] - ends[1][1])
            assert np.linalg.norm(np.cross(on_goal - ends[0][1], ends[0][2] - ends[0][1])) / \
                np.linalg.norm(ends[0][2] - ends[0][1]) > 0.03
            scene.add_sphere("on_goal", on_goal, 0.015)
            with pytest.raises(PlanningError, match="the goal is invalid: the arms, the tool"):
                dual_bridge(*args)
        finally:
            for name in ("in_the_way", "on_goal"):
                if name in scene.objects:
                    scene.remove(name)


def test_repair_windows_stop_at_goals():
    from tetherplan.planners.cmms.repair import repair_window

    kept = np.array([0, 1, 2, 5, 6, 7, 9, 10, 14, 15, 30])
    done, ahead = kept[:6], kept[6:]   # the gap 7 -> 9
    # 6 back and 6 ahead: from 1 (the first crossing's end at or after 7 - 6) to 15 (the last kept at or before 9 + 6).
    assert repair_window(done, ahead, 7, 9, [], 6, 6, 30) == (1, 15)
    # A goal at 5 and one at 10: the window starts at 5 and ends at 10, never beyond.
    assert repair_window(done, ahead, 7, 9, [5, 10], 6, 6, 30) == (5, 10)
    # Only where the motion so far passes with the slider on a candidate:
    # after a repair from 0 to 7, the kept states between are not on it.
    assert repair_window(np.array([0, 7]), ahead, 7, 9, [], 6, 6, 30) == (7, 15)
    # The gap that starts the path starts at the cable arm's own start (-1).
    assert repair_window(kept[:0], kept, -1, 0, [], 6, 6, 30) == (-1, 6)
    # A goal inside the gap itself (8, between kept 7 and 9): no window.
    assert repair_window(done, ahead, 7, 9, [8], 6, 6, 30) is None


def test_connect_repairs_a_stretch_no_timed_bridge_crosses(planned, monkeypatch):
    """With every timed bridge refused over a gap of discarded states, both
    arms are planned round it: the tool arm leaves its OMMS path only
    inside the repair (source -1 there), the held states before and after
    are followed exactly, every state is valid with the tool, the slider
    and the cable, and A_cc stays within the threshold."""
    import tetherplan.planners.cmms.connect as cc
    from tetherplan.errors import PlanningError

    task, cell, plan, held, sg = planned

    def refused(*args, **kw):
        raise cc.BridgeError(_core.PlanStatus.no_path, "refused for the test")

    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    gap = slice(len(held) // 3, len(held) // 3 + 25)
    c.verdict[gap] = int(Verdict.cable_collides)
    c.q[gap] = np.nan
    monkeypatch.setattr(cc, "timed_bridge", refused)
    real_valid = cc._Connector.valid

    def valid(self, right, left, start=held[gap.start].q["right"], end=held[gap.stop].q["right"]):
        ok, pairs = real_valid(self, right, left)
        crosses = (np.abs(right - start).max(axis=1) == 0).any() and (np.abs(right - end).max(axis=1) == 0).any()
        return (ok & False, pairs) if crosses and len(right) < 40 else (ok, pairs)

    monkeypatch.setattr(cc._Connector, "valid", valid)
    path, slider_in_tcp = _connect(planned, c)
    _assert_synchronised_and_valid(planned, path, slider_in_tcp, detours=True)
    # With the repair refused too, the stretch is reported as before.
    monkeypatch.setattr(cc, "dual_bridge", lambda *a, **k: (_ for _ in ()).throw(PlanningError("refused")))
    with pytest.raises(cc.UnbridgedStretch, match="no valid slider motion over states"):
        _connect(planned, c)


def test_cable_too_short_for_the_fixed_end_is_discarded(planned):
    import dataclasses

    task, cell, plan, held, sg = planned
    short = dataclasses.replace(cell, cable_mode="fixed", anchor=np.array([0.30, 0.40, 0.907]), cable_length=0.3)
    c = slider_candidates(short, held[:5], plan.grasps[0], "left", slider_grasp=sg)
    assert c.reasons() == {"the cable is too short to pass through the slider to its fixed end": 5}
    roomy = dataclasses.replace(short, cable_length=1.0)
    c = slider_candidates(roomy, held[:5], plan.grasps[0], "left", slider_grasp=sg)
    assert not (c.verdict == int(Verdict.cable_too_short)).any() and c.cables.shape == (5, 13, 3)
    np.testing.assert_allclose(c.cables[:, -1], np.repeat([[0.30, 0.40, 0.907]], 5, axis=0))


def test_connect_refuses_a_straight_slider_motion_the_fixed_cable_cannot_follow(planned):
    """Between two kept placements the slider arm may move straight; with a
    fixed end every state of that motion must leave cable enough for
    T -> S -> F, else the laid motion is refused (and a timed bridge, which
    checks this in the core, is tried instead)."""
    import dataclasses

    from tetherplan.planners.cmms.connect import _Connector
    from tetherplan.grasps.database import grasp_database
    from tetherplan.planners.types import StageClock

    task, cell, plan, held, sg = planned
    c = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg)
    slider_in_tcp = np.linalg.inv(grasp_database(cell.slider, cell.robot, "left").tcp_in_object[sg])
    kept = np.flatnonzero(c.kept)[:10]
    right = np.array([held[i].q["right"] for i in kept])
    anchor = np.array([0.30, 0.40, 0.907])
    tails = np.einsum("nij,j->ni", np.array([held[i].tool_pose for i in kept])[:, :3, :3], cell.tool.tail) + \
        np.array([held[i].tool_pose for i in kept])[:, :3, 3]
    sliders = (cell.robot.fk_batch("left", c.q[kept]) @ slider_in_tcp)[:, :3, 3]
    needed = np.linalg.norm(sliders - tails, axis=1) + np.linalg.norm(anchor - sliders, axis=1)
    # A cable long enough for the first five states and too short for the others.
    length = float(np.sort(needed)[4]) + 1e-9
    fixed = dataclasses.replace(cell, cable_mode="fixed", anchor=anchor, cable_length=length)
    connector = _Connector(fixed, held, plan.grasps[0], "left", slider_in_tcp, task, StageClock())
    with _held_in_scene(fixed, task, plan, slider_in_tcp):
        ok, pairs = connector.valid(right, c.q[kept])
    too_short = np.array([("cable", "too short to reach the fixed end") in p for p in pairs])
    np.testing.assert_array_equal(too_short, needed > length)
    assert too_short.sum() == 5 and not np.asarray(ok)[too_short].any()


def test_retreats_slide_the_open_jaws_off_without_pushing_a_finger_in():
    from tetherplan.planners.cmms.release import RETREAT_ANGLES, retreat
    from tetherplan.planners.omms import back_off

    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    tcp = np.eye(4)
    tcp[:3, :3] = q * np.sign(np.linalg.det(q))
    tcp[:3, 3] = [0.4, 0.1, 1.1]
    np.testing.assert_allclose(retreat(tcp, 0.08, RETREAT_ANGLES[0]), back_off(tcp, 0.08))  # the approach's line first
    for angle in RETREAT_ANGLES:
        moved = retreat(tcp, 0.08, angle)
        step = moved[:3, 3] - tcp[:3, 3]
        assert np.linalg.norm(step) == pytest.approx(0.08)
        assert abs(step @ tcp[:3, 1]) < 1e-12   # never along the jaw axis
        assert step @ tcp[:3, 2] < 1e-12        # never further into the grasp
        np.testing.assert_allclose(moved[:3, :3], tcp[:3, :3])


def test_the_slack_hanging_from_the_slider_is_kept_off_the_tool_arm(planned, tmp_path):
    """With a fixed end the slack beyond S hangs from it (a catenary of the
    length left, touching down on the table). `hang_clear_of` keeps it off
    the tool arm: judged on the kept states by the scene's path check of
    those hanging polylines, which finds some of them on the arm among the
    states kept without the rule, and none with it."""
    from tetherplan.planners.cmms.laid_cable import arm_links

    task, _, plan, held, sg = planned
    path = tmp_path / "fixed.yaml"
    path.write_text(TASK + "cable: {mode: fixed, anchor: [0.79, -0.45, 0.907], length: 1.1, slack_model: straight}\n")
    cell = build_cell(tp.load_task(path))
    tool_arm = arm_links(cell.robot, "right")
    clearance = 0.01

    def on_the_arm(c):
        kept = np.flatnonzero(c.kept)
        tails = np.array([s.tool_pose[:3, :3] @ cell.tool.tail + s.tool_pose[:3, 3] for s in held])[kept]
        hanging = np.array([cell.hanging_cable(p, cell.cable_length - np.linalg.norm(p - t))
                            for p, t in zip(c.positions[kept], tails)])
        cell.scene.set_cable(radius=cell.cable_radius + clearance - 1e-4, tail_trim=0.0)
        try:
            _, pairs = cell.scene.check_path(np.array([held[i].q["right"] for i in kept]), c.q[kept],
                                             cables=hanging)
        finally:
            cell.scene.set_cable(radius=cell.cable_radius)
        return [i for i, found in zip(kept, pairs) if any("cable" in p and set(p) & set(tool_arm) for p in found)]

    plain = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg, relaxed=True)
    ruled = slider_candidates(cell, held, plan.grasps[0], "left", slider_grasp=sg, relaxed=True,
                              hang_clear_of=tool_arm, hang_clearance=clearance)
    assert on_the_arm(plain), "the small task's slack should hang onto the right arm somewhere"
    assert ruled.kept.any() and not on_the_arm(ruled)
    with pytest.raises(ValueError, match="hang_clear_of: no link named"):
        slider_candidates(cell, held[:2], plan.grasps[0], "left", slider_grasp=sg, hang_clear_of=["NO_SUCH_LINK"],
                          hang_clearance=clearance)
    with pytest.raises(ValueError, match="hang_clearance: expected a distance of 0 m or more"):
        slider_candidates(cell, held[:2], plan.grasps[0], "left", slider_grasp=sg, hang_clear_of=tool_arm,
                          hang_clearance=float("nan"))
