#include <gtest/gtest.h>

#include <cmath>

#include "scene_fixture.hpp"
#include "tetherplan/planning/plan_arm.hpp"

using namespace tetherplan;
using namespace tetherplan::testing;

namespace {

PlanRequest aroundAWall() {
  PlanRequest request;
  request.arm = "right";
  request.all_arms = home();
  request.start = {-0.8, -0.6, -1.6, 0.0, 0.3, 0.0};
  request.goal = {0.4, -0.6, -1.6, 0.0, 0.3, 0.0};
  request.time_limit = 5.0;
  request.seed = 11;
  return request;
}

void addWall(CollisionScene& scene) {
  // A block where the hand is halfway along the straight joint-space
  // segment, so that the direct motion collides and RRT-Connect must work.
  const PlanRequest request = aroundAWall();
  std::vector<double> middle(6);
  for (int j = 0; j < 6; ++j) middle[j] = 0.5 * (request.start[j] + request.goal[j]);
  const Eigen::Isometry3d hand = scene.model().arm("right").fk(middle.data());
  scene.addObject("wall", {Shape::box(Eigen::Vector3d(0.08, 0.08, 0.08))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(hand.translation())));
}

}  // namespace

TEST(Motion, PlansAValidDiscretisedPathAroundAWall) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  addWall(scene);
  const PlanRequest request = aroundAWall();
  const PlanResult result = planArm(scene, request);
  ASSERT_TRUE(result.success) << result.reason;
  EXPECT_EQ(result.status, PlanStatus::Ok);
  EXPECT_FALSE(result.direct);
  ASSERT_GE(result.path.size(), 2u);
  EXPECT_EQ(result.path.front(), request.start);
  std::vector<double> all = request.all_arms;
  for (size_t i = 0; i < result.path.size(); ++i) {
    std::copy(result.path[i].begin(), result.path[i].end(), all.begin());
    EXPECT_TRUE(scene.isValid(all.data(), CablePolyline{})) << "state " << i;
    if (i > 0) {
      for (int j = 0; j < 6; ++j) {
        EXPECT_LE(std::abs(result.path[i][j] - result.path[i - 1][j]), request.resolution + 1e-12);
      }
    }
  }
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(result.path.back()[j], request.goal[j], 1e-12);
}

TEST(Motion, SameSeedSamePath) {
  CollisionScene a(nextageModel()), b(nextageModel());
  for (CollisionScene* scene : {&a, &b}) {
    addRobotGeometry(*scene);
    addWall(*scene);
  }
  const PlanResult first = planArm(a, aroundAWall());
  PlanRequest other = aroundAWall();
  other.seed = 99;
  planArm(b, other);  // unrelated query in between
  const PlanResult second = planArm(b, aroundAWall());
  ASSERT_TRUE(first.success && second.success);
  EXPECT_EQ(first.path, second.path);
}

TEST(Motion, FailuresSayWhy) {
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  addWall(scene);
  PlanRequest request = aroundAWall();
  request.goal[2] = 0.5;  // JOINT2 only bends one way
  PlanResult r = planArm(scene, request);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, PlanStatus::GoalOutOfLimits);
  EXPECT_NE(r.reason.find("goal is outside the planning limits: joint RARM_JOINT2"), std::string::npos) << r.reason;
  request = aroundAWall();
  for (int j = 0; j < 6; ++j) request.start[j] = 0.5 * (request.start[j] + request.goal[j]);  // in the wall
  r = planArm(scene, request);
  EXPECT_EQ(r.status, PlanStatus::StartInCollision);
  EXPECT_NE(r.reason.find("start is in collision: "), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("wall"), std::string::npos) << r.reason;
  request = aroundAWall();
  request.time_limit = 1e-9;
  r = planArm(scene, request);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, PlanStatus::NoPath);
  EXPECT_NE(r.reason.find(" tree nodes / 1e-09 s (RRT-Connect)"), std::string::npos) << r.reason;
}

TEST(Motion, TheCableBehindTheToolMayTakeAnyOfItsStretches) {
  // A crate where the stretch along the tail normal ends at the start: that
  // stretch alone blocks the start; with a sideways stretch besides, one of
  // the two is clear and the motion is planned; a lowest slider height above
  // both stretches' ends blocks the start again, and the reason says so.
  CollisionScene scene(nextageModel());
  addRobotGeometry(scene);
  PlanRequest request;
  request.arm = "right";
  request.all_arms = home();
  request.start.assign(request.all_arms.begin(), request.all_arms.begin() + 6);
  request.goal = request.start;
  request.goal[0] += 0.15;
  request.goal[1] -= 0.1;
  request.goal[2] += 0.1;
  request.cable_length = 0.12;
  request.cable_tail_in_tcp = Eigen::Vector3d(0.0, 0.0, 0.05);
  request.cable_normal_in_tcp = Eigen::Vector3d::UnitZ();
  const Eigen::Isometry3d tcp = scene.model().arm("right").fk(request.start.data());
  request.cable_anchor = tcp.translation() + Eigen::Vector3d(0.0, 0.0, 0.6);
  scene.addObject("crate", {Shape::box(Eigen::Vector3d(0.05, 0.05, 0.05))}, {Eigen::Isometry3d::Identity()},
                  Eigen::Isometry3d(Eigen::Translation3d(tcp * Eigen::Vector3d(0.0, 0.0, 0.17))));
  PlanResult r = planArm(scene, request);
  EXPECT_EQ(r.status, PlanStatus::StartInCollision);
  EXPECT_NE(r.reason.find("crate"), std::string::npos) << r.reason;
  request.cable_alternatives_in_tcp = {Eigen::Vector3d(0.0, 0.12, 0.0)};
  r = planArm(scene, request);
  ASSERT_TRUE(r.success) << r.reason;
  request.cable_min_slider_z = 5.0;
  r = planArm(scene, request);
  EXPECT_EQ(r.status, PlanStatus::StartInCollision);
  EXPECT_NE(r.reason.find("below the slider's lowest height"), std::string::npos) << r.reason;
}
