// The scene's pair lists: owners as integers, the allowed-collision matrix
// and touch links as sorted exclusion lists, the moving pairs (all, and per
// arm) that queries run through.
#include <algorithm>
#include <map>

#include "scene_body.hpp"

namespace tetherplan {

namespace {

NamePair ordered(const std::string& a, const std::string& b) {
  return a < b ? NamePair(a, b) : NamePair(b, a);
}

bool isStatic(int kind_object, int attached_arm) { return kind_object && attached_arm < 0; }

}  // namespace

void CollisionScene::allowCollision(const std::string& a, const std::string& b) {
  std::lock_guard<std::mutex> lock(mutex_);
  allowed_.insert(ordered(a, b));
  pairs_dirty_ = true;
  ++geometry_version_;
}

void CollisionScene::disallowCollision(const std::string& a, const std::string& b) {
  std::lock_guard<std::mutex> lock(mutex_);
  allowed_.erase(ordered(a, b));
  pairs_dirty_ = true;
  ++geometry_version_;
}

bool CollisionScene::isAllowed(const std::string& a, const std::string& b) const {
  return allowed_.count(ordered(a, b)) > 0;
}

std::vector<NamePair> CollisionScene::allowedPairs() const {
  return std::vector<NamePair>(allowed_.begin(), allowed_.end());
}

// Every owner (link, object, "cable") an integer, and for each the owners
// it is never checked against (the allowed pairs and the touch links of
// attached objects, both ways), so that queries compare integers.
void CollisionScene::rebuildOwners() {
  std::map<std::string, int> ids{{"cable", 0}};
  for (auto& body : bodies_) {
    body->owner_id = ids.emplace(body->owner, static_cast<int>(ids.size())).first->second;
  }
  excluded_.assign(ids.size(), {});
  owner_names_.assign(ids.size(), "");
  for (const auto& [name, id] : ids) owner_names_[id] = name;
  auto exclude = [&](const std::string& a, const std::string& b) {
    const auto ia = ids.find(a), ib = ids.find(b);
    if (ia == ids.end() || ib == ids.end()) return;
    excluded_[ia->second].push_back(ib->second);
    excluded_[ib->second].push_back(ia->second);
  };
  for (const NamePair& p : allowed_) exclude(p.first, p.second);
  for (const std::string& name : cable_ignore_) exclude("cable", name);
  for (auto& body : bodies_) {
    for (const std::string& link : body->touch) exclude(body->owner, link);
  }
  for (auto& list : excluded_) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  for (auto& body : bodies_) {
    body->cable_skip = std::binary_search(excluded_[0].begin(), excluded_[0].end(), body->owner_id);
  }
}

void CollisionScene::rebuildPairs() {
  rebuildOwners();
  last_hit_a_ = last_hit_b_ = last_limit_a_ = last_limit_b_ = nullptr;
  moving_.clear();
  static_.clear();
  for (size_t i = 0; i < bodies_.size(); ++i) {
    Body& b = *bodies_[i];
    b.index = static_cast<int>(i);
    (isStatic(b.kind == Body::Kind::Object, b.attached_arm) ? static_ : moving_).push_back(static_cast<int>(i));
  }
  // A body that has just started to move is posed per query from now on;
  // one that has stopped was marked for the tree, which poses it.
  for (int i : moving_) bodies_[i]->volumes_posed = false;
  poses_known_ = false;
  spheres_.resize(bodies_.size());
  for (auto& body : bodies_) {
    body->arms = body->kind == Body::Kind::Link ? link_arms_[body->link]
                 : body->attached_arm >= 0      ? 1u << body->attached_arm
                                                : 0u;
  }
  // Moving pairs in index order; the world does not move against itself,
  // and moving-static pairs are found through the tree at query time.
  pairs_.clear();
  arm_pairs_.assign(arm_names_.size(), {});
  for (size_t x = 0; x < moving_.size(); ++x) {
    for (size_t y = x + 1; y < moving_.size(); ++y) {
      const int i = moving_[x], j = moving_[y];
      if (!keepPair(*bodies_[i], *bodies_[j])) continue;
      pairs_.add(i, j);
      for (size_t a = 0; a < arm_names_.size(); ++a) {
        if ((bodies_[i]->arms | bodies_[j]->arms) & (1u << a)) arm_pairs_[a].add(i, j);
      }
    }
  }
  pairs_.finish();
  for (PairRows& rows : arm_pairs_) rows.finish();
  rebuildPairMaps();
  pairs_dirty_ = false;
  reach_dirty_ = true;
}

void CollisionScene::PairRows::clear() {
  first.clear();
  begin.clear();
  second.clear();
}

void CollisionScene::PairRows::add(int i, int j) {
  if (first.empty() || first.back() != i) {
    first.push_back(i);
    begin.push_back(static_cast<int>(second.size()));
  }
  second.push_back(j);
}

void CollisionScene::PairRows::finish() { begin.push_back(static_cast<int>(second.size())); }

bool CollisionScene::keepPair(const Body& a, const Body& b) const {
  if (a.owner_id == b.owner_id) return false;
  const std::vector<int>& list = excluded_[a.owner_id];
  return list.empty() || !std::binary_search(list.begin(), list.end(), b.owner_id);
}

}  // namespace tetherplan
