#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "nearest_neighbors.hpp"
#include "tetherplan/util/rng.hpp"

using namespace tetherplan;

namespace {

struct Point {
  double x[6];
};

const double* coordinatesOf(const Point* const& p) { return p->x; }

double squared(const Point& a, const Point& b) {
  double s = 0.0;
  for (int j = 0; j < 6; ++j) s += (a.x[j] - b.x[j]) * (a.x[j] - b.x[j]);
  return s;
}

}  // namespace

// Against a plain scan, at every size from empty through several rebuilds
// of the tree: the same nearest point and the same k nearest, in order.
TEST(NearestNeighbors, KdTreeAnswersAsAScanDoes) {
  Rng rng(7);
  std::vector<Point> points(700), queries(40);
  for (auto* set : {&points, &queries}) {
    for (Point& p : *set) {
      for (double& v : p.x) v = rng.uniform(-3.0, 3.0);
    }
  }
  KdNearestNeighbors<const Point*> nn(6, coordinatesOf);
  for (size_t n = 0; n < points.size(); ++n) {
    nn.add(&points[n]);
    if (n % 37 != 0 && n + 1 != points.size()) continue;
    ASSERT_EQ(nn.size(), n + 1);
    for (const Point& q : queries) {
      std::vector<const Point*> scan;
      for (size_t i = 0; i <= n; ++i) scan.push_back(&points[i]);
      std::stable_sort(scan.begin(), scan.end(),
                       [&](const Point* a, const Point* b) { return squared(*a, q) < squared(*b, q); });
      EXPECT_EQ(nn.nearest(&q), scan.front()) << "after " << n + 1 << " points";
      std::vector<const Point*> k;
      nn.nearestK(&q, 5, k);
      scan.resize(std::min<size_t>(5, scan.size()));
      EXPECT_EQ(k, scan) << "after " << n + 1 << " points";
    }
  }
}

TEST(NearestNeighbors, RemovedPointsAreNotAnswers) {
  std::vector<Point> points(100);
  for (int i = 0; i < 100; ++i) {
    for (double& v : points[i].x) v = 0.0;
    points[i].x[0] = i;
  }
  KdNearestNeighbors<const Point*> nn(6, coordinatesOf);
  for (const Point& p : points) nn.add(&p);
  Point q{};
  q.x[0] = 10.2;
  EXPECT_EQ(nn.nearest(&q), &points[10]);
  EXPECT_TRUE(nn.remove(&points[10]));
  EXPECT_FALSE(nn.remove(&points[10]));
  EXPECT_EQ(nn.size(), 99u);
  EXPECT_EQ(nn.nearest(&q), &points[11]);
  std::vector<const Point*> all;
  nn.list(all);
  EXPECT_EQ(all.size(), 99u);
  nn.clear();
  EXPECT_EQ(nn.size(), 0u);
  EXPECT_THROW(nn.nearest(&q), std::runtime_error);
}
