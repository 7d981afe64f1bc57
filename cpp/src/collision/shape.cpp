#include "tetherplan/collision/shape.hpp"

#include <fcl/narrowphase/collision.h>

#include "narrow_phase.hpp"

namespace tetherplan {

Eigen::Isometry3d segmentPose(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d dir = b - a;
  if (dir.norm() > 1e-12) {
    pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir).toRotationMatrix();
  }
  pose.translation() = 0.5 * (a + b);
  return pose;
}

DistanceAnswer shapeDistance(const Shape& a, const Eigen::Isometry3d& pose_a, const Shape& b,
                             const Eigen::Isometry3d& pose_b) {
  Eigen::Vector3d ca, cb;
  double ra, rb;
  const auto ga = makeGeometry(a, ca, ra);
  const auto gb = makeGeometry(b, cb, rb);
  return pairDistance(ga.get(), pose_a, gb.get(), pose_b);
}

std::vector<bool> groupsCollide(const std::vector<Shape>& shapes_a,
                                const std::vector<Eigen::Isometry3d>& offsets_a,
                                const std::vector<Shape>& shapes_b,
                                const std::vector<Eigen::Isometry3d>& offsets_b,
                                const std::vector<Eigen::Isometry3d>& poses) {
  struct Part {
    std::shared_ptr<Geometry> geometry;
    Eigen::Vector3d center;
    double radius;
    Eigen::Isometry3d offset;
    Volumes volumes;
  };
  auto build = [](const std::vector<Shape>& shapes, const std::vector<Eigen::Isometry3d>& offsets) {
    std::vector<Part> parts;
    for (size_t i = 0; i < shapes.size(); ++i) {
      Part p;
      p.geometry = makeGeometry(shapes[i], p.center, p.radius);
      p.offset = offsets[i];
      p.volumes = shapeVolumes(shapes[i]);
      parts.push_back(p);
    }
    return parts;
  };
  const std::vector<Part> a = build(shapes_a, offsets_a), b = build(shapes_b, offsets_b);
  std::vector<Volumes> b_volumes;
  for (const Part& pb : b) b_volumes.push_back(pb.volumes.posed(pb.offset));
  std::vector<bool> out(poses.size(), false);
  std::uint64_t exact_calls = 0;
  for (size_t k = 0; k < poses.size(); ++k) {
    for (const Part& pa : a) {
      const Eigen::Isometry3d wa = poses[k] * pa.offset;
      const Volumes va = pa.volumes.posed(wa);
      for (size_t j = 0; j < b.size() && !out[k]; ++j) {
        const Part& pb = b[j];
        const double reach = pa.radius + pb.radius;
        if ((wa * pa.center - pb.offset * pb.center).squaredNorm() > reach * reach) continue;
        out[k] = pairCollides(pa.geometry.get(), va, wa, pb.geometry.get(), b_volumes[j], pb.offset, exact_calls);
      }
      if (out[k]) break;
    }
  }
  return out;
}

Shape Shape::box(const Eigen::Vector3d& size) {
  Shape s;
  s.kind = Kind::Box;
  s.dims = size;
  return s;
}
Shape Shape::cylinder(double radius, double length) {
  Shape s;
  s.kind = Kind::Cylinder;
  s.dims << radius, length, 0.0;
  return s;
}
Shape Shape::sphere(double radius) {
  Shape s;
  s.kind = Kind::Sphere;
  s.dims << radius, 0.0, 0.0;
  return s;
}
Shape Shape::capsule(double radius, double length) {
  Shape s;
  s.kind = Kind::Capsule;
  s.dims << radius, length, 0.0;
  return s;
}
Shape Shape::convex(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> triangles) {
  Shape s = mesh(std::move(vertices), std::move(triangles));
  s.kind = Kind::Convex;
  return s;
}

Shape Shape::mesh(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> triangles) {
  Shape s;
  s.kind = Kind::Mesh;
  s.vertices = std::move(vertices);
  s.triangles = std::move(triangles);
  return s;
}

}  // namespace tetherplan
