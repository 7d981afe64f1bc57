#include "tetherplan/cable/cable_shape.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tetherplan {

namespace {

// A far end this close above the floor is on it (F on the table top, a few
// millimetres above the cable's floor height): the cable may lie up to it.
constexpr double kOnTheFloor = 0.02;

// x > 0 with sinh(x) / x = ratio (ratio > 1). sinh(x)/x grows monotonically
// from 1, so bracket and bisect: robust for ratios near 1 (almost taut) and
// large ones (very slack) alike.
double solveSinhRatio(double ratio) {
  double lo = 0.0, hi = 1.0;
  while (std::sinh(hi) / hi < ratio) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (std::sinh(mid) / mid < ratio) lo = mid; else hi = mid;
  }
  return 0.5 * (lo + hi);
}

// A cable hanging from height h above the floor that touches down with no
// slope and lies on: the catenary with its vertex at the touch-down point,
// parameter a, has hanging length s = sqrt(h^2 + 2 a h) over the horizontal
// x = a asinh(s / a). Its excess s - x over the horizontal falls from h
// (a -> 0: straight down) to 0 (a -> inf: flat), so bisect (in log a) for
// the excess the cable's length leaves. Returns a.
double solveTouchdown(double h, double excess) {
  const auto gap = [h](double a) {
    const double s = std::sqrt(h * h + 2.0 * a * h);
    return s - a * std::asinh(s / a);
  };
  double lo = 1e-9 * h, hi = h;
  for (int i = 0; i < 200 && gap(hi) > excess; ++i) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (gap(mid) > excess) lo = mid; else hi = mid;
  }
  return std::sqrt(lo * hi);
}

// The cable of `length` from `from` (above the floor) to `to` (on it) that
// would sag below the floor: hanging from `from` to where it touches down,
// then lying straight to `to`, so that it keeps its length. Cable beyond
// what hangs straight down and lies straight to `to` (excess above the
// height) has no shape we can know; it is drawn straight down, then along
// the floor, and that extra is left out. Empty where the cable is too
// nearly taut to lie at all: it would touch down beyond `to` (or, with no
// cable to spare over the floor's length, not hang down to it), and the
// free curve, lifted onto the floor where it dips below, is its shape.
std::vector<Eigen::Vector3d> touchingDown(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double length,
                                          int points, double floor_z, double span) {
  const double h = from.z() - floor_z;
  // The end may sit up to the margin above the floor: the last stretch
  // rises to it, which takes at most that much more cable.
  const double excess = length - span - std::max(to.z() - floor_z, 0.0);
  if (!(excess > 1e-12)) return {};
  double a = 0.0, x = 0.0;
  const bool hangs = excess < h;
  if (hangs) {
    a = solveTouchdown(h, excess);
    x = a * std::asinh(std::sqrt(h * h + 2.0 * a * h) / a);
    if (x > span) return {};
  }
  std::vector<Eigen::Vector3d> out(points);
  const Eigen::Vector3d chord = to - from;
  for (int k = 0; k < points; ++k) {
    const double t = static_cast<double>(k) / (points - 1);
    const double u = t * span;   // horizontal distance from `from`
    Eigen::Vector3d p = from + t * chord;
    if (k == 0) {
      p = from;
    } else if (k == points - 1) {
      p = to;
    } else if (hangs && u < x) {
      p.z() = floor_z + a * (std::cosh((x - u) / a) - 1.0);
    } else {
      p.z() = floor_z;   // lying; the last point rises to `to`, at most the margin above the floor
    }
    out[k] = p;
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector3d> catenary(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double length,
                                      int points, double floor_z) {
  if (points < 2) throw std::invalid_argument("catenary: at least 2 points, got " + std::to_string(points));
  if (!std::isfinite(length)) throw std::invalid_argument("catenary: length is not finite");
  std::vector<Eigen::Vector3d> out(points);
  const Eigen::Vector3d chord = to - from;
  const Eigen::Vector2d horizontal(chord.x(), chord.y());
  const double span = horizontal.norm();
  const double rise = chord.z();
  const double slack_span = std::sqrt(std::max(length * length - rise * rise, 0.0));
  // Taut, or nearly vertical (no horizontal span to hang over): straight.
  const bool straight = length <= chord.norm() + 1e-9 || span < 1e-6;
  double a = 0.0, vertex = 0.0, offset = 0.0;
  if (!straight) {
    const double x = solveSinhRatio(slack_span / span);
    a = span / (2.0 * x);
    // Horizontal position of the lowest point from `from`, and the height
    // offset that puts the curve through `from`.
    vertex = 0.5 * span - a * std::atanh(rise / length);
    offset = from.z() - a * std::cosh(-vertex / a);
    // Sagging below the floor between the ends: it lies there instead, its
    // length kept (clipping the curve at the floor would lose cable).
    if (vertex > 0.0 && vertex < span && a + offset < floor_z && from.z() > floor_z &&
        to.z() <= floor_z + kOnTheFloor) {
      std::vector<Eigen::Vector3d> lying = touchingDown(from, to, length, points, floor_z, span);
      if (!lying.empty()) return lying;
    }
  }
  for (int k = 0; k < points; ++k) {
    const double t = static_cast<double>(k) / (points - 1);
    Eigen::Vector3d p = from + t * chord;
    if (!straight) p.z() = a * std::cosh((t * span - vertex) / a) + offset;
    if (k == 0) p = from;
    else if (k == points - 1) p = to;
    else p.z() = std::max(p.z(), floor_z);  // lying on the table where it touches
    out[k] = p;
  }
  return out;
}

bool cableReaches(const Eigen::Vector3d& tail, const Eigen::Vector3d& slider, const Eigen::Vector3d& anchor,
                  const CableShapeOptions& options) {
  return !options.fixed_end || (slider - tail).norm() + (anchor - slider).norm() <= options.length;
}

double foldAtSlider(const std::vector<Eigen::Vector3d>& cable) {
  if (cable.size() < 3) return 0.0;
  const Eigen::Vector3d into = cable[1] - cable[0], out = cable[2] - cable[1];
  const double norms = into.norm() * out.norm();
  if (norms < 1e-18) return 0.0;
  return std::acos(std::clamp(into.dot(out) / norms, -1.0, 1.0));
}

double sliderTilt(const Eigen::Isometry3d& slider, const std::vector<Eigen::Vector3d>& cable) {
  if (cable.size() < 3) return 0.0;
  const Eigen::Vector3d leaving = cable[2] - cable[1];
  if (leaving.norm() < 1e-12) return 0.0;
  return std::acos(std::clamp(std::abs(slider.linear().col(2).dot(leaving.normalized())), 0.0, 1.0));
}

std::vector<double> flattenPoints(const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> flat;
  flat.reserve(3 * points.size());
  for (const Eigen::Vector3d& p : points) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
  return flat;
}

int cablePointCount(const CableShapeOptions& options) {
  return options.fixed_end ? 2 + options.slack_points - 1 : 3;
}

std::vector<Eigen::Vector3d> cableThroughSlider(const Eigen::Vector3d& tail, const Eigen::Vector3d& slider,
                                                const Eigen::Vector3d& anchor, const CableShapeOptions& options) {
  if (!options.fixed_end) return {tail, slider, anchor};
  std::vector<Eigen::Vector3d> out{tail};
  const double remaining = options.length - (slider - tail).norm();
  std::vector<Eigen::Vector3d> slack;
  if (options.catenary) {
    slack = catenary(slider, anchor, remaining, options.slack_points, options.floor_z);
  } else {
    slack = catenary(slider, anchor, 0.0, options.slack_points, options.floor_z);  // taut: the straight line
  }
  out.insert(out.end(), slack.begin(), slack.end());
  return out;
}

}  // namespace tetherplan
