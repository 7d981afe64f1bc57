// The scene's body (private to cpp/src/collision): one shape of a link, an
// object or a cable segment, with what the queries read of it.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "joint_pair_map.hpp"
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
  int index = -1;                         // into bodies_, from the last rebuildPairs
  // The pairs (partner's index, map) of this body with a later one that a
  // JointPairMap bounds.
  std::vector<std::pair<int, const JointPairMap*>> pair_maps;
  std::uint32_t arms = 0;                 // bit a: the body moves with arm a
  bool cable_skip = false;                // never checked against the cable
  Eigen::Vector3d bound_center = Eigen::Vector3d::Zero();  // in the shape frame
  double bound_radius = 0.0;
  // A moving body's pose is worked out only when a pair needs more than its
  // sphere (CollisionScene::worldOf); most pairs never do.
  mutable Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  mutable bool world_posed = true;
  Eigen::Vector3d world_center = Eigen::Vector3d::Zero();
  // freeStepsMoving, per query, for each of the arm's joints j: how far k
  // steps of it can move any point of the body, at most k * joint_speed[j]
  // by the chain's lengths (for any configuration), and at most
  // k * joint_near[j] + k^2 * joint_growth[j] from where the body is now
  // (its distance from the axis, and how fast the joints below can change
  // that); which of the joints move it at all; and the query for which
  // joint_near and joint_growth were worked out.
  std::array<double, kMaxArmDof> joint_speed{};
  mutable std::array<double, kMaxArmDof> joint_near{};
  mutable std::array<double, kMaxArmDof> joint_growth{};
  std::uint32_t joint_mask = 0;
  mutable std::uint64_t near_query = 0;
};

}  // namespace tetherplan
