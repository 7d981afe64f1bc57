// IK round trips: targets from FK of random in-limit configurations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tetherplan/model/ik_solver.hpp"
#include "tetherplan/util/rng.hpp"
#include "tetherplan/model/robot_model.hpp"

using namespace tetherplan;

namespace {

RobotModel nextage() {
  RobotModel model =
      RobotModel::fromUrdfFile(std::string(TETHERPLAN_MODELS_DIR) + "/nextage/nextage.urdf");
  for (const char* side : {"right", "left"}) {
    model.addArm(side, "CHEST_JOINT0_Link", side[0] == 'r' ? "RARM_TCP" : "LARM_TCP");
    ArmChain& arm = model.mutableArm(side);
    const double margin = 5.0 * M_PI / 180.0;
    arm.setPlanningLimits(arm.urdfLower().array() + margin, arm.urdfUpper().array() - margin);
  }
  return model;
}

}  // namespace

TEST(Ik, RoundTripsOnRandomReachablePoses) {
  RobotModel model = nextage();
  IkOptions options;
  for (const std::string side : {"right", "left"}) {
    const ArmChain& arm = model.arm(side);
    Rng rng(2024);
    int solved = 0;
    const int trials = 500;
    for (int t = 0; t < trials; ++t) {
      ArmVector q(arm.dof());
      for (int j = 0; j < arm.dof(); ++j) q[j] = rng.uniform(arm.lower()[j], arm.upper()[j]);
      const Eigen::Isometry3d target = arm.fk(q.data());
      const IkResult r = solveIk(arm, target, nullptr, Rng::derive(5, t), options);
      if (!r.success) continue;
      ++solved;
      EXPECT_TRUE(arm.withinLimits(r.q.data()));
      const auto err = poseError(arm.fk(r.q.data()), target);
      EXPECT_LE(err.head<3>().norm(), options.position_tolerance);
      EXPECT_LE(err.tail<3>().norm(), options.rotation_tolerance);
    }
    EXPECT_GE(solved, trials * 995 / 1000) << side;
  }
}

TEST(Ik, DeterministicForASeed) {
  RobotModel model = nextage();
  const ArmChain& arm = model.arm("right");
  ArmVector q(6);
  q << -0.3, -0.4, -1.9, 0.2, 0.3, 0.1;
  const Eigen::Isometry3d target = arm.fk(q.data());
  const IkResult a = solveIk(arm, target, nullptr, 42, IkOptions{});
  const IkResult b = solveIk(arm, target, nullptr, 42, IkOptions{});
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.attempts, b.attempts);
  EXPECT_EQ((a.q - b.q).norm(), 0.0);
}

TEST(Ik, SeedNearTheSolutionReturnsTheNearbyBranch) {
  RobotModel model = nextage();
  const ArmChain& arm = model.arm("left");
  ArmVector q(6);
  q << 0.4, -0.6, -1.7, 0.5, -0.4, 0.8;
  const Eigen::Isometry3d target = arm.fk(q.data());
  ArmVector seed = q;
  seed.array() += 0.05;
  const IkResult r = solveIk(arm, target, seed.data(), 1, IkOptions{});
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.attempts, 1);
  EXPECT_LT((r.q - q).norm(), 1e-3);
}

TEST(Ik, UnreachablePoseFailsCleanly) {
  RobotModel model = nextage();
  const ArmChain& arm = model.arm("right");
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 3.0, 0.0, 1.0;
  IkOptions options;
  options.max_attempts = 10;
  const IkResult r = solveIk(arm, far, nullptr, 0, options);
  EXPECT_FALSE(r.success);
  // Beyond the chain's reach: refused before any attempt.
  EXPECT_EQ(r.attempts, 0);
  EXPECT_TRUE(std::isnan(r.position_error));
  // Within reach but still unreachable (behind the chest): every attempt is made.
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation() = arm.firstAxisPoint() + Eigen::Vector3d(-0.5 * arm.reach(), 0.0, 0.0);
  EXPECT_EQ(solveIk(arm, behind, nullptr, 0, options).attempts, 10);
}

TEST(Ik, NoConfigurationReachesBeyondTheChainsReach) {
  RobotModel model = nextage();
  for (const char* name : {"right", "left"}) {
    const ArmChain& arm = model.arm(name);
    Rng rng(21);
    double farthest = 0.0;
    std::vector<double> q(arm.dof());
    for (int trial = 0; trial < 20000; ++trial) {
      for (int j = 0; j < arm.dof(); ++j) q[j] = rng.uniform(arm.urdfLower()[j], arm.urdfUpper()[j]);
      farthest = std::max(farthest, (arm.fk(q.data()).translation() - arm.firstAxisPoint()).norm());
    }
    EXPECT_LE(farthest, arm.reach()) << name;
    // Not a loose bound: the arm comes within 15 % of it.
    EXPECT_GT(farthest, 0.85 * arm.reach()) << name;
  }
}

TEST(Rng, ReproducibleAndUniform) {
  Rng a(9), b(9);
  double sum = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double x = a.uniform();
    EXPECT_EQ(x, b.uniform());
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
    sum += x;
  }
  EXPECT_NEAR(sum / 10000, 0.5, 0.02);
  EXPECT_NE(Rng::derive(1, 0), Rng::derive(1, 1));
}
