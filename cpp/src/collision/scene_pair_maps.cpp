// Which of the scene's pairs get a JointPairMap: two links of one chain,
// at least one of them a hull or mesh (primitive shapes' volumes are
// nearly exact, so FCL seldom decides those), with one or two limited
// joints between them. Maps are built once per pair of shapes and kept
// while the scene lives: the pairs are rebuilt whenever objects come and
// go, the links' shapes stay.
#include <algorithm>
#include <atomic>
#include <map>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/collision_geometry.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/math/bv/OBBRSS.h>

#include "joint_pair_map.hpp"
#include "scene_body.hpp"
#include "tetherplan/util/threads.hpp"

namespace tetherplan {

namespace {

// Each axis's share of the loss, and the most measurements per map: a
// pair a centimetre or more apart is decided over most of its range, and
// the maps of a Panda's wrist take a few tens of milliseconds to build.
constexpr double kLossPerAxis = 0.003;
constexpr int kMaxPoints = 4096;

bool hullOrMesh(const Geometry& geometry) {
  const fcl::NODE_TYPE type = geometry.getNodeType();
  return type == fcl::GEOM_CONVEX || type == fcl::BV_OBBRSS;
}

// The shape's points that bound it, in its own frame, each with the
// radius around it that the shape stays within: a hull's or mesh's
// vertices; for a primitive, its bounding sphere.
std::vector<std::pair<Eigen::Vector3d, double>> boundingPoints(const Geometry& geometry, const Eigen::Vector3d& center,
                                                               double radius) {
  std::vector<std::pair<Eigen::Vector3d, double>> out;
  if (geometry.getNodeType() == fcl::GEOM_CONVEX) {
    for (const Eigen::Vector3d& v : static_cast<const fcl::Convexd&>(geometry).getVertices()) out.emplace_back(v, 0.0);
  } else if (geometry.getNodeType() == fcl::BV_OBBRSS) {
    const auto& mesh = static_cast<const fcl::BVHModel<fcl::OBBRSSd>&>(geometry);
    for (int i = 0; i < mesh.num_vertices; ++i) out.emplace_back(mesh.vertices[i], 0.0);
  } else {
    out.emplace_back(center, radius);
  }
  return out;
}

double distanceFromLine(const Eigen::Vector3d& p, const Eigen::Vector3d& origin, const Eigen::Vector3d& unit) {
  return unit.cross(p - origin).norm();
}

}  // namespace

std::shared_ptr<const JointPairMap> CollisionScene::buildPairMap(const Body& a, const Body& b) const {
  if (a.kind != Body::Kind::Link || b.kind != Body::Kind::Link || a.link == b.link) return nullptr;
  if (!hullOrMesh(*a.geometry) && !hullOrMesh(*b.geometry)) return nullptr;
  std::map<std::string, const JointInfo*> joint_of_child;
  for (const JointInfo& joint : model_.joints()) joint_of_child[joint.child_link] = &joint;
  const std::vector<std::string>& names = model_.linkNames();
  // The joints from `lower` up to `upper`, if `upper` is above it.
  auto jointsBetween = [&](const Body& upper, const Body& lower, std::vector<const JointInfo*>& out) {
    out.clear();
    for (std::string link = names[lower.link]; link != names[upper.link];) {
      const auto it = joint_of_child.find(link);
      if (it == joint_of_child.end()) return false;
      if (it->second->movable) out.push_back(it->second);
      link = it->second->parent_link;
    }
    return true;
  };
  std::vector<const JointInfo*> joints;
  const Body* upper = &a;
  const Body* lower = &b;
  if (!jointsBetween(*upper, *lower, joints)) {
    std::swap(upper, lower);
    if (!jointsBetween(*upper, *lower, joints)) return nullptr;
  }
  if (joints.empty() || joints.size() > 2) return nullptr;
  std::reverse(joints.begin(), joints.end());  // from the upper body down
  std::vector<JointPairAxis> axes;
  bool any_prismatic = false;
  for (const JointInfo* joint : joints) {
    if (joint->continuous) return nullptr;
    JointPairAxis axis;
    axis.slot = model_.movableJointIndex(joint->name);
    axis.lower = joint->lower;
    axis.upper = joint->upper;
    any_prismatic = any_prismatic || joint->prismatic;
    axes.push_back(axis);
  }
  Eigen::VectorXd q = q_full_;
  std::vector<Eigen::Isometry3d> poses;
  model_.linkPoses(q, poses);
  if (any_prismatic) {
    // Every point of the lower body lies within this of its link's origin.
    const double extent = (lower->offset * lower->bound_center).norm() + lower->bound_radius;
    for (size_t k = 0; k < axes.size(); ++k) {
      axes[k].reach = joints[k]->prismatic ? 1.0 : model_.reachBelow(axes[k].slot)[lower->link] + extent;
    }
  } else {
    // The last joint turns the lower body rigidly: its points' distances
    // from that axis. The first turns each point's circle about the last
    // axis: at most the circle's centre's distance from the first axis
    // plus its radius, whatever the last joint's value (the centre stays
    // where it is on the last axis, and a turn about the first axis keeps
    // distances from it).
    std::vector<Eigen::Vector3d> origins, units;
    for (const JointPairAxis& axis : axes) {
      int child = -1;
      Eigen::Vector3d in_child;
      model_.jointAxis(axis.slot, child, in_child);
      origins.push_back(poses[child].translation());
      units.push_back((poses[child].linear() * in_child).normalized());
    }
    const Eigen::Isometry3d world = poses[lower->link] * lower->offset;
    const size_t last = axes.size() - 1;
    for (const auto& [point, radius] : boundingPoints(*lower->geometry, lower->bound_center, lower->bound_radius)) {
      const Eigen::Vector3d p = world * point;
      const double around_last = distanceFromLine(p, origins[last], units[last]);
      axes[last].reach = std::max(axes[last].reach, around_last + radius);
      if (last == 1) {
        const Eigen::Vector3d centre = origins[1] + units[1] * units[1].dot(p - origins[1]);
        axes[0].reach = std::max(axes[0].reach, distanceFromLine(centre, origins[0], units[0]) + around_last + radius);
      }
    }
  }
  auto measure = [&](const double* values) {
    for (size_t k = 0; k < axes.size(); ++k) q[axes[k].slot] = values[k];
    model_.linkPoses(q, poses);
    const DistanceAnswer answer = pairDistance(upper->geometry.get(), poses[upper->link] * upper->offset,
                                               lower->geometry.get(), poses[lower->link] * lower->offset);
    return answer.in_collision ? 0.0 : answer.distance;
  };
  return std::make_shared<const JointPairMap>(axes, kLossPerAxis, kMaxPoints, measure);
}

void CollisionScene::rebuildPairMaps() {
  using Key = std::pair<const void*, const void*>;
  auto keyOf = [](const Body& a, const Body& b) { return Key(a.geometry.get(), b.geometry.get()); };
  std::vector<std::pair<int, int>> missing;
  for (size_t r = 0; r < pairs_.first.size(); ++r) {
    const int i = pairs_.first[r];
    if (bodies_[i]->kind != Body::Kind::Link) continue;
    for (int k = pairs_.begin[r]; k < pairs_.begin[r + 1]; ++k) {
      const int j = pairs_.second[k];
      // Only links' shapes are kept: an object's come and go (and a freed
      // one's address can be a new one's).
      if (bodies_[j]->kind == Body::Kind::Link && !pair_maps_.count(keyOf(*bodies_[i], *bodies_[j]))) {
        missing.emplace_back(i, j);
      }
    }
  }
  // Each map measures its own grid: the maps are built side by side.
  std::vector<std::shared_ptr<const JointPairMap>> built(missing.size());
  const int threads = std::max(1, std::min(threads_, static_cast<int>(missing.size())));
  std::atomic<size_t> next{0};  // most pairs do not qualify and take no time
  runOnThreads(threads, [&](int) {
    for (size_t m = next++; m < missing.size(); m = next++) {
      built[m] = buildPairMap(*bodies_[missing[m].first], *bodies_[missing[m].second]);
    }
  });
  for (size_t m = 0; m < missing.size(); ++m) {
    pair_maps_.emplace(keyOf(*bodies_[missing[m].first], *bodies_[missing[m].second]), built[m]);
  }
  for (auto& body : bodies_) body->pair_maps.clear();
  for (size_t r = 0; r < pairs_.first.size(); ++r) {
    Body& a = *bodies_[pairs_.first[r]];
    if (a.kind != Body::Kind::Link) continue;
    for (int k = pairs_.begin[r]; k < pairs_.begin[r + 1]; ++k) {
      const auto found = pair_maps_.find(keyOf(a, *bodies_[pairs_.second[k]]));
      if (found != pair_maps_.end() && found->second) a.pair_maps.emplace_back(pairs_.second[k], found->second.get());
    }
  }
}

double CollisionScene::pairMapBound(const Body& a, const Body& b) const {
  for (const auto& [other, map] : a.pair_maps) {
    if (other == b.index) return map->lowerBound(q_full_.data());
  }
  for (const auto& [other, map] : b.pair_maps) {
    if (other == a.index) return map->lowerBound(q_full_.data());
  }
  return 0.0;
}

std::vector<CollisionScene::JointPairMapInfo> CollisionScene::jointPairMaps() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (pairs_dirty_) rebuildPairs();
  std::vector<JointPairMapInfo> out;
  for (const auto& body : bodies_) {
    for (const auto& [other, map] : body->pair_maps) {
      out.push_back({body->owner, bodies_[other]->owner, map->points(), map->worstLoss()});
    }
  }
  return out;
}

}  // namespace tetherplan
