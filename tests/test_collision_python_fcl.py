"""python-fcl (FCL's own Python binding, built apart from the core) as an
independent reference: the core's capsule-box and cable-segment distances on
random cases, and the scene's contacts (decided by its conservative volumes
wherever they can, FCL in between) on random NEXTAGE states near contact."""

import numpy as np
import pytest

import tetherplan as tp
from conftest import random_configurations
from tetherplan.geometry.transforms import segment_pose
from tetherplan.world.scene import shape_distance

fcl = pytest.importorskip("fcl")

# python-fcl's distance runs GJK at FCL's default tolerance (the core asks
# for 1e-8): distances agree to this, contacts are compared outside it.
TOLERANCE = 2e-4


def fcl_geometry(kind, dims, shrink=0.0):
    if kind == "box":
        return fcl.Box(*(np.asarray(dims[:3]) - 2 * shrink))
    if kind == "cylinder":
        return fcl.Cylinder(dims[0] - shrink, dims[1] - 2 * shrink)
    return fcl.Capsule(dims[0] - shrink, dims[1])


def fcl_object(kind, dims, pose, shrink=0.0):
    pose = np.asarray(pose, dtype=float)
    return fcl.CollisionObject(fcl_geometry(kind, dims, shrink), fcl.Transform(pose[:3, :3], pose[:3, 3]))


def fcl_distance(a, b):
    return fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult())


def fcl_contact(a, b):
    return fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0


def random_capsule(rng, radius_range):
    a, b = rng.uniform(-0.3, 0.3, (2, 3))
    radius = rng.uniform(*radius_range)
    dims = [radius, float(np.linalg.norm(b - a)), 0.0]
    return dims, segment_pose(a, b)


def test_capsule_box_distances_agree_with_python_fcl():
    rng = np.random.default_rng(11)
    compared = 0
    for _ in range(300):
        dims, pose = random_capsule(rng, (0.003, 0.03))
        half = rng.uniform(0.02, 0.2, 3)
        box_pose = np.eye(4)
        box_pose[:3, 3] = rng.uniform(-0.05, 0.05, 3)
        d, hit = shape_distance({"kind": "capsule", "dims": dims}, pose, {"kind": "box", "dims": list(2 * half)}, box_pose)
        theirs = fcl_distance(fcl_object("capsule", dims, pose), fcl_object("box", 2 * half, box_pose))
        contact = fcl_contact(fcl_object("capsule", dims, pose), fcl_object("box", 2 * half, box_pose))
        if not contact and theirs < TOLERANCE:
            continue
        compared += 1
        assert hit == contact, (d, theirs)
        if not contact:
            assert d == pytest.approx(theirs, abs=TOLERANCE)
    assert compared > 250


def test_cable_segment_distances_agree_with_python_fcl():
    """Cable segments (thin capsules) against link-like cylinders and capsules."""
    rng = np.random.default_rng(12)
    compared = 0
    for k in range(300):
        cable, cable_pose = random_capsule(rng, (0.003, 0.006))
        kind = "cylinder" if k % 2 else "capsule"
        other, other_pose = random_capsule(rng, (0.02, 0.06))
        ours, hit = shape_distance({"kind": "capsule", "dims": cable}, cable_pose, {"kind": kind, "dims": other},
                                   other_pose)
        a, b = fcl_object("capsule", cable, cable_pose), fcl_object(kind, other, other_pose)
        theirs, contact = fcl_distance(a, b), fcl_contact(a, b)
        if not contact and theirs < TOLERANCE:
            continue
        compared += 1
        assert hit == contact, (ours, theirs)
        if not contact:
            assert ours == pytest.approx(theirs, abs=TOLERANCE)
    assert compared > 250


def scene_bodies(robot, q, box, cable):
    """Every collision body of the scene at q as (owner, kind, dims, pose)."""
    poses = robot.link_poses(q)
    bodies = [(e.link, e.kind, list(e.dims), poses[e.link] @ np.asarray(e.origin))
              for e in robot.core.collision_elements()]
    table = np.eye(4)
    table[:3, 3] = [0.49, 0.0, 0.882]
    bodies.append(("table", "box", [0.60, 0.90, 0.03], table))
    bodies.append(("box", "box", box[1], box[0]))
    # The scene leaves the first 3 cm of the cable out: it leaves the tool there.
    start = cable[0] + 0.03 * (cable[1] - cable[0]) / np.linalg.norm(cable[1] - cable[0])
    for a, b in zip([start, *cable[1:-1]], cable[1:]):
        bodies.append(("cable", "capsule", [0.004, float(np.linalg.norm(b - a)), 0.0], segment_pose(a, b)))
    return bodies


def reference_contacts(bodies, kept):
    """Owner pairs in contact for python-fcl, and those too close to call
    (apart by less than TOLERANCE, or touching only until shrunk by it)."""
    hits, unsure = set(), set()
    for i, (oa, ka, da, pa) in enumerate(bodies):
        for ob, kb, db, pb in bodies[i + 1:]:
            pair = tuple(sorted((oa, ob)))
            if pair not in kept or pair in hits:
                continue
            if np.linalg.norm(pa[:3, 3] - pb[:3, 3]) > 1.2:
                continue
            a, b = fcl_object(ka, da, pa), fcl_object(kb, db, pb)
            if fcl_contact(a, b):
                (hits if fcl_contact(fcl_object(ka, da, pa, TOLERANCE), fcl_object(kb, db, pb, TOLERANCE))
                 else unsure).add(pair)
            elif fcl_distance(a, b) < TOLERANCE:
                unsure.add(pair)
    return hits, unsure - hits


def test_scene_contacts_agree_with_python_fcl_near_contact(nextage):
    box_pose = np.eye(4)
    box_pose[:3, 3] = [0.42, -0.18, 1.05]
    box = (box_pose, [0.10, 0.16, 0.30])
    cable = np.array([[0.40, -0.10, 1.10], [0.43, -0.05, 1.30], [0.45, 0.0, 1.60]])
    scene = tp.Scene(nextage)
    scene.add_box("box", box_pose[:3, 3], box[1])
    allowed = {tuple(sorted(p)) for p in scene.core.allowed_pairs()}
    owners = sorted({e.link for e in nextage.core.collision_elements()} | {"table", "box", "cable"})
    kept = {(a, b) for i, a in enumerate(owners) for b in owners[i + 1:]
            if (a, b) not in allowed and not {a, b} <= {"table", "box"}}
    compared = contacts = near = 0
    for trial in range(40):
        q = {arm: random_configurations(nextage, arm, 1, seed=700 + 2 * trial + k)[0]
             for k, arm in enumerate(nextage.arms)}
        ours = set(scene.collisions(q["right"], q["left"], cable=cable))
        bodies = scene_bodies(nextage, q, box, cable)
        hits, unsure = reference_contacts(bodies, kept)
        decided = ours - unsure
        assert decided == hits - unsure, (q, decided ^ (hits - unsure))
        compared += 1
        contacts += len(hits)
        near += len(unsure)
    assert compared == 40 and contacts > 40


# The Panda's forearm and the two links below its wrist joints: a grid over
# joints 6 and 7 bounds their distance (the scene's joint-pair maps).
WRIST_PAIRS = [("right_panda_link5", "right_panda_link7"), ("right_panda_hand", "right_panda_link5")]


def link_hulls(robot, links):
    from tetherplan.geometry.mesh import convex_hull, load_mesh, resolve_mesh_path

    hulls = {}
    for element in robot.core.collision_elements():
        if element.link in links:
            path = resolve_mesh_path(element.mesh_filename, robot.urdf_path)
            vertices, faces = convex_hull(*load_mesh(path, element.mesh_scale))
            hulls[element.link] = (vertices, faces, np.asarray(element.origin))
    return hulls


def hull_object(hull, link_pose):
    vertices, faces, origin = hull
    pose = link_pose @ origin
    flat = np.hstack([np.full((len(faces), 1), 3), faces]).ravel()
    return fcl.CollisionObject(fcl.Convex(vertices, len(faces), flat), fcl.Transform(pose[:3, :3], pose[:3, 3]))


def penetration(a, b):
    result = fcl.CollisionResult()
    fcl.collide(a, b, fcl.CollisionRequest(num_max_contacts=1, enable_contact=True), result)
    return max((c.penetration_depth for c in result.contacts), default=0.0)


def test_panda_wrist_pairs_agree_with_python_fcl_near_contact():
    robot = tp.Robot.load("dual_panda")
    scene = tp.Scene(robot, table=False)
    assert set(WRIST_PAIRS) <= {tuple(sorted(m["links"])) for m in scene.core.joint_pair_maps()}
    hulls = link_hulls(robot, {link for pair in WRIST_PAIRS for link in pair})
    left = robot.home("left")
    lo, hi = robot.limits("right")
    rng = np.random.default_rng(5)
    hits = near = 0
    for trial in range(300):
        q = lo + (hi - lo) * rng.random(len(lo))
        q[5] = rng.uniform(lo[5], 1.2)  # joint 6 low: the wrist folds back onto the forearm
        ours = {tuple(sorted(p)) for p in scene.collisions(q, left)}
        poses = robot.link_poses({"right": q, "left": left})
        for a, b in WRIST_PAIRS:
            oa, ob = hull_object(hulls[a], poses[a]), hull_object(hulls[b], poses[b])
            if fcl_contact(oa, ob):
                if penetration(oa, ob) > TOLERANCE:
                    hits += 1
                    assert (a, b) in ours, (trial, q, a, b)
            else:
                gap = fcl_distance(oa, ob)
                if gap > TOLERANCE:
                    near += gap < 0.02
                    assert (a, b) not in ours, (trial, q, a, b, gap)
    # Both sides of contact are well sampled.
    assert hits > 50 and near > 50, (hits, near)
