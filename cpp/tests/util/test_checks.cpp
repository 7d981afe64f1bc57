#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "tetherplan/util/checks.hpp"

using namespace tetherplan;

namespace {

std::string messageOf(void (*call)()) {
  try {
    call();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Checks, FiniteRowsNameTheRow) {
  const double values[6] = {0, 1, 2, 3, NAN, 5};
  EXPECT_NO_THROW(requireFiniteRows(values, 2, 2, "qs"));
  try {
    requireFiniteRows(values, 3, 2, "qs");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "qs row 2 contains NaN or inf");
  }
}

TEST(Checks, VectorSizeAndFinite) {
  EXPECT_EQ(messageOf([] { requireFiniteVector({1.0, 2.0}, 3, "start"); }), "start needs 3 values, got 2");
  EXPECT_EQ(messageOf([] { requireFiniteVector({1.0, INFINITY}, 2, "start"); }), "start contains NaN or inf");
  EXPECT_EQ(messageOf([] { requirePositive(0.0, "radius"); }).rfind("radius must be a positive", 0), 0u);
}

TEST(Checks, RigidTransforms) {
  double m[16] = {1, 0, 0, 0.5, 0, 1, 0, -0.25, 0, 0, 1, 2, 0, 0, 0, 1};
  EXPECT_EQ(rigidProblem(m), RigidProblem::None);
  const Eigen::Isometry3d pose = rigidFromRowMajor(m, "pose");
  EXPECT_EQ(pose.translation(), Eigen::Vector3d(0.5, -0.25, 2));
  m[15] = 2.0;
  EXPECT_EQ(rigidProblem(m), RigidProblem::BottomRow);
  m[15] = 1.0;
  m[0] = -1.0;  // a reflection
  EXPECT_EQ(rigidProblem(m), RigidProblem::NotRotation);
  m[0] = 1.1;
  EXPECT_EQ(rigidProblem(m), RigidProblem::NotRotation);
  m[0] = NAN;
  EXPECT_EQ(rigidProblem(m), RigidProblem::NotFinite);
  EXPECT_THROW(rigidFromRowMajor(m, "pose"), std::invalid_argument);
}
