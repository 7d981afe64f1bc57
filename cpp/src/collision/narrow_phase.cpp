#include "narrow_phase.hpp"

#include <algorithm>
#include <stdexcept>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "tetherplan/util/checks.hpp"

namespace tetherplan {

std::shared_ptr<Geometry> makeGeometry(const Shape& shape, Eigen::Vector3d& center, double& radius) {
  center.setZero();
  const Eigen::Vector3d& d = shape.dims;
  switch (shape.kind) {
    case Shape::Kind::Box:
      requirePositive(d.minCoeff(), "box size");
      radius = 0.5 * d.norm();
      return std::make_shared<fcl::Boxd>(d.x(), d.y(), d.z());
    case Shape::Kind::Cylinder:
      requirePositive(d.x(), "cylinder radius");
      requirePositive(d.y(), "cylinder length");
      radius = std::hypot(d.x(), 0.5 * d.y());
      return std::make_shared<fcl::Cylinderd>(d.x(), d.y());
    case Shape::Kind::Sphere:
      requirePositive(d.x(), "sphere radius");
      radius = d.x();
      return std::make_shared<fcl::Sphered>(d.x());
    case Shape::Kind::Capsule:
      requirePositive(d.x(), "capsule radius");
      if (!(d.y() >= 0.0)) throw std::invalid_argument("capsule length must be >= 0");
      radius = d.x() + 0.5 * d.y();
      return std::make_shared<fcl::Capsuled>(d.x(), d.y());
    case Shape::Kind::Mesh:
    case Shape::Kind::Convex: {
      if (shape.vertices.empty() || shape.triangles.empty()) {
        throw std::invalid_argument("mesh needs vertices and triangles");
      }
      const int nv = static_cast<int>(shape.vertices.size());
      Eigen::Vector3d lo = shape.vertices[0], hi = shape.vertices[0];
      for (const Eigen::Vector3d& v : shape.vertices) {
        if (!v.allFinite()) throw std::invalid_argument("mesh vertex is not finite");
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      std::vector<fcl::Triangle> triangles;
      triangles.reserve(shape.triangles.size());
      for (const Eigen::Vector3i& t : shape.triangles) {
        if (t.minCoeff() < 0 || t.maxCoeff() >= nv) {
          throw std::invalid_argument("mesh triangle index out of range");
        }
        triangles.emplace_back(t[0], t[1], t[2]);
      }
      center = 0.5 * (lo + hi);
      radius = 0.0;
      for (const Eigen::Vector3d& v : shape.vertices) radius = std::max(radius, (v - center).norm());
      if (shape.kind == Shape::Kind::Convex) {
        auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(shape.vertices);
        auto faces = std::make_shared<std::vector<int>>();
        for (const Eigen::Vector3i& t : shape.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
        auto convex = std::make_shared<fcl::Convexd>(vertices, static_cast<int>(shape.triangles.size()), faces);
        convex->computeLocalAABB();
        return convex;
      }
      auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      model->beginModel();
      model->addSubModel(shape.vertices, triangles);
      model->endModel();
      model->computeLocalAABB();
      return model;
    }
  }
  throw std::invalid_argument("unknown shape kind");
}

namespace {

bool exactCollide(const Geometry* ga, const Eigen::Isometry3d& ta, const Geometry* gb, const Eigen::Isometry3d& tb,
                  std::uint64_t& exact_calls) {
  ++exact_calls;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(ga, ta, gb, tb, request, result);
  return result.isCollision();
}

}  // namespace

bool pairCollides(const Geometry* ga, const Volumes& volumes_a, const Eigen::Isometry3d& ta, const Geometry* gb,
                  const Volumes& volumes_b, const Eigen::Isometry3d& tb, std::uint64_t& exact_calls) {
  switch (decidePair(volumes_a, volumes_b)) {
    case PairVerdict::Apart:
      return false;
    case PairVerdict::Touching:
      return true;
    case PairVerdict::Undecided:
      break;
  }
  return exactCollide(ga, ta, gb, tb, exact_calls);
}

double pairClearance(const Geometry* ga, const Volumes& volumes_a, const Eigen::Isometry3d& ta, const Geometry* gb,
                     const Volumes& volumes_b, const Eigen::Isometry3d& tb, double enough,
                     std::uint64_t& exact_calls) {
  PairVerdict verdict;
  const double bound = clearanceBound(volumes_a, volumes_b, enough, verdict);
  switch (verdict) {
    case PairVerdict::Apart:
      return std::max(bound, 0.0);
    case PairVerdict::Touching:
      return -1.0;
    case PairVerdict::Undecided:
      break;
  }
  return exactCollide(ga, ta, gb, tb, exact_calls) ? -1.0 : 0.0;
}

DistanceAnswer pairDistance(const Geometry* ga, const Eigen::Isometry3d& ta, const Geometry* gb,
                            const Eigen::Isometry3d& tb) {
  DistanceAnswer out;
  fcl::CollisionRequestd crequest;
  fcl::CollisionResultd cresult;
  fcl::collide(ga, ta, gb, tb, crequest, cresult);
  if (cresult.isCollision()) {
    out.in_collision = true;
    out.distance = 0.0;
    return out;
  }
  // A tight GJK tolerance: FCL's default (1e-6 relative) left capsule-box
  // distances up to 8e-5 m off the closed form; 1e-8 brings them under 1e-6.
  fcl::DistanceRequestd request(true, false, 0.0, 0.0, 1e-8, fcl::GST_LIBCCD);
  fcl::DistanceResultd result;
  fcl::distance(ga, ta, gb, tb, request, result);
  out.distance = std::max(result.min_distance, 0.0);
  out.point_a = result.nearest_points[0];
  out.point_b = result.nearest_points[1];
  return out;
}

}  // namespace tetherplan
