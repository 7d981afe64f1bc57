// The scene's body (private to cpp/src/collision): one shape of a link, an
// object or a cable segment, with what the queries read of it.
#pragma once

#include <cstdint>
#include <memory>
#include <set>
#include <string>

#include <Eigen/Geometry>

#include "narrow_phase.hpp"
#include "tetherplan/collision/scene.hpp"
#include "tetherplan/collision/volumes.hpp"

namespace tetherplan {

struct CollisionScene::Body {
  enum class Kind { Link, Object, Cable };
  Kind kind = Kind::Link;
  std::string owner;
  int link = -1;          // Link: index into the model's links
  int attached_arm = -1;  // Object: arm index while attached, else -1
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();  // shape in its owner's frame
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();   // owner pose: world, or in TCP if attached
  std::set<std::string> touch;  // attached objects: never checked against these
  std::shared_ptr<Geometry> geometry;
  Volumes volumes;                        // in the shape frame
  mutable Volumes world_volumes;          // posed at `world` when volumes_posed
  mutable bool volumes_posed = false;
  int owner_id = -1;                      // this owner's index into excluded_
  std::uint32_t arms = 0;                 // bit a: the body moves with arm a
  bool cable_skip = false;                // never checked against the cable
  Eigen::Vector3d bound_center = Eigen::Vector3d::Zero();  // in the shape frame
  double bound_radius = 0.0;
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  Eigen::Vector3d world_center = Eigen::Vector3d::Zero();
};

}  // namespace tetherplan
