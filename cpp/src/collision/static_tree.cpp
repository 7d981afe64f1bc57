#include "static_tree.hpp"

#include <algorithm>
#include <numeric>

namespace tetherplan {

namespace {
constexpr int kLeafSize = 4;
}

void StaticTree::clear() {
  nodes_.clear();
  items_.clear();
  ids_.clear();
}

void StaticTree::build(const std::vector<Eigen::Vector3d>& centers, const std::vector<double>& radii,
                       const std::vector<int>& ids) {
  clear();
  if (centers.empty()) return;
  ids_ = ids;
  items_.resize(centers.size());
  std::iota(items_.begin(), items_.end(), 0);
  nodes_.reserve(2 * centers.size() / kLeafSize + 2);
  buildRange(0, static_cast<int>(items_.size()), centers, radii);
}

// Median split along the longest axis of the centres: depth stays within
// log2(n / kLeafSize) + 1, far below the query stack's 128.
int StaticTree::buildRange(int begin, int end, const std::vector<Eigen::Vector3d>& centers,
                           const std::vector<double>& radii) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  Eigen::Vector3d clo = lo, chi = hi;
  for (int k = begin; k < end; ++k) {
    const Eigen::Vector3d& c = centers[items_[k]];
    const double r = radii[items_[k]];
    lo = lo.cwiseMin(c - Eigen::Vector3d::Constant(r));
    hi = hi.cwiseMax(c + Eigen::Vector3d::Constant(r));
    clo = clo.cwiseMin(c);
    chi = chi.cwiseMax(c);
  }
  nodes_[index].lo = lo;
  nodes_[index].hi = hi;
  if (end - begin <= kLeafSize) {
    nodes_[index].begin = begin;
    nodes_[index].end = end;
    return index;
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                   [&](int a, int b) { return centers[a][axis] < centers[b][axis]; });
  const int left = buildRange(begin, mid, centers, radii);
  const int right = buildRange(mid, end, centers, radii);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

}  // namespace tetherplan
