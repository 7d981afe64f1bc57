#include "joint_pair_map.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace tetherplan {

JointPairMap::JointPairMap(const std::vector<JointPairAxis>& axes, double loss_per_axis, int max_points,
                           const std::function<double(const double*)>& measure) {
  if (axes.empty() || axes.size() > 2) {
    throw std::invalid_argument("JointPairMap: one or two joints, got " + std::to_string(axes.size()));
  }
  if (!(loss_per_axis > 0.0) || max_points < 1) {
    throw std::invalid_argument("JointPairMap: the loss must be positive and the points at least 1");
  }
  // A point every 2 * loss / reach keeps the nearest one within loss.
  double points = 1.0;
  std::vector<double> wanted;
  for (const JointPairAxis& axis : axes) {
    if (!(axis.upper >= axis.lower) || !std::isfinite(axis.lower) || !std::isfinite(axis.upper) ||
        !(axis.reach >= 0.0) || !std::isfinite(axis.reach)) {
      throw std::invalid_argument("JointPairMap: joint slot " + std::to_string(axis.slot) +
                                  " needs finite limits and reach");
    }
    const double span = axis.upper - axis.lower;
    wanted.push_back(std::max(1.0, std::ceil(span * axis.reach / (2.0 * loss_per_axis))));
    points *= wanted.back() + 1.0;
  }
  // Too many: every axis coarser by the same factor, until they fit.
  std::vector<int> intervals(axes.size());
  for (double shrink = points > max_points ? std::pow(points / max_points, 1.0 / axes.size()) : 1.0;;
       shrink *= 1.01) {
    double total = 1.0;
    for (size_t k = 0; k < axes.size(); ++k) {
      intervals[k] = std::max(1, static_cast<int>(std::floor(wanted[k] / shrink)));
      total *= axes[k].upper > axes[k].lower ? intervals[k] + 1.0 : 1.0;
    }
    if (total <= max_points || std::all_of(intervals.begin(), intervals.end(), [](int n) { return n == 1; })) break;
  }
  for (size_t k = 0; k < axes.size(); ++k) {
    const double span = axes[k].upper - axes[k].lower;
    grids_.push_back({axes[k].slot, axes[k].lower, span > 0.0 ? span / intervals[k] : 1.0,
                      span > 0.0 ? intervals[k] + 1 : 1, axes[k].reach});
  }
  const int count_b = grids_.size() > 1 ? grids_[1].count : 1;
  distance_.resize(static_cast<size_t>(grids_[0].count) * count_b);
  double values[2] = {0.0, 0.0};
  for (int i = 0; i < grids_[0].count; ++i) {
    values[0] = grids_[0].lower + i * grids_[0].spacing;
    for (int j = 0; j < count_b; ++j) {
      if (grids_.size() > 1) values[1] = grids_[1].lower + j * grids_[1].spacing;
      distance_[static_cast<size_t>(i) * count_b + j] = measure(values);
    }
  }
}

double JointPairMap::worstLoss() const {
  double loss = kMeasureTolerance;
  for (const Grid& g : grids_) loss += 0.5 * g.spacing * g.reach;
  return loss;
}

}  // namespace tetherplan
