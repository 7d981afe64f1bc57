#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tetherplan/cable/cable_shape.hpp"
#include "tetherplan/cable/rope_cable.hpp"

using namespace tetherplan;
using Eigen::Vector3d;

namespace {

constexpr double kTableTop = 0.9;

double length(const std::vector<Vector3d>& points) {
  double total = 0.0;
  for (size_t k = 1; k < points.size(); ++k) total += (points[k] - points[k - 1]).norm();
  return total;
}

double distanceToPolyline(const Vector3d& p, const std::vector<Vector3d>& line) {
  double best = 1e300;
  for (size_t k = 1; k < line.size(); ++k) {
    const Vector3d d = line[k] - line[k - 1];
    const double t = std::clamp((p - line[k - 1]).dot(d) / d.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (line[k - 1] + t * d - p).norm());
  }
  return best;
}

// A table whose top is at kTableTop, large enough for every case.
RopeBox table() {
  RopeBox box;
  box.pose.translation() = Vector3d(0.5, 0.0, kTableTop - 0.05);
  box.half = Vector3d(1.0, 1.0, 0.05);
  return box;
}

RopeMotion still(const Vector3d& tail, size_t states) {
  RopeMotion motion;
  motion.tails.assign(states, tail);
  motion.sliders.assign(states, Eigen::Isometry3d::Identity());
  motion.slider_modes.assign(states, RopeSlider::kNone);
  return motion;
}

RopeOptions lightOptions() {
  RopeOptions o;
  o.radius = 0.0;  // the cable's centre lies on the table top
  return o;
}

}  // namespace

TEST(RopeCable, AHangingChainSettlesIntoTheCatenaryOfItsLength) {
  const Vector3d tail(0.3, 0.0, 1.3), anchor(0.9, 0.0, 1.3);
  const double cable = 0.8, half_gap = 0.3;
  const double drop = std::sqrt(0.4 * 0.4 - half_gap * half_gap);
  const std::vector<Vector3d> layout{tail, 0.5 * (tail + anchor) - Vector3d(0, 0, drop), anchor};
  const RopeResult out = carryRope(layout, 0.02, still(tail, 100), {table()}, lightOptions());
  const auto& settled = out.points.back();
  EXPECT_NEAR(length(settled), cable, 1e-3);
  const auto expected = catenary(tail, anchor, cable, 200, -1e9);
  for (const Vector3d& p : settled) EXPECT_LT(distanceToPolyline(p, expected), 2e-3);
  for (int link : out.clamped_link) EXPECT_EQ(link, -1);  // no slider on it
}

TEST(RopeCable, FrictionHoldsTheLyingCableWhereLiftingTheEndPullsLessThanItHolds) {
  // On the table from T at x = 0 by way of a loop through (0.25, 0.25) and
  // (0.5, 0) on to F at x = 1, 0.2 m of slack; T then rises by 0.1 m and
  // the cable peels off the table near it. The pull where it touches down
  // is small beside what friction holds along the rest (a quarter of its
  // weight): the stretch from 0.6 to 0.85 m along the cable must not move.
  // Without friction the loop straightens and drags it towards T.
  const Vector3d tail(0.0, 0.0, kTableTop), anchor(1.0, 0.0, kTableTop);
  const std::vector<Vector3d> layout{tail, Vector3d(0.25, 0.25, kTableTop), Vector3d(0.5, 0.0, kTableTop), anchor};
  RopeMotion motion = still(tail, 60);
  for (size_t i = 0; i < 60; ++i) motion.tails[i].z() += 0.1 * std::min(1.0, i / 40.0);
  const auto stretch_moved = [&](double friction) {
    RopeOptions o = lightOptions();
    o.friction = friction;
    const RopeResult out = carryRope(layout, 0.02, motion, {table()}, o);
    double moved = 0.0, along = 0.0;
    const auto& first = out.points.front();
    for (size_t j = 1; j < first.size(); ++j) {
      along += (first[j] - first[j - 1]).norm();
      if (along >= 0.6 && along <= 0.85) moved = std::max(moved, (out.points.back()[j] - first[j]).norm());
    }
    return moved;
  };
  EXPECT_LT(stretch_moved(0.25), 1e-3);
  EXPECT_GT(stretch_moved(0.0), 0.01);
}

TEST(RopeCable, TheCableRunsThroughTheBoreWithinItsClearance) {
  // The cable hangs between two points below a bore that rises by 0.2 m.
  const Vector3d tail(0.3, 0.0, 1.2), anchor(0.9, 0.0, 1.2);
  const std::vector<Vector3d> layout{tail, Vector3d(0.6, 0.0, 1.0), anchor};
  RopeMotion motion = still(tail, 80);
  for (size_t i = 0; i < motion.tails.size(); ++i) {
    Eigen::Isometry3d bore = Eigen::Isometry3d::Identity();
    bore.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();  // axis along x
    bore.translation() = Vector3d(0.6, 0.0, 1.0 + 0.2 * std::min(1.0, i / 60.0));
    motion.sliders[i] = bore;
    motion.slider_modes[i] = RopeSlider::kBore;
  }
  RopeOptions o = lightOptions();
  const RopeResult out = carryRope(layout, 0.02, motion, {table()}, o);
  for (size_t i = 0; i < out.points.size(); ++i) {
    const auto& points = out.points[i];
    const Vector3d centre = motion.sliders[i].translation();
    double nearest = 1e300;
    for (size_t k = 1; k < points.size(); ++k) {
      const double a = points[k - 1].x() - centre.x(), b = points[k].x() - centre.x();
      if ((a > 0) == (b > 0)) continue;
      const Vector3d crossing = points[k - 1] + a / (a - b) * (points[k] - points[k - 1]);
      nearest = std::min(nearest, (crossing - centre).norm());
    }
    EXPECT_LT(nearest, o.bore_clearance + 1e-3) << "state " << i << " crossing " << nearest;
  }
  EXPECT_NEAR(length(out.points.back()), length(out.points.front()), 1e-4);  // the links kept their length
}

TEST(RopeCable, ALetGoSliderWeighsTheCableDown) {
  const Vector3d tail(0.3, 0.0, 1.3), anchor(0.9, 0.0, 1.3);
  // Threaded through the bore at 1.25, slack hanging on both sides of it.
  const std::vector<Vector3d> layout{tail, Vector3d(0.45, 0.0, 1.1), Vector3d(0.6, 0.0, 1.25),
                                     Vector3d(0.75, 0.0, 1.1), anchor};
  RopeMotion motion = still(tail, 60);
  Eigen::Isometry3d bore = Eigen::Isometry3d::Identity();
  bore.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
  bore.translation() = Vector3d(0.6, 0.0, 1.25);
  for (size_t i = 0; i < motion.tails.size(); ++i) {
    motion.sliders[i] = bore;
    motion.slider_modes[i] = i < 20 ? RopeSlider::kBore : RopeSlider::kClamped;
  }
  const RopeResult held = carryRope(layout, 0.02, motion, {table()}, lightOptions());
  const auto lowest = [](const std::vector<Vector3d>& points) {
    double z = 1e300;
    for (const Vector3d& p : points) z = std::min(z, p.z());
    return z;
  };
  // Let go, the slider's weight (about the cable's own) pulls the middle
  // down towards the bottom of the V the cable's length makes over the
  // 0.6 m gap: lower than the cable alone hangs (its catenary), and lower
  // than the bore held it.
  const double cable = length(layout), v_bottom = 1.3 - std::sqrt(0.25 * cable * cable - 0.09);
  const double alone = lowest(catenary(tail, anchor, cable, 400, -1e9));
  EXPECT_LT(lowest(held.points.back()), alone - 0.005);
  EXPECT_GT(lowest(held.points.back()), v_bottom - 1e-3);
  EXPECT_GT(lowest(held.points[19]), lowest(held.points.back()) + 0.01);
  // Clamped on the link through the bore, the same one from the release on.
  EXPECT_EQ(held.clamped_link[19], -1);
  const int link = held.clamped_link[20];
  ASSERT_GE(link, 0);
  for (size_t i = 20; i < held.clamped_link.size(); ++i) EXPECT_EQ(held.clamped_link[i], link);
  const auto& at_release = held.points[19];
  const Vector3d middle = 0.5 * (at_release[link] + at_release[link + 1]);
  EXPECT_LT((middle - bore.translation()).norm(), 0.03);
}

TEST(RopeCable, RefusesMismatchedOrNonFiniteInput) {
  const std::vector<Vector3d> layout{Vector3d(0, 0, 1), Vector3d(1, 0, 1)};
  RopeMotion motion = still(Vector3d(0, 0, 1), 3);
  motion.slider_modes.pop_back();
  EXPECT_THROW(carryRope(layout, 0.02, motion, {table()}, RopeOptions()), std::invalid_argument);
  motion = still(Vector3d(0, 0, 1), 3);
  motion.tails[1].x() = std::nan("");
  EXPECT_THROW(carryRope(layout, 0.02, motion, {table()}, RopeOptions()), std::invalid_argument);
  EXPECT_THROW(carryRope(layout, 0.02, still(Vector3d(0, 0, 1), 3), {}, RopeOptions()), std::invalid_argument);
  RopeOptions bad;
  bad.substeps = 0;
  EXPECT_THROW(carryRope(layout, 0.02, still(Vector3d(0, 0, 1), 3), {table()}, bad), std::invalid_argument);
}
