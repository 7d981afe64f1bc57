#include "tetherplan/cable/polyline.hpp"

#include <algorithm>

namespace tetherplan {

std::vector<Eigen::Vector3d> evenlySpaced(const std::vector<Eigen::Vector3d>& polyline, int count) {
  std::vector<double> at(polyline.size(), 0.0);
  for (size_t k = 1; k < polyline.size(); ++k) at[k] = at[k - 1] + (polyline[k] - polyline[k - 1]).norm();
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<size_t>(count));
  size_t k = 1;
  for (int j = 0; j < count; ++j) {
    const double s = at.back() * j / (count - 1);
    while (k + 1 < polyline.size() && at[k] < s) ++k;
    const double step = at[k] - at[k - 1];
    const double t = step > 1e-15 ? std::clamp((s - at[k - 1]) / step, 0.0, 1.0) : 1.0;
    out.push_back(polyline[k - 1] + t * (polyline[k] - polyline[k - 1]));
  }
  out.front() = polyline.front();
  out.back() = polyline.back();
  return out;
}

}  // namespace tetherplan
