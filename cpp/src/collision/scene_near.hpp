// What a query meets near a body (private to cpp/src/collision): the
// static bodies near a sphere, and a static box held against a sphere
// itself, shared by the scene's contact and clearance queries.
#pragma once

#include <cstddef>

#include <Eigen/Geometry>

#include "scene_body.hpp"
#include "static_tree.hpp"

namespace tetherplan {

// Up to this many static bodies are run through one by one, not through the tree.
constexpr size_t kFewStatics = 16;

inline bool isStaticBox(const Volumes& v, bool is_static) {
  return is_static && v.exact && v.outer[0].kind == Volume::Kind::Box;
}

// A static box is often far flatter than its bounding sphere (the table):
// the other body's sphere is held against the box itself.
inline double squaredDistanceToBox(const Eigen::Vector3d& point, const Volumes& box) {
  const Volume& v = box.outer[0];
  const Eigen::Vector3d p = (v.axes.transpose() * (point - v.a)).cwiseAbs() - v.half;
  return p.cwiseMax(0.0).squaredNorm();
}

inline bool sphereClearOfStaticBox(const Eigen::Vector3d& center, double radius, const Volumes& box) {
  return squaredDistanceToBox(center, box) > radius * radius;
}

template <typename Visit>
bool CollisionScene::forStaticNear(const Eigen::Vector3d& center, double radius, bool every, Visit&& visit) {
  if (every || static_.size() <= kFewStatics) {
    // A handful of static bodies (a table, a box or two): their packed
    // spheres are quicker to run through than the tree.
    const Sphere sphere{center.x(), center.y(), center.z(), radius};
    for (int s : static_) {
      if (!every && !spheresMeet(sphere, spheres_[s])) continue;
      if (!visit(s)) return false;
    }
    return true;
  }
  if (!tree_->query(center, radius, [&](int s) { return !in_tree_[s] || visit(s); })) return false;
  for (int s : loose_) {
    if (!visit(s)) return false;
  }
  return true;
}

}  // namespace tetherplan
