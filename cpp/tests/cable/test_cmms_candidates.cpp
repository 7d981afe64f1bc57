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
