// The scene's queries: which pairs a query meets (bounding spheres, the
// static tree), how one pair is decided, and the answers built on them
// (validity, contacts per state or along a path, distance, robot contacts).
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "narrow_phase.hpp"
#include "scene_body.hpp"
#include "scene_near.hpp"

namespace tetherplan {

namespace {

NamePair ordered(const std::string& a, const std::string& b) {
  return a < b ? NamePair(a, b) : NamePair(b, a);
}

}  // namespace

bool CollisionScene::spheresMeet(const Sphere& a, const Sphere& b) {
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z, reach = a.r + b.r;
  return dx * dx + dy * dy + dz * dz <= reach * reach;
}

bool CollisionScene::bodiesCollide(const Body& a, const Body& b) {
  const double reach = a.bound_radius + b.bound_radius;
  if ((a.world_center - b.world_center).squaredNorm() > reach * reach) return false;
  if (isStaticBox(b.world_volumes, b.kind == Body::Kind::Object && b.attached_arm < 0) &&
      sphereClearOfStaticBox(a.world_center, a.bound_radius, b.world_volumes)) {
    return false;
  }
  if (isStaticBox(a.world_volumes, a.kind == Body::Kind::Object && a.attached_arm < 0) &&
      sphereClearOfStaticBox(b.world_center, b.bound_radius, a.world_volumes)) {
    return false;
  }
  if ((!a.pair_maps.empty() || !b.pair_maps.empty()) && pairMapBound(a, b) > 0.0) return false;
  const Volumes& volumes_a = posedVolumes(a);
  const Volumes& volumes_b = posedVolumes(b);
  return pairCollides(a.geometry.get(), volumes_a, a.world, b.geometry.get(), volumes_b, b.world, narrow_count_);
}

template <typename Visit>
bool CollisionScene::forMovingPairs(Filter filter, Visit&& visit, std::uint32_t arms) {
  const bool one_arm = arms != kAllArms && (arms & (arms - 1)) == 0;
  const PairRows& rows = one_arm ? arm_pairs_[__builtin_ctz(arms)] : pairs_;
  auto wanted = [&](int i, int j) {
    return one_arm || arms == kAllArms || ((bodies_[i]->arms | bodies_[j]->arms) & arms);
  };
  const int row_count = static_cast<int>(rows.first.size());
  if (filter != Filter::Matrix) {
    for (int r = 0; r < row_count; ++r) {
      const int i = rows.first[r];
      for (int k = rows.begin[r]; k < rows.begin[r + 1]; ++k) {
        if (wanted(i, rows.second[k]) && !visit(*bodies_[i], *bodies_[rows.second[k]])) return false;
      }
    }
    return true;
  }
  // Contacts: the bounding spheres, packed side by side, sort out the far
  // pairs before any body is touched.
  const Sphere* spheres = spheres_.data();
  for (int r = 0; r < row_count; ++r) {
    const int i = rows.first[r];
    const Sphere a = spheres[i];
    for (int k = rows.begin[r]; k < rows.begin[r + 1]; ++k) {
      const int j = rows.second[k];
      if (spheresMeet(a, spheres[j]) && wanted(i, j) && !visit(*bodies_[i], *bodies_[j])) return false;
    }
  }
  return true;
}

template <typename Visit>
void CollisionScene::forEachCandidatePair(Filter filter, Visit&& visit, std::uint32_t arms) {
  if (filter == Filter::SelfOnly) {
    std::vector<int> links;
    for (size_t i = 0; i < bodies_.size(); ++i) {
      if (bodies_[i]->kind == Body::Kind::Link) links.push_back(static_cast<int>(i));
    }
    for (size_t x = 0; x < links.size(); ++x) {
      for (size_t y = x + 1; y < links.size(); ++y) {
        const Body& a = *bodies_[links[x]];
        const Body& b = *bodies_[links[y]];
        if (a.owner == b.owner) continue;
        if (!visit(a, b)) return;
      }
    }
    return;
  }
  if (pairs_dirty_) rebuildPairs();
  if (tree_dirty_) rebuildTree();
  if (!forMovingPairs(filter, visit, arms)) return;
  const bool contacts = filter == Filter::Matrix;
  // A moving and a static body, in index order (as the narrow phase has
  // always seen them).
  auto with_static = [&](int m, int s) {
    const Body& a = *bodies_[std::min(m, s)];
    const Body& b = *bodies_[std::max(m, s)];
    if (!keepPair(a, b)) return true;
    return static_cast<bool>(visit(a, b));
  };
  const bool every = filter == Filter::Every;
  for (int m : moving_) {
    const Body& body = *bodies_[m];
    if (arms != kAllArms && !(body.arms & arms)) continue;
    if (!forStaticNear(body.world_center, body.bound_radius, every, [&](int s) { return with_static(m, s); })) {
      return;
    }
  }
  for (int k = 0; k < active_cable_segments_; ++k) {
    const Body& segment = *cable_bodies_[k];
    // Robot links meet the segment's halo (its radius + the robot margin).
    const Body& halo = cable_robot_margin_ > 0.0 ? *cable_halo_bodies_[k] : segment;
    const Sphere sphere = sphereOf(segment), halo_sphere = sphereOf(halo);
    for (int m : moving_) {
      const Body& body = *bodies_[m];
      const bool link = body.kind == Body::Kind::Link;
      if (body.cable_skip || (contacts && !spheresMeet(link ? halo_sphere : sphere, spheres_[m]))) continue;
      if (!visit(link ? halo : segment, body)) return;
    }
    auto with_cable = [&](int s) {
      const Body& body = *bodies_[s];
      if (body.cable_skip) return true;
      return static_cast<bool>(visit(segment, body));
    };
    if (!forStaticNear(segment.world_center, segment.bound_radius, every, with_cable)) return;
  }
}

bool CollisionScene::isValid(const double* arm_q, const CablePolyline& cable) {
  return isValidPairs(arm_q, cable, kAllArms);
}

bool CollisionScene::isValidMoving(const double* arm_q, const CablePolyline& cable, const std::string& arm) {
  return isValidPairs(arm_q, cable, 1u << armIndexOf(arm));
}

bool CollisionScene::isValidPairs(const double* arm_q, const CablePolyline& cable, std::uint32_t arms) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++check_count_;
  poseBodies(arm_q);
  poseCable(cable);
  if (last_hit_a_ != nullptr && (arms == kAllArms || ((last_hit_a_->arms | last_hit_b_->arms) & arms)) &&
      bodiesCollide(*last_hit_a_, *last_hit_b_)) {
    return false;
  }
  bool valid = true;
  forEachCandidatePair(Filter::Matrix, [&](const Body& a, const Body& b) {
    if (!bodiesCollide(a, b)) return true;
    valid = false;
    // A cable segment's body is reused for whatever segment it carries next.
    if (a.kind != Body::Kind::Cable && b.kind != Body::Kind::Cable) {
      last_hit_a_ = &a;
      last_hit_b_ = &b;
    }
    return false;
  }, arms);
  return valid;
}

PathContacts CollisionScene::contactsAlong(const double* arm_qs, int count, const CablePolyline* cables) {
  std::lock_guard<std::mutex> lock(mutex_);
  PathContacts out;
  out.states.resize(count);
  // Owner ids, not names, while checking; each distinct pair named once at
  // the end, numbered in state order whatever the threads did.
  std::vector<std::vector<std::pair<int, int>>> ids(count);
  const int threads = std::min(threads_, count / kStatesPerThread);
  if (threads > 1) {
    contactIdsInParallel(arm_qs, count, cables, threads, ids);
  } else {
    contactIdsAlong(arm_qs, 0, count, cables, ids);
  }
  std::map<std::pair<int, int>, int> index;
  for (int s = 0; s < count; ++s) {
    for (const auto& id : ids[s]) {
      const auto it = index.emplace(id, static_cast<int>(index.size())).first;
      out.states[s].push_back(it->second);
    }
  }
  // Pairs sorted by name, and each state's indices into them sorted too.
  std::vector<NamePair> named(index.size());
  for (const auto& [id, k] : index) named[k] = ordered(owner_names_[id.first], owner_names_[id.second]);
  std::vector<int> order(named.size()), rank(named.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  std::sort(order.begin(), order.end(), [&](int x, int y) { return named[x] < named[y]; });
  for (size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r);
  out.pairs.reserve(named.size());
  for (int k : order) out.pairs.push_back(named[k]);
  for (auto& state : out.states) {
    for (int& k : state) k = rank[k];
    std::sort(state.begin(), state.end());
  }
  return out;
}

void CollisionScene::contactIdsAlong(const double* arm_qs, int begin, int end, const CablePolyline* cables,
                                     std::vector<std::vector<std::pair<int, int>>>& ids) {
  for (int s = begin; s < end; ++s) {
    ++check_count_;
    poseBodies(arm_qs + static_cast<std::ptrdiff_t>(s) * total_dof_);
    poseCable(cables ? cables[s] : CablePolyline{});
    std::vector<std::pair<int, int>>& state_ids = ids[s];
    // An owner pair already found in the state is not checked again.
    forEachCandidatePair(Filter::Matrix, [&](const Body& a, const Body& b) {
      const std::pair<int, int> id = std::minmax(a.owner_id, b.owner_id);
      if (std::find(state_ids.begin(), state_ids.end(), id) != state_ids.end() || !bodiesCollide(a, b)) return true;
      state_ids.push_back(id);
      return true;
    });
  }
}

std::vector<NamePair> CollisionScene::collisions(const double* arm_q, const CablePolyline& cable) {
  return contactsAlong(arm_q, 1, &cable).pairs;
}

std::vector<NamePair> CollisionScene::allRobotContacts(const double* arm_q) {
  std::lock_guard<std::mutex> lock(mutex_);
  poseBodies(arm_q);
  std::set<NamePair> found;
  forEachCandidatePair(Filter::SelfOnly, [&](const Body& a, const Body& b) {
    if (!found.count(ordered(a.owner, b.owner)) && bodiesCollide(a, b)) {
      found.insert(ordered(a.owner, b.owner));
    }
    return true;
  });
  return std::vector<NamePair>(found.begin(), found.end());
}

DistanceAnswer CollisionScene::distance(const double* arm_q, const CablePolyline& cable) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++check_count_;
  poseBodies(arm_q);
  poseCable(cable);
  DistanceAnswer best;
  best.distance = INFINITY;
  forEachCandidatePair(Filter::Every, [&](const Body& a, const Body& b) {
    // Bounding spheres give a lower bound: skip pairs that cannot beat the best.
    const double lower = (a.world_center - b.world_center).norm() - a.bound_radius - b.bound_radius;
    if (lower >= best.distance) return true;
    ++narrow_count_;
    const DistanceAnswer d = pairDistance(a.geometry.get(), worldOf(a), b.geometry.get(), worldOf(b));
    if (d.in_collision) {
      best = d;
      best.pair = ordered(a.owner, b.owner);
      return false;
    }
    if (d.distance < best.distance) {
      const bool swap = !(a.owner < b.owner);
      best = d;
      best.pair = ordered(a.owner, b.owner);
      if (swap) std::swap(best.point_a, best.point_b);
    }
    return true;
  });
  return best;
}

bool CollisionScene::polylineMeetsLinks(const double* arm_q, const CablePolyline& line, double radius,
                                        const std::vector<int>& links) {
  if (line.count < 2) throw std::invalid_argument("a polyline needs at least 2 points");
  if (!(radius > 0.0)) throw std::invalid_argument("polyline radius: expected a positive number");
  std::lock_guard<std::mutex> lock(mutex_);
  ++check_count_;
  poseBodies(arm_q);
  const std::unique_ptr<Body> segment = cableBody(radius);
  for (int s = 0; s + 1 < line.count; ++s) {
    const Eigen::Vector3d a(line.points + 3 * s), b(line.points + 3 * (s + 1));
    if (!a.allFinite() || !b.allFinite()) throw std::invalid_argument("polyline point is not finite");
    const double length = (b - a).norm();
    if (length < 1e-12) continue;
    poseSegment(*segment, a, b, length, radius);
    for (const auto& body : bodies_) {
      if (body->kind != Body::Kind::Link ||
          std::find(links.begin(), links.end(), body->link) == links.end()) {
        continue;
      }
      if (bodiesCollide(*segment, *body)) return true;
    }
  }
  return false;
}

}  // namespace tetherplan
