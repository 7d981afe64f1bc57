#include <gtest/gtest.h>

#include <cmath>

#include "tetherplan/cable/laid_cable.hpp"

using namespace tetherplan;

namespace {

constexpr double kFloor = 0.9;

double length(const std::vector<Eigen::Vector3d>& points, size_t from = 0) {
  double total = 0.0;
  for (size_t k = from + 1; k < points.size(); ++k) total += (points[k] - points[k - 1]).norm();
  return total;
}

// A cable laid straight along +x on the floor from x = 0.5 to F at x = 1.0.
std::vector<Eigen::Vector3d> laidStraight() {
  return {Eigen::Vector3d(0.5, 0, kFloor), Eigen::Vector3d(0.75, 0, kFloor), Eigen::Vector3d(1.0, 0, kFloor)};
}

LaidCableOptions options() {
  LaidCableOptions o;
  o.floor_z = kFloor;
  o.exit_length = 0.0;
  o.tail_slack = 0.0;
  o.points = 200;
  return o;
}

}  // namespace

TEST(LaidCable, TouchdownLengthIsTheCatenarysArcByHand) {
  // z = a (cosh(x / a) - 1) with a = 1: at x = 1 the height is cosh 1 - 1
  // and the arc from the vertex sinh 1.
  EXPECT_NEAR(touchdownLength(std::cosh(1.0) - 1.0, 1.0), std::sinh(1.0), 1e-9);
  EXPECT_NEAR(touchdownLength(0.3, 0.0), 0.3, 1e-12);   // straight down
  EXPECT_NEAR(touchdownLength(0.0, 0.4), 0.4, 1e-12);   // lying flat
}

TEST(LaidCable, KeepsItsLengthAndLiesWhereItWasLaid) {
  // The slider 0.3 m above the floor, over x = 0.3, T 0.1 m above it; then it
  // moves a little away from F: the cable peels off the table, and the
  // cable beyond the new touch-down point has not moved.
  const double total = 1.2;
  std::vector<Eigen::Vector3d> tails, sliders, exits;
  for (double x : {0.30, 0.28, 0.26}) {
    sliders.emplace_back(x, 0.0, kFloor + 0.3);
    tails.emplace_back(x, 0.0, kFloor + 0.4);
    exits.emplace_back(0.0, 0.0, -1.0);
  }
  const auto laid = layCable(tails, sliders, exits, laidStraight(), total, options());
  ASSERT_EQ(laid.size(), 3u);
  for (size_t i = 0; i < laid.size(); ++i) {
    EXPECT_NEAR((laid[i][1] - sliders[i]).norm(), 0.0, 1e-12);             // through the slider
    EXPECT_NEAR((laid[i].back() - Eigen::Vector3d(1.0, 0, kFloor)).norm(), 0.0, 1e-12);  // ends at F
    // S -> F keeps the cable's length, but for what resampling it evenly
    // cuts off the fold where cable let down past the foot lies back.
    EXPECT_NEAR(length(laid[i], 1), total - 0.1, 6e-3);
    for (const auto& p : laid[i]) EXPECT_GE(p.z(), kFloor - 1e-9);
  }
  // Every point of the last state on the floor lies on the first state's
  // lying run, x from its touch-down point to F, y = 0.
  for (const auto& p : laid[2]) {
    if (p.z() < kFloor + 1e-9) EXPECT_NEAR(p.y(), 0.0, 1e-9);
  }
}

TEST(LaidCable, CableLetDownFallsTowardsTheSlidersFootAndStaysThere) {
  // Lowered straight down, the slider lays the cable it no longer lifts
  // towards its foot; moved sideways afterwards, that laid cable stays put:
  // the shape depends on the motion, not on where the slider ends.
  const double total = 1.2;
  std::vector<Eigen::Vector3d> tails, sliders, exits;
  const auto add = [&](double x, double y, double z) {
    sliders.emplace_back(x, y, z);
    tails.emplace_back(x, y, z + 0.1);
    exits.emplace_back(0.0, 0.0, -1.0);
  };
  add(0.30, 0.0, kFloor + 0.3);
  add(0.30, 0.0, kFloor + 0.1);   // lowered: cable laid along y = 0 towards x = 0.3
  add(0.30, 0.05, kFloor + 0.1);  // then 5 cm aside
  const auto laid = layCable(tails, sliders, exits, laidStraight(), total, options());
  const auto on_floor = [](const std::vector<Eigen::Vector3d>& cable) {
    double total = 0.0;
    for (size_t k = 2; k < cable.size(); ++k) {
      if (cable[k].z() < kFloor + 1e-9 && cable[k - 1].z() < kFloor + 1e-9) total += (cable[k] - cable[k - 1]).norm();
    }
    return total;
  };
  const auto lying = [](const std::vector<Eigen::Vector3d>& cable) {
    double nearest = 1e9;
    for (const auto& p : cable) if (p.z() < kFloor + 1e-9) nearest = std::min(nearest, p.x());
    return nearest;
  };
  // Let down 0.2 m, about that much more cable lies on the floor.
  EXPECT_GT(on_floor(laid[1]), on_floor(laid[0]) + 0.15);
  // The lying cable of state 2 runs on y = 0 (where it was laid) beyond its
  // touch-down point: moving aside only tilted the hanging stretch.
  int on_the_old_line = 0;
  for (const auto& p : laid[2]) {
    if (p.z() < kFloor + 1e-9 && p.x() > lying(laid[2]) + 0.02) {
      EXPECT_NEAR(p.y(), 0.0, 1e-9);
      ++on_the_old_line;
    }
  }
  EXPECT_GT(on_the_old_line, 10);
  // Going straight to state 2's slider gives another shape: history counts.
  const auto direct = layCable({tails[0], tails[2]}, {sliders[0], sliders[2]}, {exits[0], exits[2]}, laidStraight(),
                               total, options());
  double apart = 0.0;
  for (size_t k = 0; k < direct[1].size(); ++k) apart = std::max(apart, (direct[1][k] - laid[2][k]).norm());
  EXPECT_GT(apart, 0.01);
}

TEST(LaidCable, PulledOffTheTableItHangsFromTheSliderToTheFixedEnd) {
  // 0.3 m above the floor and 1 m from F, a slider with 1.05 m of cable
  // beyond it: more than the straight 1.044 m, less than the 1.059 m the
  // catenary touching down at F would need, so none of it rests on the
  // floor between S and F, and it keeps its length.
  const double beyond = 1.05, total = 0.1 + beyond;
  const std::vector<Eigen::Vector3d> tails{{0.3, 0, kFloor + 0.4}, {0.0, 0, kFloor + 0.4}};
  const std::vector<Eigen::Vector3d> sliders{{0.3, 0, kFloor + 0.3}, {0.0, 0, kFloor + 0.3}};
  const std::vector<Eigen::Vector3d> exits{{0, 0, -1}, {0, 0, -1}};
  EXPECT_GT(touchdownLength(0.3, 1.0), beyond);
  EXPECT_LT((sliders[1] - Eigen::Vector3d(1.0, 0, kFloor)).norm(), beyond);
  const auto laid = layCable(tails, sliders, exits, laidStraight(), total, options());
  EXPECT_NEAR(length(laid[1], 1), beyond, 2e-3);
  for (size_t k = 1; k + 1 < laid[1].size(); ++k) EXPECT_GT(laid[1][k].z(), kFloor + 1e-6);
}

TEST(LaidCable, BadInputIsNamed) {
  const std::vector<Eigen::Vector3d> one{{0.3, 0, 1.3}}, two{{0.3, 0, 1.3}, {0.3, 0, 1.3}};
  EXPECT_THROW(layCable(one, two, two, laidStraight(), 1.0, options()), std::invalid_argument);
  EXPECT_THROW(layCable(one, one, one, {}, 1.0, options()), std::invalid_argument);
  const std::vector<Eigen::Vector3d> nan{{0.3, 0, std::nan("")}};
  EXPECT_THROW(layCable(one, nan, one, laidStraight(), 1.0, options()), std::invalid_argument);
  const std::vector<Eigen::Vector3d> tail{{0.3, 0, 2.5}};
  EXPECT_THROW(layCable(tail, one, one, laidStraight(), 1.0, options()), std::invalid_argument);  // T -> S too long
}
