// A bounding-volume tree over the scene's static bodies (private to
// cpp/src/collision): each body enters as the box around its bounding
// sphere; a query with a sphere visits every body whose box the sphere
// reaches, so no pair that the bounding-sphere test would keep is missed.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace tetherplan {

class StaticTree {
 public:
  // `centers` and `radii` of the bodies to hold, `ids` what a query reports
  // for each. Bounds must be finite.
  void build(const std::vector<Eigen::Vector3d>& centers, const std::vector<double>& radii,
             const std::vector<int>& ids);
  void clear();
  bool empty() const { return nodes_.empty(); }

  // Calls visit(id) for every body whose box is within `radius` of `center`
  // (a conservative superset of the bodies whose sphere the query sphere
  // touches); visit returns false to stop. Returns false if stopped.
  template <typename Visit>
  bool query(const Eigen::Vector3d& center, double radius, Visit&& visit) const;

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1;   // children, or -1 at a leaf
    int begin = 0, end = 0;      // the leaf's range of items_
  };
  int buildRange(int begin, int end, const std::vector<Eigen::Vector3d>& centers,
                 const std::vector<double>& radii);
  std::vector<Node> nodes_;
  std::vector<int> items_;       // positions into the build arrays
  std::vector<int> ids_;
  std::vector<int> stack_;
};

template <typename Visit>
bool StaticTree::query(const Eigen::Vector3d& center, double radius, Visit&& visit) const {
  if (nodes_.empty()) return true;
  // A little slack so that rounding never drops a pair the exact sphere test keeps.
  const double reach = radius * (1.0 + 1e-9) + 1e-9;
  const double reach2 = reach * reach;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    const Eigen::Vector3d d = (node.lo - center).cwiseMax(0.0) + (center - node.hi).cwiseMax(0.0);
    if (d.squaredNorm() > reach2) continue;
    if (node.left < 0) {
      for (int k = node.begin; k < node.end; ++k) {
        if (!visit(ids_[items_[k]])) return false;
      }
      continue;
    }
    stack[top++] = node.left;
    stack[top++] = node.right;
  }
  return true;
}

}  // namespace tetherplan
