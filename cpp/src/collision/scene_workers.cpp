// Queries split over threads: each thread checks its share of a path's
// states on a worker copy of the scene (the same bodies, pairs and tree;
// its own posing and cable capsules), since a query poses the scene's
// bodies in place. The geometry of links and objects is shared read-only.
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>

#include "scene_body.hpp"
#include "static_tree.hpp"
#include "tetherplan/util/threads.hpp"

namespace tetherplan {

int CollisionScene::defaultThreads() {
  if (const char* env = std::getenv("TETHERPLAN_THREADS")) {
    char* end = nullptr;
    const long n = std::strtol(env, &end, 10);
    if (end == env || *end != '\0' || n < 1 || n > 1024) {
      throw std::invalid_argument(std::string("TETHERPLAN_THREADS must be a whole number from 1 to 1024, got '") +
                                  env + "'");
    }
    return static_cast<int>(n);
  }
  const unsigned cores = std::thread::hardware_concurrency();
  return cores == 0 ? 1 : static_cast<int>(cores);
}

void CollisionScene::setThreads(int threads) {
  if (threads < 1) throw std::invalid_argument("threads must be at least 1, got " + std::to_string(threads));
  std::lock_guard<std::mutex> lock(mutex_);
  threads_ = threads;
}

void CollisionScene::copyGeometryFrom(const CollisionScene& other) {
  bodies_.clear();
  bodies_.reserve(other.bodies_.size());
  for (const auto& body : other.bodies_) {
    bodies_.push_back(std::make_unique<Body>(*body));
    bodies_.back()->near_query = 0;  // worked out for the other scene's queries
  }
  cable_radius_ = other.cable_radius_;
  cable_tail_trim_ = other.cable_tail_trim_;
  cable_robot_margin_ = other.cable_robot_margin_;
  cable_ignore_ = other.cable_ignore_;
  allowed_ = other.allowed_;
  excluded_ = other.excluded_;
  owner_names_ = other.owner_names_;
  pairs_ = other.pairs_;
  arm_pairs_ = other.arm_pairs_;
  pair_maps_ = other.pair_maps_;  // the bodies' map pointers point into these
  pairs_dirty_ = other.pairs_dirty_;
  reach_dirty_ = true;
  moving_ = other.moving_;
  static_ = other.static_;
  *tree_ = *other.tree_;
  in_tree_ = other.in_tree_;
  loose_ = other.loose_;
  tree_dirty_ = other.tree_dirty_;
  spheres_ = other.spheres_;
  last_hit_a_ = last_hit_b_ = last_limit_a_ = last_limit_b_ = nullptr;
  poses_known_ = false;  // every moving body is posed afresh by the first query
}

CollisionScene& CollisionScene::worker(size_t k) {
  while (workers_.size() <= k) {
    workers_.push_back(std::make_unique<CollisionScene>(model_));
    worker_versions_.push_back(~std::uint64_t{0});
  }
  if (worker_versions_[k] != geometry_version_) {
    workers_[k]->copyGeometryFrom(*this);
    worker_versions_[k] = geometry_version_;
  }
  return *workers_[k];
}

std::vector<CollisionScene*> CollisionScene::workerCopies(int count) {
  std::lock_guard<std::mutex> lock(mutex_);
  return copiesLocked(count);
}

void CollisionScene::collectWorkerCounts() {
  std::lock_guard<std::mutex> lock(mutex_);
  collectCountsLocked();
}

std::vector<CollisionScene*> CollisionScene::copiesLocked(int count) {
  if (pairs_dirty_) rebuildPairs();
  if (tree_dirty_) rebuildTree();
  std::vector<CollisionScene*> copies;
  handed_counts_.clear();
  for (int k = 0; k < count; ++k) {
    copies.push_back(&worker(static_cast<size_t>(k)));
    handed_counts_.emplace_back(copies.back()->check_count_, copies.back()->narrow_count_);
  }
  return copies;
}

void CollisionScene::collectCountsLocked() {
  for (size_t k = 0; k < handed_counts_.size(); ++k) {
    check_count_ += workers_[k]->check_count_ - handed_counts_[k].first;
    narrow_count_ += workers_[k]->narrow_count_ - handed_counts_[k].second;
  }
  handed_counts_.clear();
}

void CollisionScene::contactIdsInParallel(const double* arm_qs, int count, const CablePolyline* cables, int threads,
                                          std::vector<std::vector<std::pair<int, int>>>& ids) {
  std::vector<int> bounds(threads + 1);
  for (int t = 0; t <= threads; ++t) bounds[t] = static_cast<int>(static_cast<long long>(count) * t / threads);
  std::vector<CollisionScene*> scenes{this};
  for (CollisionScene* copy : copiesLocked(threads - 1)) scenes.push_back(copy);
  // Contiguous shares in state order: the first error is a serial pass's.
  runOnThreads(threads, [&](int t) { scenes[t]->contactIdsAlong(arm_qs, bounds[t], bounds[t + 1], cables, ids); });
  collectCountsLocked();
}

}  // namespace tetherplan
