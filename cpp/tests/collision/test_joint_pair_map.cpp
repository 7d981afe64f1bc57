// JointPairMap against distances worked out by hand: a planar arm of two
// turning joints whose tip, a small ball, passes by a fixed ball. The map
// must never bound the distance from above, and must fall short of it by
// no more than twice the loss it says it subtracts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "joint_pair_map.hpp"
#include "tetherplan/util/rng.hpp"

using namespace tetherplan;

namespace {

constexpr double kUpperArm = 0.30, kForearm = 0.20, kTipRadius = 0.02;
constexpr double kBallX = 0.35, kBallY = 0.15, kBallRadius = 0.05;

// The tip ball's distance from the fixed ball, 0 where they overlap.
double handDistance(double q1, double q2) {
  const double x = kUpperArm * std::cos(q1) + kForearm * std::cos(q1 + q2);
  const double y = kUpperArm * std::sin(q1) + kForearm * std::sin(q1 + q2);
  return std::max(0.0, std::hypot(x - kBallX, y - kBallY) - kTipRadius - kBallRadius);
}

std::vector<JointPairAxis> planarAxes() {
  // Slots 3 and 5 of a longer configuration: the map reads only its own.
  JointPairAxis shoulder{3, -1.2, 1.4, kUpperArm + kForearm + kTipRadius};
  JointPairAxis elbow{5, -2.0, 2.5, kForearm + kTipRadius};
  return {shoulder, elbow};
}

}  // namespace

TEST(JointPairMap, BoundsAPlanarArmsDistanceFromBelow) {
  int calls = 0;
  const JointPairMap map(planarAxes(), 0.003, 4096, [&](const double* v) {
    ++calls;
    return handDistance(v[0], v[1]);
  });
  EXPECT_EQ(calls, map.points());
  EXPECT_LE(map.points(), 4096);
  EXPECT_LT(map.worstLoss(), 0.02);
  Rng rng(11);
  int decided = 0, close = 0;
  double q[7] = {9, 9, 9, 0, 9, 0, 9};
  for (int trial = 0; trial < 20000; ++trial) {
    // A little beyond the limits too: the bound still holds there.
    q[3] = rng.uniform(-1.3, 1.5);
    q[5] = rng.uniform(-2.1, 2.6);
    const double truth = handDistance(q[3], q[5]);
    const double bound = map.lowerBound(q);
    ASSERT_LE(bound, truth + 1e-12) << q[3] << " " << q[5];
    const bool inside = q[3] >= -1.2 && q[3] <= 1.4 && q[5] >= -2.0 && q[5] <= 2.5;
    if (inside) ASSERT_GE(bound, truth - 2.0 * map.worstLoss() - 1e-12);
    decided += bound > 0.0;
    close += truth > 0.0 && truth < 0.02;
  }
  // The case covers both sides: most states decided, many close to the ball.
  EXPECT_GT(decided, 15000);
  EXPECT_GT(close, 200);
}

TEST(JointPairMap, OneJointAndItsBounds) {
  JointPairAxis elbow{0, -2.0, 2.5, kForearm + kTipRadius};
  const JointPairMap map({elbow}, 0.001, 100000, [](const double* v) { return handDistance(0.4, v[0]); });
  Rng rng(12);
  for (int trial = 0; trial < 5000; ++trial) {
    const double q = rng.uniform(-2.0, 2.5);
    const double truth = handDistance(0.4, q);
    ASSERT_LE(map.lowerBound(&q), truth + 1e-12);
    ASSERT_GE(map.lowerBound(&q), truth - 2.0 * map.worstLoss() - 1e-12);
  }
  EXPECT_LE(map.worstLoss(), 0.001 + 1e-6);
}

TEST(JointPairMap, RefusesWhatItCannotBound) {
  auto zero = [](const double*) { return 0.0; };
  EXPECT_THROW(JointPairMap({}, 0.003, 10, zero), std::invalid_argument);
  JointPairAxis endless{0, 0.0, INFINITY, 0.1};
  EXPECT_THROW(JointPairMap({endless}, 0.003, 10, zero), std::invalid_argument);
  JointPairAxis fine{0, 0.0, 1.0, 0.1};
  EXPECT_THROW(JointPairMap({fine, fine, fine}, 0.003, 10, zero), std::invalid_argument);
  EXPECT_THROW(JointPairMap({fine}, 0.0, 10, zero), std::invalid_argument);
}
