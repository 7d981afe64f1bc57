#include "tetherplan/collision/volumes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include <Eigen/Eigenvalues>

#include "closed_form.hpp"

namespace tetherplan {

namespace {

// Margins within which the volumes do not decide: FCL's own tolerances are
// far coarser, so a pair this close is left to it rather than answered by a
// rounding of ours.
constexpr double kHair = 1e-9;

double capsuleBox(const Volume& c, const Volume& box) {
  const Eigen::Matrix3d to_box = box.axes.transpose();
  const Eigen::Vector3d a = to_box * (c.a - box.a), b = to_box * (c.b - box.a);
  // Most pairs are clear along one of the box's axes: that gap is already
  // a positive lower bound, with no need for the exact distance.
  double gap = -INFINITY;
  for (int i = 0; i < 3; ++i) {
    gap = std::max(gap, std::min(a[i], b[i]) - box.half[i]);
    gap = std::max(gap, -std::max(a[i], b[i]) - box.half[i]);
  }
  if (gap > c.radius) return gap - c.radius;
  // Clipped to the box grown by the radius (and a micrometre) on every side:
  // a segment that misses it is that much further than the radius from the
  // box; one that crosses the box itself meets it. Only the rest needs the
  // exact distance.
  constexpr double kMargin = 1e-6;
  const Eigen::Vector3d d = b - a;
  double lo = 0.0, hi = 1.0;
  bool crosses_box = true;
  for (int i = 0; i < 3 && lo <= hi; ++i) {
    const double grown = box.half[i] + c.radius + kMargin;
    if (d[i] == 0.0) {
      crosses_box = crosses_box && std::abs(a[i]) <= box.half[i];
      if (std::abs(a[i]) > grown) return kMargin;
      continue;
    }
    double t0 = (-grown - a[i]) / d[i], t1 = (grown - a[i]) / d[i];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
  }
  if (lo > hi) return kMargin;
  if (crosses_box) {
    double in_lo = 0.0, in_hi = 1.0;
    for (int i = 0; i < 3; ++i) {
      if (d[i] == 0.0) continue;
      double t0 = (-box.half[i] - a[i]) / d[i], t1 = (box.half[i] - a[i]) / d[i];
      if (t0 > t1) std::swap(t0, t1);
      in_lo = std::max(in_lo, t0);
      in_hi = std::min(in_hi, t1);
    }
    if (in_lo < in_hi) return -c.radius;  // the axis runs through the box
  }
  return std::sqrt(segmentBoxDistance2(a, b, box.half)) - c.radius;
}

// A capsule around points: along `axis` through `center`, the radius the
// largest distance from the axis, each end pulled in as far as every point
// stays within the radius of the segment.
Volume capsuleAround(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& center,
                     const Eigen::Vector3d& axis) {
  double radius = 0.0;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d v = p - center;
    radius = std::max(radius, (v - v.dot(axis) * axis).norm());
  }
  radius = radius * (1.0 + 1e-12) + 1e-12;
  double top = -INFINITY, bottom = INFINITY;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d v = p - center;
    const double t = v.dot(axis);
    const double slack = std::sqrt(std::max(0.0, radius * radius - (v - t * axis).squaredNorm()));
    top = std::max(top, t - slack);
    bottom = std::min(bottom, t + slack);
  }
  if (bottom > top) bottom = top = 0.5 * (bottom + top);
  return Volume::capsule(center + bottom * axis, center + top * axis, radius);
}

// A capsule inside a convex hull given as a closed surface of triangles:
// along the longest spread through the vertices' centroid, as thick as
// keeps the most volume; inside because both ends keep the radius from
// every face plane. None (radius 0) unless every edge joins exactly two
// triangles and no vertex lies outside any face plane, so that the planes
// bound exactly the hull FCL decides.
bool capsuleInsideHull(const Shape& shape, const Eigen::Vector3d& axis, Volume& out) {
  const auto& v = shape.vertices;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : v) centroid += p;
  centroid /= static_cast<double>(v.size());
  std::map<std::pair<int, int>, int> edges;
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> offsets;
  double scale = 0.0;
  for (const Eigen::Vector3d& p : v) scale = std::max(scale, (p - centroid).norm());
  for (const Eigen::Vector3i& t : shape.triangles) {
    for (int k = 0; k < 3; ++k) ++edges[std::minmax(t[k], t[(k + 1) % 3])];
    Eigen::Vector3d n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    if (n.norm() < 1e-12 * scale * scale) continue;
    n.normalize();
    double d = n.dot(v[t[0]]);
    if (n.dot(centroid) > d) {
      n = -n;
      d = -d;
    }
    normals.push_back(n);
    offsets.push_back(d);
  }
  for (const auto& [edge, count] : edges) {
    if (count != 2) return false;
  }
  const double tolerance = 1e-9 * scale;
  for (size_t f = 0; f < normals.size(); ++f) {
    for (const Eigen::Vector3d& p : v) {
      if (normals[f].dot(p) > offsets[f] + tolerance) return false;
    }
  }
  double room = INFINITY;  // distance from the centroid to the nearest face plane
  for (size_t f = 0; f < normals.size(); ++f) room = std::min(room, offsets[f] - normals[f].dot(centroid));
  if (!(room > 0.0)) return false;
  double best = 0.0;
  for (double fraction : {0.4, 0.55, 0.7, 0.85}) {
    const double r = fraction * room;
    double lo = -INFINITY, hi = INFINITY;
    for (size_t f = 0; f < normals.size(); ++f) {
      const double along = normals[f].dot(axis), slack = offsets[f] - normals[f].dot(centroid) - r - tolerance;
      if (along > 1e-12) hi = std::min(hi, slack / along);
      if (along < -1e-12) lo = std::max(lo, slack / along);
    }
    if (!(hi >= lo)) continue;
    const double volume = r * r * (hi - lo) + 4.0 / 3.0 * r * r * r;
    if (volume > best) {
      best = volume;
      out = Volume::capsule(centroid + lo * axis, centroid + hi * axis, r);
    }
  }
  return best > 0.0;
}

// The box around `points` with the given axes (columns), a hair larger so
// that rounding never leaves a point outside.
Volume boxAround(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix3d& axes) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d local = axes.transpose() * p;
    lo = lo.cwiseMin(local);
    hi = hi.cwiseMax(local);
  }
  const Eigen::Vector3d half = (0.5 * (hi - lo)) * (1.0 + 1e-12) + Eigen::Vector3d::Constant(1e-12);
  return Volume::box(axes * (0.5 * (lo + hi)), axes, half);
}

double boxVolume(const Volume& v) { return v.half.prod(); }

double capsuleVolume(const Volume& v) {
  return M_PI * v.radius * v.radius * ((v.b - v.a).norm() + 4.0 / 3.0 * v.radius);
}

// The principal axes of `points` (a right-handed frame).
Eigen::Matrix3d principalAxes(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) covariance += (p - mean) * (p - mean).transpose();
  Eigen::Matrix3d axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvectors();
  if (axes.determinant() < 0) axes.col(0) = -axes.col(0);
  return axes;
}

// The smaller of the box in the shape frame and along the points' principal axes.
Volume smallBoxAround(const std::vector<Eigen::Vector3d>& points) {
  const Volume aligned = boxAround(points, Eigen::Matrix3d::Identity());
  const Volume principal = boxAround(points, principalAxes(points));
  return boxVolume(principal) < boxVolume(aligned) ? principal : aligned;
}

// The points whose convex hull is the part of the surface between the
// planes t = lo and t = hi along `axis`: its vertices there, and where its
// triangles' edges cross the planes. The part of a closed convex surface's
// solid there is their hull too (a convex body is the hull of its boundary).
std::vector<Eigen::Vector3d> slabPoints(const Shape& shape, const Eigen::Vector3d& axis, double lo, double hi) {
  std::vector<Eigen::Vector3d> out;
  const auto& v = shape.vertices;
  for (const Eigen::Vector3d& p : v) {
    const double t = p.dot(axis);
    if (t >= lo && t <= hi) out.push_back(p);
  }
  for (const Eigen::Vector3i& tri : shape.triangles) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& a = v[tri[k]];
      const Eigen::Vector3d& b = v[tri[(k + 1) % 3]];
      const double ta = a.dot(axis), tb = b.dot(axis);
      for (double plane : {lo, hi}) {
        if ((ta - plane) * (tb - plane) < 0.0) out.push_back(a + (plane - ta) / (tb - ta) * (b - a));
      }
    }
  }
  return out;
}

// The smallest of the capsules around `points` along their principal axes
// and the shape frame's.
Volume smallCapsuleAround(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  const Eigen::Matrix3d principal = principalAxes(points);
  Volume best;
  double best_volume = INFINITY;
  for (int c = 0; c < 6; ++c) {
    const Eigen::Vector3d axis = c < 3 ? Eigen::Vector3d::Unit(c) : Eigen::Vector3d(principal.col(c - 3));
    const Volume v = capsuleAround(points, mean, axis);
    const double volume = capsuleVolume(v);
    if (volume < best_volume) {
      best_volume = volume;
      best = v;
    }
  }
  return best;
}

// Slabs of equal thickness across the shape along each of the shape
// frame's and the principal axes; the axis whose pieces are smallest in all.
void slabPieces(const Shape& shape, Volumes& v) {
  const Eigen::Matrix3d principal = principalAxes(shape.vertices);
  double best = INFINITY;
  for (int c = 0; c < 6; ++c) {
    const Eigen::Vector3d axis = c < 3 ? Eigen::Vector3d::Unit(c) : Eigen::Vector3d(principal.col(c - 3));
    double lo = INFINITY, hi = -INFINITY;
    for (const Eigen::Vector3d& p : shape.vertices) {
      lo = std::min(lo, p.dot(axis));
      hi = std::max(hi, p.dot(axis));
    }
    Volume pieces[Volumes::kPieces];
    double total = 0.0;
    int count = 0;
    for (int k = 0; k < Volumes::kPieces; ++k) {
      const double a = lo + (hi - lo) * k / Volumes::kPieces;
      const double b = k + 1 == Volumes::kPieces ? hi : lo + (hi - lo) * (k + 1) / Volumes::kPieces;
      const std::vector<Eigen::Vector3d> points = slabPoints(shape, axis, a, b);
      if (points.empty()) continue;
      pieces[count] = smallCapsuleAround(points);
      total += capsuleVolume(pieces[count++]);
    }
    if (count > 0 && total < best) {
      best = total;
      v.setPieces(pieces, count);
    }
  }
}

Volumes meshVolumes(const Shape& shape) {
  Volumes v;
  Eigen::Vector3d lo = shape.vertices[0], hi = shape.vertices[0];
  for (const Eigen::Vector3d& p : shape.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  int longest = 0;
  (hi - lo).maxCoeff(&longest);
  v.outer[v.outer_count++] = capsuleAround(shape.vertices, center, Eigen::Vector3d::Unit(longest));
  v.outer[v.outer_count++] = smallBoxAround(shape.vertices);
  slabPieces(shape, v);
  // A mesh is a surface (a body inside it is no contact): nothing inside.
  // A hull gets a capsule along its longest spread and one along the next.
  if (shape.kind == Shape::Kind::Convex) {
    const Eigen::Vector3d spread = hi - lo;
    const int next = spread[(longest + 1) % 3] >= spread[(longest + 2) % 3] ? (longest + 1) % 3 : (longest + 2) % 3;
    for (int axis : {longest, next}) {
      if (capsuleInsideHull(shape, Eigen::Vector3d::Unit(axis), v.inner[v.inner_count])) ++v.inner_count;
    }
  }
  return v;
}

// Two capsules whose bounding spheres are apart need no closest points.
bool capsulesApart(const Volume& x, const Volume& y) {
  const double reach = x.radius + y.radius + 0.5 * ((x.b - x.a).norm() + (y.b - y.a).norm()) + kHair;
  return (0.5 * (x.a + x.b - y.a - y.b)).squaredNorm() > reach * reach || separation(x, y) > kHair;
}

// Every piece of `a` apart from `b`: from each of b's pieces where b has
// them (their bounding spheres sort out most), else from one of b's outer
// volumes.
bool piecesApart(const Volumes& a, const Volumes& b) {
  const Volume* pa = a.posedPieces();
  const Volume* pb = b.piece_count > 0 ? b.posedPieces() : nullptr;
  for (int i = 0; i < a.piece_count; ++i) {
    bool apart = pb != nullptr;
    for (int j = 0; j < b.piece_count && apart; ++j) apart = capsulesApart(pa[i], pb[j]);
    for (int j = 0; pb == nullptr && j < b.outer_count && !apart; ++j) apart = separation(pa[i], b.outer[j]) > kHair;
    if (!apart) return false;
  }
  return true;
}

}  // namespace

Volume Volume::capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) {
  Volume v;
  v.kind = Kind::Capsule;
  v.a = a;
  v.b = b;
  v.radius = radius;
  return v;
}

Volume Volume::box(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half) {
  Volume v;
  v.kind = Kind::Box;
  v.a = center;
  v.axes = axes;
  v.half = half;
  v.aligned = axes.isIdentity(0.0);
  return v;
}

void Volume::poseInto(const Eigen::Isometry3d& pose, Volume& out) const {
  out.kind = kind;
  out.a = pose * a;
  if (kind == Kind::Capsule) {
    out.b = pose * b;
    out.radius = radius;
  } else {
    out.axes = aligned ? Eigen::Matrix3d(pose.linear()) : Eigen::Matrix3d(pose.linear() * axes);
    out.half = half;
    out.aligned = false;
  }
}

Volume Volume::posed(const Eigen::Isometry3d& pose) const {
  Volume v;
  poseInto(pose, v);
  return v;
}

double separation(const Volume& x, const Volume& y) {
  if (x.kind == Volume::Kind::Capsule && y.kind == Volume::Kind::Capsule) {
    return std::sqrt(segmentSegmentDistance2(x.a, x.b, y.a, y.b)) - x.radius - y.radius;
  }
  if (x.kind == Volume::Kind::Capsule) return capsuleBox(x, y);
  if (y.kind == Volume::Kind::Capsule) return capsuleBox(y, x);
  return boxBoxSeparation(x.a, x.axes, x.half, y.a, y.axes, y.half);
}

void Volumes::setPieces(const Volume* pieces, int count) {
  piece_count = count;
  std::copy(pieces, pieces + count, pieces_);
}

void Volumes::poseRest() const {
  if (rest_posed_) return;
  // An exact shape's one inner volume is its outer one.
  for (int i = 0; i < inner_count; ++i) {
    if (exact) {
      inner[i] = outer[i];
    } else {
      source_->inner[i].poseInto(*pose_, inner[i]);
    }
  }
  for (int i = 0; i < piece_count; ++i) source_->pieces_[i].poseInto(*pose_, pieces_[i]);
  rest_posed_ = true;
}

const Volume* Volumes::posedInner() const {
  poseRest();
  return inner;
}

const Volume* Volumes::posedPieces() const {
  poseRest();
  return pieces_;
}

void Volumes::poseInto(const Eigen::Isometry3d& pose, Volumes& out) const {
  out.outer_count = outer_count;
  out.inner_count = inner_count;
  out.piece_count = piece_count;
  out.exact = exact;
  for (int i = 0; i < outer_count; ++i) outer[i].poseInto(pose, out.outer[i]);
  poseRest();
  out.rest_posed_ = false;
  out.source_ = this;
  out.pose_ = &pose;
}

Volumes Volumes::posed(const Eigen::Isometry3d& pose) const {
  Volumes v;
  poseInto(pose, v);
  v.poseRest();  // now, while `pose` is alive: the copy returned owns its volumes
  v.source_ = nullptr;
  v.pose_ = nullptr;
  return v;
}

Volumes shapeVolumes(const Shape& shape) {
  Volumes v;
  const Eigen::Vector3d& d = shape.dims;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  switch (shape.kind) {
    case Shape::Kind::Box:
      v.outer[v.outer_count++] = v.inner[v.inner_count++] = Volume::box(Eigen::Vector3d::Zero(), identity, 0.5 * d);
      v.exact = true;
      return v;
    case Shape::Kind::Sphere:
      v.outer[v.outer_count++] = v.inner[v.inner_count++] =
          Volume::capsule(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), d.x());
      v.exact = true;
      return v;
    case Shape::Kind::Capsule:
      v.outer[v.outer_count++] = v.inner[v.inner_count++] = Volume::capsule(-0.5 * d.y() * z, 0.5 * d.y() * z, d.x());
      v.exact = true;
      return v;
    case Shape::Kind::Cylinder: {
      const double r = d.x(), h = 0.5 * d.y();
      // Around: the capsule over the axis and the box over the disk;
      // inside: the capsule that fits between the end faces and the box
      // inscribed in the disk, both shrunk a hair so rounding keeps them in.
      v.outer[v.outer_count++] = Volume::capsule(-h * z, h * z, r);
      v.outer[v.outer_count++] = Volume::box(Eigen::Vector3d::Zero(), identity, Eigen::Vector3d(r, r, h));
      const double ri = std::min(r, h) * (1.0 - 1e-9);
      v.inner[v.inner_count++] = Volume::capsule(-(h - ri) * z, (h - ri) * z, ri);
      const double side = r * std::sqrt(0.5) * (1.0 - 1e-9);
      v.inner[v.inner_count++] = Volume::box(Eigen::Vector3d::Zero(), identity,
                                             Eigen::Vector3d(side, side, h * (1.0 - 1e-9)));
      return v;
    }
    case Shape::Kind::Mesh:
    case Shape::Kind::Convex:
      return meshVolumes(shape);
  }
  return v;
}

namespace {

// Some inner volumes of the two overlapping by more than a hair.
bool innerVolumesMeet(const Volumes& a, const Volumes& b) {
  const Volume* inner_a = a.posedInner();
  const Volume* inner_b = b.posedInner();
  for (int i = 0; i < a.inner_count; ++i) {
    for (int j = 0; j < b.inner_count; ++j) {
      if (separation(inner_a[i], inner_b[j]) < -kHair) return true;
    }
  }
  return false;
}

// decidePair's verdict once the outer volumes have not shown the pair apart.
PairVerdict decideWithinOuter(const Volumes& a, const Volumes& b) {
  if (innerVolumesMeet(a, b)) return PairVerdict::Touching;
  // The shape with more pieces is cut finer: its pieces go first.
  const bool a_first = a.piece_count >= b.piece_count;
  if ((a.piece_count > 0 || b.piece_count > 0) && (a_first ? piecesApart(a, b) : piecesApart(b, a))) {
    return PairVerdict::Apart;
  }
  return PairVerdict::Undecided;
}

// A lower bound on the distance from shape a to shape b through a's pieces
// (their union holds a): each piece against b's pieces (whose union holds
// b), or against b's outer volumes, whichever shows it further.
double piecesBound(const Volumes& a, const Volumes& b) {
  const Volume* pa = a.posedPieces();
  const Volume* pb = b.piece_count > 0 ? b.posedPieces() : nullptr;
  double bound = std::numeric_limits<double>::infinity();
  for (int i = 0; i < a.piece_count && bound > kHair; ++i) {
    double piece = -std::numeric_limits<double>::infinity();
    if (pb != nullptr) {
      piece = std::numeric_limits<double>::infinity();
      for (int j = 0; j < b.piece_count; ++j) piece = std::min(piece, separation(pa[i], pb[j]));
    }
    for (int j = 0; j < b.outer_count; ++j) piece = std::max(piece, separation(pa[i], b.outer[j]));
    bound = std::min(bound, piece);
  }
  return bound;
}

PairVerdict exactVerdict(double s) {
  return s > kHair ? PairVerdict::Apart : s < -kHair ? PairVerdict::Touching : PairVerdict::Undecided;
}

}  // namespace

PairVerdict decidePair(const Volumes& a, const Volumes& b) {
  if (a.exact && b.exact) return exactVerdict(separation(a.outer[0], b.outer[0]));
  for (int i = 0; i < a.outer_count; ++i) {
    for (int j = 0; j < b.outer_count; ++j) {
      if (separation(a.outer[i], b.outer[j]) > kHair) return PairVerdict::Apart;
    }
  }
  return decideWithinOuter(a, b);
}

double clearanceBound(const Volumes& a, const Volumes& b, double enough, PairVerdict& verdict) {
  if (a.exact && b.exact) {
    const double s = separation(a.outer[0], b.outer[0]);
    verdict = exactVerdict(s);
    return verdict == PairVerdict::Apart ? s : 0.0;
  }
  // Each outer volume holds its shape, so the shapes are at least as far
  // apart as any two of them.
  double best = -1.0;
  for (int i = 0; i < a.outer_count && best < enough; ++i) {
    for (int j = 0; j < b.outer_count && best < enough; ++j) best = std::max(best, separation(a.outer[i], b.outer[j]));
  }
  if (best > kHair) {
    verdict = PairVerdict::Apart;
    return best;
  }
  if (innerVolumesMeet(a, b)) {
    verdict = PairVerdict::Touching;
    return 0.0;
  }
  if (a.piece_count > 0 || b.piece_count > 0) {
    const bool a_first = a.piece_count >= b.piece_count;
    const double bound = a_first ? piecesBound(a, b) : piecesBound(b, a);
    if (bound > kHair) {
      verdict = PairVerdict::Apart;
      return bound;
    }
  }
  verdict = PairVerdict::Undecided;
  return 0.0;
}

}  // namespace tetherplan
