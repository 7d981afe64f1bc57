// Polylines of the cable models: one resampling rule for every model that
// turns a shape into evenly spaced points.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace tetherplan {

// `count` points (at least 2) along the polyline, evenly spaced by arc
// length, its first and last points kept exactly.
std::vector<Eigen::Vector3d> evenlySpaced(const std::vector<Eigen::Vector3d>& polyline, int count);

}  // namespace tetherplan
