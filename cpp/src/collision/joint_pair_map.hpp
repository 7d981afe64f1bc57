// A lower bound on the distance between two bodies of one chain whose pose
// relative to each other is set by one or two joints only (a forearm and
// the wrist link two joints below it). Their distance is measured once on
// a grid over those joints; at any configuration it is at least the
// nearest grid point's distance less how far the joints can have moved the
// lower body relative to the upper one since that point. Such pairs stay
// a centimetre or two apart over most of their joints' range, closer than
// the conservative volumes can tell, so without the map FCL decides them
// at nearly every state.
#pragma once

#include <cmath>
#include <functional>
#include <vector>

namespace tetherplan {

struct JointPairAxis {
  int slot = -1;  // in the full configuration
  double lower = 0.0, upper = 0.0;
  // How far a unit of this joint can move any point of the lower body
  // relative to the upper one, whatever the other joint's value.
  double reach = 0.0;
};

class JointPairMap {
 public:
  // `measure(values)`: the pair's distance (0 where they touch) with the
  // axes' joints at `values`, one per axis. The grid is as fine as keeps
  // each axis's share of the bound's loss at `loss_per_axis` (metres), or
  // coarser where that would take more than `max_points` measurements.
  JointPairMap(const std::vector<JointPairAxis>& axes, double loss_per_axis, int max_points,
               const std::function<double(const double*)>& measure);

  // At most the pair's distance at `q_full`; not positive where the map
  // cannot tell.
  double lowerBound(const double* q_full) const {
    int index = 0;
    double loss = kMeasureTolerance;
    for (const Grid& g : grids_) {
      const double t = std::round((q_full[g.slot] - g.lower) / g.spacing);
      const int i = t < 0.0 ? 0 : (t >= g.count ? g.count - 1 : static_cast<int>(t));
      loss += std::abs(q_full[g.slot] - (g.lower + i * g.spacing)) * g.reach;
      index = index * g.count + i;
    }
    return distance_[index] - loss;
  }

  int points() const { return static_cast<int>(distance_.size()); }
  // The most the bound subtracts within the joints' limits; it falls short
  // of the distance by at most twice this.
  double worstLoss() const;

 private:
  // Below FCL's distance accuracy on convex pairs (its GJK is run to 1e-8).
  static constexpr double kMeasureTolerance = 1e-6;
  struct Grid {
    int slot;
    double lower, spacing;
    int count;
    double reach;
  };
  std::vector<Grid> grids_;
  std::vector<double> distance_;  // row-major over grids_
};

}  // namespace tetherplan
