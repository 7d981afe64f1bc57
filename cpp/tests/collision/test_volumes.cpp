// The conservative volumes against the shapes they stand for: every point
// of a shape lies in each volume around it, every point of a volume inside
// it lies in the shape, and on random poses near contact the closed-form
// verdict never contradicts FCL's exact one (never free where FCL touches).
#include <gtest/gtest.h>

#include <cmath>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "narrow_phase.hpp"
#include "scene_fixture.hpp"
#include "tetherplan/collision/volumes.hpp"
#include "tetherplan/util/rng.hpp"

using namespace tetherplan;

namespace {

// Distance from p to a volume (0 inside).
double outside(const Volume& v, const Eigen::Vector3d& p) {
  if (v.kind == Volume::Kind::Capsule) {
    const Eigen::Vector3d d = v.b - v.a;
    const double t = d.squaredNorm() > 0 ? std::clamp((p - v.a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    return std::max(0.0, (p - (v.a + t * d)).norm() - v.radius);
  }
  const Eigen::Vector3d local = (v.axes.transpose() * (p - v.a)).cwiseAbs() - v.half;
  return local.cwiseMax(0.0).norm();
}

// A point of the shape (surface and inside), uniform in its box-like parameters.
Eigen::Vector3d pointOf(const Shape& s, Rng& rng, bool surface) {
  const Eigen::Vector3d& d = s.dims;
  if (s.kind == Shape::Kind::Box) {
    Eigen::Vector3d p(rng.uniform(-0.5, 0.5) * d.x(), rng.uniform(-0.5, 0.5) * d.y(), rng.uniform(-0.5, 0.5) * d.z());
    if (surface) {
      const int axis = static_cast<int>(rng.uniform() * 3) % 3;
      p[axis] = (rng.uniform() < 0.5 ? -0.5 : 0.5) * d[axis];
    }
    return p;
  }
  // Cylinder: radius d.x, length d.y along z; the surface includes the rims.
  const double angle = rng.uniform(0.0, 2.0 * M_PI);
  const double r = surface ? d.x() : d.x() * std::sqrt(rng.uniform());
  const double z = surface && rng.uniform() < 0.3 ? (rng.uniform() < 0.5 ? -0.5 : 0.5) * d.y()
                                                  : rng.uniform(-0.5, 0.5) * d.y();
  return Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), z);
}

bool inside(const Shape& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d& d = s.dims;
  if (s.kind == Shape::Kind::Box) return (p.cwiseAbs() - 0.5 * d).maxCoeff() <= 0.0;
  return std::hypot(p.x(), p.y()) <= d.x() && std::abs(p.z()) <= 0.5 * d.y();
}

// A point of a volume, on its surface or inside.
Eigen::Vector3d pointOf(const Volume& v, Rng& rng) {
  if (v.kind == Volume::Kind::Box) {
    const Eigen::Vector3d u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    return v.a + v.axes * u.cwiseProduct(v.half);
  }
  Eigen::Vector3d dir(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  if (dir.norm() < 1e-9) dir = Eigen::Vector3d::UnitX();
  return v.a + rng.uniform() * (v.b - v.a) + v.radius * std::cbrt(rng.uniform()) * dir.normalized();
}

std::vector<Shape> urdfShapes() {
  std::vector<Shape> shapes;
  for (const CollisionElement& e : tetherplan::testing::nextageModel().collisionElements()) {
    if (e.kind == CollisionElement::Kind::Box) shapes.push_back(Shape::box(e.dims));
    if (e.kind == CollisionElement::Kind::Cylinder) shapes.push_back(Shape::cylinder(e.dims.x(), e.dims.y()));
  }
  return shapes;
}

// A closed convex surface: rings of `m` points at z = -h (radius r1) and
// z = +h (radius r2), their sides and end caps, then sheared and turned so
// that no frame axis is special.
Shape frustumHull(double r1, double r2, double h, int m) {
  std::vector<Eigen::Vector3d> v;
  for (int ring = 0; ring < 2; ++ring) {
    for (int i = 0; i < m; ++i) {
      const double angle = 2.0 * M_PI * i / m, r = ring ? r2 : r1;
      v.emplace_back(r * std::cos(angle), r * std::sin(angle), ring ? h : -h);
    }
  }
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 2) = 0.4;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (Eigen::Vector3d& p : v) p = turn * shear * p;
  std::vector<Eigen::Vector3i> t;
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    t.emplace_back(i, j, m + j);
    t.emplace_back(i, m + j, m + i);
    if (i > 0 && j > 0) {
      t.emplace_back(0, j, i);
      t.emplace_back(m, m + i, m + j);
    }
  }
  return Shape::convex(v, t);
}

// A point of a convex hull: a random convex combination of its vertices,
// or a point on one of its edges.
Eigen::Vector3d pointOfHull(const Shape& hull, Rng& rng, bool edge) {
  const auto& v = hull.vertices;
  if (edge) {
    const Eigen::Vector3i& t = hull.triangles[static_cast<size_t>(rng.uniform() * hull.triangles.size())];
    const double s = rng.uniform();
    return (1 - s) * v[t[0]] + s * v[t[1]];
  }
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double total = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double w = -std::log(std::max(rng.uniform(), 1e-300));
    p += w * v[static_cast<size_t>(rng.uniform() * v.size())];
    total += w;
  }
  return p / total;
}

Eigen::Isometry3d randomPose(Rng& rng, double reach) {
  Eigen::Quaterniond q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(rng.uniform(-reach, reach), rng.uniform(-reach, reach), rng.uniform(-reach, reach));
  return pose;
}

}  // namespace

TEST(Volumes, OuterVolumesHoldEveryPointOfTheUrdfShapes) {
  Rng rng(3);
  const std::vector<Shape> shapes = urdfShapes();
  ASSERT_GT(shapes.size(), 20u);
  for (const Shape& shape : shapes) {
    const Volumes v = shapeVolumes(shape);
    ASSERT_GE(v.outer_count, 1);
    for (int k = 0; k < 400; ++k) {
      const Eigen::Vector3d p = pointOf(shape, rng, k % 2 == 0);
      for (int i = 0; i < v.outer_count; ++i) EXPECT_LE(outside(v.outer[i], p), 1e-12);
    }
  }
}

TEST(Volumes, InnerVolumesLieInsideTheUrdfShapes) {
  Rng rng(4);
  for (const Shape& shape : urdfShapes()) {
    const Volumes v = shapeVolumes(shape);
    ASSERT_GE(v.inner_count, 1);
    for (int i = 0; i < v.inner_count; ++i) {
      for (int k = 0; k < 400; ++k) EXPECT_TRUE(inside(shape, pointOf(v.inner[i], rng)));
    }
  }
}

TEST(Volumes, ConvexHullVolumesBoundTheHull) {
  // A box given as a closed triangle surface: its hull is the box itself.
  const Eigen::Vector3d half(0.03, 0.05, 0.12);
  std::vector<Eigen::Vector3d> vertices;
  for (int i = 0; i < 8; ++i) {
    vertices.emplace_back((i & 1 ? 1 : -1) * half.x(), (i & 2 ? 1 : -1) * half.y(), (i & 4 ? 1 : -1) * half.z());
  }
  const std::vector<Eigen::Vector3i> triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  const Shape box = Shape::box(2 * half);
  const Volumes hull = shapeVolumes(Shape::convex(vertices, triangles));
  ASSERT_EQ(hull.inner_count, 2);
  Rng rng(5);
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d p = pointOf(box, rng, k % 2 == 0);
    for (int i = 0; i < hull.outer_count; ++i) EXPECT_LE(outside(hull.outer[i], p), 1e-12);
    for (int i = 0; i < hull.inner_count; ++i) EXPECT_TRUE(inside(box, pointOf(hull.inner[i], rng)));
  }
  // An open surface (one face missing) gets nothing inside: its planes do not bound a solid.
  const std::vector<Eigen::Vector3i> open(triangles.begin(), triangles.end() - 2);
  EXPECT_EQ(shapeVolumes(Shape::convex(vertices, open)).inner_count, 0);
  EXPECT_EQ(shapeVolumes(Shape::mesh(vertices, triangles)).inner_count, 0);
}

TEST(Volumes, HullPiecesTogetherHoldEveryPointOfTheHull) {
  for (const Shape& hull : {frustumHull(0.05, 0.02, 0.15, 12), frustumHull(0.03, 0.06, 0.04, 9)}) {
    const Volumes v = shapeVolumes(hull);
    ASSERT_EQ(v.piece_count, Volumes::kPieces);
    const Volume* pieces = v.posedPieces();
    for (int i = 0; i < v.piece_count; ++i) ASSERT_EQ(pieces[i].kind, Volume::Kind::Capsule);
    Rng rng(8);
    for (int k = 0; k < 4000; ++k) {
      const Eigen::Vector3d p = pointOfHull(hull, rng, k % 3 == 0);
      double best = INFINITY;
      for (int i = 0; i < v.piece_count; ++i) best = std::min(best, outside(pieces[i], p));
      EXPECT_LE(best, 1e-12) << "point " << p.transpose();
      for (int i = 0; i < v.outer_count; ++i) EXPECT_LE(outside(v.outer[i], p), 1e-12);
    }
  }
}

// Beside the narrow end of a cone, inside the capsule and the box around the
// whole cone: only its pieces tell that a small ball there is clear of it.
TEST(Volumes, HullPiecesDecideWhereTheWholeHullsVolumesCannot) {
  const double h = 0.15;
  const Shape cone = frustumHull(0.05, 0.02, h, 12);
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 2) = 0.4;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Shape ball = Shape::sphere(0.004);
  Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
  at.translation() = turn * shear * Eigen::Vector3d(0.042, 0.0, 0.85 * h);
  const Volumes hull = shapeVolumes(cone).posed(Eigen::Isometry3d::Identity());
  const Volumes small = shapeVolumes(ball).posed(at);
  Volumes whole = hull;
  whole.piece_count = 0;
  EXPECT_EQ(decidePair(whole, small), PairVerdict::Undecided);
  EXPECT_EQ(decidePair(hull, small), PairVerdict::Apart);
  EXPECT_EQ(decidePair(small, hull), PairVerdict::Apart);
  Eigen::Vector3d c;
  double r;
  const auto gc = makeGeometry(cone, c, r), gb = makeGeometry(ball, c, r);
  fcl::DistanceRequestd request(true, false, 0.0, 0.0, 1e-8, fcl::GST_LIBCCD);
  fcl::DistanceResultd result;
  fcl::distance(gc.get(), Eigen::Isometry3d::Identity(), gb.get(), at, request, result);
  EXPECT_GT(result.min_distance, 0.0);
}

// Random pairs of the URDF's shapes, capsules and the box hull, posed so
// that many are within a few millimetres of touching: wherever the volumes
// decide, FCL agrees.
TEST(Volumes, VerdictsNeverContradictFclNearContact) {
  std::vector<Shape> shapes = urdfShapes();
  shapes.push_back(Shape::capsule(0.004, 0.3));  // a cable segment
  shapes.push_back(Shape::capsule(0.02, 0.0));
  shapes.push_back(Shape::sphere(0.03));
  // Hulls, decided by their pieces where their other volumes leave them open.
  for (int k = 0; k < 4; ++k) shapes.push_back(frustumHull(0.05, 0.02, 0.15, 12));
  for (int k = 0; k < 2; ++k) shapes.push_back(frustumHull(0.03, 0.06, 0.04, 9));
  Rng rng(6);
  int decided = 0, touching = 0, near = 0, checked = 0;
  for (int k = 0; k < 20000; ++k) {
    const Shape& a = shapes[static_cast<size_t>(rng.uniform() * shapes.size()) % shapes.size()];
    const Shape& b = shapes[static_cast<size_t>(rng.uniform() * shapes.size()) % shapes.size()];
    Eigen::Vector3d ca, cb;
    double ra, rb;
    const auto ga = makeGeometry(a, ca, ra), gb = makeGeometry(b, cb, rb);
    const Eigen::Isometry3d pa = randomPose(rng, 0.01);
    Eigen::Isometry3d pb = randomPose(rng, 0.0);
    // Along a random direction, at a distance around where the two meet.
    Eigen::Vector3d dir(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    dir.normalize();
    pb.translation() = pa.translation() + dir * rng.uniform(0.3, 1.1) * (ra + rb);
    // FCL's contact, kept only where it holds a hair (1e-5 m) nearer and further away.
    auto collide = [&](double shift) {
      Eigen::Isometry3d moved = pb;
      moved.translation() += shift * dir;
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      fcl::collide(ga.get(), pa, gb.get(), moved, request, result);
      return result.isCollision();
    };
    const bool hit = collide(0.0);
    if (collide(-1e-5) != hit || collide(1e-5) != hit) continue;
    ++checked;
    fcl::DistanceRequestd request(true, false, 0.0, 0.0, 1e-8, fcl::GST_LIBCCD);
    fcl::DistanceResultd result;
    const double d = hit ? 0.0 : (fcl::distance(ga.get(), pa, gb.get(), pb, request, result), result.min_distance);
    const PairVerdict verdict = decidePair(shapeVolumes(a).posed(pa), shapeVolumes(b).posed(pb));
    if (verdict == PairVerdict::Undecided) continue;
    ++decided;
    touching += verdict == PairVerdict::Touching;
    near += !hit && d < 0.01;
    EXPECT_EQ(verdict == PairVerdict::Touching, hit) << "distance " << d << " case " << k;
  }
  EXPECT_GT(checked, 15000);
  EXPECT_GT(decided, checked * 7 / 10);  // the volumes decide most pairs
  EXPECT_GT(touching, 1000);
  EXPECT_GT(near, 1000);  // free pairs within 1 cm
}
