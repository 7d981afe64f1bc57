// Collision shapes and what can be asked of them without a scene: the
// distance between two posed shapes, rigid groups of shapes against each
// other, the pose of a segment's capsule.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace tetherplan {

struct Shape {
  // Mesh: a triangle soup checked through a BVH (surfaces only: a mesh fully
  // inside another body is not a contact). Convex: a convex hull's vertices
  // and triangles, checked as a solid.
  enum class Kind { Box, Cylinder, Sphere, Capsule, Mesh, Convex };
  Kind kind = Kind::Box;
  // box: full sizes; cylinder/capsule: (radius, length, 0) along local z;
  // sphere: (radius, 0, 0); mesh: unused.
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> vertices;   // mesh only
  std::vector<Eigen::Vector3i> triangles;  // mesh only

  static Shape box(const Eigen::Vector3d& size);
  static Shape cylinder(double radius, double length);
  static Shape sphere(double radius);
  static Shape capsule(double radius, double length);
  static Shape mesh(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> triangles);
  static Shape convex(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> triangles);
};

using NamePair = std::pair<std::string, std::string>;

struct DistanceAnswer {
  double distance = 0.0;  // 0 when some pair is in collision
  bool in_collision = false;
  NamePair pair;
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero(), point_b = Eigen::Vector3d::Zero();
};

// Distance between two posed shapes through the same FCL path the scene
// uses (0 and in_collision when they touch). For tests and diagnostics.
DistanceAnswer shapeDistance(const Shape& a, const Eigen::Isometry3d& pose_a, const Shape& b,
                             const Eigen::Isometry3d& pose_b);

// For each relative pose P_k of group A in B's frame: does any shape of A
// (at its offset, then P_k) touch any shape of B (at its offset)?
std::vector<bool> groupsCollide(const std::vector<Shape>& shapes_a,
                                const std::vector<Eigen::Isometry3d>& offsets_a,
                                const std::vector<Shape>& shapes_b,
                                const std::vector<Eigen::Isometry3d>& offsets_b,
                                const std::vector<Eigen::Isometry3d>& poses);

// The pose of a capsule (axis along local z) spanning segment a-b.
Eigen::Isometry3d segmentPose(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace tetherplan
