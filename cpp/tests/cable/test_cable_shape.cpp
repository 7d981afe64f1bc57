#include <gtest/gtest.h>

#include <cmath>

#include "tetherplan/cable/cable_shape.hpp"

using namespace tetherplan;

namespace {

double polylineLength(const std::vector<Eigen::Vector3d>& points) {
  double total = 0.0;
  for (size_t k = 1; k < points.size(); ++k) total += (points[k] - points[k - 1]).norm();
  return total;
}

}  // namespace

TEST(CableShape, LevelCatenaryHasTheHandComputedSag) {
  // Span 1, length 1.2, both ends at z = 1: a solves 1.2 = 2 a sinh(1 / 2a);
  // found here by Newton's method from a = 0.5 (independent of the
  // bisection in the code); the sag is a (cosh(1 / 2a) - 1).
  double a = 0.5;
  for (int i = 0; i < 100; ++i) {
    const double f = 2 * a * std::sinh(0.5 / a) - 1.2;
    const double df = 2 * std::sinh(0.5 / a) - (1.0 / a) * std::cosh(0.5 / a);
    a -= f / df;
  }
  const double sag = a * (std::cosh(0.5 / a) - 1.0);
  const auto curve = catenary({0, 0, 1}, {1, 0, 1}, 1.2, 101, -1e9);
  EXPECT_NEAR(curve[50].z(), 1.0 - sag, 1e-9);
  EXPECT_NEAR(curve[50].x(), 0.5, 1e-12);
  EXPECT_NEAR(polylineLength(curve), 1.2, 2e-4);  // chords of a finely sampled curve
}

TEST(CableShape, SlopedCatenaryKeepsItsLengthAndEnds) {
  const Eigen::Vector3d from(0.4, 0.1, 1.4), to(0.19, -0.45, 0.907);
  const double length = 1.1;
  const auto curve = catenary(from, to, length, 2001, -1e9);
  EXPECT_EQ((curve.front() - from).norm(), 0.0);
  EXPECT_EQ((curve.back() - to).norm(), 0.0);
  EXPECT_NEAR(polylineLength(curve), length, 1e-5);
  // It hangs: its lowest point is below both ends.
  double lowest = 1e9;
  for (const auto& p : curve) lowest = std::min(lowest, p.z());
  EXPECT_LT(lowest, to.z());
}

TEST(CableShape, TautCableIsStraightAndTheFloorHoldsItUp) {
  const auto taut = catenary({0, 0, 1}, {1, 0, 1.5}, 1.0, 5, -1e9);  // shorter than the distance
  for (int k = 0; k < 5; ++k) EXPECT_NEAR((taut[k] - Eigen::Vector3d(0.25 * k, 0, 1 + 0.125 * k)).norm(), 0.0, 1e-12);
  const auto lying = catenary({0, 0, 1.2}, {1, 0, 0.91}, 2.0, 21, 0.90);
  for (size_t k = 1; k + 1 < lying.size(); ++k) EXPECT_GE(lying[k].z(), 0.90);
  int on_floor = 0;
  for (const auto& p : lying) on_floor += p.z() == 0.90;
  EXPECT_GT(on_floor, 3);
}

TEST(CableShape, ASlackCableTouchesDownAndLiesOnKeepingItsLength) {
  // From 0.5 above the floor to a point on it 1.0 away, 1.3 of cable: it
  // hangs to the floor and lies on to the end. Independently of the code's
  // bisection: the hanging part is a catenary with its vertex on the floor,
  // s - x = 0.3 and a (cosh(x / a) - 1) = 0.5, solved here by Newton's
  // method on a; the touch-down is x from the start.
  const double h = 0.5, excess = 0.3;
  double a = 0.3;
  for (int i = 0; i < 100; ++i) {
    const auto g = [h](double b) { const double s = std::sqrt(h * h + 2 * b * h); return s - b * std::asinh(s / b); };
    const double d = 1e-7 * a;
    a -= (g(a) - excess) / ((g(a + d) - g(a - d)) / (2 * d));
  }
  const double x = a * std::acosh(1.0 + h / a);
  const Eigen::Vector3d from(0, 0, 1.4), to(1.0, 0, 0.9);
  const auto curve = catenary(from, to, 1.3, 2001, 0.9);
  EXPECT_EQ((curve.front() - from).norm(), 0.0);
  EXPECT_EQ((curve.back() - to).norm(), 0.0);
  EXPECT_NEAR(polylineLength(curve), 1.3, 1e-4);
  for (const auto& p : curve) {
    EXPECT_GE(p.z(), 0.9 - 1e-12);
    const double expected = p.x() < x ? 0.9 + a * (std::cosh((x - p.x()) / a) - 1.0) : 0.9;
    EXPECT_NEAR(p.z(), expected, 1e-6) << "at x = " << p.x();
  }
  // Clipped at the floor instead, the curve would have lost cable: the old
  // free catenary between the ends dips below the floor.
  EXPECT_GT(x, 0.1);
  EXPECT_LT(x, 1.0);
}

// A cable only just slack, its far end on the floor: the free curve dips a
// little below the floor, but there is too little cable for a hanging part
// to touch down before the end. It is never drawn longer than it is (the
// bug was a first segment dropping from the start to a curve through the
// end), and it is lifted onto the floor, not through it.
TEST(CableShape, ANearlyTautCableToTheFloorIsNeverLongerThanItIs) {
  const Eigen::Vector3d to(0.79, 0.45, 0.907);
  const double floor_z = 0.904;
  for (double slack : {1e-4, 1e-3, 2.6e-3, 1e-2, 3e-2}) {
    for (double height : {0.01, 0.05, 0.2}) {
      const Eigen::Vector3d from(0.2, -0.33, floor_z + height);
      const double length = (to - from).norm() + slack;
      const auto curve = catenary(from, to, length, 11, floor_z);
      EXPECT_LE(polylineLength(curve), length + 1e-9) << "slack " << slack << " height " << height;
      EXPECT_EQ((curve.front() - from).norm(), 0.0);
      EXPECT_EQ((curve.back() - to).norm(), 0.0);
      for (const auto& p : curve) EXPECT_GE(p.z(), floor_z - 1e-12);
    }
  }
}

TEST(CableShape, ThroughSliderBalancerAndFixedEnd) {
  const Eigen::Vector3d tail(0.45, 0, 1.3), slider(0.45, 0, 1.42), anchor(0.19, -0.45, 0.907);
  CableShapeOptions balancer;
  EXPECT_EQ(cableThroughSlider(tail, slider, anchor, balancer).size(), 3u);
  CableShapeOptions fixed;
  fixed.fixed_end = true;
  fixed.length = 1.5;
  fixed.slack_points = 12;
  const auto cable = cableThroughSlider(tail, slider, anchor, fixed);
  ASSERT_EQ(static_cast<int>(cable.size()), cablePointCount(fixed));
  EXPECT_EQ((cable[0] - tail).norm(), 0.0);
  EXPECT_EQ((cable[1] - slider).norm(), 0.0);
  EXPECT_EQ((cable.back() - anchor).norm(), 0.0);
  fixed.catenary = false;
  const auto straight = cableThroughSlider(tail, slider, anchor, fixed);
  for (size_t k = 1; k < straight.size(); ++k) {
    const double t = static_cast<double>(k - 1) / (straight.size() - 2);
    EXPECT_NEAR((straight[k] - (slider + t * (anchor - slider))).norm(), 0.0, 1e-12);
  }
}

TEST(CableShape, FoldAtSliderIsTheTurnBetweenTheStretches) {
  const Eigen::Vector3d tail(0, 0, 1), slider(0, 0, 0.9);  // T -> S straight down
  EXPECT_NEAR(foldAtSlider({tail, slider, Eigen::Vector3d(0, 0, 0.5)}), 0.0, 1e-12);
  EXPECT_NEAR(foldAtSlider({tail, slider, Eigen::Vector3d(1, 0, 0.9)}), M_PI / 2, 1e-12);
  // Up to a balancer 1 m over and 1 m up: 135 degrees.
  EXPECT_NEAR(foldAtSlider({tail, slider, Eigen::Vector3d(1, 0, 1.9)}), 3 * M_PI / 4, 1e-12);
  EXPECT_NEAR(foldAtSlider({tail, slider, Eigen::Vector3d(0, 0, 2.0)}), M_PI, 1e-12);
  EXPECT_EQ(foldAtSlider({tail, tail, Eigen::Vector3d(0, 0, 2.0)}), 0.0);  // no stretch, no turn
  EXPECT_EQ(foldAtSlider({tail, slider}), 0.0);
}
