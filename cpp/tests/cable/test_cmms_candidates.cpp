#include <gtest/gtest.h>

#include "tetherplan/cable/cmms_candidates.hpp"

using namespace tetherplan;

TEST(Cmms, SliderPositionIsEq5WithTheLift) {
  // Tool hanging tail up: tool x along world -z, so υ = -x_tool points up.
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.linear() << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  tool.translation() << 0.45, 0.0, 1.19;
  const Eigen::Vector3d tail(-0.11, 0, 0), normal(-1, 0, 0);
  const Eigen::Vector3d p = sliderPosition(tool, tail, normal, 0.12, 0.947);
  EXPECT_NEAR((p - Eigen::Vector3d(0.45, 0.0, 1.30 + 0.12)).norm(), 0.0, 1e-12);
  // Tail pointing down towards the table: the candidate would sink below
  // z_min and is lifted straight up to it.
  tool.linear() << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  tool.translation() << 0.45, 0.0, 1.10;
  const Eigen::Vector3d low = sliderPosition(tool, tail, normal, 0.12, 0.947);
  EXPECT_NEAR(low.x(), 0.45, 1e-12);
  EXPECT_NEAR(low.z(), 0.947, 1e-12);  // 1.10 - 0.11 - 0.12 = 0.87 < z_min
}

// Hand-computed: T at the origin, the anchor 1 m straight up, S 0.12 m
// straight down (the cable folded back on itself, 180 deg). Bounded at
// 110 deg, S turns about T in a vertical plane, 0.12 m from T; its fold is
// 110 deg, so the angle between T -> S and straight down, theta, satisfies
// 180 - theta + asin(0.12 sin(theta) / |B - S|) = 110: the triangle T, S, B's
// angles, 180 - theta at T and 180 - 110 at S, add up to 180 with the one at B.
TEST(CmmsCandidates, FoldIsBoundedByTurningTheSliderAboutTheTail) {
  const Eigen::Vector3d tail(0, 0, 0), anchor(0, 0, 1);
  const Eigen::Vector3d down(0, 0, -0.12);
  const double bound = 110.0 * M_PI / 180.0;
  const Eigen::Vector3d s = boundFold(tail, down, anchor, bound);
  EXPECT_NEAR(s.norm(), 0.12, 1e-12);
  const Eigen::Vector3d in = s.normalized(), out = (anchor - s).normalized();
  EXPECT_NEAR(std::acos(in.dot(out)), bound, 1e-9);
  const double theta = std::acos(-in.z());
  const double at_b = std::asin(0.12 * std::sin(theta) / (anchor - s).norm());
  EXPECT_NEAR(M_PI - theta + at_b, bound, 1e-9);
  // A fold within the bound is left alone.
  const Eigen::Vector3d sideways(0.12, 0, 0);
  EXPECT_EQ(boundFold(tail, sideways, anchor, bound), sideways);
  // A generic case: still 0.12 from T, in the plane of T, S and the anchor.
  const Eigen::Vector3d oblique(0.05, -0.03, -0.1);
  const Eigen::Vector3d t = boundFold(tail, oblique, anchor, bound);
  EXPECT_NEAR(t.norm(), oblique.norm(), 1e-12);
  EXPECT_NEAR(t.dot(oblique.cross(anchor - tail)), 0.0, 1e-12);
  EXPECT_NEAR(std::acos(t.normalized().dot((anchor - t).normalized())), bound, 1e-9);
}
