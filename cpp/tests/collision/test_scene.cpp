#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "scene_fixture.hpp"
#include "tetherplan/util/rng.hpp"

using namespace tetherplan;
using namespace tetherplan::testing;

namespace {

bool hasPair(const std::vector<NamePair>& pairs, const std::string& a, const std::string& b) {
  return std::find(pairs.begin(), pairs.end(), NamePair(std::min(a, b), std::max(a, b))) != pairs.end();
}

}  // namespace

TEST(Collision, HomeIsFreeOnlyOnceAdjacentLinksAreAllowed) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  std::vector<double> q = home();
  EXPECT_TRUE(scene.isValid(q.data(), CablePolyline{}));
  const DistanceAnswer d = scene.distance(q.data(), CablePolyline{});
  EXPECT_FALSE(d.in_collision);
  EXPECT_GT(d.distance, 0.005);
  EXPECT_NEAR((d.point_a - d.point_b).norm(), d.distance, 1e-6);
  scene.disallowCollision("RARM_JOINT4_Link", "RARM_JOINT5_Link");
  EXPECT_TRUE(hasPair(scene.collisions(q.data(), CablePolyline{}), "RARM_JOINT4_Link", "RARM_JOINT5_Link"));
}

TEST(Collision, ObstacleAtTheHandAndAttachedObjects) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  std::vector<double> q = home();
  const Eigen::Isometry3d tcp = scene.model().arm("right").fk(q.data());
  scene.addObject("crate", {Shape::box(Eigen::Vector3d(0.12, 0.12, 0.12))}, {Eigen::Isometry3d::Identity()}, tcp);
  auto pairs = scene.collisions(q.data(), CablePolyline{});
  EXPECT_TRUE(hasPair(pairs, "RARM_FINGER_L", "crate") || hasPair(pairs, "RARM_FINGER_R", "crate"));
  // Held by the right hand with its fingers as touch links, it is fine there...
  scene.attachObject("crate", "right", Eigen::Isometry3d::Identity(),
                     {"RARM_FINGER_L", "RARM_FINGER_R", "RARM_GRIPPER"});
  EXPECT_TRUE(scene.isValid(q.data(), CablePolyline{}));
  // ...and follows the hand into the table.
  scene.addObject("table", {Shape::box(Eigen::Vector3d(0.6, 0.9, 0.03))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.49, 0.0, tcp.translation().z() - 0.07)));
  pairs = scene.collisions(q.data(), CablePolyline{});
  EXPECT_TRUE(hasPair(pairs, "crate", "table"));
}

TEST(Collision, CableTrimAndIgnores) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  std::vector<double> q = home();
  scene.addObject("post", {Shape::box(Eigen::Vector3d(0.05, 0.05, 0.05))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.45, 0.0, 1.5)));
  const double through[] = {0.45, 0, 1.40, 0.45, 0, 1.80};
  const double from_inside[] = {0.45, 0, 1.49, 0.45, 0, 1.40};
  EXPECT_TRUE(hasPair(scene.collisions(q.data(), CablePolyline{through, 2}), "cable", "post"));
  scene.setCableOptions(0.004, 0.03, {});
  EXPECT_TRUE(scene.isValid(q.data(), CablePolyline{from_inside, 2}));
  scene.setCableOptions(0.004, 0.0, {});
  EXPECT_FALSE(scene.isValid(q.data(), CablePolyline{from_inside, 2}));
  scene.setCableOptions(0.004, 0.03, {"post"});
  EXPECT_TRUE(scene.isValid(q.data(), CablePolyline{through, 2}));
}

// The robot margin widens the cable against robot links only: a post 1 cm
// from the cable stays clear at a 2 cm margin, a hand 1-2 cm from it does not.
TEST(Collision, CableRobotMarginWidensTheCableAgainstLinksOnly) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  std::vector<double> q = home();
  scene.addObject("post", {Shape::box(Eigen::Vector3d(0.05, 0.05, 0.05))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.45, 0.0, 1.5)));
  // Vertical, 0.010 m beside the post's face (0.025 from its centre) plus the radius.
  const double by_post[] = {0.45 + 0.025 + 0.004 + 0.010, 0, 1.40, 0.45 + 0.025 + 0.004 + 0.010, 0, 1.60};
  scene.setCableOptions(0.004, 0.0, {}, 0.02);
  EXPECT_TRUE(scene.isValid(q.data(), CablePolyline{by_post, 2}));
  // Beside the right hand: find how near it passes with no margin, then
  // straddle that distance with the margin.
  const Eigen::Vector3d tcp = scene.model().arm("right").fk(q.data()).translation();
  double x = tcp.x() + 0.20;
  const auto cable_at = [&](double at, std::vector<double>& out) {
    out = {at, tcp.y(), tcp.z() - 0.1, at, tcp.y(), tcp.z() + 0.1};
    return CablePolyline{out.data(), 2};
  };
  std::vector<double> points;
  scene.setCableOptions(0.004, 0.0, {"post"}, 0.0);
  // Step towards the hand until the bare cable touches it, then back 15 mm.
  while (scene.isValid(q.data(), cable_at(x, points)) && x > tcp.x() - 0.2) x -= 0.001;
  ASSERT_FALSE(scene.isValid(q.data(), cable_at(x, points)));
  x += 0.015;
  EXPECT_TRUE(scene.isValid(q.data(), cable_at(x, points)));
  scene.setCableOptions(0.004, 0.0, {"post"}, 0.010);
  EXPECT_TRUE(scene.isValid(q.data(), cable_at(x, points)));
  scene.setCableOptions(0.004, 0.0, {"post"}, 0.020);
  const auto pairs = scene.collisions(q.data(), cable_at(x, points));
  ASSERT_FALSE(pairs.empty());
  for (const NamePair& p : pairs) EXPECT_TRUE(p.first == "cable" || p.second == "cable");
  EXPECT_THROW(scene.setCableOptions(0.004, 0.0, {}, -0.01), std::invalid_argument);
}

TEST(Collision, CapsulePairsMatchSegmentDistance) {
  Rng rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    // Two parallel segments along z, offset in x: distance is the offset
    // minus the radii when their z ranges overlap.
    const double gap = rng.uniform(0.01, 0.3);
    const double r1 = rng.uniform(0.002, 0.02), r2 = rng.uniform(0.002, 0.02);
    const Eigen::Vector3d a0(0, 0, 0), a1(0, 0, 0.2), b0(gap, 0, 0.05), b1(gap, 0, 0.3);
    const DistanceAnswer d = shapeDistance(Shape::capsule(r1, 0.2), segmentPose(a0, a1),
                                           Shape::capsule(r2, 0.25), segmentPose(b0, b1));
    if (gap - r1 - r2 > 1e-6) {
      EXPECT_FALSE(d.in_collision);
      EXPECT_NEAR(d.distance, gap - r1 - r2, 1e-6);
    } else if (gap - r1 - r2 < -1e-6) {
      EXPECT_TRUE(d.in_collision);
    }
  }
}

// polylineMeetsLinks against brute force: the capsule's distance to every
// URDF shape of the chosen links, posed by the model's own link poses, on
// random lines near the right hand. Other links and objects play no part.
TEST(Collision, PolylineMeetsOnlyTheChosenLinks) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  const RobotModel& model = scene.model();
  const std::vector<double> q = home();
  Eigen::VectorXd full = model.jointPositions();
  for (const std::string& arm : model.armNames()) {
    const std::vector<std::string>& names = model.arm(arm).jointNames();
    for (size_t j = 0; j < names.size(); ++j) full[model.movableJointIndex(names[j])] = q[model.armOffset(arm) + j];
  }
  std::vector<Eigen::Isometry3d> poses;
  model.linkPoses(full, poses);
  std::vector<int> right, left;
  for (const std::string& link : model.linkNames()) {
    if (link.rfind("RARM_", 0) == 0) right.push_back(model.linkIndex(link));
    if (link.rfind("LARM_", 0) == 0) left.push_back(model.linkIndex(link));
  }
  // Nearest distance from the capsule a -> b of radius r to the links' shapes (negative: they meet).
  const auto brute = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r, const std::vector<int>& links) {
    double nearest = INFINITY;
    for (const CollisionElement& e : model.collisionElements()) {
      if (std::find(links.begin(), links.end(), model.linkIndex(e.link)) == links.end()) continue;
      Shape shape;
      if (!primitiveShape(e, shape)) continue;
      const DistanceAnswer d = shapeDistance(Shape::capsule(r, (b - a).norm()), segmentPose(a, b), shape,
                                             poses[model.linkIndex(e.link)] * e.origin);
      nearest = std::min(nearest, d.in_collision ? -1.0 : d.distance);
    }
    return nearest;
  };
  // A post the lines pass through: objects are not among the chosen links.
  scene.addObject("post", {Shape::box(Eigen::Vector3d(0.4, 0.4, 0.6))}, {Eigen::Isometry3d::Identity()},
                  scene.model().arm("right").fk(q.data()));
  const Eigen::Vector3d tcp = scene.model().arm("right").fk(q.data()).translation();
  Rng rng(11);
  int met = 0, clear = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d a = tcp + Eigen::Vector3d(rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15), 0.25);
    const Eigen::Vector3d b = tcp + Eigen::Vector3d(rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15), -0.25);
    const Eigen::Vector3d mid = 0.5 * (a + b) + Eigen::Vector3d(0, 0, rng.uniform(-0.05, 0.05));
    const double points[] = {a.x(), a.y(), a.z(), mid.x(), mid.y(), mid.z(), b.x(), b.y(), b.z()};
    const double r = rng.uniform(0.004, 0.03);
    const double d = std::min(brute(a, mid, r, right), brute(mid, b, r, right));
    if (std::abs(d) < 1e-4) continue;  // at contact either answer is right
    const bool meets = scene.polylineMeetsLinks(q.data(), CablePolyline{points, 3}, r, right);
    EXPECT_EQ(meets, d < 0.0) << "trial " << trial << ": brute-force distance " << d;
    (meets ? met : clear) += 1;
    const double far = std::min(brute(a, mid, r, left), brute(mid, b, r, left));
    if (std::abs(far) > 1e-4) EXPECT_EQ(scene.polylineMeetsLinks(q.data(), CablePolyline{points, 3}, r, left), far < 0.0);
  }
  EXPECT_GT(met, 20);
  EXPECT_GT(clear, 20);
  const double one[] = {0.4, 0.0, 1.2};
  EXPECT_THROW(scene.polylineMeetsLinks(q.data(), CablePolyline{one, 1}, 0.01, right), std::invalid_argument);
  const double two[] = {0.4, 0.0, 1.2, 0.4, 0.0, 1.0};
  EXPECT_THROW(scene.polylineMeetsLinks(q.data(), CablePolyline{two, 2}, 0.0, right), std::invalid_argument);
}

TEST(Collision, BadInputIsRejected) {
  CollisionScene scene(nextageModel());
  EXPECT_THROW(scene.addLinkShape("NO_LINK", Shape::sphere(0.1), Eigen::Isometry3d::Identity()),
               std::invalid_argument);
  EXPECT_THROW(scene.addObject("x", {Shape::box(Eigen::Vector3d(0.1, -0.1, 0.1))},
                               {Eigen::Isometry3d::Identity()}, Eigen::Isometry3d::Identity()),
               std::invalid_argument);
  EXPECT_THROW(scene.addObject("cable", {Shape::sphere(0.1)}, {Eigen::Isometry3d::Identity()},
                               Eigen::Isometry3d::Identity()),
               std::invalid_argument);
  std::vector<double> q = home();
  q[3] = NAN;
  EXPECT_THROW(scene.isValid(q.data(), CablePolyline{}), std::invalid_argument);
  EXPECT_THROW(scene.setCableOptions(-1.0, 0.0, {}), std::invalid_argument);
}

// With the left arm at home (where nothing else touches it), checking only
// the pairs that move with the right arm gives isValid's answer, whatever
// order the states come in (link poses are then updated, not recomputed).
TEST(Collision, MovingArmPairsGiveTheFullAnswerOnceTheRestIsFree) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  scene.addObject("box", {Shape::box(Eigen::Vector3d(0.1, 0.16, 0.3))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.4, -0.2, 1.05)));
  const ArmChain& right = scene.model().arm("right");
  Rng rng(21);
  int invalid = 0;
  for (int k = 0; k < 200; ++k) {
    std::vector<double> q = home();
    for (int j = 0; j < right.dof(); ++j) q[j] = rng.uniform(right.lower()[j], right.upper()[j]);
    const bool moving = scene.isValidMoving(q.data(), CablePolyline{}, "right");
    CollisionScene fresh(nextageModel());  // no history: every pose computed from scratch
    addRobotGeometry(fresh);
    fresh.addObject("box", {Shape::box(Eigen::Vector3d(0.1, 0.16, 0.3))}, {Eigen::Isometry3d::Identity()},
                    Eigen::Isometry3d(Eigen::Translation3d(0.4, -0.2, 1.05)));
    ASSERT_EQ(moving, fresh.isValid(q.data(), CablePolyline{})) << "state " << k;
    ASSERT_EQ(moving, scene.isValid(q.data(), CablePolyline{})) << "state " << k;
    invalid += !moving;
  }
  EXPECT_GT(invalid, 20);
  EXPECT_LT(invalid, 180);
}

namespace {

// Random configurations of both arms with a cable per state from a point
// near the right hand up to a fixed anchor: (states, cables' points).
std::pair<std::vector<double>, std::vector<double>> randomPath(const CollisionScene& scene, int count,
                                                               std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> qs, points;
  for (int s = 0; s < count; ++s) {
    std::vector<double> q = home();
    for (const char* arm : {"right", "left"}) {
      const ArmChain& chain = scene.model().arm(arm);
      const int offset = scene.model().armOffset(arm);
      for (int j = 0; j < chain.dof(); ++j) {
        q[offset + j] = std::clamp(q[offset + j] + rng.uniform(-1.0, 1.0), chain.lower()[j], chain.upper()[j]);
      }
    }
    qs.insert(qs.end(), q.begin(), q.end());
    const double x = rng.uniform(0.2, 0.5), y = rng.uniform(-0.3, 0.3), z = rng.uniform(0.9, 1.3);
    points.insert(points.end(), {x, y, z, 0.5 * (x + 0.45), 0.5 * y, 0.5 * (z + 1.8), 0.45, 0.0, 1.8});
  }
  return {qs, points};
}

PathContacts contactsWith(CollisionScene& scene, int threads, const std::vector<double>& qs,
                          const std::vector<double>& points) {
  scene.setThreads(threads);
  const int count = static_cast<int>(points.size() / 9);
  std::vector<CablePolyline> cables;
  for (int s = 0; s < count; ++s) cables.push_back(CablePolyline{points.data() + 9 * s, 3});
  return scene.contactsAlong(qs.data(), count, cables.data());
}

}  // namespace

TEST(Collision, ThreadsGiveTheSerialAnswerAndFollowTheScene) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  scene.addObject("box", {Shape::box(Eigen::Vector3d(0.1, 0.16, 0.3))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.4, -0.2, 1.05)));
  const auto [qs, points] = randomPath(scene, 700, 5);
  const PathContacts serial = contactsWith(scene, 1, qs, points);
  int colliding = 0;
  for (const auto& state : serial.states) colliding += !state.empty();
  ASSERT_GT(colliding, 50);
  ASSERT_LT(colliding, 650);
  for (int threads : {2, 3, 7}) {
    const std::uint64_t checks = scene.checkCount();
    const PathContacts split = contactsWith(scene, threads, qs, points);
    EXPECT_EQ(split.pairs, serial.pairs) << threads << " threads";
    EXPECT_EQ(split.states, serial.states) << threads << " threads";
    EXPECT_EQ(scene.checkCount() - checks, 700u);
  }
  // The workers copied before follow the scene: a moved box, a new object,
  // a changed cable radius.
  scene.setObjectPose("box", Eigen::Isometry3d(Eigen::Translation3d(0.35, 0.2, 1.0)));
  scene.addObject("post", {Shape::box(Eigen::Vector3d(0.05, 0.05, 0.6))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.3, 0.0, 1.2)));
  scene.setCableOptions(0.02, 0.03, {});
  const PathContacts moved_serial = contactsWith(scene, 1, qs, points);
  const PathContacts moved_split = contactsWith(scene, 2, qs, points);
  EXPECT_NE(moved_serial.states, serial.states);
  EXPECT_EQ(moved_split.pairs, moved_serial.pairs);
  EXPECT_EQ(moved_split.states, moved_serial.states);
  EXPECT_THROW(scene.setThreads(0), std::invalid_argument);
}

TEST(Collision, ABadStateInAnyThreadsShareIsReported) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  auto [qs, points] = randomPath(scene, 400, 9);
  qs[static_cast<size_t>(scene.totalArmDof()) * 350 + 2] = std::nan("");
  for (int threads : {1, 2, 4}) {
    try {
      contactsWith(scene, threads, qs, points);
      ADD_FAILURE() << threads << " threads: no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos) << e.what();
    }
  }
}

// The steps freeStepsMoving proves free are free: around random valid
// configurations, many of them a little short of contact with a box, the
// table, the other arm or the right arm's own links, every configuration
// within the proved number of steps (the box's corners and random points
// in it) passes the full check; a configuration in collision is -1.
TEST(Collision, FreeStepsAreFreeNearContact) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  scene.addObject("box", {Shape::box(Eigen::Vector3d(0.1, 0.16, 0.3))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.4, -0.2, 1.05)));
  scene.addObject("table", {Shape::box(Eigen::Vector3d(0.6, 0.9, 0.03))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(0.49, 0.0, 0.882)));
  std::vector<double> q = home();
  const ArmChain& right = scene.model().arm("right");
  Eigen::Isometry3d grasp = Eigen::Isometry3d::Identity();
  grasp.translation() = Eigen::Vector3d(0.0, 0.0, 0.05);
  scene.addObject("tool", {Shape::cylinder(0.02, 0.2)}, {Eigen::Isometry3d::Identity()}, right.fk(q.data()) * grasp);
  scene.attachObject("tool", "right", grasp, {"RARM_FINGER_L", "RARM_FINGER_R", "RARM_GRIPPER", "RARM_FLANGE", "RARM_JOINT5_Link"});
  Rng rng(17);
  const int dof = right.dof();
  const int cap = 8;
  int proved = 0, proved_near = 0, colliding = 0;
  std::vector<double> step(dof), probe;
  for (int trial = 0; trial < 600; ++trial) {
    std::vector<double> start = home(), direction(dof);
    for (int j = 0; j < dof; ++j) {
      start[j] = std::clamp(start[j] + rng.uniform(-0.8, 0.8), right.lower()[j], right.upper()[j]);
      direction[j] = rng.uniform(-1.0, 1.0);
    }
    if (!scene.isValid(start.data(), CablePolyline{})) {
      EXPECT_EQ(scene.freeStepsMoving(start.data(), "right", step.data(), cap), -1) << "trial " << trial;
      ++colliding;
      continue;
    }
    // Walk towards contact, then back off by a random part of the way.
    double t = 0.0;
    q = start;
    while (t < 1.5 && scene.isValid(q.data(), CablePolyline{})) {
      t += 0.01;
      for (int j = 0; j < dof; ++j) q[j] = start[j] + t * direction[j];
    }
    const bool near = t < 1.5;
    const double back = near ? std::max(0.0, t - rng.uniform(0.01, 0.15)) : 0.0;
    for (int j = 0; j < dof; ++j) q[j] = start[j] + back * direction[j];
    if (!scene.isValid(q.data(), CablePolyline{})) continue;
    // Small steps, so that many states have some proved free.
    const double largest = rng.uniform(0.001, 0.01);
    for (int j = 0; j < dof; ++j) step[j] = rng.uniform(0.0, largest);
    step[trial % dof] = largest;
    const int free = scene.freeStepsMoving(q.data(), "right", step.data(), cap);
    ASSERT_GE(free, 0) << "trial " << trial;
    ASSERT_LE(free, cap);
    if (free == 0) continue;
    ++proved;
    proved_near += near;
    for (int sample = 0; sample < 24; ++sample) {
      probe = q;
      for (int j = 0; j < dof; ++j) {
        const double at = sample < 16 ? (rng.uniform() < 0.5 ? -1.0 : 1.0) : rng.uniform(-1.0, 1.0);
        probe[j] += at * free * step[j];
      }
      ASSERT_TRUE(scene.isValid(probe.data(), CablePolyline{}))
          << "trial " << trial << ": " << free << " steps proved free, sample " << sample << " collides";
    }
  }
  EXPECT_GT(colliding, 10);
  EXPECT_GT(proved, 40);
  EXPECT_GT(proved_near, 20);
  EXPECT_THROW(scene.freeStepsMoving(q.data(), "middle", step.data(), cap), std::invalid_argument);
  step[0] = -0.01;
  EXPECT_THROW(scene.freeStepsMoving(q.data(), "right", step.data(), cap), std::invalid_argument);
}
