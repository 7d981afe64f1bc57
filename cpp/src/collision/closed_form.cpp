#include "closed_form.hpp"

#include <algorithm>
#include <cmath>

namespace tetherplan {

namespace {
double clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }
}  // namespace

// The clamped closest parameters of the two lines, the standard derivation:
// s from the unclamped solution, t from s, then each re-clamped once.
double segmentSegmentDistance2(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1,
                               const Eigen::Vector3d& p2, const Eigen::Vector3d& q2) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-20;
  double s = 0.0, t = 0.0;
  if (a <= kTiny && e <= kTiny) return r.squaredNorm();
  if (a <= kTiny) {
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > kTiny * a * e ? clamp01((b * f - c * e) / denom) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
    }
  }
  return (p1 + s * d1 - p2 - t * d2).squaredNorm();
}

// The squared distance along the segment is convex and piecewise quadratic,
// its pieces split where a coordinate crosses a face plane (at most six
// crossings): the minimum of each piece's quadratic over its interval, the
// least of those, is the exact minimum.
double segmentBoxDistance2(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& half) {
  const Eigen::Vector3d d = b - a;
  double cuts[8];
  int n = 0;
  cuts[n++] = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) continue;
    for (double face : {-half[i], half[i]}) {
      const double t = (face - a[i]) / d[i];
      if (t > 0.0 && t < 1.0) cuts[n++] = t;
    }
  }
  cuts[n++] = 1.0;
  std::sort(cuts + 1, cuts + n - 1);
  double best = INFINITY;
  for (int k = 0; k + 1 < n; ++k) {
    const double lo = cuts[k], hi = cuts[k + 1];
    const double mid = 0.5 * (lo + hi);
    // On this piece each coordinate is below, within or above its slab.
    double qa = 0.0, qb = 0.0;  // f(t) = qa t^2 + 2 qb t + const, from the active axes
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    bool active[3];
    for (int i = 0; i < 3; ++i) {
      const double x = a[i] + mid * d[i];
      active[i] = x < -half[i] || x > half[i];
      if (!active[i]) continue;
      target[i] = x < 0.0 ? -half[i] : half[i];
      qa += d[i] * d[i];
      qb += (a[i] - target[i]) * d[i];
    }
    const double t = qa > 0.0 ? std::min(hi, std::max(lo, -qb / qa)) : lo;
    double f = 0.0;
    for (int i = 0; i < 3; ++i) {
      if (!active[i]) continue;
      const double x = a[i] + t * d[i];
      f += (x - target[i]) * (x - target[i]);
    }
    best = std::min(best, f);
    if (best == 0.0) break;
  }
  // A piece can start inside the box with no axis active at its midpoint
  // only if it lies inside: f is then 0 there, as computed.
  return best;
}

double boxBoxSeparation(const Eigen::Vector3d& ca, const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha,
                        const Eigen::Vector3d& cb, const Eigen::Matrix3d& rb, const Eigen::Vector3d& hb) {
  // B's axes and the centre offset in A's frame.
  const Eigen::Matrix3d r = ra.transpose() * rb;
  const Eigen::Vector3d t = ra.transpose() * (cb - ca);
  // A little slack on |r| keeps near-parallel edge axes from reporting a
  // separation that rounding made up; it only ever lowers a separation.
  const Eigen::Matrix3d abs_r = r.cwiseAbs().array() + 1e-12;
  double best = -INFINITY;
  for (int i = 0; i < 3; ++i) {
    best = std::max(best, std::abs(t[i]) - ha[i] - abs_r.row(i).dot(hb));
    best = std::max(best, std::abs(t.dot(r.col(i))) - abs_r.col(i).dot(ha) - hb[i]);
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      // Axis A_i x B_j, of length sin(angle) = |that cross product|.
      const double length = std::sqrt(std::max(0.0, 1.0 - r(i, j) * r(i, j)));
      if (length < 1e-9) continue;  // parallel edges: the face axes decide
      const double spread = ha[i1] * abs_r(i2, j) + ha[i2] * abs_r(i1, j) + hb[j1] * abs_r(i, j2) +
                            hb[j2] * abs_r(i, j1);
      const double offset = std::abs(t[i2] * r(i1, j) - t[i1] * r(i2, j));
      best = std::max(best, (offset - spread) / length);
    }
  }
  return best;
}

}  // namespace tetherplan
