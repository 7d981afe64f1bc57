// Nearest neighbours for the planner's trees (private to cpp/src/planning):
// OMPL's NearestNeighbors interface over points in R^dof, in Euclidean
// distance. The older points sit in a nanoflann k-d tree, the newest in a
// short list scanned one by one; the tree is rebuilt when that list has
// grown to half its size (and at least kMinTail points), so a tree of n
// points costs O(n log n) to build in all and a query O(log n + tail).
//
// The answer is the point at the smallest squared distance (the same sum
// over coordinates, in the same order, wherever the point sits), exact, not
// approximate: the same points added in the same order give the same
// neighbours, as the planner's determinism needs. Equal distances, which
// sampled states practically never give, are broken by the order of adding
// among the newest points and by the tree's own fixed order among the rest.
#pragma once

#include <algorithm>
#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include <nanoflann.hpp>
#include <ompl/datastructures/NearestNeighbors.h>

namespace tetherplan {

template <typename T>
class KdNearestNeighbors : public ompl::NearestNeighbors<T> {
 public:
  using Coordinates = std::function<const double*(const T&)>;

  KdNearestNeighbors(int dof, Coordinates coordinates) : dof_(dof), coordinates_(std::move(coordinates)) {}

  bool reportsSortedResults() const override { return true; }

  void clear() override {
    items_.clear();
    points_.clear();
    removed_.clear();
    live_ = 0;
    tree_.reset();
    indexed_ = 0;
  }

  void add(const T& item) override {
    const double* c = coordinates_(item);
    items_.push_back(item);
    points_.insert(points_.end(), c, c + dof_);
    removed_.push_back(0);
    ++live_;
    const std::size_t tail = items_.size() - indexed_;
    if (tail >= kMinTail && 2 * tail >= indexed_) rebuild();
  }

  bool remove(const T& item) override {
    for (std::size_t i = items_.size(); i-- > 0;) {
      if (!removed_[i] && items_[i] == item) {
        removed_[i] = 1;
        --live_;
        return true;
      }
    }
    return false;
  }

  T nearest(const T& item) const override {
    std::vector<T> out;
    nearestK(item, 1, out);
    if (out.empty()) throw std::runtime_error("no points in the nearest-neighbour structure");
    return out.front();
  }

  // The k nearest, nearest first.
  void nearestK(const T& item, std::size_t k, std::vector<T>& out) const override {
    out.clear();
    if (k == 0 || live_ == 0) return;
    const double* q = coordinates_(item);
    std::vector<std::pair<double, std::size_t>> best;  // (squared distance, index), sorted
    auto offer = [&](double d, std::size_t i) {
      if (removed_[i]) return;
      if (best.size() == k && !(d < best.back().first || (d == best.back().first && i < best.back().second))) return;
      auto at = best.begin();
      while (at != best.end() && (at->first < d || (at->first == d && at->second < i))) ++at;
      best.insert(at, {d, i});
      if (best.size() > k) best.pop_back();
    };
    if (tree_) {
      // Removed points are rare (the planner never removes): ask for as many
      // more as there are, so that k live ones remain.
      const std::size_t want = std::min(indexed_, k + (items_.size() - live_));
      std::vector<unsigned> index(want);
      std::vector<double> distance(want);
      nanoflann::KNNResultSet<double, unsigned> result(want);
      result.init(index.data(), distance.data());
      tree_->findNeighbors(result, q, nanoflann::SearchParams());
      for (std::size_t m = 0; m < result.size(); ++m) offer(squaredDistance(q, index[m]), index[m]);
    }
    for (std::size_t i = indexed_; i < items_.size(); ++i) offer(squaredDistance(q, i), i);
    for (const auto& [d, i] : best) out.push_back(items_[i]);
  }

  void nearestR(const T& item, double radius, std::vector<T>& out) const override {
    out.clear();
    const double* q = coordinates_(item);
    std::vector<std::pair<double, std::size_t>> found;
    for (std::size_t i = 0; i < items_.size(); ++i) {
      const double d = squaredDistance(q, i);
      if (!removed_[i] && d <= radius * radius) found.emplace_back(d, i);
    }
    std::sort(found.begin(), found.end());
    for (const auto& [d, i] : found) out.push_back(items_[i]);
  }

  std::size_t size() const override { return live_; }

  void list(std::vector<T>& out) const override {
    out.clear();
    for (std::size_t i = 0; i < items_.size(); ++i) {
      if (!removed_[i]) out.push_back(items_[i]);
    }
  }

  // nanoflann's dataset interface: the first `indexed_` points.
  std::size_t kdtree_get_point_count() const { return indexed_; }
  double kdtree_get_pt(std::size_t i, std::size_t j) const { return points_[i * dof_ + j]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }

 private:
  static constexpr std::size_t kMinTail = 32;
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, KdNearestNeighbors>,
                                                   KdNearestNeighbors, -1, unsigned>;

  // The same sum, in the same order, that nanoflann's L2_Simple_Adaptor
  // forms; recomputed here for every candidate so that the tree's and the
  // list's points are compared alike.
  double squaredDistance(const double* q, std::size_t i) const {
    const double* p = points_.data() + i * dof_;
    double sum = 0.0;
    for (int j = 0; j < dof_; ++j) {
      const double d = q[j] - p[j];
      sum += d * d;
    }
    return sum;
  }

  void rebuild() {
    indexed_ = items_.size();
    tree_ = std::make_unique<Tree>(dof_, *this, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }

  const int dof_;
  Coordinates coordinates_;
  std::vector<T> items_;
  std::vector<double> points_;  // dof_ per item, in the order added
  std::vector<char> removed_;
  std::size_t live_ = 0;
  std::size_t indexed_ = 0;     // items_[0, indexed_) are in tree_
  std::unique_ptr<Tree> tree_;
};

}  // namespace tetherplan
