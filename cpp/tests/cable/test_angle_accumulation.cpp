#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include "tetherplan/cable/angle_accumulation.hpp"

using namespace tetherplan;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The plane of paper Fig. 3: υ = −x of the tool, the hand on the −z side.
TailGeometry figure3(double beta) {
  TailGeometry g;
  g.side_axis = Eigen::Vector3d(0.0, 0.0, -1.0);
  g.beta = beta;
  return g;
}

void appendPose(std::vector<double>& buffer, const Eigen::Isometry3d& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) buffer.push_back(m(r, c));
  }
}

// The tool held still at `pose` while the anchor circles T at distance 0.5,
// starting straight behind the tail (θ = 0) and turning by θ towards u.
struct Path {
  std::vector<double> poses, anchors;
  std::size_t size() const { return anchors.size() / 3; }
};

Path anchorCircle(const TailGeometry& g, const Eigen::Isometry3d& pose, double turn, int states) {
  Path p;
  for (int k = 0; k < states; ++k) {
    const double theta = turn * k / (states - 1);
    const Eigen::Vector3d in_tool = g.tail + 0.5 * (std::cos(theta) * g.tail_normal + std::sin(theta) * g.side_axis);
    appendPose(p.poses, pose);
    const Eigen::Vector3d a = pose * in_tool;
    p.anchors.insert(p.anchors.end(), {a.x(), a.y(), a.z()});
  }
  return p;
}

// The same relative motion made by the tool instead: the anchor stays put and
// the tool turns by −θ about the plane normal through T, so interpolating the
// tool poses (slerp, lerp) keeps reproducing the motion between sparse states.
Path toolTurn(const TailGeometry& g, double turn, int states) {
  Path p;
  const Eigen::Vector3d normal = g.tail_normal.cross(g.side_axis);
  const Eigen::Vector3d anchor = g.tail + 0.5 * g.tail_normal;
  for (int k = 0; k < states; ++k) {
    const double theta = turn * k / (states - 1);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(-theta, normal).toRotationMatrix();
    pose.translation() = g.tail - pose.linear() * g.tail;
    appendPose(p.poses, pose);
    p.anchors.insert(p.anchors.end(), {anchor.x(), anchor.y(), anchor.z()});
  }
  return p;
}

AccResult run(const Path& p, const TailGeometry& g, const AccOptions& o = {}) {
  return angleAccumulation(p.poses.data(), p.anchors.data(), p.size(), g, o);
}

Eigen::Isometry3d somePose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.4, -0.1, 1.1);
  return pose;
}

}  // namespace

TEST(Cable, FullTurnTowardsTheHandAccumulatesTwoPiMinusBeta) {
  const TailGeometry g = figure3(0.6);
  const AccResult r = run(anchorCircle(g, somePose(), 2.0 * kPi, 721), g);
  ASSERT_EQ(r.acc.size(), 721u);
  for (std::size_t k = 0; k < r.acc.size(); ++k) {
    const double theta = 2.0 * kPi * k / 720.0;
    EXPECT_NEAR(r.phi_unwrapped[k], theta, 1e-9) << k;
    EXPECT_NEAR(r.bending[k], theta <= kPi ? theta : 2.0 * kPi - theta, 1e-9) << k;
    EXPECT_EQ(r.acc_tool[k], 0.0) << k;
    EXPECT_NEAR(r.acc_ee[k], std::max(0.0, theta - 0.6), 1e-9) << k;
    EXPECT_DOUBLE_EQ(r.acc[k], r.acc_ee[k] + r.acc_tool[k]);
  }
  EXPECT_NEAR(r.acc.back(), 2.0 * kPi - 0.6, 1e-9);
  EXPECT_EQ(r.summary.subdivided_intervals, 0);
  EXPECT_TRUE(r.summary.unresolved.empty());
}

TEST(Cable, FullTurnAwayFromTheHandWindsAroundTheTool) {
  const TailGeometry g = figure3(0.6);
  const AccResult r = run(anchorCircle(g, somePose(), -2.0 * kPi, 721), g);
  for (std::size_t k = 0; k < r.acc.size(); ++k) {
    const double theta = -2.0 * kPi * k / 720.0;
    EXPECT_NEAR(r.phi_unwrapped[k], theta, 1e-9) << k;
    EXPECT_EQ(r.acc_ee[k], 0.0) << k;
    EXPECT_NEAR(r.acc_tool[k], std::max(0.0, -theta - kPi / 2), 1e-9) << k;
  }
  EXPECT_NEAR(r.acc_tool.back(), 1.5 * kPi, 1e-9);
}

TEST(Cable, PassingBehindTheTailKeepsAccumulating) {
  const TailGeometry g = figure3(kPi / 2);
  Path p = anchorCircle(g, somePose(), 1.2 * kPi, 121);
  const AccResult r = run(p, g);
  for (std::size_t k = 1; k < r.acc.size(); ++k) EXPECT_GT(r.phi_unwrapped[k], r.phi_unwrapped[k - 1]);
  EXPECT_NEAR(r.phi.back(), -0.8 * kPi, 1e-9);  // the raw angle turned back...
  EXPECT_NEAR(r.phi_unwrapped.back(), 1.2 * kPi, 1e-9);  // ...the unwrapped one did not
  EXPECT_NEAR(r.bending.back(), 0.8 * kPi, 1e-9);
}

TEST(Cable, SparseStatesAreSubdividedThroughTheInterpolatedMotion) {
  TailGeometry g = figure3(0.6);
  const AccResult dense = run(toolTurn(g, 2.0 * kPi, 721), g);
  const AccResult sparse = run(toolTurn(g, 2.0 * kPi, 5), g);  // 90 degree steps
  EXPECT_NEAR(dense.phi_unwrapped.back(), 2.0 * kPi, 1e-9);
  EXPECT_NEAR(sparse.phi_unwrapped.back(), dense.phi_unwrapped.back(), 1e-9);
  EXPECT_TRUE(sparse.summary.unresolved.empty());
  // 150 degree steps the other way round: each bisected, all resolved.
  const AccResult back = run(toolTurn(g, -2.5 * kPi, 4), g);
  EXPECT_NEAR(back.phi_unwrapped.back(), -2.5 * kPi, 1e-9);
  EXPECT_EQ(back.summary.subdivided_intervals, 3);
  EXPECT_EQ(back.summary.midpoints, 9);  // each 150° step halved twice, under 45°
  EXPECT_TRUE(back.summary.unresolved.empty());
  // Without bisection the same steps are all flagged.
  const AccResult none = run(toolTurn(g, -2.5 * kPi, 4), g, AccOptions{0});
  EXPECT_EQ(none.summary.unresolved, (std::vector<int>{1, 2, 3}));
}

TEST(Cable, HalfTurnStepsAreReportedUnresolved) {
  const TailGeometry g = figure3(0.6);
  // A tool half turn per step: slerp's way round is arbitrary.
  const AccResult turn = run(toolTurn(g, 2.0 * kPi, 3), g);
  EXPECT_EQ(turn.summary.unresolved, (std::vector<int>{1, 2}));
  EXPECT_NEAR(std::remainder(turn.phi_unwrapped.back(), 2.0 * kPi), 0.0, 1e-9);
  // The anchor jumping from behind the tail to in front of it along the tool
  // axis: the straight interpolation passes through T itself.
  Path p;
  appendPose(p.poses, Eigen::Isometry3d::Identity());
  appendPose(p.poses, Eigen::Isometry3d::Identity());
  p.anchors = {-0.61, 0.0, 0.0, 0.39, 0.0, 0.0};
  const AccResult jump = run(p, g);
  EXPECT_EQ(jump.summary.unresolved, (std::vector<int>{1}));
  EXPECT_NEAR(jump.phi_unwrapped[1], kPi, 1e-12);  // wrap's (−π, π] convention
}

TEST(Cable, GraspAngleIsTheSmallestBendingToAGripperPointClamped) {
  const Eigen::Vector3d tail(-0.11, 0.0, 0.0), normal(-1.0, 0.0, 0.0);
  // A point beyond the tail, 0.05 out and 0.05 back: 45 degrees.
  std::vector<double> pts = {-0.16, 0.0, 0.05, 0.0, 0.0, -0.05, 0.05, 0.03, 0.0};
  EXPECT_NEAR(graspAngle(pts.data(), 3, tail, normal), kPi / 4, 1e-12);
  // Everything on the tool's side of T: the cable reaches none of it before 90 degrees.
  std::vector<double> ahead = {0.0, 0.0, -0.05, 0.05, 0.03, 0.0, -0.11, 0.0, 0.04};
  EXPECT_DOUBLE_EQ(graspAngle(ahead.data(), 3, tail, normal), kPi / 2);
  EXPECT_DOUBLE_EQ(graspAngle(nullptr, 0, tail, normal), kPi / 2);
  // On the unbent cable: kept positive.
  std::vector<double> on_axis = {-0.2, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(graspAngle(on_axis.data(), 1, tail, normal), kMinGraspAngle);
  std::vector<double> bad = {0.0, NAN, 0.0};
  EXPECT_THROW(graspAngle(bad.data(), 1, tail, normal), std::invalid_argument);
}

TEST(Cable, SideAxisAndErrors) {
  const Eigen::Vector3d tail(-0.11, 0.0, 0.0), normal(-1.0, 0.0, 0.0);
  EXPECT_TRUE(sideAxis(Eigen::Vector3d(0.02, 0.0, -0.1), tail, normal).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_THROW(sideAxis(Eigen::Vector3d(0.05, 0.0, 0.0), tail, normal), std::invalid_argument);

  TailGeometry g = figure3(0.6);
  Path p = anchorCircle(g, somePose(), 1.0, 3);
  EXPECT_NO_THROW(run(p, g));
  TailGeometry bad = g;
  bad.side_axis = Eigen::Vector3d::Zero();
  EXPECT_THROW(run(p, bad), std::invalid_argument);
  bad.side_axis = Eigen::Vector3d(0.1, 0.0, -1.0);  // leans on υ
  EXPECT_THROW(run(p, bad), std::invalid_argument);
  bad = g;
  bad.beta = 2.0;
  EXPECT_THROW(run(p, bad), std::invalid_argument);
  Path nan = p;
  nan.poses[16 + 5] = NAN;
  try {
    run(nan, g);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tool_poses[1]"), std::string::npos) << e.what();
  }
  Path on_tail = p;
  const Eigen::Vector3d t = somePose() * g.tail;
  std::copy(t.data(), t.data() + 3, on_tail.anchors.begin() + 6);
  EXPECT_THROW(run(on_tail, g), std::invalid_argument);
}

TEST(Cable, WrapAngle) {
  EXPECT_DOUBLE_EQ(wrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrapAngle(-kPi), kPi);
  EXPECT_NEAR(wrapAngle(7.0 * kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(wrapAngle(-1.5 * kPi), 0.5 * kPi, 1e-12);
}
