// The modelled shape of the cable between the slider and its far end
// (SPEC §3, §6.4): straight up to a balancer, which keeps it taut; in the
// balancer-less mode a catenary of the remaining cable length hanging from S
// to the fixed end F, resting on the table where it would sink into it.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tetherplan {

struct CableShapeOptions {
  bool fixed_end = false;    // false: a balancer at the anchor keeps the cable straight
  bool catenary = true;      // fixed end only; false models S -> F as a straight line (the paper's model)
  double length = 1.5;       // total cable length T -> F (fixed end)
  double floor_z = -1e9;     // the cable lies no lower than this (table top + cable radius + a margin)
  int slack_points = 12;     // points of the slack part S -> F, both ends included
};

// Points of a cable of `length` hanging from `from` to `to` under gravity
// (world -z), `points` of them evenly spaced horizontally, both ends
// included; straight when the cable is taut (length at most the distance)
// and lifted to `floor_z` where the curve would go lower.
std::vector<Eigen::Vector3d> catenary(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double length,
                                      int points, double floor_z);

// The cable polyline T -> S -> anchor for a slider at S: 3 points with a
// balancer, 2 + slack_points - 1 with a fixed end (the same count for every
// state, so that a whole path is one array).
std::vector<Eigen::Vector3d> cableThroughSlider(const Eigen::Vector3d& tail, const Eigen::Vector3d& slider,
                                                const Eigen::Vector3d& anchor, const CableShapeOptions& options);

int cablePointCount(const CableShapeOptions& options);

// The cable's turn at the slider (rad): between T -> S and the first
// stretch beyond S of a polyline from cableThroughSlider. A stiff cable
// pulled taut rounds a sharp turn there instead of following it.
double foldAtSlider(const std::vector<Eigen::Vector3d>& cable);

// rad between a slider's hole axis (z of `slider`, either way along it)
// and the cable leaving it (cable[1] -> cable[2]): a bore held across a
// taut cable kinks it.
double sliderTilt(const Eigen::Isometry3d& slider, const std::vector<Eigen::Vector3d>& cable);

// False when a fixed-end cable is too short to run T -> S -> F at all.
bool cableReaches(const Eigen::Vector3d& tail, const Eigen::Vector3d& slider, const Eigen::Vector3d& anchor,
                  const CableShapeOptions& options);

// x, y, z of every point in turn: the layout CablePolyline reads.
std::vector<double> flattenPoints(const std::vector<Eigen::Vector3d>& points);

}  // namespace tetherplan
