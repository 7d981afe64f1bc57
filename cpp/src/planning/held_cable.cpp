#include "tetherplan/planning/held_cable.hpp"

#include <algorithm>
#include <cmath>

namespace tetherplan {

bool heldCablePolyline(const HeldCable& held, const Eigen::Isometry3d& tool_pose, const Eigen::Vector3d& slider,
                       std::vector<double>& flat, const char*& why) {
  const Eigen::Vector3d tail = tool_pose * held.tail;
  const Eigen::Vector3d out = (slider - tail).normalized();
  const Eigen::Vector3d normal = (tool_pose.linear() * held.tail_normal).normalized();
  if (std::acos(std::clamp(out.dot(normal), -1.0, 1.0)) > held.max_bend) {
    why = "the cable bends too far at T";
    return false;
  }
  if (!cableReaches(tail, slider, held.anchor, held.cable)) {
    why = "the cable is too short to reach its fixed end";
    return false;
  }
  flat = flattenPoints(cableThroughSlider(tail, slider, held.anchor, held.cable));
  return true;
}

}  // namespace tetherplan
