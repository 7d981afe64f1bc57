// A NEXTAGE collision scene built the way the Python Scene builds it:
// primitive link shapes from the URDF, adjacent links allowed.
#pragma once

#include <set>
#include <string>

#include "tetherplan/collision/scene.hpp"
#include "tetherplan/model/robot_model.hpp"

namespace tetherplan::testing {

inline RobotModel nextageModel() {
  RobotModel model =
      RobotModel::fromUrdfFile(std::string(TETHERPLAN_MODELS_DIR) + "/nextage/nextage.urdf");
  model.addArm("right", "CHEST_JOINT0_Link", "RARM_TCP");
  model.addArm("left", "CHEST_JOINT0_Link", "LARM_TCP");
  for (const char* finger : {"RARM_FINGER_L_JOINT", "RARM_FINGER_R_JOINT", "LARM_FINGER_L_JOINT",
                             "LARM_FINGER_R_JOINT"}) {
    model.setJointPosition(finger, 0.0425);
  }
  return model;
}

// The URDF element's primitive shape; false for a mesh (left out of the scene).
inline bool primitiveShape(const CollisionElement& e, Shape& shape) {
  switch (e.kind) {
    case CollisionElement::Kind::Box: shape = Shape::box(e.dims); return true;
    case CollisionElement::Kind::Cylinder: shape = Shape::cylinder(e.dims.x(), e.dims.y()); return true;
    case CollisionElement::Kind::Sphere: shape = Shape::sphere(e.dims.x()); return true;
    case CollisionElement::Kind::Mesh: return false;
  }
  return false;
}

inline void addRobotGeometry(CollisionScene& scene) {
  const RobotModel& model = scene.model();
  std::set<std::string> with_geometry;
  for (const CollisionElement& e : model.collisionElements()) {
    Shape shape;
    if (!primitiveShape(e, shape)) continue;
    scene.addLinkShape(e.link, shape, e.origin);
    with_geometry.insert(e.link);
  }
  for (const std::string& link : with_geometry) {
    std::string parent = model.parentLink(link);
    while (!parent.empty() && !with_geometry.count(parent)) parent = model.parentLink(parent);
    if (!parent.empty()) scene.allowCollision(link, parent);
  }
}

// Home: JOINT2 = -143 degrees, JOINT0 15 degrees outward.
inline std::vector<double> home() {
  return {-0.2617993878, 0, -2.4958, 0, 0, 0, 0.2617993878, 0, -2.4958, 0, 0, 0};
}

}  // namespace tetherplan::testing
