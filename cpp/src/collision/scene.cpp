#include "tetherplan/collision/scene.hpp"

#include <algorithm>
#include <map>
#include <cmath>
#include <stdexcept>

#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/collision.h>

#include "narrow_phase.hpp"
#include "scene_body.hpp"
#include "static_tree.hpp"
#include "tetherplan/util/checks.hpp"

namespace tetherplan {


namespace {

NamePair ordered(const std::string& a, const std::string& b) {
  return a < b ? NamePair(a, b) : NamePair(b, a);
}

// Static bodies moved after the tree was built are checked one by one until
// this many have been, then the tree is rebuilt.
constexpr size_t kMaxLoose = 64;


}  // namespace

CollisionScene::CollisionScene(const RobotModel& model) : model_(model), tree_(std::make_unique<StaticTree>()) {
  arm_names_ = model_.armNames();
  if (arm_names_.empty()) throw std::invalid_argument("the robot model has no arms");
  for (const std::string& arm : arm_names_) {
    std::vector<int> slots;
    for (const std::string& joint : model_.arm(arm).jointNames()) {
      slots.push_back(model_.movableJointIndex(joint));
    }
    total_dof_ += static_cast<int>(slots.size());
    arm_slots_.push_back(slots);
    arm_tip_link_.push_back(model_.linkIndex(model_.armTipLink(arm)));
  }
  if (arm_names_.size() > 32) throw std::invalid_argument("the collision scene handles at most 32 arms");
  // Per link, the arms whose joints lie between it and the root.
  std::map<std::string, const JointInfo*> joint_above;
  for (const JointInfo& j : model_.joints()) joint_above[j.child_link] = &j;
  link_arms_.assign(model_.linkNames().size(), 0);
  for (size_t l = 0; l < model_.linkNames().size(); ++l) {
    for (std::string link = model_.linkNames()[l]; joint_above.count(link); link = joint_above[link]->parent_link) {
      for (size_t a = 0; a < arm_names_.size(); ++a) {
        const auto& names = model_.arm(arm_names_[a]).jointNames();
        if (std::find(names.begin(), names.end(), joint_above[link]->name) != names.end()) link_arms_[l] |= 1u << a;
      }
    }
  }
  q_full_ = model_.jointPositions();
}

CollisionScene::~CollisionScene() = default;

int CollisionScene::armIndexOf(const std::string& arm) const {
  for (size_t i = 0; i < arm_names_.size(); ++i) {
    if (arm_names_[i] == arm) return static_cast<int>(i);
  }
  throw std::invalid_argument("unknown arm '" + arm + "'");
}

void CollisionScene::addLinkShape(const std::string& link, const Shape& shape,
                                  const Eigen::Isometry3d& offset) {
  const int index = model_.linkIndex(link);
  if (index < 0) throw std::invalid_argument("no link named '" + link + "' in the robot model");
  std::lock_guard<std::mutex> lock(mutex_);
  auto body = std::make_unique<Body>();
  body->kind = Body::Kind::Link;
  body->owner = link;
  body->link = index;
  body->offset = offset;
  body->geometry = makeGeometry(shape, body->bound_center, body->bound_radius);
  body->volumes = shapeVolumes(shape);
  bodies_.push_back(std::move(body));
  pairs_dirty_ = true;
  tree_dirty_ = true;
}

bool CollisionScene::hasObject(const std::string& name) const {
  for (const auto& body : bodies_) {
    if (body->kind == Body::Kind::Object && body->owner == name) return true;
  }
  return false;
}

namespace {

// The owners of the bodies of one kind, each once, in the order first seen.
template <typename Bodies, typename Kind>
std::vector<std::string> ownersOf(const Bodies& bodies, Kind kind) {
  std::vector<std::string> names;
  for (const auto& body : bodies) {
    if (body->kind == kind && std::find(names.begin(), names.end(), body->owner) == names.end()) {
      names.push_back(body->owner);
    }
  }
  return names;
}

}  // namespace

std::vector<std::string> CollisionScene::objectNames() const { return ownersOf(bodies_, Body::Kind::Object); }

std::vector<std::string> CollisionScene::linkNamesWithGeometry() const {
  return ownersOf(bodies_, Body::Kind::Link);
}

void CollisionScene::addObject(const std::string& name, const std::vector<Shape>& shapes,
                               const std::vector<Eigen::Isometry3d>& offsets,
                               const Eigen::Isometry3d& pose) {
  if (name.empty() || name == "cable") throw std::invalid_argument("object name '" + name + "' is reserved");
  if (model_.hasLink(name)) throw std::invalid_argument("object name '" + name + "' is a robot link");
  if (shapes.empty() || shapes.size() != offsets.size()) {
    throw std::invalid_argument("object '" + name + "' needs one offset per shape and at least one shape");
  }
  std::vector<std::unique_ptr<Body>> made;
  for (size_t i = 0; i < shapes.size(); ++i) {
    auto body = std::make_unique<Body>();
    body->kind = Body::Kind::Object;
    body->owner = name;
    body->offset = offsets[i];
    body->frame = pose;
    body->geometry = makeGeometry(shapes[i], body->bound_center, body->bound_radius);
    body->volumes = shapeVolumes(shapes[i]);
    made.push_back(std::move(body));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (hasObject(name)) throw std::invalid_argument("an object named '" + name + "' already exists");
  for (auto& body : made) bodies_.push_back(std::move(body));
  pairs_dirty_ = true;
  tree_dirty_ = true;
}

void CollisionScene::setObjectPose(const std::string& name, const Eigen::Isometry3d& pose) {
  std::lock_guard<std::mutex> lock(mutex_);
  bool found = false;
  for (auto& body : bodies_) {
    if (body->kind != Body::Kind::Object || body->owner != name) continue;
    if (body->attached_arm >= 0) {
      throw std::invalid_argument("object '" + name + "' is attached; detach it to place it");
    }
    body->frame = pose;
    found = true;
  }
  if (!found) throw std::invalid_argument("no object named '" + name + "'");
  if (tree_dirty_) return;
  // Keep the tree: the moved bodies leave it and are checked one by one.
  for (size_t i = 0; i < bodies_.size(); ++i) {
    Body& body = *bodies_[i];
    if (body.kind != Body::Kind::Object || body.owner != name) continue;
    body.world = body.frame * body.offset;
    body.world_center = body.world * body.bound_center;
    body.world_volumes = body.volumes.posed(body.world);
    body.volumes_posed = true;
    spheres_[i] = sphereOf(body);
    if (in_tree_[i]) {
      in_tree_[i] = 0;
      loose_.push_back(static_cast<int>(i));
    }
  }
  if (loose_.size() > kMaxLoose) tree_dirty_ = true;
}

void CollisionScene::attachObject(const std::string& name, const std::string& arm,
                                  const Eigen::Isometry3d& object_in_tcp,
                                  const std::vector<std::string>& touch_links) {
  const int arm_index = armIndexOf(arm);
  for (const std::string& link : touch_links) {
    if (!model_.hasLink(link)) throw std::invalid_argument("touch link '" + link + "' is not a robot link");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  bool found = false;
  for (auto& body : bodies_) {
    if (body->kind != Body::Kind::Object || body->owner != name) continue;
    body->attached_arm = arm_index;
    body->frame = object_in_tcp;
    body->touch = std::set<std::string>(touch_links.begin(), touch_links.end());
    found = true;
  }
  if (!found) throw std::invalid_argument("no object named '" + name + "'");
  pairs_dirty_ = true;
  tree_dirty_ = true;
}

void CollisionScene::detachObject(const std::string& name, const double* arm_q) {
  std::lock_guard<std::mutex> lock(mutex_);
  poseBodies(arm_q);
  bool found = false;
  for (auto& body : bodies_) {
    if (body->kind != Body::Kind::Object || body->owner != name) continue;
    if (body->attached_arm >= 0) {
      body->frame = link_poses_[arm_tip_link_[body->attached_arm]] * body->frame;
    }
    body->attached_arm = -1;
    body->touch.clear();
    found = true;
  }
  if (!found) throw std::invalid_argument("no object named '" + name + "'");
  pairs_dirty_ = true;
  tree_dirty_ = true;
}

void CollisionScene::removeObject(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  const size_t before = bodies_.size();
  bodies_.erase(std::remove_if(bodies_.begin(), bodies_.end(),
                               [&](const std::unique_ptr<Body>& b) {
                                 return b->kind == Body::Kind::Object && b->owner == name;
                               }),
                bodies_.end());
  if (bodies_.size() == before) throw std::invalid_argument("no object named '" + name + "'");
  pairs_dirty_ = true;
  tree_dirty_ = true;
}

void CollisionScene::setCableOptions(double radius, double tail_trim,
                                     const std::vector<std::string>& ignore, double robot_margin) {
  requirePositive(radius, "cable radius");
  if (!(tail_trim >= 0.0) || !std::isfinite(tail_trim)) {
    throw std::invalid_argument("cable tail trim must be >= 0");
  }
  if (!(robot_margin >= 0.0) || !std::isfinite(robot_margin)) {
    throw std::invalid_argument("cable robot margin must be >= 0");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  cable_radius_ = radius;
  cable_tail_trim_ = tail_trim;
  cable_robot_margin_ = robot_margin;
  cable_ignore_ = std::set<std::string>(ignore.begin(), ignore.end());
  pairs_dirty_ = true;
}

namespace {

// The bounding-sphere test of bodiesCollide, on packed spheres.
bool spheresApart(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  const double reach = a[3] + b[3];
  return (a.head<3>() - b.head<3>()).squaredNorm() > reach * reach;
}

// Up to this many static bodies are run through one by one, not through the tree.
constexpr size_t kFewStatics = 16;

}  // namespace

Eigen::Vector4d CollisionScene::sphereOf(const Body& body) {
  return Eigen::Vector4d(body.world_center.x(), body.world_center.y(), body.world_center.z(), body.bound_radius);
}

const Volumes& CollisionScene::posedVolumes(const Body& body) {
  if (!body.volumes_posed) {
    body.volumes.poseInto(body.world, body.world_volumes);
    body.volumes_posed = true;
  }
  return body.world_volumes;
}

void CollisionScene::rebuildTree() {
  if (pairs_dirty_) rebuildPairs();
  in_tree_.assign(bodies_.size(), 0);
  spheres_.resize(bodies_.size());
  loose_.clear();
  std::vector<Eigen::Vector3d> centers;
  std::vector<double> radii;
  std::vector<int> ids;
  for (int i : static_) {
    Body& body = *bodies_[i];
    body.world = body.frame * body.offset;
    body.world_center = body.world * body.bound_center;
    body.world_volumes = body.volumes.posed(body.world);
    body.volumes_posed = true;
    spheres_[i] = sphereOf(body);
    if (body.world_center.allFinite() && std::isfinite(body.bound_radius)) {
      centers.push_back(body.world_center);
      radii.push_back(body.bound_radius);
      ids.push_back(i);
      in_tree_[i] = 1;
    } else {
      loose_.push_back(i);  // no finite bound: always checked
    }
  }
  tree_->build(centers, radii, ids);
  tree_dirty_ = false;
}

void CollisionScene::poseBodies(const double* arm_q) {
  for (int j = 0; j < total_dof_; ++j) {
    if (!std::isfinite(arm_q[j])) throw std::invalid_argument("arm configuration contains NaN or inf");
  }
  int offset = 0;
  for (size_t a = 0; a < arm_slots_.size(); ++a) {
    for (size_t j = 0; j < arm_slots_[a].size(); ++j) q_full_[arm_slots_[a][j]] = arm_q[offset + j];
    offset += static_cast<int>(arm_slots_[a].size());
  }
  if (pairs_dirty_) rebuildPairs();
  if (tree_dirty_) rebuildTree();  // static bodies are posed there and in setObjectPose
  // Only the links below a joint that moved since the last query, and the
  // bodies on them: a planner moving one arm leaves the rest in place.
  if (poses_known_) {
    model_.updateLinkPoses(q_full_, posed_q_, link_poses_, link_moved_);
  } else {
    model_.linkPoses(q_full_, link_poses_);
    link_moved_.assign(link_poses_.size(), 1);
    poses_known_ = true;
  }
  posed_q_ = q_full_;
  for (int index : moving_) {
    Body* body = bodies_[index].get();
    const bool attached = body->kind == Body::Kind::Object && body->attached_arm >= 0;
    const int link = attached ? arm_tip_link_[body->attached_arm] : body->link;
    if (link < 0 || !link_moved_[link]) continue;
    body->world = link_poses_[link] * (attached ? body->frame * body->offset : body->offset);
    body->world_center = body->world * body->bound_center;
    body->volumes_posed = false;
    spheres_[index] = sphereOf(*body);
  }
}

void CollisionScene::poseCable(const CablePolyline& cable) {
  active_cable_segments_ = 0;
  if (cable.count == 0) return;
  if (cable.count < 2) throw std::invalid_argument("a cable needs at least 2 points");
  const int segments = cable.count - 1;
  const auto cable_body = [](double radius) {
    auto body = std::make_unique<Body>();
    body->kind = Body::Kind::Cable;
    body->owner = "cable";
    body->owner_id = 0;
    body->geometry = std::make_shared<fcl::Capsuled>(radius, 0.0);
    return body;
  };
  // One segment's body: the capsule a -> b of `length`.
  const auto pose_segment = [](Body& body, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double length,
                               double radius) {
    auto* capsule = static_cast<fcl::Capsuled*>(body.geometry.get());
    capsule->radius = radius;
    capsule->lz = length;
    capsule->computeLocalAABB();
    body.world = segmentPose(a, b);
    body.bound_radius = radius + 0.5 * length;
    body.world_center = body.world.translation();
    Volumes& v = body.world_volumes;
    v.outer_count = v.inner_count = 1;
    v.outer[0] = v.inner[0] = Volume::capsule(a, b, radius);
    v.exact = true;
    body.volumes_posed = true;
  };
  while (static_cast<int>(cable_bodies_.size()) < segments) {
    cable_bodies_.push_back(cable_body(cable_radius_));
    cable_halo_bodies_.push_back(cable_body(cable_radius_ + cable_robot_margin_));
  }
  for (int s = 0; s < segments; ++s) {
    Eigen::Vector3d a(cable.points + 3 * s), b(cable.points + 3 * (s + 1));
    if (!a.allFinite() || !b.allFinite()) throw std::invalid_argument("cable point is not finite");
    Eigen::Vector3d dir = b - a;
    double length = dir.norm();
    if (length < 1e-12) continue;
    dir /= length;
    if (s == 0) {
      // The cable leaves the tool at T: its first stretch touches the tool
      // (and the fingers near it) by construction.
      if (length <= cable_tail_trim_) continue;
      a += dir * cable_tail_trim_;
      length -= cable_tail_trim_;
    }
    const int k = active_cable_segments_++;
    pose_segment(*cable_bodies_[k], a, b, length, cable_radius_);
    if (cable_robot_margin_ > 0.0) {
      pose_segment(*cable_halo_bodies_[k], a, b, length, cable_radius_ + cable_robot_margin_);
    }
  }
}

namespace {

// A static box is often far flatter than its bounding sphere (the table):
// the other body's sphere is held against the box itself.
bool sphereClearOfStaticBox(const Eigen::Vector3d& center, double radius, const Volumes& box) {
  const Volume& v = box.outer[0];
  const Eigen::Vector3d p = (v.axes.transpose() * (center - v.a)).cwiseAbs() - v.half;
  return p.cwiseMax(0.0).squaredNorm() > radius * radius;
}

bool isStaticBox(const Volumes& v, bool is_static) {
  return is_static && v.exact && v.outer[0].kind == Volume::Kind::Box;
}

}  // namespace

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
  return pairCollides(a.geometry.get(), posedVolumes(a), a.world, b.geometry.get(), posedVolumes(b), b.world,
                      narrow_count_);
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
  const bool one_arm = arms != kAllArms && (arms & (arms - 1)) == 0;
  // Contacts only: the bounding spheres, packed side by side, sort out the
  // far pairs before any body is touched.
  const bool contacts = filter == Filter::Matrix;
  for (const auto& [i, j] : one_arm ? arm_pairs_[__builtin_ctz(arms)] : pairs_) {
    if (contacts && spheresApart(spheres_[i], spheres_[j])) continue;
    if (!one_arm && arms != kAllArms && !((bodies_[i]->arms | bodies_[j]->arms) & arms)) continue;
    if (!visit(*bodies_[i], *bodies_[j])) return;
  }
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
    const Eigen::Vector4d sphere = sphereOf(segment), halo_sphere = sphereOf(halo);
    for (int m : moving_) {
      const Body& body = *bodies_[m];
      const bool link = body.kind == Body::Kind::Link;
      if (body.cable_skip || (contacts && spheresApart(link ? halo_sphere : sphere, spheres_[m]))) continue;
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

template <typename Visit>
bool CollisionScene::forStaticNear(const Eigen::Vector3d& center, double radius, bool every, Visit&& visit) {
  if (every || static_.size() <= kFewStatics) {
    // A handful of static bodies (a table, a box or two): their packed
    // spheres are quicker to run through than the tree.
    const Eigen::Vector4d sphere(center.x(), center.y(), center.z(), radius);
    for (int s : static_) {
      if (!every && spheresApart(sphere, spheres_[s])) continue;
      if (!visit(s)) return false;
    }
    return true;
  }
  if (!tree_->query(center, radius, [&](int s) { return !in_tree_[s] || visit(s); })) return false;
  for (int s : loose_) {
    if (!visit(s)) return false;
  }
  return true;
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

std::vector<NamePair> CollisionScene::collisions(const double* arm_q, const CablePolyline& cable) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++check_count_;
  poseBodies(arm_q);
  poseCable(cable);
  // Owner ids, not names, while checking (an owner pair already found is
  // not checked again); each pair named once at the end.
  std::vector<std::pair<int, int>> ids;
  std::vector<NamePair> found;
  forEachCandidatePair(Filter::Matrix, [&](const Body& a, const Body& b) {
    const std::pair<int, int> id = std::minmax(a.owner_id, b.owner_id);
    if (std::find(ids.begin(), ids.end(), id) != ids.end() || !bodiesCollide(a, b)) return true;
    ids.push_back(id);
    found.push_back(ordered(a.owner, b.owner));
    return true;
  });
  std::sort(found.begin(), found.end());
  return found;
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
    const DistanceAnswer d = pairDistance(a.geometry.get(), a.world, b.geometry.get(), b.world);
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

}  // namespace tetherplan
