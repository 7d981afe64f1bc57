#include "tetherplan/planning/held_cable.hpp"

#include <algorithm>
#include <cmath>

namespace tetherplan {

bool heldCablePolyline(const HeldCable& held, const Eigen::Isometry3d& tool_pose, const Eigen::Isometry3d& slider_pose,
                       std::vector<double>& flat, const char*& why) {
  const Eigen::Vector3d slider = slider_pose.translation();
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
  const std::vector<Eigen::Vector3d> cable = cableThroughSlider(tail, slider, held.anchor, held.cable);
  if (held.max_fold < M_PI && foldAtSlider(cable) > held.max_fold) {
    why = "the cable folds too far at the slider";
    return false;
  }
  if (held.max_tilt < M_PI / 2 && sliderTilt(slider_pose, cable) > held.max_tilt) {
    why = "the slider is held across the cable";
    return false;
  }
  flat = flattenPoints(cable);
  return true;
}

}  // namespace tetherplan
