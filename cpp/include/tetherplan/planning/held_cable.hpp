// The cable as the bridges over a CMMS gap (timed_bridge, dual_bridge) hold
// it: from the tail T of the tool in one hand through the slider in the
// other to the anchor, its bend at T bounded so that it stays behind the
// tool while the slider moves off its candidates.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "tetherplan/cable/cable_shape.hpp"

namespace tetherplan {

struct HeldCable {
  Eigen::Vector3d tail = Eigen::Vector3d(-0.11, 0, 0);         // T in the tool frame
  Eigen::Vector3d tail_normal = Eigen::Vector3d(-1, 0, 0);     // υ in the tool frame
  Eigen::Vector3d anchor = Eigen::Vector3d(0.45, 0, 1.80);
  Eigen::Isometry3d slider_in_tcp = Eigen::Isometry3d::Identity();
  CableShapeOptions cable;
  double max_bend = 0.5235987755982988;  // rad between υ and T -> S
  // rad the cable may turn at the slider (foldAtSlider); pi bounds nothing.
  double max_fold = 3.141592653589793;
  // rad between the slider's hole (its z axis) and the cable leaving it:
  // a bore held across the cable kinks it; pi/2 bounds nothing.
  double max_tilt = 1.5707963267948966;
};

// The cable T -> S -> anchor (flattened points) with the tool at
// `tool_pose` and the slider at `slider`; false, with `why` saying for a
// person, when it bends at T beyond max_bend, folds at the slider beyond
// max_fold, leaves the slider's hole beyond max_tilt or cannot reach the
// anchor. The scene's check of the arms with this cable is the caller's.
bool heldCablePolyline(const HeldCable& held, const Eigen::Isometry3d& tool_pose, const Eigen::Isometry3d& slider,
                       std::vector<double>& flat, const char*& why);

}  // namespace tetherplan
