#include "tetherplan/cable/laid_cable.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tetherplan/cable/cable_shape.hpp"
#include "tetherplan/cable/polyline.hpp"

namespace tetherplan {

namespace {

using Vec2 = Eigen::Vector2d;

// Points on the hanging stretch from the slider's bore to the touch-down
// point; the lying stretch keeps its own vertices.
constexpr int kHangingPoints = 32;
// Peeling looks along the lying cable in steps this long, then bisects.
constexpr double kPeelStep = 0.005;  // m

// a of the catenary z = a (cosh(x / a) - 1) through (d, h): the right side
// falls monotonically from infinity (a -> 0) to 0 (a -> infinity) for a
// fixed d, so bisect in log a.
double touchdownParameter(double h, double d) {
  double lo = std::log(1e-9 * std::max(d, 1e-9)), hi = std::log(1e9 * std::max(d, h));
  for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
    const double mid = 0.5 * (lo + hi), a = std::exp(mid);
    const double z = a * (std::cosh(std::min(d / a, 700.0)) - 1.0);
    if (z > h) lo = mid; else hi = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

double polylineLength(const std::vector<Vec2>& points) {
  double total = 0.0;
  for (size_t k = 1; k < points.size(); ++k) total += (points[k] - points[k - 1]).norm();
  return total;
}

// The point `s` along the polyline (clamped to it) and the index of the
// segment it is on.
Vec2 pointAlong(const std::vector<Vec2>& points, double s, size_t& segment) {
  segment = 0;
  for (size_t k = 1; k < points.size(); ++k) {
    const double step = (points[k] - points[k - 1]).norm();
    if (s <= step || k + 1 == points.size()) {
      segment = k - 1;
      const double t = step > 1e-15 ? std::clamp(s / step, 0.0, 1.0) : 0.0;
      return points[k - 1] + t * (points[k] - points[k - 1]);
    }
    s -= step;
  }
  return points.front();
}

// The lying cable carried from state to state.
class LyingCable {
 public:
  LyingCable(std::vector<Vec2> lying, double floor_z) : lying_(std::move(lying)), floor_(floor_z) {}

  // The cable from `from` (where it leaves the bore) to F with `beyond` of
  // cable: the lying part updated, then the whole shape from `from`.
  std::vector<Eigen::Vector3d> hang(const Eigen::Vector3d& from, double beyond) {
    const Vec2 foot = from.head<2>();
    const double h = std::max(from.z() - floor_, 0.0);
    const Vec2 end = lying_.back();
    const Eigen::Vector3d anchor(end.x(), end.y(), floor_);
    if (beyond <= (from - anchor).norm() + 1e-9) {
      lying_ = {end};
      return catenary(from, anchor, 0.0, kHangingPoints, floor_);  // taut
    }
    const double lifted = beyond - polylineLength(lying_);
    const double d = (foot - lying_.front()).norm();
    if (lifted >= touchdownLength(h, d)) {
      layDown(foot, h, d, lifted);
    } else if (!peel(foot, h, lifted)) {
      lying_ = {end};
      return catenary(from, anchor, beyond, kHangingPoints, floor_);
    }
    return shape(from, h);
  }

 private:
  // More cable lifted than hangs to the touch-down point: the extra falls
  // on the table between that point and the slider's foot; where even a
  // straight drop to the foot leaves some over, it falls past the foot and
  // lies back to the old touch-down point (a cable let down onto where it
  // lies folds back on itself).
  void layDown(const Vec2& foot, double h, double d, double lifted) {
    Vec2 along = foot - lying_.front();
    if (along.norm() < 1e-12) {
      along = lying_.size() > 1 ? Vec2(lying_[0] - lying_[1]) : Vec2(1.0, 0.0);
    }
    along.normalize();
    Vec2 touchdown;
    if (lifted >= h + d) {
      // touchdownLength(h, x) + x + d rises with x, the distance past the foot.
      double lo = 0.0, hi = lifted;
      for (int i = 0; i < 100 && hi - lo > 1e-12; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (touchdownLength(h, mid) + mid + d < lifted) lo = mid; else hi = mid;
      }
      touchdown = foot + lo * along;
    } else {
      double lo = 0.0, hi = d;  // touchdownLength(h, d - x) + x rises with x
      for (int i = 0; i < 100 && hi - lo > 1e-12; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (touchdownLength(h, d - mid) + mid < lifted) lo = mid; else hi = mid;
      }
      touchdown = lying_.front() + lo * along;
    }
    if ((touchdown - lying_.front()).norm() > 1e-9) lying_.insert(lying_.begin(), touchdown);
  }

  // Too little lifted: the cable peels off the table along where it lies
  // until the catenary to the new touch-down point has enough. False when
  // the whole lying cable would not do.
  bool peel(const Vec2& foot, double h, double lifted) {
    const double total = polylineLength(lying_);
    size_t segment = 0;
    const auto short_by = [&](double w) {
      return touchdownLength(h, (foot - pointAlong(lying_, w, segment)).norm()) - (lifted + w);
    };
    double lo = 0.0, hi = -1.0;
    for (double w = kPeelStep;; w += kPeelStep) {
      const double at = std::min(w, total);
      if (short_by(at) <= 0.0) {
        hi = at;
        break;
      }
      lo = at;
      if (at >= total) break;
    }
    if (hi < 0.0) return false;
    for (int i = 0; i < 60 && hi - lo > 1e-10; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (short_by(mid) > 0.0) lo = mid; else hi = mid;
    }
    const Vec2 touchdown = pointAlong(lying_, hi, segment);
    std::vector<Vec2> rest{touchdown};
    rest.insert(rest.end(), lying_.begin() + static_cast<long>(segment) + 1, lying_.end());
    lying_ = std::move(rest);
    return true;
  }

  std::vector<Eigen::Vector3d> shape(const Eigen::Vector3d& from, double h) const {
    const Vec2 touchdown = lying_.front();
    const Vec2 offset = from.head<2>() - touchdown;
    const double d = offset.norm();
    std::vector<Eigen::Vector3d> out{from};
    if (d > 1e-9 && h > 1e-9) {
      // Evenly along the arc (x = a asinh(s / a) from the vertex), so that
      // the chords keep the cable's length where it hangs steeply.
      const double a = touchdownParameter(h, d);
      const double arc = a * std::sinh(d / a);
      const Vec2 along = offset / d;
      for (int k = kHangingPoints - 2; k >= 1; --k) {
        const double s = arc * k / (kHangingPoints - 1);
        const double x = a * std::asinh(s / a);
        const Vec2 p = touchdown + x * along;
        out.emplace_back(p.x(), p.y(), floor_ + std::sqrt(a * a + s * s) - a);
      }
    }
    for (const Vec2& p : lying_) out.emplace_back(p.x(), p.y(), floor_);
    return out;
  }

  std::vector<Vec2> lying_;
  double floor_;
};

void requireFinite(const Eigen::Vector3d& v, const std::string& what, size_t i) {
  if (!v.allFinite()) throw std::invalid_argument(what + "[" + std::to_string(i) + "]: must be finite");
}

}  // namespace

double touchdownLength(double h, double d) {
  if (d <= 1e-12 || h <= 1e-12) return std::max(h, 0.0) + std::max(d, 0.0);
  const double a = touchdownParameter(h, d);
  return std::sqrt(h * h + 2.0 * a * h);
}

std::vector<std::vector<Eigen::Vector3d>> layCable(const std::vector<Eigen::Vector3d>& tails,
                                                   const std::vector<Eigen::Vector3d>& sliders,
                                                   const std::vector<Eigen::Vector3d>& exits,
                                                   const std::vector<Eigen::Vector3d>& lying, double length,
                                                   const LaidCableOptions& options) {
  const size_t n = tails.size();
  if (sliders.size() != n || exits.size() != n) {
    throw std::invalid_argument("tails, sliders, exits: expected one of each per state, got " + std::to_string(n) +
                                ", " + std::to_string(sliders.size()) + ", " + std::to_string(exits.size()));
  }
  if (lying.empty()) throw std::invalid_argument("lying: at least the fixed end F");
  if (!(length > 0.0) || !std::isfinite(length)) throw std::invalid_argument("length: must be positive and finite");
  if (options.points < 2) throw std::invalid_argument("points: at least 2, got " + std::to_string(options.points));
  if (!std::isfinite(options.floor_z)) throw std::invalid_argument("floor_z: must be finite");
  if (!(options.exit_length >= 0.0) || !(options.tail_slack >= 0.0)) {
    throw std::invalid_argument("exit_length, tail_slack: must be non-negative");
  }
  std::vector<Vec2> start;
  for (size_t k = 0; k < lying.size(); ++k) {
    requireFinite(lying[k], "lying", k);
    start.push_back(lying[k].head<2>());
  }
  LyingCable cable(std::move(start), options.floor_z);
  std::vector<std::vector<Eigen::Vector3d>> out;
  out.reserve(n);
  double tail_side = 0.0;
  for (size_t i = 0; i < n; ++i) {
    requireFinite(tails[i], "tails", i);
    requireFinite(sliders[i], "sliders", i);
    requireFinite(exits[i], "exits", i);
    const double straight = (sliders[i] - tails[i]).norm();
    tail_side = i == 0 ? straight : straight + std::min(std::max(tail_side - straight, 0.0), options.tail_slack);
    if (tail_side >= length) {
      throw std::invalid_argument("state " + std::to_string(i) + ": the cable (" + std::to_string(length) +
                                  " m) is too short to reach the slider");
    }
    Eigen::Vector3d exit = exits[i].norm() > 1e-12 ? Eigen::Vector3d(exits[i].normalized())
                                                   : Eigen::Vector3d(sliders[i] - tails[i]);
    if (exit.norm() > 1e-12) exit.normalize();
    const double run = std::min(options.exit_length, 0.5 * (length - tail_side));
    Eigen::Vector3d from = sliders[i] + run * exit;
    from.z() = std::max(from.z(), options.floor_z);
    const double beyond = length - tail_side - (from - sliders[i]).norm();
    std::vector<Eigen::Vector3d> polyline{sliders[i]};
    for (const Eigen::Vector3d& p : cable.hang(from, beyond)) polyline.push_back(p);
    polyline.back() = lying.back();  // F itself, which may sit a little above the lying cable's height
    std::vector<Eigen::Vector3d> state{tails[i]};
    for (const Eigen::Vector3d& p : evenlySpaced(polyline, options.points)) state.push_back(p);
    out.push_back(std::move(state));
  }
  return out;
}

}  // namespace tetherplan
