#include "tetherplan/cable/angle_accumulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "tetherplan/util/checks.hpp"

namespace tetherplan {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kHalfPi = 0.5 * kPi;
// Consecutive cable directions this far apart (45°) are too sparse to say how
// the cable moved between them: the interval is bisected.
constexpr double kSparseStep = 0.25 * kPi;
constexpr double kPerpendicularTolerance = 1e-6;
// Below this distance the anchor sits on the tail and the cable has no direction.
constexpr double kMinCableLength = 1e-9;
// |q0·q1| below this is a half turn: slerp's way round is then decided by the
// quaternions' signs, not by the motion, so the interval cannot be trusted.
constexpr double kHalfTurnDot = 1e-9;

// TailGeometry with unit vectors, u made exactly perpendicular to υ: a sign
// test against a u that leans on υ would misplace states near b = π.
struct Frame {
  Eigen::Vector3d tail, normal, side;
  double beta;
};

std::string indexed(const char* what, std::size_t i) {
  return std::string(what) + "[" + std::to_string(i) + "]";
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

Eigen::Vector3d unitVector(const Eigen::Vector3d& v, const char* what) {
  if (!finite(v)) throw std::invalid_argument(std::string(what) + ": contains NaN or inf");
  const double norm = v.norm();
  if (!(norm > 1e-12)) throw std::invalid_argument(std::string(what) + ": must be a nonzero vector");
  return v / norm;
}

Frame checkedFrame(const TailGeometry& g) {
  Frame f;
  if (!finite(g.tail)) throw std::invalid_argument("tail: contains NaN or inf");
  f.tail = g.tail;
  f.normal = unitVector(g.tail_normal, "tail_normal");
  const Eigen::Vector3d u = unitVector(g.side_axis, "side_axis");
  const double c = u.dot(f.normal);
  if (std::abs(c) > kPerpendicularTolerance) {
    throw std::invalid_argument("side_axis: must be perpendicular to tail_normal (cosine between them is " +
                                std::to_string(c) + ")");
  }
  f.side = (u - c * f.normal).normalized();
  // π/2 itself must pass whichever way the caller rounded it.
  if (!std::isfinite(g.beta) || !(g.beta > 0.0) || g.beta > kHalfPi + 1e-12) {
    throw std::invalid_argument("beta: must be in (0, pi/2], got " + std::to_string(g.beta));
  }
  f.beta = std::min(g.beta, kHalfPi);
  return f;
}

void readPose(const double* m, std::size_t i, Eigen::Matrix3d& r, Eigen::Vector3d& t) {
  switch (rigidProblem(m)) {
    case RigidProblem::NotFinite:
      throw std::invalid_argument(indexed("tool_poses", i) + ": not a rigid transform: contains NaN or inf");
    case RigidProblem::BottomRow:
      throw std::invalid_argument(indexed("tool_poses", i) +
                                  ": not a rigid transform: bottom row must be [0, 0, 0, 1]");
    case RigidProblem::NotRotation:
      throw std::invalid_argument(indexed("tool_poses", i) +
                                  ": not a rigid transform: rotation part is not orthonormal with determinant +1");
    case RigidProblem::None:
      break;
  }
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  t << m[3], m[7], m[11];
}

// b, φ and the unit direction of the cable from the tail (tool pose r, t) to
// anchor a, in Σt. False when the anchor is on the tail. atan2(|υ×α|, υ·α)
// keeps b accurate near 0 and π, where acos of a dot product loses digits.
inline bool signedBending(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, const Eigen::Vector3d& a,
                          const Frame& f, double& bending, double& phi, Eigen::Vector3d& direction) {
  const Eigen::Vector3d d = a - (r * f.tail + t);
  if (!(d.squaredNorm() > kMinCableLength * kMinCableLength)) return false;
  direction = (r.transpose() * d).normalized();
  bending = std::atan2(f.normal.cross(direction).norm(), f.normal.dot(direction));
  phi = direction.dot(f.side) >= 0.0 ? bending : -bending;
  if (phi <= -kPi) phi = kPi;  // b = π with α·u rounding below 0: keep φ in (−π, π]
  return true;
}

// The change of Φ between two nearby cable directions. On one side of the
// plane α·u = 0, φ = ±b is continuous and Φ follows it. Crossing that plane
// flips the sign of φ; where the crossing happens decides what it means:
// behind the tail (nearer −υ than the sideways axis w = υ × u) the cable has
// gone round the back and keeps winding, SPEC's wrap; in front or sideways
// it has not wound round anything and Φ simply changes sign. (Wrapping every
// crossing, as SPEC's wording does, turns a cable swinging sideways past the
// hand at b just above 90° into half a turn of winding.)
inline double stepAngle(const Eigen::Vector3d& a0, double phi0, const Eigen::Vector3d& a1, double phi1,
                        const Frame& f) {
  const double s0 = a0.dot(f.side), s1 = a1.dot(f.side);
  // Same side: the small change (φ = +π and −π are one direction at b = π).
  if ((s0 >= 0.0) == (s1 >= 0.0)) return wrapAngle(phi1 - phi0);
  const double t = s0 / (s0 - s1);
  const Eigen::Vector3d c = a0 + t * (a1 - a0);
  const double behind = -c.dot(f.normal);
  const double sideways = std::abs(c.dot(f.normal.cross(f.side)));
  return behind > sideways ? wrapAngle(phi1 - phi0) : phi1 - phi0;
}

inline double directionChange(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1) {
  return std::atan2(a0.cross(a1).norm(), a0.dot(a1));
}

// One interval i-1 -> i over which the cable direction turned by kSparseStep
// or more: too far apart to tell how the cable got from one to the other, so
// follow the interpolated motion instead.
struct Bisection {
  const Frame& frame;
  Eigen::Quaterniond q0, q1;
  Eigen::Vector3d t0, t1, a0, a1;
  int max_depth;
  int midpoints = 0;
  bool unresolved = false;

  double accumulate(double s0, double s1, const Eigen::Vector3d& d0, double phi0, const Eigen::Vector3d& d1,
                    double phi1, int depth) {
    if (directionChange(d0, d1) < kSparseStep) return stepAngle(d0, phi0, d1, phi1, frame);
    if (depth >= max_depth) {
      unresolved = true;
      return stepAngle(d0, phi0, d1, phi1, frame);
    }
    const double s = 0.5 * (s0 + s1);
    const Eigen::Matrix3d r = q0.slerp(s, q1).toRotationMatrix();
    const Eigen::Vector3d t = (1.0 - s) * t0 + s * t1;
    const Eigen::Vector3d a = (1.0 - s) * a0 + s * a1;
    ++midpoints;
    double b = 0.0, phi = 0.0;
    Eigen::Vector3d d;
    if (!signedBending(r, t, a, frame, b, phi, d)) {
      // The interpolated anchor passes through the tail: no direction there,
      // hence no way to tell how the cable got round.
      unresolved = true;
      return stepAngle(d0, phi0, d1, phi1, frame);
    }
    return accumulate(s0, s, d0, phi0, d, phi, depth + 1) + accumulate(s, s1, d, phi, d1, phi1, depth + 1);
  }
};

}  // namespace

double wrapAngle(double x) {
  if (x > -kPi && x <= kPi) return x;
  double r = std::remainder(x, kTwoPi);
  if (r <= -kPi) r += kTwoPi;
  if (r > kPi) r -= kTwoPi;
  return r;
}

AccSummary angleAccumulation(const double* tool_poses, const double* anchors, std::size_t n,
                             const TailGeometry& geometry, const AccOutputs& out, const AccOptions& options) {
  const Frame f = checkedFrame(geometry);
  if (options.max_depth < 0 || options.max_depth > 30) {
    throw std::invalid_argument("max_depth: must be in [0, 30], got " + std::to_string(options.max_depth));
  }
  AccSummary summary;
  Eigen::Matrix3d r, r_prev;
  Eigen::Vector3d t, t_prev, a, a_prev, dir, dir_prev;
  double phi_prev = 0.0, unwrapped = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    readPose(tool_poses + 16 * i, i, r, t);
    a = Eigen::Map<const Eigen::Vector3d>(anchors + 3 * i);
    if (!finite(a)) throw std::invalid_argument(indexed("anchors", i) + ": contains NaN or inf");
    double b = 0.0, phi = 0.0;
    if (!signedBending(r, t, a, f, b, phi, dir)) {
      throw std::invalid_argument(indexed("anchors", i) + ": coincides with the tail point of " +
                                  indexed("tool_poses", i) + ", so the cable has no direction");
    }
    if (i == 0) {
      unwrapped = phi;
    } else if (directionChange(dir_prev, dir) < kSparseStep) {
      unwrapped += stepAngle(dir_prev, phi_prev, dir, phi, f);
    } else {
      Bisection step{f, Eigen::Quaterniond(r_prev), Eigen::Quaterniond(r), t_prev, t, a_prev, a,
                     options.max_depth};
      unwrapped += step.accumulate(0.0, 1.0, dir_prev, phi_prev, dir, phi, 0);
      if (std::abs(step.q0.dot(step.q1)) < kHalfTurnDot) step.unresolved = true;
      ++summary.subdivided_intervals;
      summary.midpoints += step.midpoints;
      if (step.unresolved) summary.unresolved.push_back(static_cast<int>(i));
    }
    out.bending[i] = b;
    out.phi[i] = phi;
    out.phi_unwrapped[i] = unwrapped;
    out.acc_ee[i] = std::max(0.0, unwrapped - f.beta);
    out.acc_tool[i] = std::max(0.0, -unwrapped - kHalfPi);
    out.acc[i] = out.acc_ee[i] + out.acc_tool[i];
    r_prev = r;
    t_prev = t;
    a_prev = a;
    dir_prev = dir;
    phi_prev = phi;
  }
  return summary;
}

AccResult angleAccumulation(const double* tool_poses, const double* anchors, std::size_t n,
                            const TailGeometry& geometry, const AccOptions& options) {
  AccResult result;
  for (auto* v : {&result.bending, &result.phi, &result.phi_unwrapped, &result.acc, &result.acc_ee,
                  &result.acc_tool}) {
    v->resize(n);
  }
  const AccOutputs out{result.bending.data(), result.phi.data(), result.phi_unwrapped.data(),
                       result.acc.data(), result.acc_ee.data(), result.acc_tool.data()};
  result.summary = angleAccumulation(tool_poses, anchors, n, geometry, out, options);
  return result;
}

Eigen::Vector3d sideAxis(const Eigen::Vector3d& hand_point, const Eigen::Vector3d& tail,
                         const Eigen::Vector3d& tail_normal, double min_offset) {
  if (!(min_offset > 0.0) || !std::isfinite(min_offset)) {
    throw std::invalid_argument("min_offset: must be a positive distance");
  }
  if (!finite(hand_point)) throw std::invalid_argument("hand_point: contains NaN or inf");
  if (!finite(tail)) throw std::invalid_argument("tail: contains NaN or inf");
  const Eigen::Vector3d v = unitVector(tail_normal, "tail_normal");
  const Eigen::Vector3d d = hand_point - tail;
  const Eigen::Vector3d side = d - d.dot(v) * v;
  const double offset = side.norm();
  if (!(offset >= min_offset)) {
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "%.3g m off it, less than min_offset %.3g m", offset, min_offset);
    throw TailAxisError(std::string("hand_point: lies on the tail axis (the line through tail "
                                            "along tail_normal; ") + buffer +
                                "), so the hand is on no side of it and the side axis u is undefined");
  }
  return side / offset;
}

double graspAngle(const double* points, std::size_t n, const Eigen::Vector3d& tail,
                  const Eigen::Vector3d& tail_normal) {
  if (!finite(tail)) throw std::invalid_argument("tail: contains NaN or inf");
  const Eigen::Vector3d v = unitVector(tail_normal, "tail_normal");
  double best = kHalfPi;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(points + 3 * i);
    if (!finite(p)) throw std::invalid_argument(indexed("points", i) + ": contains NaN or inf");
    const Eigen::Vector3d d = p - tail;
    // A sample on T itself has no direction; its neighbours on the surface do.
    if (!(d.squaredNorm() > 1e-24)) continue;
    best = std::min(best, std::atan2(v.cross(d).norm(), v.dot(d)));
  }
  return std::max(best, kMinGraspAngle);
}

}  // namespace tetherplan
